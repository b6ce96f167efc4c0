// Repairs of contoured surfaces. Separation of pinched sheets: closed surfaces that touch along
// an edge or at a vertex become separate closed oriented manifolds, with one new vertex per
// shared vertex and nothing else changed. Removal of vertices of three triangles: a spike or pit
// on a box goes, and the box is what remains; a tetrahedron, all of whose vertices have three
// triangles, stays.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <array>

#include "mesher/surface/pinched_sheets.hpp"
#include "mesher/surface/self_intersection.hpp"
#include "mesher/surface/triangle_mesh.hpp"
#include "mesher/surface/valence_three.hpp"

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

// Splits triangle t of `mesh` at its centroid moved by `lift` along its normal: a vertex of three
// triangles, a spike (lift > 0) or a pit (lift < 0).
void add_spike(TriangleMesh& mesh, std::size_t t, double lift) {
  const auto [a, b, c] = mesh.triangles[t];
  const Eigen::Vector3d &pa = mesh.vertices[std::size_t(a)], &pb = mesh.vertices[std::size_t(b)],
                        &pc = mesh.vertices[std::size_t(c)];
  const Eigen::Vector3d normal = (pb - pa).cross(pc - pa).normalized();
  const int v = int(mesh.vertices.size());
  mesh.vertices.push_back((pa + pb + pc) / 3.0 + lift * normal);
  mesh.triangles[t] = {a, b, v};
  mesh.triangles.push_back({b, c, v});
  mesh.triangles.push_back({c, a, v});
}

TEST(ValenceThree, SpikesAndPitsOnABoxAreRemovedAndTheBoxRemains) {
  TriangleMesh box;
  append_box(box, {0, 0, 0}, 1.0);
  TriangleMesh mesh = box;
  add_spike(mesh, 0, 0.02);
  add_spike(mesh, 5, -0.02);
  add_spike(mesh, 13, 0.0);  // one of the spike's own triangles: two in a row
  ASSERT_EQ(mesh.vertices.size(), 11u);
  EXPECT_EQ(remove_valence_three_vertices(mesh), 3u);
  EXPECT_TRUE(mesh.vertices == box.vertices);
  ASSERT_EQ(mesh.triangles.size(), box.triangles.size());
  EXPECT_TRUE(surface_topology(mesh).closed_oriented_manifold());
  EXPECT_NEAR(enclosed_volume(mesh), 1.0, 1e-12);
  EXPECT_NEAR(surface_area(mesh), 6.0, 1e-12);
}

TEST(ValenceThree, ATetrahedronIsKept) {
  TriangleMesh tetrahedron;
  tetrahedron.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  tetrahedron.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  ASSERT_TRUE(surface_topology(tetrahedron).closed_oriented_manifold());
  ASSERT_GT(enclosed_volume(tetrahedron), 0.0);
  TriangleMesh mesh = tetrahedron;
  EXPECT_EQ(remove_valence_three_vertices(mesh), 0u);
  EXPECT_EQ(mesh.triangles, tetrahedron.triangles);
}

}  // namespace
}  // namespace molmesh
