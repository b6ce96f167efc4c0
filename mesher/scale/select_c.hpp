#pragma once
// Choosing the Gaussian decay constant C for a probe radius sigma (paper section 3, eq. 13):
// find C with e(M(C)) = sigma for each of e_min, e_mean and e_max.
//
// As in the paper, e is tabulated on the sequence C_{k+1} = 2 C_k (from C_1 = -0.0625 by
// default), extended in either direction until sigma is bracketed for all three metrics, and the
// root is found by cubic inverse interpolation through the four table entries around the bracket.
// We interpolate ln(-C) rather than C as a function of e: the nodes are then equally spaced, and
// the interpolant cannot leave the admissible half-line C < 0.

#include <functional>
#include <vector>

#include "mesher/molecule/molecule.hpp"
#include "mesher/scale/surface_error.hpp"

namespace molmesh {

struct SelectCOptions {
  double first_decay = -0.0625;  // C_1
  int icosphere_level = 2;       // 162 samples per atom sphere
  int threads = 0;
  double tolerance = 1e-6;       // bound on the Gaussian cutoff error
  int max_table_size = 12;
  int refinement_rounds = 2;     // evaluations of e at the interpolated C, each followed by re-interpolation
  bool verify = true;            // evaluate e at each chosen C
  // Called after each evaluation of e(C), with its wall-clock seconds (progress reports).
  std::function<void(const SurfaceErrorMetrics&, double)> on_evaluation;
};

struct SelectCResult {
  double sigma = 0.0;
  double C_min = 0.0, C_mean = 0.0, C_max = 0.0;  // solutions of e_min/e_mean/e_max = sigma
  std::vector<SurfaceErrorMetrics> table;          // the doubling sequence, from -0 towards -inf
  std::vector<SurfaceErrorMetrics> refinement;     // e at the intermediate interpolated C values
  // e at the chosen C (filled when options.verify): e_min at C_min, e_mean at C_mean, e_max at C_max.
  double achieved_e_min = 0.0, achieved_e_mean = 0.0, achieved_e_max = 0.0;
  std::size_t points_per_sphere = 0;
  std::size_t sampled_points = 0;    // on all atom spheres
  std::size_t surface_points = 0;    // on M0
};

// Throws InputError when sigma <= 0 or when no table of the allowed size brackets sigma.
SelectCResult select_decay_for_probe(const Molecule& molecule, double sigma,
                                     const SelectCOptions& options = {});

// Monotone cubic inverse interpolation of ln(-C) over e through the table entries (ordered by C
// from -0 towards -inf) around the bracket of `sigma`, evaluated at sigma; NaN when sigma is not
// bracketed. `metric` selects e_min (0), e_mean (1) or e_max (2).
double interpolate_decay(const std::vector<SurfaceErrorMetrics>& table, int metric, double sigma);

}  // namespace molmesh
