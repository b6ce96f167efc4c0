#pragma once
// The distance between the Gaussian surface M(C) = {G = 1} and the van der Waals surface M0
// (paper section 3, eqs. 6-12 and 14).
//
// Every atom sphere is sampled by a scaled icosphere; samples buried inside another atom are not
// on M0 and are dropped. From each remaining sample q the ray q + t n(q) is followed outward to
// its first crossing P(q) with M(C) (Newton's iteration of eq. 14, safeguarded by bracketing).
// A sample counts only if P(q) belongs properly to q's own atom by the power-distance test of
// eq. 10, so that P^-1 exists (eqs. 9, 11, 12). Over the counted samples N0:
//   e_min = min t*, e_max = max t*, e_mean = sum t* w / sum w, with w = 4 pi r^2 / m (eq. 8).

#include <cstdint>
#include <vector>

#include "mesher/molecule/molecule.hpp"
#include "mesher/volume/gaussian_density.hpp"

namespace molmesh {

struct VdwSurfaceSamples {
  std::vector<Eigen::Vector3d> point;   // q on M0
  std::vector<Eigen::Vector3d> normal;  // outward unit normal of q's atom sphere
  std::vector<double> weight;           // area share, Å^2
  std::vector<std::uint32_t> atom;      // index of q's atom in the molecule
  std::size_t points_per_sphere = 0;
  std::size_t sampled_points = 0;  // before dropping buried ones
};

// Samples M0 with the level-`icosphere_level` icosphere on every atom of positive radius.
VdwSurfaceSamples sample_vdw_surface(const Molecule& molecule, int icosphere_level, int threads);

struct SurfaceErrorMetrics {
  double decay = 0.0;  // C
  double e_min = 0.0, e_mean = 0.0, e_max = 0.0;  // Å
  std::size_t counted_samples = 0;  // samples in N0
  double counted_area = 0.0;        // Area(N0), Å^2
  std::size_t unresolved = 0;       // rays with no crossing within max_ray_length
  double grid_spacing = 0.0;           // of the interpolant used before polishing; 0 = exact only
  std::size_t exactly_solved = 0;       // rays solved (or polished) on the exact density
  double max_polish_correction = 0.0;   // largest |t_exact - t_interpolated| of polished rays, Å
  double mean_polish_correction = 0.0;  // area-weighted mean t_exact - t_interpolated over the
                                        // strided rays in N0: estimates e_mean's bias, Å
};

struct RaySolveOptions {
  double max_ray_length = 40.0;  // Å
  // Spacing (Å) of the tricubic grid interpolant on which crossings are found before Newton
  // polishing on the exact density; 0 solves on the exact density throughout. The spacing
  // grows when the grid would exceed max_grid_samples.
  double grid_spacing = 0.0;
  std::size_t max_grid_samples = std::size_t(64) << 20;
  // With an interpolant, the polished_extremes rays of smallest and of largest distance (which
  // decide e_min and e_max) and every polish_stride-th ray are also solved on the exact density.
  std::size_t polish_stride = 32;
  std::size_t polished_extremes = 64;
};

// e_min, e_mean and e_max of M(C) for the density's C. The samples must come from the same
// molecule. Deterministic for any thread count.
SurfaceErrorMetrics surface_error_metrics(const GaussianDensity& density,
                                          const VdwSurfaceSamples& samples, int threads,
                                          const RaySolveOptions& options = {});

// Distance t* >= 0 along q + t n to the first point where G = 1 (eq. 14, safeguarded), or a
// negative value when there is none within max_ray_length.
double distance_to_level_set(const GaussianDensity& density, const Eigen::Vector3d& q,
                             const Eigen::Vector3d& n, double max_ray_length);

}  // namespace molmesh
