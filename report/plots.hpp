#pragma once
// PNG charts for the reports: panels of histograms (before / after quality improvement, as in the
// meshing paper's Fig. 13) and line plots (rate constant against ionic strength).

#include <string>
#include <vector>

namespace molmesh::report {

// "Nice" tick values (1, 2 or 5 × 10^k apart) covering [low, high] with about `count` ticks,
// first ≤ low and last ≥ high. low < high required.
std::vector<double> axis_ticks(double low, double high, int count);

// Tick values for a logarithmic axis over [low, high] (both > 0): the powers of ten in it, with
// 2 and 5 times them when fewer than three powers fall inside.
std::vector<double> log_axis_ticks(double low, double high);

struct HistogramSeries {
  std::string label;
  std::vector<double> counts;  // one per equal bin over the panel's [low, high]
};

struct HistogramPanel {
  std::string title, x_label;
  double low = 0.0, high = 1.0;
  std::vector<HistogramSeries> series;  // drawn side by side in each bin, as fractions of their totals
};

// Writes `path` (atomically): the panels in a grid of two columns under `title`.
void write_histograms_png(const std::string& path, const std::string& title, const std::vector<HistogramPanel>& panels);

struct LineSeries {
  std::string label;
  std::vector<double> x, y;
};

struct LinePlot {
  std::string title, x_label, y_label;
  bool log_y = false;  // needs every y > 0
  std::vector<LineSeries> series;
};

// Writes `path` (atomically).
void write_line_plot_png(const std::string& path, const LinePlot& plot);

}  // namespace molmesh::report
