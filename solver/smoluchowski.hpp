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
// This header is free of deal.II; the finite-element code lives in smoluchowski.cpp. The
// parameters and results are in smoluchowski_parameters.hpp, free of MPI too.

#include <mpi.h>

#include <string>

#include "solver/electrostatic_potential.hpp"
#include "solver/smoluchowski_parameters.hpp"
#include "solver/tagged_mesh.hpp"

namespace molmesh {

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
