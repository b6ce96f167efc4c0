// Moving vertices onto targets (mesher/octree/vertex_placement): untangling where the targets
// invert tetrahedra, giving everything back where no valid mesh exists, and stepping along a
// line to a better star; on an octahedron whose closed forms are known.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

#include "mesher/core/mesh_ids.hpp"
#include "mesher/octree/vertex_placement.hpp"
#include "mesher/tetmesh/tet_mesh.hpp"
#include "mesher/tetmesh/tet_quality.hpp"

namespace molmesh {
namespace {

// The regular octahedron with corners +-e_i (vertices 0 .. 5: +x, -x, +y, -y, +z, -z), its
// faces tagged as the outer boundary, and a free centre (vertex 6) at `center` joined to all
// eight faces.
TetMesh octahedron_star(const Eigen::Vector3d& center) {
  TetMesh mesh;
  mesh.vertices = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}, center};
  for (const int x : {0, 1})
    for (const int y : {2, 3})
      for (const int z : {4, 5}) {
        std::array<int, 3> face = {x, y, z};
        // Outward: counter-clockwise seen from outside.
        const Eigen::Vector3d& a = mesh.vertices[std::size_t(x)];
        const Eigen::Vector3d& b = mesh.vertices[std::size_t(y)];
        const Eigen::Vector3d& c = mesh.vertices[std::size_t(z)];
        if ((b - a).cross(c - a).dot(a) < 0.0) std::swap(face[1], face[2]);
        mesh.boundary_faces.push_back(face);
        mesh.boundary_ids.push_back(mesh_ids::outer_boundary);
        mesh.tets.push_back({6, face[0], face[1], face[2]});
        mesh.tet_regions.push_back(mesh_ids::solvent);
      }
  return mesh;
}

// Sum of |volume| over the tetrahedra: the solid's volume exactly when none is inverted.
double total_volume(const TetMesh& mesh) {
  double volume = 0.0;
  for (const auto& [region, summary] : region_summaries(mesh)) volume += summary.volume;
  return volume;
}

double worst_quality(const TetMesh& mesh) {
  double worst = 1.0;
  for (const auto& t : mesh.tets)
    worst = std::min(worst, volume_length_quality(mesh.vertices[std::size_t(t[0])], mesh.vertices[std::size_t(t[1])],
                                                  mesh.vertices[std::size_t(t[2])], mesh.vertices[std::size_t(t[3])]));
  return worst;
}

TEST(VertexPlacement, OctahedronStarIsValidAtItsCentre) {
  const TetMesh mesh = octahedron_star(Eigen::Vector3d::Zero());
  EXPECT_TRUE(check_tet_mesh(mesh).ok());
  EXPECT_NEAR(total_volume(mesh), 4.0 / 3.0, 1e-12);
}

// Pushing +z down to z = -0.3 dents the octahedron: the centre at the origin is then above the
// dent's faces and their tetrahedra are inverted. The dented solid is star-shaped from the axis
// between the dent's apex and the bottom apex (-1 < z < -0.3), so a valid mesh exists, and
// untangling must find it with +z exactly on its target.
TEST(VertexPlacement, UntanglingMovesTheFreeCentreIntoTheDentedSolidsKernel) {
  TetMesh mesh = octahedron_star(Eigen::Vector3d::Zero());
  const Eigen::Vector3d target(0.0, 0.0, -0.3);
  VertexPlacementReport report;
  untangle_onto_targets(mesh, 4, {target}, 0.02, report);
  EXPECT_EQ(report.untangled, 1u);
  EXPECT_GT(report.untangling_moves, 0u);
  EXPECT_EQ(mesh.vertices[4], target);
  const Eigen::Vector3d& center = mesh.vertices[6];
  EXPECT_GT(center.z(), -1.0);
  EXPECT_LT(center.z(), -0.3);
  EXPECT_TRUE(check_tet_mesh(mesh).ok());
  EXPECT_GE(worst_quality(mesh), 0.02);
  // Every tetrahedron positive: their volumes add up to the lower pyramid's (base 2, height 1)
  // less the dent's (base 2, height 0.3).
  EXPECT_NEAR(total_volume(mesh), 2.0 / 3.0 - 0.2, 1e-12);
}

// Pushing +z through to z = -1.5, below the bottom apex, turns the solid inside out: no position
// of the centre is valid. Everything goes back where it was.
TEST(VertexPlacement, UntanglingGivesBackWhatHasNoValidMesh) {
  TetMesh mesh = octahedron_star(Eigen::Vector3d(0.1, -0.05, 0.2));
  const std::vector<Eigen::Vector3d> start = mesh.vertices;
  VertexPlacementReport report;
  untangle_onto_targets(mesh, 4, {Eigen::Vector3d(0.0, 0.0, -1.5)}, 0.02, report);
  EXPECT_EQ(report.untangled, 0u);
  EXPECT_EQ(mesh.vertices, start);
}

