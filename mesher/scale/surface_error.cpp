#include "mesher/scale/surface_error.hpp"

#include <algorithm>
#include <cmath>

#include "mesher/core/error.hpp"
#include "mesher/core/parallel.hpp"
#include "mesher/scale/sphere_sampling.hpp"
#include "mesher/volume/atom_cell_index.hpp"
#include "mesher/volume/grid_interpolation.hpp"

namespace molmesh {

namespace {
constexpr std::size_t samples_per_chunk = 256;
}

VdwSurfaceSamples sample_vdw_surface(const Molecule& molecule, int icosphere_level, int threads) {
  const std::vector<Eigen::Vector3d> directions = icosphere_points(icosphere_level);

  const std::vector<std::size_t> atoms = atoms_with_volume(molecule);
  std::vector<Eigen::Vector3d> centers;
  double max_radius = 0.0;
  for (const std::size_t n : atoms) {
    centers.push_back(molecule.atoms[n].position);
    max_radius = std::max(max_radius, molecule.atoms[n].radius);
  }
  const AtomCellIndex index(centers, 2.0 * max_radius);
  const auto& order = index.order();

  // Each atom's sphere points are tested in parallel; a point is on M0 unless strictly inside
  // another atom.
  const std::size_t m = directions.size();
  std::vector<char> exposed(atoms.size() * m, 0);
  parallel_for_chunks(atoms.size(), 64, threads, [&](std::size_t begin, std::size_t end) {
    for (std::size_t a = begin; a < end; ++a) {
      const Atom& atom = molecule.atoms[atoms[a]];
      for (std::size_t v = 0; v < m; ++v) {
        const Eigen::Vector3d q = atom.position + atom.radius * directions[v];
        bool buried = false;
        index.for_each_candidate(q, max_radius, [&](std::uint32_t slot) {
          const std::uint32_t other = order[slot];
          if (buried || other == a) return;
          const Atom& neighbour = molecule.atoms[atoms[other]];
          buried = (q - neighbour.position).squaredNorm() < neighbour.radius * neighbour.radius;
        });
        exposed[a * m + v] = !buried;
      }
    }
  });

  VdwSurfaceSamples samples;
  samples.points_per_sphere = m;
  samples.sampled_points = exposed.size();
  for (std::size_t a = 0; a < atoms.size(); ++a) {
    const Atom& atom = molecule.atoms[atoms[a]];
    const double weight = 4.0 * M_PI * atom.radius * atom.radius / double(m);
    for (std::size_t v = 0; v < m; ++v) {
      if (!exposed[a * m + v]) continue;
      samples.point.push_back(atom.position + atom.radius * directions[v]);
      samples.normal.push_back(directions[v]);
      samples.weight.push_back(weight);
      samples.atom.push_back(std::uint32_t(atoms[a]));
    }
  }
  return samples;
}

namespace {

// First crossing of G = 1 along q + t n for any field with value_and_gradient(x, gradient).
// f(t) = G(q + t n) - 1 is >= 0 at t = 0, because q's own atom contributes exactly 1.
// March outward with Newton steps (capped, so that a first crossing is not jumped over) until
// f changes sign, then close the bracket with Newton steps that fall back to bisection (eq. 14).
template <class Field>
double first_crossing(const Field& field, const Eigen::Vector3d& q, const Eigen::Vector3d& n,
                      double max_ray_length) {
  constexpr double max_step = 1.0;   // Å, below the smallest atom diameter
  constexpr double min_step = 0.05;  // Å, for when G does not decrease outward (crevices)
  auto f = [&](double t, double& slope) {
    Eigen::Vector3d gradient;
    const double g = field.value_and_gradient(q + t * n, gradient);
    slope = n.dot(gradient);
    return g - 1.0;
  };

  double slope = 0.0;
  double a = 0.0, fa = f(0.0, slope);
  if (fa <= 0.0) return 0.0;
  double b = 0.0, fb = fa;
  for (;;) {
    double step = slope < 0.0 ? -fa / slope : min_step;
    step = std::clamp(step, min_step * 1e-3, max_step);
    b = a + step;
    if (b > max_ray_length) return -1.0;
    fb = f(b, slope);
    if (fb <= 0.0) break;
    a = b;
    fa = fb;
  }
  if (fb == 0.0) return b;

  // Bracket [a, b] with f(a) > 0 >= f(b): Newton steps that stay inside it, else bisection.
  double t = b, ft = fb;
  for (int iteration = 0; iteration < 100; ++iteration) {
    double next = t - ft / slope;
    if (!(slope < 0.0 && next > a && next < b)) next = 0.5 * (a + b);
    t = next;
    ft = f(t, slope);
    if (ft > 0.0) a = t; else b = t;
    if (std::abs(ft) < 1e-13 || b - a < 1e-12) break;
  }
  return t;
}

// Newton steps on the exact density from a crossing found on an interpolant. Returns the
// polished distance, or a negative value when Newton does not settle close by (the caller then
// solves on the exact density from scratch).
double polish_crossing(const GaussianDensity& density, const Eigen::Vector3d& q,
                       const Eigen::Vector3d& n, double t, double spacing) {
  const double start = t;
  for (int step = 0; step < 6; ++step) {
    Eigen::Vector3d gradient;
    const double f = density.value_and_gradient(q + t * n, gradient) - 1.0;
    const double slope = n.dot(gradient);
    if (!(slope < 0.0)) return -1.0;
    const double correction = -f / slope;
    t += correction;
    if (std::abs(t - start) > spacing || t < 0.0) return -1.0;
    if (std::abs(correction) < 1e-9) return t;
  }
  return -1.0;
}

}  // namespace

double distance_to_level_set(const GaussianDensity& density, const Eigen::Vector3d& q,
                             const Eigen::Vector3d& n, double max_ray_length) {
  return first_crossing(density, q, n, max_ray_length);
}

namespace {

// Power distance |x - c|^2 - r^2 (the quantity compared in eq. 10).
inline double power_distance(const Eigen::Vector3d& x, const Eigen::Vector3d& c, double r) {
  return (x - c).squaredNorm() - r * r;
}

// Whether P belongs properly to the atom at `own_slot` (strict inequality of eq. 10 against
// every other atom of the model).
bool belongs_properly(const GaussianDensity& density, double max_radius, const Eigen::Vector3d& P,
                      std::size_t own_slot) {
  const double own = power_distance(P, density.center(own_slot), density.radius(own_slot));
  // Another atom can only be as close in power if |P - x_j|^2 <= own + r_j^2.
  const double reach = std::sqrt(std::max(0.0, own + max_radius * max_radius));
  bool proper = true;
  density.index().for_each_candidate(P, reach, [&](std::uint32_t slot) {
    if (!proper || slot == own_slot) return;
    if (power_distance(P, density.center(slot), density.radius(slot)) <= own) proper = false;
  });
  return proper;
}

}  // namespace

SurfaceErrorMetrics surface_error_metrics(const GaussianDensity& density,
                                          const VdwSurfaceSamples& samples, int threads,
                                          const RaySolveOptions& options) {
  std::size_t molecule_size = 0;
  double max_radius = 0.0;
  for (std::size_t slot = 0; slot < density.modelled_atom_count(); ++slot) {
    molecule_size = std::max(molecule_size, density.molecule_index(slot) + 1);
    max_radius = std::max(max_radius, density.radius(slot));
  }
  std::vector<std::uint32_t> slot_of(molecule_size, UINT32_MAX);
  for (std::size_t slot = 0; slot < density.modelled_atom_count(); ++slot)
    slot_of[density.molecule_index(slot)] = std::uint32_t(slot);
  for (auto atom : samples.atom)
    if (atom >= molecule_size || slot_of[atom] == UINT32_MAX)
      throw InputError("surface error samples do not come from the density's molecule");

  // Broad kernels make every exact evaluation touch thousands of atoms, so crossings are first
  // found on a tricubic interpolant of G sampled on a grid (cheap: the grid sum is separable),
  // then polished by Newton steps on the exact G.
  double spacing = options.grid_spacing;
  ScalarGrid grid;
  if (spacing > 0.0) {
    const Box box = density.bounding_box();
    for (;; spacing *= 1.25) {
      double samples_needed = 1.0;
      for (int a = 0; a < 3; ++a) samples_needed *= (box.upper[a] - box.lower[a]) / spacing + 3.0;
      if (samples_needed <= double(options.max_grid_samples)) break;
    }
    grid = density.sample(grid_covering(box, spacing, spacing), threads);
  }
  const TricubicInterpolant interpolant(grid);

  const std::size_t count = samples.point.size();
  std::vector<double> distance(count, -1.0), correction(count, 0.0);
  std::vector<char> counted(count, 0), polished(count, 0), strided(count, 0);
  auto classify = [&](std::size_t s) {
    const double t = distance[s];
    counted[s] = t >= 0.0 && belongs_properly(density, max_radius, samples.point[s] + t * samples.normal[s],
                                              slot_of[samples.atom[s]]);
  };
  auto solve_exactly = [&](std::size_t s) {
    const Eigen::Vector3d& q = samples.point[s];
    const Eigen::Vector3d& n = samples.normal[s];
    double t = distance[s] >= 0.0 ? polish_crossing(density, q, n, distance[s], spacing) : -1.0;
    if (t < 0.0) t = first_crossing(density, q, n, options.max_ray_length);
    if (distance[s] >= 0.0 && t >= 0.0) correction[s] = t - distance[s];
    distance[s] = t;
    polished[s] = 1;
    classify(s);
  };

  if (spacing <= 0.0) {
    parallel_for_chunks(count, samples_per_chunk, threads, [&](std::size_t begin, std::size_t end) {
      for (std::size_t s = begin; s < end; ++s) solve_exactly(s);
    });
  } else {
    parallel_for_chunks(count, samples_per_chunk, threads, [&](std::size_t begin, std::size_t end) {
      for (std::size_t s = begin; s < end; ++s) {
        distance[s] = first_crossing(interpolant, samples.point[s], samples.normal[s], options.max_ray_length);
        // G >= 1 on the sphere holds for the exact G only; where the interpolant dips below, the
        // ray is solved exactly rather than reported as distance 0.
        if (distance[s] == 0.0) solve_exactly(s); else classify(s);
      }
    });
    // Exact evaluations are what cost, so only some rays are solved on the exact density: the
    // ones that decide e_min and e_max, and every polish_stride-th ray, whose corrections measure
    // the interpolant's error (reported; it bounds what e_mean may be off by).
    std::vector<std::size_t> chosen;
    for (std::size_t s = 0; s < count; s += options.polish_stride) {
      chosen.push_back(s);
      strided[s] = 1;
    }
    std::vector<std::size_t> candidates;
    for (std::size_t s = 0; s < count; ++s)
      if (counted[s]) candidates.push_back(s);
    const std::size_t extremes = std::min(candidates.size(), options.polished_extremes);
    auto by_distance = [&](std::size_t x, std::size_t y) {
      return distance[x] < distance[y] || (distance[x] == distance[y] && x < y);
    };
    std::partial_sort(candidates.begin(), candidates.begin() + extremes, candidates.end(), by_distance);
    chosen.insert(chosen.end(), candidates.begin(), candidates.begin() + extremes);
    std::partial_sort(candidates.begin(), candidates.begin() + extremes, candidates.end(),
                      [&](std::size_t x, std::size_t y) { return by_distance(y, x); });
    chosen.insert(chosen.end(), candidates.begin(), candidates.begin() + extremes);
    std::sort(chosen.begin(), chosen.end());
    chosen.erase(std::unique(chosen.begin(), chosen.end()), chosen.end());
    parallel_for_chunks(chosen.size(), 16, threads, [&](std::size_t begin, std::size_t end) {
      for (std::size_t c = begin; c < end; ++c) solve_exactly(chosen[c]);
    });
  }

  SurfaceErrorMetrics metrics;
  metrics.e_min = INFINITY;
  metrics.e_max = -INFINITY;
  double weighted = 0.0;
  for (std::size_t s = 0; s < count; ++s) {
    if (distance[s] < 0.0) {
      ++metrics.unresolved;
      continue;
    }
    if (!counted[s]) continue;
    ++metrics.counted_samples;
    metrics.counted_area += samples.weight[s];
    weighted += samples.weight[s] * distance[s];
    metrics.e_min = std::min(metrics.e_min, distance[s]);
    metrics.e_max = std::max(metrics.e_max, distance[s]);
  }
  if (metrics.counted_samples == 0)
    throw InputError("no sample of the van der Waals surface projects properly onto M(C) (" +
                     std::to_string(metrics.unresolved) + " of " + std::to_string(count) +
                     " rays found no crossing within " + std::to_string(options.max_ray_length) +
                     " Å); the atoms may all coincide, or C may be too close to 0");
  metrics.e_mean = weighted / metrics.counted_area;
  metrics.grid_spacing = spacing > 0.0 ? spacing : 0.0;
  // e_mean's bias estimate: the area-weighted mean correction over the evenly strided rays in N0
  // (the extremes are chosen by distance and would skew it).
  double correction_sum = 0.0, strided_area = 0.0;
  for (std::size_t s = 0; s < count; ++s) {
    if (!polished[s]) continue;
    ++metrics.exactly_solved;
    metrics.max_polish_correction = std::max(metrics.max_polish_correction, std::abs(correction[s]));
    if (strided[s] && counted[s]) {
      correction_sum += samples.weight[s] * correction[s];
      strided_area += samples.weight[s];
    }
  }
  if (strided_area > 0.0) metrics.mean_polish_correction = correction_sum / strided_area;
  return metrics;
}

}  // namespace molmesh
