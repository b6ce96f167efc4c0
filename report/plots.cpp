#include "report/plots.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include "report/cairo_canvas.hpp"

namespace molmesh::report {

namespace {

struct Rect {
  double left, top, width, height;
  double right() const { return left + width; }
  double bottom() const { return top + height; }
};

// Maps data coordinates into a plot rectangle (y up), linear or logarithmic in y.
struct Axes {
  Rect area;
  double x_low, x_high, y_low, y_high;
  bool log_y = false;
  double x(double value) const { return area.left + (value - x_low) / (x_high - x_low) * area.width; }
  double y(double value) const {
    const double t = log_y ? (std::log10(value) - std::log10(y_low)) / (std::log10(y_high) - std::log10(y_low))
                           : (value - y_low) / (y_high - y_low);
    return area.bottom() - t * area.height;
  }
};

std::string tick_label(double value) {
  char text[32];
  if (value == 0.0) return "0";
  const double magnitude = std::abs(value);
  if (magnitude >= 1e4 || magnitude < 1e-3)
    std::snprintf(text, sizeof text, "%.3g", value);
  else
    std::snprintf(text, sizeof text, "%g", value);
  return text;
}

// Grid lines, ticks and their labels, the frame, and the axis labels.
void draw_axes(const Canvas& canvas, const Axes& axes, const std::vector<double>& x_ticks,
               const std::vector<double>& y_ticks, const std::string& x_label, const std::string& y_label) {
  cairo_t* cr = canvas.context();
  cairo_set_line_width(cr, 1.0);
  for (const double t : y_ticks) {
    if (t < axes.y_low || t > axes.y_high) continue;
    canvas.set_color(grid_color);
    cairo_move_to(cr, axes.area.left, axes.y(t));
    cairo_line_to(cr, axes.area.right(), axes.y(t));
    cairo_stroke(cr);
    canvas.set_color(ink_color);
    canvas.text(tick_label(t), axes.area.left - 6, axes.y(t), 13, 1.0, 0.5);
  }
  for (const double t : x_ticks) {
    if (t < axes.x_low || t > axes.x_high) continue;
    canvas.set_color(ink_color);
    cairo_move_to(cr, axes.x(t), axes.area.bottom());
    cairo_line_to(cr, axes.x(t), axes.area.bottom() + 5);
    cairo_stroke(cr);
    canvas.text(tick_label(t), axes.x(t), axes.area.bottom() + 9, 13, 0.5, 0.0);
  }
  canvas.set_color(ink_color);
  cairo_rectangle(cr, axes.area.left, axes.area.top, axes.area.width, axes.area.height);
  cairo_stroke(cr);
  canvas.text(x_label, axes.area.left + 0.5 * axes.area.width, axes.area.bottom() + 30, 14, 0.5, 0.0);
  canvas.text(y_label, axes.area.left - 58, axes.area.top + 0.5 * axes.area.height, 14, 0.5, 0.5, -M_PI / 2);
}

void draw_legend(const Canvas& canvas, const std::vector<std::string>& labels, double left, double top) {
  for (std::size_t i = 0; i < labels.size(); ++i) {
    const double y = top + 22.0 * double(i);
    canvas.set_color(category_color(i));
    cairo_rectangle(canvas.context(), left, y, 14, 14);
    cairo_fill(canvas.context());
    canvas.set_color(ink_color);
    canvas.text(labels[i], left + 20, y + 7, 13, 0.0, 0.5);
  }
}

void draw_histogram_panel(const Canvas& canvas, const HistogramPanel& panel, const Rect& cell) {
  std::vector<std::vector<double>> fractions;
  double highest = 0.0;
  for (const HistogramSeries& series : panel.series) {
    double total = 0.0;
    for (const double c : series.counts) total += c;
    std::vector<double> f;
    for (const double c : series.counts) f.push_back(total > 0.0 ? c / total : 0.0);
    for (const double v : f) highest = std::max(highest, v);
    fractions.push_back(std::move(f));
  }
  if (highest <= 0.0) highest = 1.0;
  const std::vector<double> y_ticks = axis_ticks(0.0, highest, 5);
  const Axes axes{{cell.left + 75, cell.top + 35, cell.width - 100, cell.height - 95},
                  panel.low, panel.high, 0.0, y_ticks.back(), false};
  canvas.set_color(ink_color);
  canvas.text(panel.title, cell.left + 0.5 * cell.width, cell.top + 12, 16, 0.5, 0.5);
  draw_axes(canvas, axes, axis_ticks(panel.low, panel.high, 6), y_ticks, panel.x_label, "fraction");
  cairo_t* cr = canvas.context();
  for (std::size_t s = 0; s < fractions.size(); ++s) {
    const std::size_t bins = fractions[s].size();
    const double bin_width = (panel.high - panel.low) / double(bins);
    const double bar_width = bin_width / double(fractions.size());
    canvas.set_color(category_color(s));
    for (std::size_t b = 0; b < bins; ++b) {
      if (fractions[s][b] <= 0.0) continue;
      const double x0 = axes.x(panel.low + double(b) * bin_width + double(s) * bar_width);
      const double x1 = axes.x(panel.low + double(b) * bin_width + double(s + 1) * bar_width);
      cairo_rectangle(cr, x0, axes.y(fractions[s][b]), std::max(1.0, x1 - x0), axes.y(0.0) - axes.y(fractions[s][b]));
      cairo_fill(cr);
    }
  }
  std::vector<std::string> labels;
  for (const HistogramSeries& series : panel.series) labels.push_back(series.label);
  draw_legend(canvas, labels, axes.area.left + 8, axes.area.top + 8);
}

}  // namespace

std::vector<double> axis_ticks(double low, double high, int count) {
  if (!(high > low)) throw std::invalid_argument("axis_ticks needs low < high");
  const double raw_step = (high - low) / std::max(1, count - 1);
  const int exponent = int(std::floor(std::log10(raw_step)));
  // The round step nearest the raw one on a log scale, as multiple × 10^exponent.
  double multiple = 1.0;
  for (const double candidate : {2.0, 5.0, 10.0})
    if (std::abs(std::log(candidate * std::pow(10.0, exponent) / raw_step)) <
        std::abs(std::log(multiple * std::pow(10.0, exponent) / raw_step)))
      multiple = candidate;
  // Tick k is k × multiple × 10^exponent, computed so that 0.6 comes out as 0.6: dividing by an
  // exact power of ten rounds once, multiplying by an inexact 0.1 twice.
  auto tick = [&](long k) {
    return exponent >= 0 ? double(k) * multiple * std::pow(10.0, exponent)
                         : double(k) * multiple / std::pow(10.0, -exponent);
  };
  const double step = tick(1);
  std::vector<double> ticks;
  for (long k = long(std::floor(low / step + 1e-9)); ticks.empty() || ticks.back() < high - 1e-9 * step; ++k)
    ticks.push_back(tick(k));
  return ticks;
}

std::vector<double> log_axis_ticks(double low, double high) {
  const int first = int(std::floor(std::log10(low))), last = int(std::ceil(std::log10(high)));
  std::vector<double> powers;
  int inside = 0;
  for (int k = first; k <= last; ++k) {
    powers.push_back(std::pow(10.0, k));
    if (powers.back() >= low && powers.back() <= high) ++inside;
  }
  if (inside >= 3) return powers;
  std::vector<double> ticks;
  for (const double p : powers)
    for (const double m : {1.0, 2.0, 5.0}) ticks.push_back(m * p);
  return ticks;
}

void write_histograms_png(const std::string& path, const std::string& title, const std::vector<HistogramPanel>& panels) {
  constexpr int columns = 2, cell_width = 560, cell_height = 400, title_height = 50;
  const int rows = int((panels.size() + columns - 1) / columns);
  const Canvas canvas(columns * cell_width, title_height + rows * cell_height);
  canvas.set_color(ink_color);
  canvas.text(title, 20, 25, 20, 0.0, 0.5);
  for (std::size_t i = 0; i < panels.size(); ++i) {
    const Rect cell{double(int(i) % columns * cell_width), double(title_height + int(i) / columns * cell_height),
                    double(cell_width), double(cell_height)};
    draw_histogram_panel(canvas, panels[i], cell);
  }
  canvas.write_png(path);
}

void write_line_plot_png(const std::string& path, const LinePlot& plot) {
  double x_low = std::numeric_limits<double>::max(), x_high = -x_low, y_low = x_low, y_high = -x_low;
  for (const LineSeries& series : plot.series)
    for (std::size_t i = 0; i < series.x.size(); ++i) {
      x_low = std::min(x_low, series.x[i]);
      x_high = std::max(x_high, series.x[i]);
      y_low = std::min(y_low, series.y[i]);
      y_high = std::max(y_high, series.y[i]);
    }
  if (x_low > x_high) throw std::invalid_argument("write_line_plot_png needs at least one point");
  if (plot.log_y && !(y_low > 0.0)) throw std::invalid_argument("a logarithmic axis needs positive values");
  if (x_high - x_low <= 0.0) { x_low -= 0.5; x_high += 0.5; }
  const std::vector<double> x_ticks = axis_ticks(x_low, x_high, 6);
  std::vector<double> y_ticks;
  double y_axis_low, y_axis_high;
  if (plot.log_y) {
    // A quarter-decade of room above and below the points.
    y_axis_low = y_low / std::pow(10.0, 0.25);
    y_axis_high = y_high * std::pow(10.0, 0.25);
    y_ticks = log_axis_ticks(y_axis_low, y_axis_high);
  } else {
    if (y_high - y_low <= 0.0) { y_low -= 0.5 * std::abs(y_low) + 0.5; y_high += 0.5 * std::abs(y_high) + 0.5; }
    y_ticks = axis_ticks(y_low, y_high, 6);
    y_axis_low = y_ticks.front();
    y_axis_high = y_ticks.back();
  }
  constexpr int width = 900, height = 600;
  const Canvas canvas(width, height);
  const Axes axes{{100, 60, width - 140.0, height - 140.0}, x_ticks.front(), x_ticks.back(), y_axis_low, y_axis_high,
                  plot.log_y};
  canvas.set_color(ink_color);
  canvas.text(plot.title, 20, 25, 20, 0.0, 0.5);
  draw_axes(canvas, axes, x_ticks, y_ticks, plot.x_label, plot.y_label);
  cairo_t* cr = canvas.context();
  for (std::size_t s = 0; s < plot.series.size(); ++s) {
    const LineSeries& series = plot.series[s];
    canvas.set_color(category_color(s));
    cairo_set_line_width(cr, 2.5);
    for (std::size_t i = 0; i < series.x.size(); ++i) {
      if (i == 0)
        cairo_move_to(cr, axes.x(series.x[i]), axes.y(series.y[i]));
      else
        cairo_line_to(cr, axes.x(series.x[i]), axes.y(series.y[i]));
    }
    cairo_stroke(cr);
    for (std::size_t i = 0; i < series.x.size(); ++i) {
      cairo_arc(cr, axes.x(series.x[i]), axes.y(series.y[i]), 5.0, 0.0, 2.0 * M_PI);
      cairo_fill(cr);
    }
  }
  std::vector<std::string> labels;
  for (const LineSeries& series : plot.series) labels.push_back(series.label);
  draw_legend(canvas, labels, axes.area.right() - 160, axes.area.top + 8);
  canvas.write_png(path);
}

}  // namespace molmesh::report
