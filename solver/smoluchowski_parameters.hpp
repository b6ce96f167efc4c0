#pragma once
// The parameters and results of the steady-state Smoluchowski solver (smoluchowski.hpp), free of
// deal.II and MPI, so that the command line can hold them without loading either
// (solver_module.hpp).

#include <cstddef>
#include <map>
#include <string>
#include <vector>

namespace molmesh {

enum class OuterBoundaryCondition { bulk_density, asymptotic_robin };

struct SmoluchowskiParameters {
  double diffusion_A2_per_us = 7.8e4;  // relative diffusion coefficient D
  double ligand_charge = 0.0;          // z, in e; W = z φ
  unsigned degree = 1;                 // FE_SimplexP degree (1 or 2), with a mapping of that degree
  OuterBoundaryCondition outer_condition = OuterBoundaryCondition::bulk_density;
  // κ (Å/µs) of partially reactive patches, by boundary id; every other reactive patch absorbs.
  std::map<int, double> reactivity_A_per_us;
  // Uniform refinements after the input mesh: the rates are reported at each of the
  // 1 + refinements levels (a convergence study).
  unsigned refinements = 0;
  double relative_tolerance = 1e-10;  // CG, on the preconditioned residual relative to the right-hand side
  unsigned max_iterations = 10000;
  // Boundaries whose vertices all lie on one sphere are treated as that sphere (curved cells).
  bool curve_spherical_boundaries = true;
  // Where VTU/PVTU fields of the finest level go; empty writes none.
  std::string output_prefix;
};

// Throws InputError for impossible parameters, saying which and why.
void check_parameters(const SmoluchowskiParameters& parameters);

struct SiteRate {
  int boundary_id = 0;
  std::string name;
  bool absorbing = true;
  double area_A2 = 0.0;         // reachable from the bulk
  double rate_A3_per_us = 0.0;
  // Faces of the input mesh's patch that lie in solvent pockets sealed off from the bulk: no
  // ligand reaches them, so they add nothing to the rate. A patch with only such faces has rate
  // 0 and area 0; the molecule then blocks the site completely at this surface's resolution.
  std::size_t sealed_faces = 0;
};

struct RateLevel {
  unsigned level = 0;
  std::size_t cells = 0;
  std::size_t dofs = 0;
  unsigned iterations = 0;
  std::vector<SiteRate> sites;
  double total_A3_per_us = 0.0;
  // The rate for an outer boundary at infinity: 1/k∞ = 1/k_b + 1/(4πDb) for the bulk condition
  // (exact where W ≈ 0 beyond b); the asymptotic Robin condition already estimates k∞.
  double infinite_outer_A3_per_us = 0.0;
  std::map<std::string, double> timings_s;  // setup, assemble, solve, rates, output
};

struct SmoluchowskiResult {
  std::vector<RateLevel> levels;  // coarsest first; the last is the answer
  double outer_radius_A = 0.0;    // b: radius of the outer sphere (or the equal-area sphere)
  bool outer_boundary_is_sphere = false;
  std::vector<int> curved_boundaries;  // ids treated as spheres
  std::size_t mpi_ranks = 1;
  std::size_t dropped_cavity_tetrahedra = 0;  // solvent pockets unreachable from the bulk
  std::string potential;  // what the potential was
  std::string quadrature_note;
  std::size_t refined_quadrature_cells = 0;  // cells of the finest level with a composite rule
};

// Unit conversions of rate constants (1 Å³/µs = 602.214 M⁻¹s⁻¹): 1 Å³/µs is 1e-27 L per 1e-6 s
// per molecule, times Avogadro's number per mole.
inline double per_molar_per_second(double rate_A3_per_us) { return rate_A3_per_us * 1e-27 / 1e-6 * 6.02214076e23; }
inline double per_molar_per_minute(double rate_A3_per_us) { return 60.0 * per_molar_per_second(rate_A3_per_us); }

}  // namespace molmesh
