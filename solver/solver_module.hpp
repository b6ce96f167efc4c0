#pragma once
// The solver as the command line reaches it: a module, molmesh_solver.so, loaded on first use
// (app/solver_loader.hpp). A process that only meshes never loads deal.II then: with its two
// hundred libraries the executable took 0.35 s to start instead of 0.10 s, and held 135 MiB more
// resident while meshing mache.
//
// This header is free of deal.II and MPI. The module and the executable are built together, so
// the structs cross between them as they are; `version` catches a module left from another build
// of a different interface.

#include <string>
#include <vector>

#include "solver/electrostatic_potential.hpp"
#include "solver/run_parameters.hpp"
#include "solver/smoluchowski_parameters.hpp"

namespace molmesh {

struct SolverModule {
  static constexpr int interface_version = 1;
  int version = 0;
  // MpiEnvironment (smoluchowski.hpp) from start_mpi until stop_mpi is given its handle.
  void* (*start_mpi)() = nullptr;
  void (*stop_mpi)(void* handle) = nullptr;
  unsigned (*mpi_rank)() = nullptr;
  // solve_smoluchowski on MPI_COMM_WORLD.
  SmoluchowskiResult (*solve_smoluchowski)(const std::string& mesh_path, const ElectrostaticPotential& potential,
                                           const SmoluchowskiParameters& parameters) = nullptr;
  // run_parameters.hpp.
  RunParameters (*read_run_parameters)(const std::string& prm_path,
                                       const std::vector<ParameterOverride>& overrides) = nullptr;
  ParameterOverride (*parse_parameter_override)(const std::string& text) = nullptr;
  std::string (*annotated_default_parameters)() = nullptr;
};

}  // namespace molmesh

// The module's one exported symbol, looked up by this name.
extern "C" const molmesh::SolverModule* molmesh_solver_module();
