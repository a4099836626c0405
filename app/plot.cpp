#include "app/plot.h"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>

namespace ipamacs::app {
namespace {

// gnuplot single-quoted string: a quote is written twice.
std::string quoted(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("''") : std::string(1, c);
  return out + "'";
}

}  // namespace

const char* const kPalette[7] = {"#0072B2", "#D55E00", "#009E73", "#000000",
                                 "#CC79A7", "#56B4E9", "#E69F00"};

std::string short_name(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

namespace {

// Axes, labels and the plot command of one panel.
std::string panel_script(const PlotSpec& spec) {
  std::string script = "set title " + quoted(spec.title) + "\nunset label\n";
  for (const PlotSpec::Label& l : spec.labels) {
    char at[64];
    std::snprintf(at, sizeof at, " at graph %.3f,%.3f", l.x, l.y);
    script += "set label " + quoted(l.text) + at + " front\n";
  }
  script += "set xlabel " + quoted(spec.x_label) + "\nset ylabel " + quoted(spec.y_label) + "\n";
  script += "set grid\nset key " + (spec.key.empty() ? std::string("top left") : spec.key) +
            "\nset datafile separator '\\t'\n";
  if (spec.log_x) script += "set logscale x\n";
  if (!spec.y_range.empty()) script += "set yrange " + spec.y_range + "\n";
  script += "set xrange " + (spec.x_range.empty() ? std::string("[*:*]") : spec.x_range) + "\n";
  if (!spec.y2_label.empty()) {
    script += "set y2label " + quoted(spec.y2_label) + "\nset y2tics\nset ytics nomirror\n";
  }
  script += "plot ";
  for (size_t k = 0; k < spec.series.size(); ++k) {
    const PlotSeries& s = spec.series[k];
    const std::string style = s.impulses    ? " with impulses lw 3"
                              : s.points    ? " with points pt 7 ps 1.3"
                              : spec.points ? " with linespoints pt 7 lw 1.5"
                                            : " with lines lw 1.5";
    script += (k ? ", " : "") + quoted(spec.data_path) + " using " + std::to_string(s.x_column) +
              ":" + std::to_string(s.column) + style + " lc rgb '" + kPalette[k % 7] + "' title " +
              quoted(s.label) + (s.right_axis ? " axes x1y2" : " axes x1y1");
  }
  if (spec.band > 0.0) {
    char band[192];
    std::snprintf(band, sizeof band,
                  ", %.6g with lines dt 2 lc rgb '#555555' title '95 %% band', -%.6g with lines "
                  "dt 2 lc rgb '#555555' notitle",
                  spec.band, spec.band);
    script += band;
  }
  script += "\n";
  return script;
}

void run_gnuplot(const std::string& script, const std::string& png_path) {
  // gnuplot's messages go to a temporary file, its standard output nowhere: when it cannot
  // open the PNG it would otherwise write the image to our standard output.
  char messages[] = "/tmp/ipamacs-gnuplot-XXXXXX";
  const int fd = mkstemp(messages);
  if (fd < 0) throw std::runtime_error(png_path + ": cannot create a temporary file for gnuplot");
  close(fd);
  const std::string command = std::string("gnuplot >/dev/null 2>") + messages;
  FILE* pipe = popen(command.c_str(), "w");
  if (!pipe) {
    std::remove(messages);
    throw std::runtime_error("cannot start gnuplot (install the gnuplot-nox package)");
  }
  std::fwrite(script.data(), 1, script.size(), pipe);
  const int status = pclose(pipe);
  std::string said;
  if (std::FILE* f = std::fopen(messages, "r")) {
    char buf[512];
    const std::size_t n = std::fread(buf, 1, sizeof buf - 1, f);
    said.assign(buf, n);
    std::fclose(f);
  }
  std::remove(messages);
  while (!said.empty() && (said.back() == '\n' || said.back() == ' ')) said.pop_back();
  if (status == -1 || !WIFEXITED(status) || WEXITSTATUS(status) == 127) {
    throw std::runtime_error(png_path + ": cannot run gnuplot (install the gnuplot-nox package)");
  }
  if (WEXITSTATUS(status) != 0 || said.find("cannot open") != std::string::npos) {
    throw std::runtime_error(png_path + ": gnuplot failed" +
                             (said.empty() ? std::string() : ": " + said));
  }
}

}  // namespace

void plot_log(const PlotSpec& spec) {
  std::string script = "set terminal pngcairo size 1200,700 noenhanced font 'sans,11'\n";
  script += "set output " + quoted(spec.png_path) + "\n";
  run_gnuplot(script + panel_script(spec), spec.png_path);
}

void plot_panels(const std::string& png_path, const std::string& title,
                 const std::vector<PlotSpec>& panels, int columns) {
  if (panels.empty()) throw std::invalid_argument(png_path + ": nothing to plot");
  columns = std::max(1, columns);
  const int rows = (static_cast<int>(panels.size()) + columns - 1) / columns;
  const int height = 120 + 330 * rows, width = columns == 1 ? 1200 : 750 * columns;
  std::string script = "set terminal pngcairo size " + std::to_string(width) + "," +
                       std::to_string(height) + " noenhanced font 'sans,10'\n";
  script += "set output " + quoted(png_path) + "\n";
  script += "set multiplot layout " + std::to_string(rows) + "," + std::to_string(columns) +
            " title " + quoted(title) + "\n";
  for (const PlotSpec& p : panels) {
    script += "unset logscale\nunset y2label\nunset y2tics\nset ytics mirror\n";
    script += panel_script(p);
  }
  script += "unset multiplot\n";
  run_gnuplot(script, png_path);
}

}  // namespace ipamacs::app
