// Parts of a tetrahedral mesh (mesher/tetmesh/mesh_parts): the tetrahedra near some vertices,
// found by passes over the mesh, against vertex-graph distances and the closed-form stars of a
// lattice of Kuhn-cut cubes; and the parts cut out with the stars of their own tetrahedra alone.

#include <gtest/gtest.h>

#include <algorithm>
#include <deque>
#include <vector>

#include "box_meshes.hpp"
#include "mesher/tetmesh/mesh_parts.hpp"
#include "mesher/tetmesh/tet_mesh.hpp"

namespace molmesh {
namespace {

int lattice_vertex(int n, int i, int j, int k) { return (i * (n + 1) + j) * (n + 1) + k; }

// Each vertex's distance from the seeds along the tetrahedra's edges (-1: not reached).
std::vector<int> edge_distances(const TetMesh& mesh, const std::vector<int>& seeds) {
  std::vector<std::vector<int>> neighbours(mesh.vertices.size());
  for (const auto& t : mesh.tets)
    for (int a = 0; a < 4; ++a)
      for (int b = 0; b < 4; ++b)
        if (a != b) neighbours[std::size_t(t[std::size_t(a)])].push_back(t[std::size_t(b)]);
  std::vector<int> distance(mesh.vertices.size(), -1);
  std::deque<int> queue;
  for (const int s : seeds) {
    distance[std::size_t(s)] = 0;
    queue.push_back(s);
  }
  while (!queue.empty()) {
    const int v = queue.front();
    queue.pop_front();
    for (const int u : neighbours[std::size_t(v)])
      if (distance[std::size_t(u)] < 0) {
        distance[std::size_t(u)] = distance[std::size_t(v)] + 1;
        queue.push_back(u);
      }
  }
  return distance;
}

std::size_t chosen_count(const std::vector<int>& part_of) {
  return std::size_t(std::count(part_of.begin(), part_of.end(), 0));
}

TEST(MeshParts, TetsNearAreThoseWithACornerFewerEdgesFromTheSeedsThanTheRings) {
  const int n = 8;
  const TetMesh mesh = box_around_cube(n, 2, 6);
  const std::vector<int> seeds = {lattice_vertex(n, 4, 4, 4), lattice_vertex(n, 1, 6, 2), lattice_vertex(n, 0, 0, 0)};
  const std::vector<int> distance = edge_distances(mesh, seeds);
  for (int rings = 0; rings <= 3; ++rings) {
    const std::vector<int> one = tets_near(mesh, seeds, rings, 1);
    EXPECT_EQ(tets_near(mesh, seeds, rings, 2), one) << rings << " rings";
    for (std::size_t t = 0; t < mesh.tets.size(); ++t) {
      int nearest = n * n;
      for (const int c : mesh.tets[t]) nearest = std::min(nearest, distance[std::size_t(c)]);
      ASSERT_EQ(one[t], nearest < rings ? 0 : -1) << "tetrahedron " << t << ", " << rings << " rings";
    }
  }
}

TEST(MeshParts, OneRingOfAnInnerLatticeVertexIsItsTwentyFourTetrahedra) {
  // Six tetrahedra per cube along its main diagonal: an inner vertex is the diagonal's end in 2
  // cubes (6 each) and an other corner in 6 (2 each), 24 in all; the corner of the box is one
  // diagonal's end.
  const int n = 6;
  const TetMesh mesh = box_around_cube(n, 2, 4);
  EXPECT_EQ(chosen_count(tets_near(mesh, {lattice_vertex(n, 3, 3, 3)}, 1, 2)), 24u);
  EXPECT_EQ(chosen_count(tets_near(mesh, {lattice_vertex(n, 0, 0, 0)}, 1, 2)), 6u);
  EXPECT_EQ(chosen_count(tets_near(mesh, {}, 2, 2)), 0u);
}

TEST(MeshParts, StarsOfSomeTetrahedraAreTheMeshsStarsKeptToThem) {
  const int n = 5;
  const TetMesh mesh = box_around_cube(n, 1, 4);
  const std::vector<int> part_of = tets_near(mesh, {lattice_vertex(n, 2, 2, 2), lattice_vertex(n, 5, 0, 3)}, 2, 1);
  const std::vector<int> some = tets_in_parts(part_of);
  ASSERT_TRUE(std::is_sorted(some.begin(), some.end()));
  ASSERT_EQ(some.size(), chosen_count(part_of));
  const VertexTets whole = tets_around_vertices(mesh, 2), kept = tets_around_vertices(mesh, some);
  ASSERT_EQ(kept.offsets.size(), mesh.vertices.size() + 1);
  std::size_t entries = 0;
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
    std::vector<int> expected;
    for (std::size_t k = whole.offsets[v]; k < whole.offsets[v + 1]; ++k)
      if (part_of[std::size_t(whole.tets[k])] >= 0) expected.push_back(whole.tets[k]);
    const std::vector<int> row(kept.tets.begin() + std::ptrdiff_t(kept.offsets[v]),
                               kept.tets.begin() + std::ptrdiff_t(kept.offsets[v + 1]));
    EXPECT_EQ(row, expected) << "vertex " << v;
    entries += expected.size();
  }
  EXPECT_EQ(entries, 4 * some.size());
}

TEST(MeshParts, PartsCutOutWithTheirOwnStarsAreThoseCutOutWithTheMeshs) {
  // Two parts across the molecular surface, so both hold its faces there.
  const int n = 6;
  const TetMesh mesh = box_around_cube(n, 1, 4);
  std::vector<int> part_of = tets_near(mesh, {lattice_vertex(n, 4, 2, 2), lattice_vertex(n, 6, 6, 6)}, 2, 2);
  const int parts = split_parts_by_region(mesh, part_of);
  ASSERT_EQ(parts, 2);
  const std::vector<MeshPart> with_mesh_stars = cut_out_parts(mesh, tets_around_vertices(mesh, 1), part_of, parts);
  const std::vector<MeshPart> with_own_stars =
      cut_out_parts(mesh, tets_around_vertices(mesh, tets_in_parts(part_of)), part_of, parts);
  std::size_t surface_faces = 0, outer_faces = 0;
  for (int p = 0; p < parts; ++p) {
    const MeshPart &a = with_mesh_stars[std::size_t(p)], &b = with_own_stars[std::size_t(p)];
    EXPECT_EQ(a.global_of, b.global_of);
    EXPECT_EQ(a.mesh.vertices, b.mesh.vertices);
    EXPECT_EQ(a.mesh.tets, b.mesh.tets);
    EXPECT_EQ(a.mesh.boundary_faces, b.mesh.boundary_faces);
    EXPECT_EQ(a.mesh.boundary_ids, b.mesh.boundary_ids);
    for (const int id : b.mesh.boundary_ids) (id == mesh_ids::molecular_surface ? surface_faces : outer_faces) += 1;
  }
  // The vertex (4, 2, 2) is on the molecule's face x = 4, and (6, 6, 6) is a corner of the box.
  EXPECT_GT(surface_faces, 0u);
  EXPECT_GT(outer_faces, 0u);
}

}  // namespace
}  // namespace molmesh
