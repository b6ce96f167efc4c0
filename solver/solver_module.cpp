// The solver module's entry points (solver_module.hpp).

#include "solver/solver_module.hpp"

#include "solver/smoluchowski.hpp"

namespace {

void* start_mpi() { return new molmesh::MpiEnvironment; }

void stop_mpi(void* handle) { delete static_cast<molmesh::MpiEnvironment*>(handle); }

unsigned mpi_rank() { return molmesh::MpiEnvironment::rank(); }

molmesh::SmoluchowskiResult solve_on_world(const std::string& mesh_path, const molmesh::ElectrostaticPotential& potential,
                                           const molmesh::SmoluchowskiParameters& parameters) {
  return molmesh::solve_smoluchowski(mesh_path, potential, parameters, MPI_COMM_WORLD);
}

molmesh::RunParameters read_run_parameters(const std::string& prm_path,
                                           const std::vector<molmesh::ParameterOverride>& overrides) {
  return molmesh::read_run_parameters(prm_path, overrides);
}

}  // namespace

extern "C" __attribute__((visibility("default"))) const molmesh::SolverModule* molmesh_solver_module() {
  static const molmesh::SolverModule module = [] {
    molmesh::SolverModule entries;
    entries.version = molmesh::SolverModule::interface_version;
    entries.start_mpi = start_mpi;
    entries.stop_mpi = stop_mpi;
    entries.mpi_rank = mpi_rank;
    entries.solve_smoluchowski = solve_on_world;
    entries.read_run_parameters = read_run_parameters;
    entries.parse_parameter_override = molmesh::parse_parameter_override;
    entries.annotated_default_parameters = molmesh::annotated_default_parameters;
    return entries;
  }();
  return &module;
}
