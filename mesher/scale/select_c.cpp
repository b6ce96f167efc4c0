#include "mesher/scale/select_c.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

#include "mesher/core/error.hpp"

namespace molmesh {

namespace {

double metric_of(const SurfaceErrorMetrics& m, int metric) {
  return metric == 0 ? m.e_min : metric == 1 ? m.e_mean : m.e_max;
}

SurfaceErrorMetrics metrics_at(const Molecule& molecule, const VdwSurfaceSamples& samples,
                               double decay, const SelectCOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const GaussianDensity density = GaussianDensity::with_decay(molecule, decay, options.tolerance);
  // The interpolant must resolve the kernel exp(C d^2), whose width scales as 1/sqrt(-C); for
  // steep kernels exact evaluation is cheap anyway (few atoms within the cutoff).
  RaySolveOptions rays;
  const double spacing = 0.35 / std::sqrt(-decay);
  rays.grid_spacing = spacing >= 0.25 ? std::min(0.5, spacing) : 0.0;
  SurfaceErrorMetrics metrics = surface_error_metrics(density, samples, options.threads, rays);
  metrics.decay = decay;
  if (options.on_evaluation)
    options.on_evaluation(metrics, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  return metrics;
}

}  // namespace

// Fritsch-Carlson derivative at an interior node from the neighbouring secants: zero at a
// local extremum, else a weighted harmonic mean, which keeps the interpolant monotone.
double monotone_slope(double h0, double h1, double s0, double s1) {
  if (s0 * s1 <= 0.0) return 0.0;
  const double w0 = 2.0 * h1 + h0, w1 = h1 + 2.0 * h0;
  return (w0 + w1) / (w0 / s0 + w1 / s1);
}

// One-sided end derivative, limited so the end interval stays monotone.
double end_slope(double h0, double h1, double s0, double s1) {
  double d = ((2.0 * h0 + h1) * s0 - h0 * s1) / (h0 + h1);
  if (d * s0 <= 0.0) return 0.0;
  if (s0 * s1 <= 0.0 && std::abs(d) > 3.0 * std::abs(s0)) d = 3.0 * s0;
  return d;
}

double interpolate_decay(const std::vector<SurfaceErrorMetrics>& table, int metric, double sigma) {
  const int n = int(table.size());
  // The table runs from C near 0 (large e) to C very negative (small e).
  int bracket = -1;
  for (int k = 0; k + 1 < n; ++k)
    if (metric_of(table[k], metric) >= sigma && sigma >= metric_of(table[k + 1], metric)) {
      bracket = k;
      break;
    }
  if (bracket < 0) return NAN;
  if (metric_of(table[bracket], metric) == metric_of(table[bracket + 1], metric))
    return table[bracket].decay;

  // Nodes x = e (increasing, so the table is read backwards), y = ln(-C), restricted to the
  // strictly monotone run around the bracket and to two neighbours on each side.
  int first = bracket, last = bracket + 1;
  while (first > std::max(0, bracket - 2) && metric_of(table[first - 1], metric) > metric_of(table[first], metric)) --first;
  while (last < std::min(n - 1, bracket + 3) && metric_of(table[last + 1], metric) < metric_of(table[last], metric)) ++last;
  std::vector<double> x, y;
  for (int k = last; k >= first; --k) {
    x.push_back(metric_of(table[k], metric));
    y.push_back(std::log(-table[k].decay));
  }
  const int m = int(x.size());
  std::vector<double> h(m - 1), secant(m - 1), slope(m);
  for (int k = 0; k + 1 < m; ++k) {
    h[k] = x[k + 1] - x[k];
    secant[k] = (y[k + 1] - y[k]) / h[k];
  }
  if (m == 2) {
    slope[0] = slope[1] = secant[0];
  } else {
    for (int k = 1; k + 1 < m; ++k) slope[k] = monotone_slope(h[k - 1], h[k], secant[k - 1], secant[k]);
    slope[0] = end_slope(h[0], h[1], secant[0], secant[1]);
    slope[m - 1] = end_slope(h[m - 2], h[m - 3], secant[m - 2], secant[m - 3]);
  }

  // Cubic Hermite on the interval holding sigma.
  const int k = last - bracket - 1;  // index of the bracket's smaller-e node in x
  const double t = (sigma - x[k]) / h[k];
  const double t2 = t * t, t3 = t2 * t;
  const double log_decay = (2 * t3 - 3 * t2 + 1) * y[k] + (t3 - 2 * t2 + t) * h[k] * slope[k] +
                           (-2 * t3 + 3 * t2) * y[k + 1] + (t3 - t2) * h[k] * slope[k + 1];
  return -std::exp(log_decay);
}

SelectCResult select_decay_for_probe(const Molecule& molecule, double sigma,
                                     const SelectCOptions& options) {
  if (!(sigma > 0.0) || !std::isfinite(sigma))
    throw InputError("the probe radius sigma must be a positive number of Å, got " + std::to_string(sigma));
  if (!(options.first_decay < 0.0))
    throw InputError("the first C of the table must be negative");

  SelectCResult result;
  result.sigma = sigma;
  const VdwSurfaceSamples samples =
      sample_vdw_surface(molecule, options.icosphere_level, options.threads);
  result.points_per_sphere = samples.points_per_sphere;
  result.sampled_points = samples.sampled_points;
  result.surface_points = samples.point.size();

  auto& table = result.table;
  table.push_back(metrics_at(molecule, samples, options.first_decay, options));
  // Less negative C inflates more: extend towards 0 until e_min exceeds sigma, and towards -inf
  // until e_max falls below it. Where a bracket is the table's end interval, the monotone cubic
  // uses a one-sided end slope there; the refinement rounds make up for it.
  while (table.front().e_min < sigma) {
    if (int(table.size()) >= options.max_table_size) break;
    table.insert(table.begin(), metrics_at(molecule, samples, table.front().decay / 2.0, options));
  }
  while (table.back().e_max > sigma) {
    if (int(table.size()) >= options.max_table_size) break;
    table.push_back(metrics_at(molecule, samples, table.back().decay * 2.0, options));
  }
  if (table.front().e_min < sigma || table.back().e_max > sigma) {
    std::ostringstream message;
    message << "no C in [" << table.back().decay << ", " << table.front().decay
            << "] gives e = sigma = " << sigma << " Å for all three metrics (e_min("
            << table.front().decay << ") = " << table.front().e_min << ", e_max("
            << table.back().decay << ") = " << table.back().e_max
            << "); choose a probe radius between these";
    throw InputError(message.str());
  }

  // Interpolate, then refine: e evaluated at the interpolated C joins the nodes and the
  // interpolation is repeated, which converges on e(C) = sigma far below the table spacing.
  std::vector<SurfaceErrorMetrics> nodes = table;
  auto interpolate_all = [&] {
    result.C_min = interpolate_decay(nodes, 0, sigma);
    result.C_mean = interpolate_decay(nodes, 1, sigma);
    result.C_max = interpolate_decay(nodes, 2, sigma);
  };
  auto add_node = [&](const SurfaceErrorMetrics& row) {
    const auto at = std::find_if(nodes.begin(), nodes.end(),
                                 [&](const SurfaceErrorMetrics& node) { return node.decay <= row.decay; });
    if (at != nodes.end() && at->decay == row.decay) return;
    nodes.insert(at, row);
  };
  interpolate_all();
  for (int round = 0; round < options.refinement_rounds; ++round) {
    for (double decay : {result.C_min, result.C_mean, result.C_max}) {
      result.refinement.push_back(metrics_at(molecule, samples, decay, options));
      add_node(result.refinement.back());
    }
    interpolate_all();
  }

  if (options.verify) {
    result.achieved_e_min = metrics_at(molecule, samples, result.C_min, options).e_min;
    result.achieved_e_mean = metrics_at(molecule, samples, result.C_mean, options).e_mean;
    result.achieved_e_max = metrics_at(molecule, samples, result.C_max, options).e_max;
  }
  return result;
}

}  // namespace molmesh
