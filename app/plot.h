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
  bool points = false;    ///< markers only (measured points, e.g. calibration holds)
  bool impulses = false;  ///< vertical bars from 0 (correlations per lag)
  int x_column = 1;       ///< the column on the x axis
};

struct PlotSpec {
  std::string png_path;
  std::string title;
  std::string data_path;  ///< log with '#' header lines
  std::string x_label;
  std::string y_label;
  std::string y2_label;  ///< empty: no right axis
  std::vector<PlotSeries> series;
  bool log_x = false;     ///< logarithmic x axis
  bool points = false;    ///< mark the data points (lines and points)
  std::string y_range{};  ///< gnuplot range of the left axis, e.g. "[0:1]"; empty: automatic
  std::string x_range{};  ///< gnuplot range of the x axis, e.g. "[2.5:6]"; empty: automatic
  std::string key{};      ///< gnuplot key placement, e.g. "top right"; empty: top left
  /// Horizontal lines ±band (a 95 % band of correlations), drawn dashed; 0: none.
  double band = 0.0;
  /// Text labels at graph coordinates: {x, y in 0…1, text} (metrics marked on a plot).
  struct Label {
    double x, y;
    std::string text;
  };
  std::vector<Label> labels{};
};

/// The file name without its folder, for titles ("…/data/x.tsv" → "x.tsv").
std::string short_name(const std::string& path);

/// Series colours, colour-blind safe (Okabe & Ito): blue, vermillion, bluish green, black,
/// reddish purple, sky blue, orange; series k takes colour k mod 7.
extern const char* const kPalette[7];

/// Renders the plot (1200×700 PNG). Throws std::runtime_error with gnuplot's status.
void plot_log(const PlotSpec& spec);
/// Several panels in one PNG (each panel's png_path is ignored): stacked, or row by row
/// in a grid of `columns` columns.
void plot_panels(const std::string& png_path, const std::string& title,
                 const std::vector<PlotSpec>& panels, int columns = 1);

}  // namespace ipamacs::app
