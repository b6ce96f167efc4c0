// libFuzzer target: Gmsh meshes, ASCII or binary, as the solver reads them (`molmesh solve
// FILE.msh`): through molmesh's MSH reader into the solvent region's deal.II triangulation.

#include <deal.II/grid/tria.h>

#include "fuzz/fuzz_input.hpp"
#include "solver/solvent_mesh.hpp"

namespace {

void read_mesh(const std::string& path) {
  dealii::Triangulation<3> triangulation;
  const molmesh::SolventMeshSummary summary = molmesh::read_solvent_mesh(path, triangulation);
  if (summary.tetrahedra != triangulation.n_active_cells())
    molmesh::fuzz::report_finding("the summary counts " + std::to_string(summary.tetrahedra) +
                                  " tetrahedra but the triangulation has " +
                                  std::to_string(triangulation.n_active_cells()));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // molmesh solve takes the mesh by its .msh name.
  static molmesh::fuzz::InputFile file(".msh");
  const std::string& path = file.write(data, size);
  molmesh::fuzz::expect_result_or_input_error(path, [&] { read_mesh(path); });
  return 0;
}
