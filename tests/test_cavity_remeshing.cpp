// Putting vertices on their targets by tetrahedralising the cavity around them anew
// (mesher/tetmesh/cavity_remeshing), on a box of cubes around a cube-shaped molecule whose
// bumped volumes are known in closed form.

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <map>

#include <Eigen/Geometry>

#include "mesher/core/mesh_ids.hpp"
#include "mesher/tetmesh/cavity_remeshing.hpp"
#include "mesher/tetmesh/tet_mesh.hpp"
#include "mesher/tetmesh/tet_quality.hpp"
#include "box_meshes.hpp"

namespace molmesh {
namespace {

int vertex_at(const TetMesh& mesh, const Eigen::Vector3d& x) {
  return int(std::find(mesh.vertices.begin(), mesh.vertices.end(), x) - mesh.vertices.begin());
}

double region_volume(const TetMesh& mesh, int region) {
  const auto summaries = region_summaries(mesh);
  const auto it = summaries.find(region);
  return it == summaries.end() ? 0.0 : it->second.volume;
}

TEST(CavityRemeshing, TheBoxIsAValidMeshWithTheCubeAsItsMolecule) {
  const TetMesh mesh = box_around_cube(4, 1, 3);
  EXPECT_TRUE(check_tet_mesh(mesh).ok());
  EXPECT_EQ(std::count(mesh.boundary_ids.begin(), mesh.boundary_ids.end(), mesh_ids::molecular_surface), 6 * 8);
  EXPECT_NEAR(region_volume(mesh, mesh_ids::molecule), 8.0, 1e-12);
}

// Lifting the middle vertex of the cube's top by 0.9 of a cell puts it just under the box's top:
// the solvent's tetrahedra between them are nearly flat or inverted. The cavity's new mesh has it
// exactly there, keeps every tagged triangle, and the molecule gains the bump's cone over the
// vertex's hexagon: area 3, height 0.9, volume 0.9.
TEST(CavityRemeshing, LiftsASurfaceVertexWithTheBumpsVolumeInTheMolecule) {
  TetMesh mesh = box_around_cube(4, 1, 3);
  const int v = vertex_at(mesh, Eigen::Vector3d(2, 2, 3));
  const Eigen::Vector3d target(2.0, 2.0, 3.9);
  const std::size_t tets_before = mesh.tets.size(), tagged_before = mesh.boundary_faces.size();
  std::size_t leading = tets_before;
  std::vector<int> new_index;
  const CavityRemeshingReport report = remesh_onto_targets(mesh, {v}, {target}, {}, new_index, &leading);
  ASSERT_EQ(report.remeshed, 1u);
  EXPECT_EQ(report.cavities, 1u);
  EXPECT_EQ(report.moved_vertices, 1u);
  ASSERT_GE(new_index[std::size_t(v)], 0);
  EXPECT_EQ(mesh.vertices[std::size_t(new_index[std::size_t(v)])], target);
  EXPECT_TRUE(check_tet_mesh(mesh).ok());
  EXPECT_EQ(mesh.boundary_faces.size(), tagged_before);
  EXPECT_NEAR(region_volume(mesh, mesh_ids::molecule), 8.9, 1e-9);
  EXPECT_NEAR(region_volume(mesh, mesh_ids::solvent), 64.0 - 8.9, 1e-9);
  EXPECT_GE(report.min_new_dihedral_deg, CavityRemeshingOptions{}.min_dihedral_deg);
  EXPECT_EQ(leading, tets_before - report.removed_tetrahedra);
  EXPECT_EQ(mesh.tets.size(), tets_before - report.removed_tetrahedra + report.added_tetrahedra);
  EXPECT_FALSE(report.reworked_vertices.empty());
}

// A target above the box's top leaves the cavity through its hull, at two rings and at three:
// no polyhedron, so nothing changes.
TEST(CavityRemeshing, RefusesATargetBeyondTheCavitysHullAndChangesNothing) {
  TetMesh mesh = box_around_cube(4, 1, 3);
  const TetMesh before = mesh;
  const int v = vertex_at(mesh, Eigen::Vector3d(2, 2, 3));
  std::vector<int> new_index;
  const CavityRemeshingReport report = remesh_onto_targets(mesh, {v}, {Eigen::Vector3d(2.0, 2.0, 5.0)}, {}, new_index);
  EXPECT_EQ(report.cavities, 2u);
  EXPECT_EQ(report.remeshed, 0u);
  EXPECT_EQ(mesh.vertices, before.vertices);
  EXPECT_EQ(mesh.tets, before.tets);
  EXPECT_EQ(mesh.tet_regions, before.tet_regions);
}

double smallest_dihedral(const TetMesh& mesh) {
  double smallest = 180.0;
  for (const TetQuality& q : tet_qualities(mesh, 1)) smallest = std::min(smallest, q.min_dihedral_deg);
  return smallest;
}

// Two rings around the top's middle vertex reach z = 7 on this lattice, so a target at 7.5 is
// beyond that cavity's hull; the cavity of three rings holds it. The molecule gains the cone
// over the vertex's hexagon, of height 2.5.
TEST(CavityRemeshing, ARefusedCavityTriesAgainWithARingMore) {
  TetMesh mesh = box_around_cube(8, 1, 5);
  const int v = vertex_at(mesh, Eigen::Vector3d(3, 3, 5));
  const Eigen::Vector3d target(3.0, 3.0, 7.5);
  std::vector<int> new_index;
  CavityRemeshingOptions two_rings_only;
  two_rings_only.max_rings = 2;
  {
    TetMesh once = mesh;
    EXPECT_EQ(remesh_onto_targets(once, {v}, {target}, two_rings_only, new_index).remeshed, 0u);
  }
  const CavityRemeshingReport report = remesh_onto_targets(mesh, {v}, {target}, {}, new_index);
  EXPECT_EQ(report.cavities, 2u);
  ASSERT_EQ(report.remeshed, 1u);
  EXPECT_EQ(mesh.vertices[std::size_t(new_index[std::size_t(v)])], target);
  EXPECT_TRUE(check_tet_mesh(mesh).ok());
  EXPECT_NEAR(region_volume(mesh, mesh_ids::molecule), 64.0 + 3.0 * 2.5 / 3.0, 1e-9);
}

// A free vertex pushed down to 0.05 over the cube's top leaves slivers on the top's triangles.
// Remeshing around the surface vertex under it, which stays where it is, drops the free vertex
// and comes out better, with every surface vertex and the molecule's volume as they were.
TEST(CavityRemeshing, RemeshesSliversAwayWithTheVerticesWhereTheyAre) {
  TetMesh mesh = box_around_cube(6, 1, 4);
  mesh.vertices[std::size_t(vertex_at(mesh, Eigen::Vector3d(2, 2, 5)))] = Eigen::Vector3d(2.0, 2.0, 4.05);
  ASSERT_TRUE(check_tet_mesh(mesh).ok());
  const double worst_before = smallest_dihedral(mesh);
  ASSERT_LT(worst_before, 5.0);
  const int under = vertex_at(mesh, Eigen::Vector3d(2, 2, 4));
  const TetMesh before = mesh;
  std::vector<int> new_index;
  const CavityRemeshingReport report =
      remesh_onto_targets(mesh, {under}, {mesh.vertices[std::size_t(under)]}, {}, new_index);
  ASSERT_EQ(report.remeshed, 1u);
  EXPECT_EQ(report.moved_vertices, 0u);
  EXPECT_GT(report.removed_vertices, 0u);
  EXPECT_TRUE(check_tet_mesh(mesh).ok());
  EXPECT_GT(smallest_dihedral(mesh), worst_before);
  EXPECT_NEAR(region_volume(mesh, mesh_ids::molecule), 27.0, 1e-9);
  for (const auto& face : before.boundary_faces)
    for (const int c : face)
      EXPECT_EQ(mesh.vertices[std::size_t(new_index[std::size_t(c)])], before.vertices[std::size_t(c)]);
}

// Two vertices of the cube's top, one lifted and one lowered, in cavities meshed at once: the
// same mesh on one and two threads, and each bump's volume where it belongs.
TEST(CavityRemeshing, GivesTheSameMeshOnOneAndTwoThreads) {
  std::vector<TetMesh> meshes;
  for (const int threads : {1, 2}) {
    TetMesh mesh = box_around_cube(6, 1, 5);
    const int up = vertex_at(mesh, Eigen::Vector3d(2, 2, 5)), down = vertex_at(mesh, Eigen::Vector3d(4, 4, 5));
    CavityRemeshingOptions options;
    options.threads = threads;
    std::vector<int> new_index;
    const CavityRemeshingReport report = remesh_onto_targets(
        mesh, {up, down}, {Eigen::Vector3d(2.0, 2.0, 5.6), Eigen::Vector3d(4.0, 4.0, 4.3)}, options, new_index);
    EXPECT_EQ(report.moved_vertices, 2u);
    EXPECT_TRUE(check_tet_mesh(mesh).ok());
    EXPECT_NEAR(region_volume(mesh, mesh_ids::molecule), 4.0 * 4.0 * 4.0 + 3.0 * (0.6 - 0.7) / 3.0, 1e-9);
    meshes.push_back(std::move(mesh));
  }
  EXPECT_EQ(meshes[0].vertices, meshes[1].vertices);
  EXPECT_EQ(meshes[0].tets, meshes[1].tets);
  EXPECT_EQ(meshes[0].tet_regions, meshes[1].tet_regions);
}

}  // namespace
}  // namespace molmesh
