// The solvent-accessible surface of real proteins against FreeSASA's Lee-Richards area with the
// same radii and probe: characteristic function with sigma = 1.4 Å, radii from the PQR.

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "mesher/molecule/read_structure.hpp"
#include "mesher/surface/dual_contouring.hpp"
#include "mesher/volume/characteristic_function.hpp"
#include "test_data.hpp"

namespace molmesh {
namespace {

// FreeSASA's total Lee-Richards area for the atoms with volume, radii passed in the occupancy
// column (its --radius-from-occupancy option); NaN when FreeSASA is unavailable.
double freesasa_area(const Molecule& molecule, double probe, const std::string& dir) {
  if (std::system("command -v freesasa > /dev/null 2>&1") != 0) return NAN;
  const std::string pdb = dir + "/radii.pdb", log = dir + "/freesasa.log";
  {
    std::ofstream out(pdb);
    int serial = 0;
    for (const Atom& atom : molecule.atoms) {
      if (atom.radius <= 0.0) continue;
      char line[100];
      std::snprintf(line, sizeof line, "ATOM  %5d %-4s %3s A%4d    %8.3f%8.3f%8.3f%6.2f%6.2f           C\n",
                    ++serial % 100000, atom.name.substr(0, 4).c_str(), atom.residue_name.substr(0, 3).c_str(),
                    atom.residue_number % 10000, atom.position.x(), atom.position.y(), atom.position.z(),
                    atom.radius, 0.0);
      out << line;
    }
  }
  const std::string command = "freesasa --radius-from-occupancy --probe-radius=" + std::to_string(probe) +
                              " --lee-richards --resolution=100 --hetatm --hydrogen " + pdb + " > " + log + " 2>&1";
  if (std::system(command.c_str()) != 0) return NAN;
  std::ifstream in(log);
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("Total", 0) == 0) return std::stod(line.substr(line.find(':') + 1));
  return NAN;
}

class SolventAccessibleArea : public ::testing::TestWithParam<const char*> {};

TEST_P(SolventAccessibleArea, MatchesFreeSASAWithinTwoPercent) {
  const std::string name = GetParam();
  const std::string path = testing::structure_path(name);
  MOLMESH_REQUIRE_FILE(path, name);
  const Molecule molecule = read_structure(path);
  const std::string dir = testing::scratch_directory("sas_" + name);
  const double reference = freesasa_area(molecule, 1.4, dir);
  if (std::isnan(reference)) GTEST_SKIP() << "freesasa not installed (Debian package freesasa)";

  const CharacteristicFunction sas(molecule, 1.4);
  // The mesh cuts the SAS's creases (where probe spheres meet) with chords, so its area falls
  // short by O(h): -2.2% at 0.5 Å and -1.4% at 0.35 Å for mache.pqr.
  const TriangleMesh mesh = dual_contour(sas, grid_covering(sas.bounding_box(), 0.35, 0.7));
  const double area = surface_area(mesh);
  const SurfaceTopology topology = surface_topology(mesh);
  std::printf("%s: SAS area %.1f Å² (FreeSASA %.1f Å², %+.2f%%); %zu components, %zu non-manifold edges\n",
              name.c_str(), area, reference, 100.0 * (area / reference - 1.0), topology.components,
              topology.non_manifold_edges);
  EXPECT_NEAR(area / reference, 1.0, 0.02);
  EXPECT_EQ(topology.boundary_edges, 0u);
}

INSTANTIATE_TEST_SUITE_P(Proteins, SolventAccessibleArea, ::testing::Values("2lzt_apbs.pqr", "mache.pqr"),
                         [](const auto& info) { return std::string(info.param).substr(0, 4); });

}  // namespace
}  // namespace molmesh
