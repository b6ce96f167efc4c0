// libFuzzer target: OpenDX potential maps, as `molmesh solve --potential FILE` reads them
// (GridPotential::read, which checks what read_dx returns), then the potential at points the
// map covers, where the solver samples it.

#include <array>
#include <cmath>

#include "fuzz/fuzz_input.hpp"
#include "mesher/volume/grid_io.hpp"
#include "solver/electrostatic_potential.hpp"

namespace {

using molmesh::GridSpec;

// The first corner, the centre and the far corner of the map's box.
std::array<Eigen::Vector3d, 3> covered_points(const GridSpec& spec) {
  const Eigen::Vector3d extent(spec.spacing * double(spec.counts[0] - 1), spec.spacing * double(spec.counts[1] - 1),
                               spec.spacing * double(spec.counts[2] - 1));
  return {spec.origin, spec.origin + 0.5 * extent, spec.origin + extent};
}

void sample_potential(const std::string& path) {
  const molmesh::GridPotential potential = molmesh::GridPotential::read({path}, nullptr);
  // Read again for the box: GridPotential keeps its grids to itself.
  const GridSpec spec = molmesh::read_dx(path).spec;
  for (const Eigen::Vector3d& point : covered_points(spec)) {
    if (!potential.covers(point)) continue;  // rounding at the far corner
    if (!std::isfinite(potential.potential(point)))
      molmesh::fuzz::report_finding("a finite map gave a non-finite potential inside its box");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static molmesh::fuzz::InputFile file(".dx");
  const std::string& path = file.write(data, size);
  molmesh::fuzz::expect_result_or_input_error(path, [&] { sample_potential(path); });
  return 0;
}