// place_vertices takes +z all the way to z = -0.3 (here its moves and relaxations suffice; mache
// needs the untangling, see cli_paper_mesh) and leaves a valid mesh.
TEST(VertexPlacement, PlacementTakesAVertexThroughTheDentValidly) {
  TetMesh mesh = octahedron_star(Eigen::Vector3d::Zero());
  const VertexPlacementReport report = place_vertices(mesh, 4, {Eigen::Vector3d(0.0, 0.0, -0.3)});
  EXPECT_EQ(report.short_of_target, 0u);
  EXPECT_EQ(report.max_shortfall, 0.0);
  EXPECT_TRUE(check_tet_mesh(mesh).ok());
  EXPECT_NEAR(total_volume(mesh), 2.0 / 3.0 - 0.2, 1e-12);
}

// The centre at z = 0.8 gives the upper tetrahedra q = 0.146 (corners (0, 0, 0.8), e_x, e_y, e_z).
// Placed there, the centre leaves them with no free corner: with floor_without_free_corner 0.3
// it stops short with its star still at 0.3 or above; without, it gets there. The +z apex at
// z = 0.15 gives q = 0.209 (corners 0, e_x, e_y, 0.15 e_z), but every tetrahedron at it has the
// free centre: the lower floor holds there, and it gets there either way.
TEST(VertexPlacement, TetrahedraWithoutAFreeCornerKeepTheirOwnFloor) {
  VertexPlacementOptions options;
  options.floor_without_free_corner = 0.3;
  TetMesh centre = octahedron_star(Eigen::Vector3d::Zero());
  const VertexPlacementReport held = place_vertices(centre, 6, {Eigen::Vector3d(0.0, 0.0, 0.8)}, options);
  EXPECT_EQ(held.short_of_target, 1u);
  EXPECT_GE(worst_quality(centre), 0.3);

  TetMesh free_centre = octahedron_star(Eigen::Vector3d::Zero());
  EXPECT_EQ(place_vertices(free_centre, 6, {Eigen::Vector3d(0.0, 0.0, 0.8)}).short_of_target, 0u);
  EXPECT_NEAR(worst_quality(free_centre), 0.146, 1e-3);

  TetMesh apex = octahedron_star(Eigen::Vector3d::Zero());
  EXPECT_EQ(place_vertices(apex, 4, {Eigen::Vector3d(0.0, 0.0, 0.15)}, options).short_of_target, 0u);
  EXPECT_NEAR(worst_quality(apex), 0.209, 1e-3);
  EXPECT_TRUE(check_tet_mesh(apex).ok());
}

// The held centre of the test above cannot reach its target, and each pass after the first
// brings no vertex onto its target: with a least progress asked of each pass they end after the
// second, without one they go on while any vertex moves.
TEST(VertexPlacement, PassesEndOnceOneBringsTooFewVerticesOntoTheirTargets) {
  auto held_centre_passes = [](double min_pass_progress) {
    VertexPlacementOptions options;
    options.floor_without_free_corner = 0.3;
    options.min_pass_progress = min_pass_progress;
    TetMesh mesh = octahedron_star(Eigen::Vector3d::Zero());
    const VertexPlacementReport report = place_vertices(mesh, 6, {Eigen::Vector3d(0.0, 0.0, 0.8)}, options);
    EXPECT_EQ(report.short_of_target, 1u);
    EXPECT_GE(worst_quality(mesh), 0.3);
    return report.passes;
  };
  EXPECT_EQ(held_centre_passes(0.01), 2);
  EXPECT_GT(held_centre_passes(0.0), 2);
}

// The centre pushed up to z = 0.8 makes the upper tetrahedra flat; by symmetry its star is best
// at the origin, and a search along z gets near it. A vertex already there stays.
TEST(VertexPlacement, SteppingAlongALineRaisesTheStarsWorstAngle) {
  TetMesh mesh = octahedron_star(Eigen::Vector3d(0.0, 0.0, 0.8));
  auto min_dihedral = [](const TetMesh& m) { return summarize_quality(tet_qualities(m, 1)).min_dihedral_deg; };
  const double before = min_dihedral(mesh);
  const std::vector<int> moved = step_along_lines(mesh, {6}, {Eigen::Vector3d::UnitZ()}, 1.0);
  EXPECT_EQ(moved, std::vector<int>{6});
  EXPECT_LT(std::abs(mesh.vertices[6].z()), 0.1);
  EXPECT_GT(min_dihedral(mesh), before);
  EXPECT_TRUE(check_tet_mesh(mesh).ok());

  TetMesh centred = octahedron_star(Eigen::Vector3d::Zero());
  EXPECT_TRUE(step_along_lines(centred, {6}, {Eigen::Vector3d::UnitZ()}, 1.0).empty());
  EXPECT_EQ(centred.vertices[6], Eigen::Vector3d::Zero());
}

}  // namespace
}  // namespace molmesh
