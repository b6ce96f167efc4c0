// Separation of pinched sheets: closed surfaces that touch along an edge or at a vertex become
// separate closed oriented manifolds, with one new vertex per shared vertex and nothing else
// changed.

#include <gtest/gtest.h>

#include <array>

#include "mesher/surface/pinched_sheets.hpp"
#include "mesher/surface/self_intersection.hpp"
#include "mesher/surface/triangle_mesh.hpp"

namespace molmesh {
namespace {

// The surface of the box [low, low + size], outward, two triangles per face, appended to `mesh`;
// corners already in the mesh at the same place are shared.
void append_box(TriangleMesh& mesh, const Eigen::Vector3d& low, double size) {
  std::array<int, 8> corner{};
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector3d p = low + size * Eigen::Vector3d(c & 1, (c >> 1) & 1, (c >> 2) & 1);
    int found = -1;
    for (std::size_t v = 0; v < mesh.vertices.size(); ++v)
      if (mesh.vertices[v] == p) found = int(v);
    if (found < 0) {
      found = int(mesh.vertices.size());
      mesh.vertices.push_back(p);
    }
    corner[std::size_t(c)] = found;
  }
  // Faces as corner bit patterns, counter-clockwise seen from outside.
  const int faces[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& f : faces) {
    mesh.triangles.push_back({corner[f[0]], corner[f[1]], corner[f[2]]});
    mesh.triangles.push_back({corner[f[0]], corner[f[2]], corner[f[3]]});
  }
}

SurfaceTopology expect_separated(TriangleMesh& mesh, std::size_t shared_vertices) {
  const TriangleMesh before = mesh;
  const SurfaceTopology touching = surface_topology(mesh);
  EXPECT_FALSE(touching.closed_oriented_manifold());
  std::vector<int> origin;
  const PinchSeparation separation = separate_pinched_sheets(mesh, origin);
  EXPECT_EQ(separation.new_vertices, shared_vertices);
  EXPECT_EQ(mesh.vertices.size(), before.vertices.size() + shared_vertices);
  EXPECT_EQ(origin.size(), mesh.vertices.size());
  for (std::size_t v = 0; v < before.vertices.size(); ++v) EXPECT_EQ(origin[v], int(v));
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t)
    for (int c = 0; c < 3; ++c) EXPECT_EQ(origin[std::size_t(mesh.triangles[t][c])], before.triangles[t][c]);
  const SurfaceTopology topology = surface_topology(mesh);
  EXPECT_TRUE(topology.closed_oriented_manifold())
      << topology.non_manifold_edges << " non-manifold edges, " << topology.non_manifold_vertices
      << " non-manifold vertices";
  EXPECT_EQ(topology.components, 2u);
  EXPECT_TRUE(self_intersections(mesh).empty());
  // The copies moved into their own boxes, a quarter of the way to their rings' centroids: the
  // enclosed volume falls, but by less than the two corner tetrahedra each copy can cut.
  EXPECT_LT(enclosed_volume(mesh), 2.0);
  EXPECT_GT(enclosed_volume(mesh), 2.0 - 2.0 * double(shared_vertices) / 6.0);
  return topology;
}

TEST(PinchedSheets, BoxesTouchingAlongAnEdgeComeApart) {
  TriangleMesh mesh;
  append_box(mesh, {0, 0, 0}, 1.0);
  append_box(mesh, {1, 1, 0}, 1.0);
  ASSERT_EQ(mesh.vertices.size(), 14u);
  EXPECT_EQ(surface_topology(mesh).non_manifold_edges, 1u);
  expect_separated(mesh, 2);
}

TEST(PinchedSheets, BoxesTouchingAtACornerComeApart) {
  TriangleMesh mesh;
  append_box(mesh, {0, 0, 0}, 1.0);
  append_box(mesh, {1, 1, 1}, 1.0);
  ASSERT_EQ(mesh.vertices.size(), 15u);
  EXPECT_EQ(surface_topology(mesh).non_manifold_edges, 0u);
  EXPECT_EQ(surface_topology(mesh).non_manifold_vertices, 1u);
  expect_separated(mesh, 1);
}

TEST(PinchedSheets, ManifoldMeshIsLeftAlone) {
  TriangleMesh mesh;
  append_box(mesh, {0, 0, 0}, 1.0);
  append_box(mesh, {3, 0, 0}, 1.0);
  const TriangleMesh before = mesh;
  std::vector<int> origin;
  const PinchSeparation separation = separate_pinched_sheets(mesh, origin);
  EXPECT_EQ(separation.new_vertices, 0u);
  EXPECT_EQ(separation.pinched_edges, 0u);
  EXPECT_TRUE(mesh.vertices == before.vertices);
  EXPECT_EQ(mesh.triangles, before.triangles);
}

}  // namespace
}  // namespace molmesh
