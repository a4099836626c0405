#pragma once
// PNG plots of TAB-separated logs through gnuplot (Debian package gnuplot-nox).
//
//   PlotSpec spec{"ol.png", "open-loop run", "ol.tsv", "time [s]", {...}};
//   plot_log(spec);   // throws std::runtime_error if gnuplot is missing or fails

#include <string>
#include <vector>

namespace ipamacs::app {

struct PlotSeries {
  int column;  ///< 1-based column in the log
  std::string label;
  bool right_axis = false;
};

struct PlotSpec {
  std::string png_path;
  std::string title;
  std::string data_path;  ///< log with '#' header lines
  std::string x_label;
  std::string y_label;
  std::string y2_label;  ///< empty: no right axis
  std::vector<PlotSeries> series;
};

/// Renders the plot (1200×700 PNG). Throws std::runtime_error with gnuplot's status.
void plot_log(const PlotSpec& spec);

}  // namespace ipamacs::app
