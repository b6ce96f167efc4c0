#pragma once
// The solver module (solver/solver_module.hpp), loaded on first use, and MPI through it.

#include "solver/solver_module.hpp"

namespace molmesh::cli {

// The module's entry points. It is looked for beside the executable (the build tree), then in
// ../lib/molmesh from it (an installation). Throws std::runtime_error naming the places tried
// where it is missing or from another build.
const SolverModule& solver();

// MPI (and deal.II's thread pool) for the lifetime of the object; harmless without mpirun.
class SolverMpi {
 public:
  SolverMpi() : handle_(solver().start_mpi()) {}
  ~SolverMpi() { solver().stop_mpi(handle_); }
  SolverMpi(const SolverMpi&) = delete;
  SolverMpi& operator=(const SolverMpi&) = delete;
  static unsigned rank() { return solver().mpi_rank(); }

 private:
  void* handle_;
};

}  // namespace molmesh::cli
