// The octree volume mesher of paper section 4.2.2 (mesher/octree/): the balanced octree, the
// manifold labels, and the primal mesh against the closed forms of balls and their unions.

#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <random>

#include "mesher/core/error.hpp"
#include "mesher/core/memory_budget.hpp"
#include "mesher/core/mesh_ids.hpp"
#include "mesher/molecule/read_structure.hpp"
#include "mesher/octree/balanced_octree.hpp"
#include "mesher/octree/manifold_labels.hpp"
#include "mesher/octree/octree_mesher.hpp"
#include "mesher/tetmesh/outer_sphere.hpp"
#include "mesher/tetmesh/surface_quads.hpp"
#include "mesher/tetmesh/tet_mesh.hpp"
#include "mesher/tetmesh/tet_quality.hpp"
#include "mesher/volume/characteristic_function.hpp"
#include "mesher/volume/gaussian_density.hpp"
#include "mesh_expectations.hpp"
#include "synthetic_molecules.hpp"
#include "test_data.hpp"

namespace molmesh {
namespace {

using testing::make_atom;
using testing::molecule_of;

// ---------------------------------------------------------------------------------------------
// Balanced octree

bool boxes_touch(const OctreeCell& a, const OctreeCell& b) {
  for (int k = 0; k < 3; ++k)
    if (a.lower[k] > b.lower[k] + b.size() || b.lower[k] > a.lower[k] + a.size()) return false;
  return true;
}

TEST(BalancedOctree, LeavesTileTheRootAndTouchingLeavesDifferByAtMostOneLevel) {
  const int root = 5;
  std::vector<BalancedOctree::Seed> seeds{{0, {3, 4, 5}}, {0, {20, 20, 21}}, {0, {31, 0, 31}}, {2, {1, 6, 2}}};
  const BalancedOctree octree(root, seeds, 1);
  const auto& leaves = octree.leaves();
  std::int64_t volume = 0;
  for (const auto& leaf : leaves) volume += leaf.size() * leaf.size() * leaf.size();
  EXPECT_EQ(volume, std::int64_t(1) << (3 * root));
  std::size_t touching = 0;
  for (std::size_t i = 0; i < leaves.size(); ++i)
    for (std::size_t j = i + 1; j < leaves.size(); ++j)
      if (boxes_touch(leaves[i], leaves[j])) {
        ++touching;
        EXPECT_LE(std::abs(leaves[i].level - leaves[j].level), 1) << i << " " << j;
      }
  EXPECT_GT(touching, leaves.size());
  // Seeds are nodes: the leaf holding a seed's cell is no coarser than the seed.
  for (const auto& seed : seeds) {
    const std::array<std::int64_t, 3> finest{seed.cell[0] << seed.level, seed.cell[1] << seed.level,
                                             seed.cell[2] << seed.level};
    EXPECT_LE(leaves[std::size_t(octree.leaf_containing(finest))].level, seed.level);
  }
  // The lookup finds the leaf that holds the cell, and nothing outside the root.
  std::mt19937 random(3);
  std::uniform_int_distribution<std::int64_t> coordinate(0, 31);
  for (int n = 0; n < 2000; ++n) {
    const std::array<std::int64_t, 3> cell{coordinate(random), coordinate(random), coordinate(random)};
    const OctreeCell& leaf = leaves[std::size_t(octree.leaf_containing(cell))];
    for (int k = 0; k < 3; ++k) {
      EXPECT_GE(cell[k], leaf.lower[k]);
      EXPECT_LT(cell[k], leaf.lower[k] + leaf.size());
    }
  }
  EXPECT_EQ(octree.leaf_containing({-1, 0, 0}), -1);
  EXPECT_EQ(octree.leaf_containing({0, 32, 0}), -1);
  // Searched from any leaf, the lookup finds the same one: from the first, the last, one beside
  // it and one anywhere.
  std::uniform_int_distribution<int> any_leaf(0, int(leaves.size()) - 1);
  for (int n = 0; n < 2000; ++n) {
    const std::array<std::int64_t, 3> cell{coordinate(random), coordinate(random), coordinate(random)};
    const int leaf = octree.leaf_containing(cell);
    for (const int near : {0, int(leaves.size()) - 1, std::max(0, leaf - 1), leaf, any_leaf(random)})
      ASSERT_EQ(octree.leaf_containing(cell, near), leaf) << "from leaf " << near;
  }
  EXPECT_EQ(octree.leaf_containing({0, 0, -1}, 3), -1);
  EXPECT_EQ(octree.leaf_containing({32, 0, 0}, 3), -1);
}

TEST(BalancedOctree, WiderGradingKeepsMoreCellsOfEachSize) {
  const std::vector<BalancedOctree::Seed> seed{{0, {16, 16, 16}}};
  const BalancedOctree narrow(6, seed, 1), wide(6, seed, 2);
  EXPECT_GT(wide.leaves().size(), narrow.leaves().size());
  // Along a ray from the seed, the leaf edge at distance d is at most about d / g.
  for (std::int64_t x = 17; x < 64; ++x) {
    const auto& a = narrow.leaves()[std::size_t(narrow.leaf_containing({x, 16, 16}))];
    const auto& b = wide.leaves()[std::size_t(wide.leaf_containing({x, 16, 16}))];
    EXPECT_LE(b.level, a.level) << x;
  }
}

// ---------------------------------------------------------------------------------------------
// Manifold labels

TEST(ManifoldLabels, CellTestAcceptsOneDiscAndRejectsTwo) {
  EXPECT_TRUE(cell_is_manifold(0));
  EXPECT_TRUE(cell_is_manifold(255));
  EXPECT_TRUE(cell_is_manifold(0b00000001));  // one corner
  EXPECT_TRUE(cell_is_manifold(0b00000011));  // an edge
  EXPECT_TRUE(cell_is_manifold(0b00001111));  // a face
  EXPECT_TRUE(cell_is_manifold(0b11111110));  // all but one
  EXPECT_FALSE(cell_is_manifold(0b10000001));  // opposite corners
  EXPECT_FALSE(cell_is_manifold(0b00001001));  // a face's diagonal: checkerboard face
  EXPECT_FALSE(cell_is_manifold(0b01111110));  // all but opposite corners
  std::size_t manifold = 0;
  for (int mask = 0; mask < 256; ++mask) manifold += cell_is_manifold(std::uint8_t(mask));
  // Complement symmetry: a cell is one disc exactly when its complement is.
  for (int mask = 0; mask < 256; ++mask)
    EXPECT_EQ(cell_is_manifold(std::uint8_t(mask)), cell_is_manifold(std::uint8_t(255 - mask))) << mask;
  EXPECT_GT(manifold, 2u);
  EXPECT_LT(manifold, 256u);
}

TEST(ManifoldLabels, RepairLeavesEveryCellManifoldOnNoise) {
  ScalarGrid samples;
  samples.spec.counts = {14, 13, 12};
  samples.values.resize(samples.spec.size());
  std::mt19937 random(11);
  std::uniform_real_distribution<double> noise(0.0, 1.0);
  const auto [nx, ny, nz] = samples.spec.counts;
  for (std::size_t i = 0; i < nx; ++i)
    for (std::size_t j = 0; j < ny; ++j)
      for (std::size_t k = 0; k < nz; ++k) {
        const bool border = i == 0 || j == 0 || k == 0 || i == nx - 1 || j == ny - 1 || k == nz - 1;
        samples.values[samples.spec.index(i, j, k)] = border ? 0.0 : noise(random);
      }
  ManifoldLabelReport report;
  const auto labels = manifold_inside_labels(samples, 0.5, {}, &report);
  EXPECT_GT(report.joined_points, 0u);
  EXPECT_GT(report.repaired_cells, 0u);
  for (std::size_t i = 0; i + 1 < nx; ++i)
    for (std::size_t j = 0; j + 1 < ny; ++j)
      for (std::size_t k = 0; k + 1 < nz; ++k) {
        std::uint8_t mask = 0;
        for (int c = 0; c < 8; ++c)
          if (labels[samples.spec.index(i + (c & 1), j + ((c >> 1) & 1), k + ((c >> 2) & 1))]) mask |= std::uint8_t(1 << c);
        EXPECT_TRUE(cell_is_manifold(mask)) << i << " " << j << " " << k;
      }
  // The same labels again (deterministic), and a molecule reaching the border is refused.
  EXPECT_EQ(manifold_inside_labels(samples, 0.5), labels);
  samples.values[0] = 1.0;
  EXPECT_THROW(manifold_inside_labels(samples, 0.5), InputError);
}

// A block of molecule with two cavities: two samples side by side, narrower than a cell, and a
// 2 x 2 x 3 pocket that holds whole cells.
TEST(ManifoldLabels, CavitiesNarrowerThanACellFillAndWiderOnesStay) {
  ScalarGrid samples;
  samples.spec.counts = {12, 10, 10};
  samples.values.resize(samples.spec.size());
  const auto [nx, ny, nz] = samples.spec.counts;
  for (std::size_t i = 0; i < nx; ++i)
    for (std::size_t j = 0; j < ny; ++j)
      for (std::size_t k = 0; k < nz; ++k) {
        const bool border = i == 0 || j == 0 || k == 0 || i == nx - 1 || j == ny - 1 || k == nz - 1;
        samples.values[samples.spec.index(i, j, k)] = border ? 0.0 : 2.0;
      }
  const std::vector<std::size_t> narrow = {samples.spec.index(3, 4, 4), samples.spec.index(3, 5, 4)};
  std::vector<std::size_t> roomy;
  for (std::size_t i = 7; i < 9; ++i)
    for (std::size_t j = 4; j < 6; ++j)
      for (std::size_t k = 3; k < 6; ++k) roomy.push_back(samples.spec.index(i, j, k));
  for (std::size_t p : narrow) samples.values[p] = 0.93;
  for (std::size_t p : roomy) samples.values[p] = 0.5;

  ManifoldLabelReport report;
  const auto labels = manifold_inside_labels(samples, 1.0, {}, &report);
  for (std::size_t p : narrow) EXPECT_EQ(labels[p], 1) << "the narrow cavity fills";
  for (std::size_t p : roomy) EXPECT_EQ(labels[p], 0) << "the pocket that holds cells stays";
  EXPECT_EQ(report.filled_bubble_points, narrow.size());

  ManifoldLabelOptions keep_narrow;
  keep_narrow.fill_cavities_without_a_cell = false;
  const auto kept = manifold_inside_labels(samples, 1.0, keep_narrow, &report);
  for (std::size_t p : narrow) EXPECT_EQ(kept[p], 0);
  EXPECT_EQ(report.filled_bubble_points, 0u);

  ManifoldLabelOptions fill_all;
  fill_all.fill_cavities = true;
  const auto filled = manifold_inside_labels(samples, 1.0, fill_all, &report);
  for (std::size_t p : roomy) EXPECT_EQ(filled[p], 1);
  EXPECT_EQ(report.filled_bubble_points, narrow.size() + roomy.size());
}

// ---------------------------------------------------------------------------------------------
// Primal mesh

struct PrimalCase {
  TetMesh mesh;
  TriangleMesh surface;
  OctreeMeshReport report;
};

// The primal mesh of `model` at spacing h with S0 of `radius` about the origin, its molecular
// surface's vertices placed at their targets (no flow), and the invariants checked on the way.
PrimalCase primal_case(const ImplicitModel& model, double h, double radius, int threads = 1,
                       std::vector<OctreeMeshOptions::Sphere> regions = {}) {
  const NarrowBandGrid samples = sample_narrow_band(model, grid_covering(model.bounding_box(), h, 2.0 * h), threads);
  OctreeMeshOptions options;
  options.outer_radius = radius;
  options.threads = threads;
  options.refinement_regions = std::move(regions);
  OctreePrimalMesh primal = octree_primal_mesh(model, samples, options);
  EXPECT_TRUE(check_tet_mesh(primal.mesh).ok()) << "at the cells' centres";
  EXPECT_EQ(primal.molecular_surface.vertices.size(), primal.surface_vertices);
  const VertexPlacementReport placed = place_vertices(primal.mesh, 0, primal.molecular_surface.vertices);
  EXPECT_EQ(placed.vertices, primal.surface_vertices);
  const TetMeshCheck check = check_tet_mesh(primal.mesh);
  EXPECT_TRUE(check.ok()) << "placed: inverted " << check.inverted << ", open " << !check.molecular_surface_closed;
  TriangleMesh surface = tagged_surface(primal.mesh, [](int id) { return id == mesh_ids::molecular_surface; });
  EXPECT_TRUE(surface_topology(surface).closed_oriented_manifold());
  return {std::move(primal.mesh), std::move(surface), primal.report};
}

double region_volume(const TetMesh& mesh, int region) {
  const auto regions = region_summaries(mesh);
  return regions.count(region) ? regions.at(region).volume : 0.0;
}

TEST(OctreeMesher, SingleAtomGivesBallAndShellConvergingToTheClosedForms) {
  const double a = 3.0, r0 = 12.0;
  const CharacteristicFunction ball(molecule_of({make_atom(0.2, -0.1, 0.3, a)}), 0.0);
  double previous_volume_error = 1.0, previous_area_error = 1.0;
  for (const double h : {0.5, 0.25}) {
    const PrimalCase m = primal_case(ball, h, r0);
    const double volume = region_volume(m.mesh, mesh_ids::molecule);
    const double area = surface_area(m.surface);
    const double volume_error = std::abs(volume / (4.0 / 3.0 * M_PI * a * a * a) - 1.0);
    const double area_error = std::abs(area / (4.0 * M_PI * a * a) - 1.0);
    std::printf("h %.2f: %zu tetrahedra, ball volume error %.2e, area error %.2e\n", h, m.mesh.tets.size(),
                volume_error, area_error);
    EXPECT_LT(volume_error, 0.02);
    EXPECT_LT(area_error, 0.03);
    EXPECT_LT(volume_error, previous_volume_error);
    EXPECT_LT(area_error, previous_area_error);
    previous_volume_error = volume_error;
    previous_area_error = area_error;
    // The molecule's tetrahedra fill exactly what the surface encloses, and the regions fill S0.
    EXPECT_NEAR(volume / enclosed_volume(m.surface), 1.0, 1e-9);
    const TriangleMesh outer = tagged_surface(m.mesh, [](int id) { return id == mesh_ids::outer_boundary; });
    EXPECT_NEAR((volume + region_volume(m.mesh, mesh_ids::solvent)) / enclosed_volume(outer), 1.0, 1e-9);
    for (const auto& v : outer.vertices) EXPECT_NEAR(v.norm(), r0, 1e-9 * r0);
    EXPECT_NEAR(enclosed_volume(outer) / (4.0 / 3.0 * M_PI * r0 * r0 * r0), 1.0, 0.05);
    // Finest cells at the molecular surface, coarser outward.
    EXPECT_DOUBLE_EQ(m.report.leaves_by_edge.front().first, h);
    EXPECT_GE(m.report.leaves_by_edge.size(), 3u);
  }
}

TEST(OctreeMesher, TwoOverlappingAtomsGiveTheUnionOfTwoBalls) {
  const double r1 = 2.5, r2 = 2.0, d = 3.0;
  const CharacteristicFunction pair(molecule_of({make_atom(-1.5, 0, 0, r1), make_atom(1.5, 0, 0, r2)}), 0.0);
  const double lens = M_PI * std::pow(r1 + r2 - d, 2) * (d * d + 2 * d * r2 - 3 * r2 * r2 + 2 * d * r1 + 6 * r1 * r2 - 3 * r1 * r1) / (12 * d);
  const double union_volume = 4.0 / 3.0 * M_PI * (r1 * r1 * r1 + r2 * r2 * r2) - lens;
  const double h1 = r1 - (d * d + r1 * r1 - r2 * r2) / (2 * d), h2 = r2 - (d * d + r2 * r2 - r1 * r1) / (2 * d);
  const double union_area = 4.0 * M_PI * (r1 * r1 + r2 * r2) - 2.0 * M_PI * (r1 * h1 + r2 * h2);
  const PrimalCase m = primal_case(pair, 0.25, 10.0);
  const double volume = region_volume(m.mesh, mesh_ids::molecule);
  std::printf("union: volume %.3f (closed form %.3f), area %.3f (%.3f)\n", volume, union_volume, surface_area(m.surface),
              union_area);
  EXPECT_NEAR(volume / union_volume, 1.0, 0.02);
  EXPECT_NEAR(surface_area(m.surface) / union_area, 1.0, 0.03);
  EXPECT_EQ(surface_topology(m.surface).components, 1u);
}

// Every quad of the octree's surface recut along its other diagonal: the mesh stays valid and
// conforming, the molecule still fills exactly what the (recut) surface encloses, and the
// regions still fill S0; recut back, it has the same tetrahedra and faces.
TEST(SurfaceQuads, RecuttingTheOctreesQuadsKeepsAValidMesh) {
  const CharacteristicFunction ball(molecule_of({make_atom(0.2, -0.1, 0.3, 3.0)}), 0.0);
  const PrimalCase m = primal_case(ball, 0.5, 12.0);
  std::vector<SurfaceQuad> quads = surface_quads(m.mesh, mesh_ids::molecular_surface);
  const std::size_t faces = m.surface.triangles.size();
  std::printf("%zu quads over %zu molecular-surface faces\n", quads.size(), faces);
  EXPECT_GT(2 * quads.size(), faces / 2);  // most faces come in quads (the rest, triangles of 3 cells)
  TetMesh recut = m.mesh;
  for (SurfaceQuad& quad : quads) {
    swap_quad_diagonal(recut, quad);
    for (int k = 0; k < 2; ++k) {
      const auto& face = recut.boundary_faces[quad.faces[std::size_t(k)]];
      for (int v : quad.diagonal) EXPECT_NE(std::find(face.begin(), face.end(), v), face.end());
    }
  }
  const TetMeshCheck check = check_tet_mesh(recut);
  EXPECT_TRUE(check.ok()) << "inverted " << check.inverted << ", stray faces " << check.stray_tagged_faces;
  const TriangleMesh surface = tagged_surface(recut, [](int id) { return id == mesh_ids::molecular_surface; });
  EXPECT_TRUE(surface_topology(surface).closed_oriented_manifold());
  EXPECT_NE(surface.triangles, m.surface.triangles);
  EXPECT_NEAR(region_volume(recut, mesh_ids::molecule) / enclosed_volume(surface), 1.0, 1e-9);
  const double total = region_volume(m.mesh, mesh_ids::molecule) + region_volume(m.mesh, mesh_ids::solvent);
  EXPECT_NEAR((region_volume(recut, mesh_ids::molecule) + region_volume(recut, mesh_ids::solvent)) / total, 1.0, 1e-12);
  for (SurfaceQuad& quad : quads) swap_quad_diagonal(recut, quad);
  auto corner_sets = [](const TetMesh& mesh) {
    std::vector<std::array<int, 4>> sets = mesh.tets;
    for (auto& t : sets) std::sort(t.begin(), t.end());
    std::sort(sets.begin(), sets.end());
    return sets;
  };
  EXPECT_EQ(corner_sets(recut), corner_sets(m.mesh));
  EXPECT_TRUE(check_tet_mesh(recut).ok());
  std::vector<std::array<int, 3>> back = recut.boundary_faces, original = m.mesh.boundary_faces;
  for (auto* faces_of : {&back, &original}) {
    for (auto& f : *faces_of) std::rotate(f.begin(), std::min_element(f.begin(), f.end()), f.end());
    std::sort(faces_of->begin(), faces_of->end());  // a quad's two faces may trade places
  }
  EXPECT_EQ(back, original);
}

TEST(OctreeMesher, SameMeshForOneAndTwoThreads) {
  const GaussianDensity density = GaussianDensity::with_decay(testing::random_globule(60), -0.3);
  const PrimalCase one = primal_case(density, 0.6, 25.0, 1), two = primal_case(density, 0.6, 25.0, 2);
  ASSERT_EQ(one.mesh.vertices.size(), two.mesh.vertices.size());
  EXPECT_EQ(one.mesh.vertices, two.mesh.vertices);
  EXPECT_EQ(one.mesh.tets, two.mesh.tets);
  EXPECT_EQ(one.mesh.boundary_faces, two.mesh.boundary_faces);
  EXPECT_EQ(one.mesh.boundary_ids, two.mesh.boundary_ids);
}

TEST(OctreeMesher, RefinementRegionKeepsTheFinestCellsInTheSolvent) {
  const CharacteristicFunction ball(molecule_of({make_atom(0, 0, 0, 2.0)}), 0.0);
  const OctreeMeshOptions::Sphere region{Eigen::Vector3d(6.0, 0.0, 0.0), 2.5};
  const PrimalCase plain = primal_case(ball, 0.5, 16.0), refined = primal_case(ball, 0.5, 16.0, 1, {region});
  EXPECT_GT(refined.mesh.tets.size(), plain.mesh.tets.size());
  // Inside the region every tetrahedron has the finest cells' size: no edge over a cell diagonal.
  std::size_t inside = 0;
  for (const auto& tet : refined.mesh.tets) {
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    for (const int v : tet) centroid += refined.mesh.vertices[std::size_t(v)] / 4.0;
    if ((centroid - region.center).norm() > region.radius - 1.0) continue;
    ++inside;
    for (int i = 0; i < 4; ++i)
      for (int j = i + 1; j < 4; ++j)
        EXPECT_LE((refined.mesh.vertices[std::size_t(tet[i])] - refined.mesh.vertices[std::size_t(tet[j])]).norm(),
                  0.5 * std::sqrt(3.0) + 1e-9);
  }
  EXPECT_GT(inside, 100u);
}

TEST(OctreeMesher, RegionsSplitApartAndMergeBackToTheSameMesh) {
  const CharacteristicFunction pair(molecule_of({make_atom(-1.0, 0, 0, 2.0), make_atom(1.5, 0.5, 0, 1.8)}), 0.0);
  const PrimalCase m = primal_case(pair, 0.5, 12.0);
  const std::size_t shared = m.surface.vertices.size();
  const std::vector<TetMesh> parts = split_regions(m.mesh, shared);
  ASSERT_EQ(parts.size(), 2u);
  for (const TetMesh& part : parts) {
    EXPECT_TRUE(check_tet_mesh(part).ok());
    EXPECT_EQ(region_summaries(part).size(), 1u);
    for (std::size_t v = 0; v < shared; ++v) EXPECT_EQ(part.vertices[v], m.mesh.vertices[v]);
  }
  // The molecule's part is bounded by the molecular surface alone, the solvent's by it and S0.
  EXPECT_EQ(boundary_summaries(parts[1]).size(), 1u);
  EXPECT_EQ(boundary_summaries(parts[0]).size(), 2u);
  const TetMesh merged = merge_conforming_meshes(parts, shared);
  EXPECT_TRUE(check_tet_mesh(merged).ok());
  EXPECT_EQ(merged.tets.size(), m.mesh.tets.size());
  EXPECT_EQ(merged.vertices.size(), m.mesh.vertices.size());
  testing::expect_same_regions_and_boundaries(m.mesh, merged);
}

TEST(OctreeMesher, OuterSphereThroughTheMoleculeIsRefused) {
  const CharacteristicFunction ball(molecule_of({make_atom(0, 0, 0, 3.0)}), 0.0);
  const NarrowBandGrid samples = sample_narrow_band(ball, grid_covering(ball.bounding_box(), 0.5, 1.0), 1);
  OctreeMeshOptions options;
  options.outer_radius = 4.0;
  EXPECT_THROW(octree_primal_mesh(ball, samples, options), InputError);
  options.outer_radius = 0.0;
  EXPECT_THROW(octree_primal_mesh(ball, samples, options), InputError);
}

// Every structure of the shared set, at a coarse spacing: the invariants hold at the cells'
// centres and with the surface placed (primal_case), and the molecule's volume is what its
// surface encloses.
class OctreeMesherStructure : public ::testing::TestWithParam<const char*> {};

TEST_P(OctreeMesherStructure, GivesAValidMesh) {
  const std::string path = testing::structure_path(GetParam());
  if (path.empty()) GTEST_SKIP() << "test data not found: " << GetParam() << " (provide ../shared/data/pdb)";
  const Molecule molecule = read_structure(path);
  const GaussianDensity density = GaussianDensity::with_decay(molecule, -0.262346);
  const Eigen::Vector3d center = molecule_center(molecule);
  Box box = density.bounding_box();
  const double reach = std::max((box.lower - center).norm(), (box.upper - center).norm());
  const NarrowBandGrid samples = sample_narrow_band(density, grid_covering(box, 1.5, 3.0), 0);
  OctreeMeshOptions options;
  options.center = center;
  options.outer_radius = 1.5 * reach;
  OctreePrimalMesh primal = octree_primal_mesh(density, samples, options);
  EXPECT_TRUE(check_tet_mesh(primal.mesh).ok());
  place_vertices(primal.mesh, 0, primal.molecular_surface.vertices);
  EXPECT_TRUE(check_tet_mesh(primal.mesh).ok());
  const TriangleMesh surface = tagged_surface(primal.mesh, [](int id) { return id == mesh_ids::molecular_surface; });
  EXPECT_TRUE(surface_topology(surface).closed_oriented_manifold());
  EXPECT_NEAR(region_volume(primal.mesh, mesh_ids::molecule) / enclosed_volume(surface), 1.0, 1e-9);
  std::printf("%s: %zu tetrahedra, %zu surface triangles\n", GetParam(), primal.mesh.tets.size(), surface.triangles.size());
}

// The narrow band of `model` on `spec` against the dense grid: the same signs everywhere, bitwise
// the same values wherever it keeps them, both ends of every sign-change edge kept, the same band
// for 1 and 3 threads, and the same repaired labels without a value taken off the band.
void expect_narrow_band_matches_dense_grid(const ImplicitModel& model, const GridSpec& spec, const char* name) {
  const ScalarGrid dense = model.sample(spec, 1);
  const NarrowBandGrid band = sample_narrow_band(model, spec, 2);
  ASSERT_EQ(band.inside.size(), dense.values.size());
  std::size_t wrong_signs = 0, wrong_values = 0, kept = 0, unkept_edge_ends = 0;
  const auto [nx, ny, nz] = spec.counts;
  for (std::size_t i = 0; i < nx; ++i)
    for (std::size_t j = 0; j < ny; ++j)
      for (std::size_t k = 0; k < nz; ++k) {
        const std::size_t p = spec.index(i, j, k);
        wrong_signs += band.inside[p] != (dense.values[p] >= model.isovalue());
        if (const auto value = band.value(i, j, k)) {
          ++kept;
          wrong_values += *value != dense.values[p];
        }
        const std::array<std::size_t, 3> ends[3] = {{i + 1, j, k}, {i, j + 1, k}, {i, j, k + 1}};
        for (const auto& [a, b, c] : ends)
          if (a < nx && b < ny && c < nz && band.inside[p] != band.inside[spec.index(a, b, c)])
            unkept_edge_ends += !band.value(i, j, k) + !band.value(a, b, c);
      }
  std::printf("%s (%zu x %zu x %zu): %zu of %zu samples kept (%zu of %zu bricks), %.1f%% of the dense grid's bytes\n",
              name, nx, ny, nz, kept, dense.values.size(), band.bricks_in_band(), band.band_slot.size(),
              100.0 * double(band.bytes()) / double(dense.values.size() * sizeof(double)));
  EXPECT_EQ(wrong_signs, 0u);
  EXPECT_EQ(wrong_values, 0u);
  EXPECT_EQ(unkept_edge_ends, 0u);
  EXPECT_GT(band.bricks_in_band(), 0u);
  EXPECT_LT(kept, dense.values.size());
  EXPECT_LT(double(band.bytes()), narrow_band_bytes_without_values(spec, 2) + narrow_band_values_bytes(spec.size()));
  const NarrowBandGrid serial = sample_narrow_band(model, spec, 1);
  EXPECT_EQ(serial.band_slot, band.band_slot);
  EXPECT_EQ(serial.band_values, band.band_values);
  ManifoldLabelReport from_dense, from_band;
  EXPECT_EQ(manifold_inside_labels(band, model, {}, &from_band), manifold_inside_labels(dense, model.isovalue(), {}, &from_dense));
  EXPECT_EQ(from_band.joined_points, from_dense.joined_points);
  EXPECT_EQ(from_band.off_band_lookups, 0u);
}

// Grids whose counts are no multiples of the bricks' or the slabs' planes, one thinner than a
// slab, and the two models.
TEST(NarrowBand, HoldsTheDenseGridsSignsAndSurfaceValues) {
  const GaussianDensity globule = GaussianDensity::with_decay(testing::random_globule(300), -0.3);
  expect_narrow_band_matches_dense_grid(globule, grid_covering(globule.bounding_box(), 0.7, 1.4), "globule");
  const GaussianDensity pair = GaussianDensity::with_decay(molecule_of({make_atom(0, 0, 0, 1.8), make_atom(2.9, 0.3, 0, 1.5)}), -0.4);
  expect_narrow_band_matches_dense_grid(pair, grid_covering(pair.bounding_box(), 1.5, 1.5), "two atoms");
  // With every value dropped, the repair takes them all from the model, and still repairs as on
  // the dense grid.
  NarrowBandGrid signs_only = sample_narrow_band(globule, grid_covering(globule.bounding_box(), 0.7, 1.4), 2);
  std::fill(signs_only.band_slot.begin(), signs_only.band_slot.end(), NarrowBandGrid::no_values);
  ManifoldLabelReport from_model, from_dense;
  EXPECT_EQ(manifold_inside_labels(signs_only, globule, {}, &from_model),
            manifold_inside_labels(globule.sample(signs_only.spec, 1), 1.0, {}, &from_dense));
  std::printf("globule without values: %zu joins, %zu values from the model\n", from_model.joined_points,
              from_model.off_band_lookups);
  EXPECT_GT(from_model.joined_points, 0u);
  EXPECT_GT(from_model.off_band_lookups, 0u);
  const CharacteristicFunction balls(testing::random_globule(200), 1.4);
  expect_narrow_band_matches_dense_grid(balls, grid_covering(balls.bounding_box(), 0.6, 1.2), "characteristic function");
}

// The same on real structures at 1 Å.
TEST_P(OctreeMesherStructure, NarrowBandHoldsTheDenseGridsSignsAndSurfaceValues) {
  const std::string path = testing::structure_path(GetParam());
  if (path.empty()) GTEST_SKIP() << "test data not found: " << GetParam() << " (provide ../shared/data/pdb)";
  const GaussianDensity density = GaussianDensity::with_decay(read_structure(path), -0.262346);
  expect_narrow_band_matches_dense_grid(density, grid_covering(density.bounding_box(), 1.0, 2.0), GetParam());
}

INSTANTIATE_TEST_SUITE_P(SharedSet, OctreeMesherStructure, ::testing::ValuesIn(testing::real_structure_names()),
                         [](const auto& info) { return testing::test_name_of(info.param); });

}  // namespace
}  // namespace molmesh
