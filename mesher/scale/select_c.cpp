#include "mesher/scale/select_c.hpp"

#include <algorithm>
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
  const GaussianDensity density = GaussianDensity::with_decay(molecule, decay, options.tolerance);
  SurfaceErrorMetrics metrics = surface_error_metrics(density, samples, options.threads);
  metrics.decay = decay;
  return metrics;
}

}  // namespace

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

  int first = std::clamp(bracket - 1, 0, std::max(0, n - 4));
  int last = std::min(n - 1, first + 3);
  // e must be strictly monotone over the interpolation window, or the inverse is not a function;
  // fall back to the bracket alone.
  for (int k = first; k < last; ++k)
    if (!(metric_of(table[k], metric) > metric_of(table[k + 1], metric))) {
      first = bracket;
      last = bracket + 1;
      break;
    }
  if (metric_of(table[first], metric) == metric_of(table[last], metric)) return table[first].decay;

  // Lagrange form of the interpolant of ln(-C) in e.
  double log_decay = 0.0;
  for (int i = first; i <= last; ++i) {
    double basis = 1.0;
    for (int j = first; j <= last; ++j)
      if (j != i)
        basis *= (sigma - metric_of(table[j], metric)) /
                 (metric_of(table[i], metric) - metric_of(table[j], metric));
    log_decay += basis * std::log(-table[i].decay);
  }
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
  result.sampled_points = samples.sampled_points;
  result.surface_points = samples.point.size();

  auto& table = result.table;
  table.push_back(metrics_at(molecule, samples, options.first_decay, options));
  // Less negative C inflates more: extend towards 0 until e_min exceeds sigma, and towards -inf
  // until e_max falls below it, keeping one extra entry on each side for the cubic when cheap.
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

  result.C_min = interpolate_decay(table, 0, sigma);
  result.C_mean = interpolate_decay(table, 1, sigma);
  result.C_max = interpolate_decay(table, 2, sigma);

  if (options.verify) {
    result.achieved_e_min = metrics_at(molecule, samples, result.C_min, options).e_min;
    result.achieved_e_mean = metrics_at(molecule, samples, result.C_mean, options).e_mean;
    result.achieved_e_max = metrics_at(molecule, samples, result.C_max, options).e_max;
  }
  return result;
}

}  // namespace molmesh
