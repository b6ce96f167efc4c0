#pragma once
// Diffusion-influenced reaction rate constants from the steady-state Smoluchowski equation
// (SSSE), as in Song et al., Biophys. J. 86:2017 and 87:1558 (2004).
//
// In the solvent Ω the ligand density p obeys ∇·J = 0, J = D (∇p + β p ∇W), W = z φ. With the
// Slotboom variable u = p e^{βW} this is the symmetric problem ∇·(D e^{−βW} ∇u) = 0, which
// conjugate gradients with algebraic multigrid solve. Boundary conditions, by boundary id
// (mesher/core/mesh_ids.hpp):
//   - reactive patches (10 + i): absorbing, p = 0, or partially reactive, n·J = κ p (Robin);
//   - the rest of the molecular surface (1): reflective, n·J = 0;
//   - the outer boundary (2): bulk density p = p_bulk, or the asymptotic Robin condition
//     ∂u/∂r = (p_bulk − u)/r, which stands for an unbounded solvent where W ≈ 0.
// The rate of patch i is k_i = (1/p_bulk) ∫ n·J dS over the patch. For absorbing patches it is
// taken from the residual of the weak form at the patch's degrees of freedom (the consistent
// flux, which converges at the rate of the energy, not of the gradient).
//
// This header is free of deal.II; the finite-element code lives in smoluchowski.cpp.

#include <mpi.h>

#include <cstddef>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "solver/electrostatic_potential.hpp"
#include "solver/tagged_mesh.hpp"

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

// Solves the SSSE on the solvent region of the Gmsh mesh `mesh_path` (see solvent_mesh.hpp)
// with the potential φ and returns the rate constants at each refinement level. Collective over
// `communicator` (MPI must be initialised, see MpiEnvironment); every rank returns the same result.
// Throws InputError for a mesh without reactive patches or outer boundary, a potential that is
// not finite or does not cover the mesh, or impossible parameters.
SmoluchowskiResult solve_smoluchowski(const std::string& mesh_path, const ElectrostaticPotential& potential,
                                      const SmoluchowskiParameters& parameters,
                                      MPI_Comm communicator = MPI_COMM_WORLD);

// The same on a mesh straight from the mesher; `name` stands for the file in messages.
SmoluchowskiResult solve_smoluchowski(const TaggedTetrahedra& mesh, const std::string& name,
                                      const ElectrostaticPotential& potential, const SmoluchowskiParameters& parameters,
                                      MPI_Comm communicator = MPI_COMM_WORLD);

// Unit conversions of rate constants (1 Å³/µs = 602.214 M⁻¹s⁻¹).
double per_molar_per_second(double rate_A3_per_us);
double per_molar_per_minute(double rate_A3_per_us);

// MPI (and deal.II's thread pool) for the lifetime of the object; harmless without mpirun.
class MpiEnvironment {
 public:
  MpiEnvironment();
  ~MpiEnvironment();
  MpiEnvironment(const MpiEnvironment&) = delete;
  MpiEnvironment& operator=(const MpiEnvironment&) = delete;
  static unsigned rank();
  static unsigned size();

 private:
  struct Impl;
  Impl* impl_;
};

}  // namespace molmesh
