// Adaptive dual contouring (coarse cells where the surface is simple and flat, the finest level
// in refinement regions) and the edge flips that follow it, against closed forms and the mesh
// invariants, and against the uniform contouring at the same finest spacing on a real protein.

#include <gtest/gtest.h>

#include <set>

#include <algorithm>
#include <cmath>
#include <vector>
#include <cstdio>

#include "mesher/core/error.hpp"
#include "mesher/molecule/read_structure.hpp"
#include "mesher/surface/dual_contouring.hpp"
#include "mesher/surface/edge_flips.hpp"
#include "mesher/surface/self_intersection.hpp"
#include "mesher/surface/triangle_mesh.hpp"
#include "mesher/volume/characteristic_function.hpp"
#include "mesher/volume/gaussian_density.hpp"
#include "synthetic_molecules.hpp"
#include "test_data.hpp"

namespace molmesh {
namespace {

using testing::make_atom;
using testing::molecule_of;

void expect_closed_manifold(const TriangleMesh& mesh) {
  const SurfaceTopology topology = surface_topology(mesh);
  EXPECT_TRUE(topology.closed_oriented_manifold())
      << topology.boundary_edges << " boundary, " << topology.non_manifold_edges << " non-manifold, "
      << topology.misoriented_edges << " misoriented edges; " << topology.non_manifold_vertices
      << " non-manifold vertices";
  EXPECT_EQ(topology.degenerate_triangles, 0u);
  EXPECT_TRUE(self_intersections(mesh).empty());
}

// Mean edge length of the triangles whose vertices all satisfy `where`, and their count.
template <class Where>
std::pair<double, std::size_t> mean_edge_where(const TriangleMesh& mesh, const Where& where) {
  double sum = 0.0;
  std::size_t count = 0;
  for (const auto& t : mesh.triangles) {
    if (!(where(mesh.vertices[t[0]]) && where(mesh.vertices[t[1]]) && where(mesh.vertices[t[2]]))) continue;
    for (int c = 0; c < 3; ++c) sum += (mesh.vertices[t[c]] - mesh.vertices[t[(c + 1) % 3]]).norm();
    ++count;
  }
  return {count ? sum / double(3 * count) : 0.0, count};
}

// A sphere's curvature is the same everywhere, so with a tolerance above its chord error at the
// coarsest level every cell coarsens; the area and volume stay within the finest level's error.
TEST(AdaptiveContouring, SphereCoarsensEverywhereAndKeepsItsAreaAndVolume) {
  const double r = 4.0, h = 0.125;
  const Molecule atom = molecule_of({make_atom(0.1, -0.2, 0.3, r)});
  const GaussianDensity density = GaussianDensity::with_decay(atom, -0.5);
  const GridSpec grid = grid_covering(density.bounding_box(), h, 2 * h);
  const TriangleMesh uniform = dual_contour(density, grid);
  DualContouringOptions options;
  options.coarsening_levels = 2;
  options.coarsening_tolerance = 0.02;  // the chord error of a 4h cell, (4h)^2 / 8r, is 0.008 Å
  DualContouringReport report;
  const TriangleMesh mesh = dual_contour(density, grid, options, &report);
  expect_closed_manifold(mesh);
  const double area = 4 * M_PI * r * r, volume = 4.0 / 3.0 * M_PI * r * r * r;
  std::printf("sphere r = %.0f, h = %.3f: uniform %zu vertices, area error %.2e; adaptive (2 levels) %zu vertices, "
              "area error %.2e, volume error %.2e; cells by edge/h:",
              r, h, uniform.vertices.size(), surface_area(uniform) / area - 1, mesh.vertices.size(),
              surface_area(mesh) / area - 1, enclosed_volume(mesh) / volume - 1);
  for (const auto& [size, count] : report.surface_cells_by_size) std::printf(" %g: %zu", size, count);
  std::printf("\n");
  EXPECT_NEAR(surface_area(mesh) / area, 1.0, 0.01);
  EXPECT_NEAR(enclosed_volume(mesh) / volume, 1.0, 0.01);
  for (const auto& v : mesh.vertices) ASSERT_NEAR((v - atom.atoms[0].position).norm(), r, 1e-8);
  // Cells of 4h carry about 1/16 of the vertices of cells of h.
  EXPECT_LT(double(mesh.vertices.size()), 0.15 * double(uniform.vertices.size()));
  ASSERT_FALSE(report.surface_cells_by_size.empty());
  EXPECT_EQ(report.surface_cells_by_size.back().first, 4.0);
}

// A tolerance below the chord error keeps the finest level, which is the uniform mesh again.
TEST(AdaptiveContouring, ToleranceBelowTheChordErrorKeepsTheFinestLevel) {
  const double r = 2.0, h = 0.25;
  const Molecule atom = molecule_of({make_atom(0, 0, 0, r)});
  const GaussianDensity density = GaussianDensity::with_decay(atom, -0.5);
  const GridSpec grid = grid_covering(density.bounding_box(), h, 2 * h);
  DualContouringOptions options;
  options.coarsening_levels = 2;
  options.coarsening_tolerance = 1e-4;  // a 2h cell's chord error is (2h)^2 / 8r = 0.016 Å
  DualContouringReport report;
  const TriangleMesh mesh = dual_contour(density, grid, options, &report);
  expect_closed_manifold(mesh);
  // Only cells the surface barely touches (a small cap at a corner) may still coarsen. (Cells
  // finer than h come from topology-driven splits, which split a whole coarse cell.)
  std::size_t coarser = 0, all = 0;
  for (const auto& [size, count] : report.surface_cells_by_size) {
    all += count;
    if (size > 1.0) coarser += count;
  }
  EXPECT_LT(double(coarser), 0.01 * double(all));
  EXPECT_GE(double(mesh.vertices.size()), double(dual_contour(density, grid).vertices.size()));
}

TEST(AdaptiveContouring, RefinementRegionKeepsTheFinestLevelThere) {
  const double r = 4.0, h = 0.125;
  const Molecule atom = molecule_of({make_atom(0, 0, 0, r)});
  const GaussianDensity density = GaussianDensity::with_decay(atom, -0.5);
  const GridSpec grid = grid_covering(density.bounding_box(), h, 2 * h);
  DualContouringOptions options;
  options.coarsening_levels = 2;
  options.coarsening_tolerance = 0.02;
  const Eigen::Vector3d pole(0, 0, r);
  options.refinement_regions.push_back({pole, 1.5});
  DualContouringReport report;
  const TriangleMesh mesh = dual_contour(density, grid, options, &report);
  expect_closed_manifold(mesh);
  EXPECT_GT(report.refined_for_regions, 0u);
  const auto [inside, inside_count] =
      mean_edge_where(mesh, [&](const Eigen::Vector3d& v) { return (v - pole).norm() < 1.0; });
  const auto [outside, outside_count] =
      mean_edge_where(mesh, [&](const Eigen::Vector3d& v) { return (v - pole).norm() > 3.0; });
  std::printf("mean edge in the region %.3f Å (%zu triangles), away from it %.3f Å (%zu triangles), h = %.3f Å\n",
              inside, inside_count, outside, outside_count, h);
  ASSERT_GT(inside_count, 0u);
  ASSERT_GT(outside_count, 0u);
  EXPECT_LT(inside, 1.5 * h);
  EXPECT_GT(outside, 2.5 * h);
}

// A ball smaller than a coarse cell, centred in one, changes no sign at the coarse corners: only
// the finest level's samples show it, and the adaptive contouring must keep it.
TEST(AdaptiveContouring, BallInsideOneCoarseCellIsFound) {
  const double h = 0.125, small = 0.45;
  GridSpec grid;
  grid.origin = Eigen::Vector3d::Constant(-6.0);
  grid.spacing = h;
  grid.counts = {113, 113, 113};  // up to +8 Å
  // Three levels: coarse cells of 1 Å with corners at -7 + integers; centres at half-integers.
  const Eigen::Vector3d centre(5.5, 0.5, 0.5);
  const Molecule molecule = molecule_of({make_atom(0, 0, 0, 3.0), make_atom(centre.x(), centre.y(), centre.z(), small)});
  const CharacteristicFunction f(molecule, 0.0);
  DualContouringOptions options;
  options.coarsening_levels = 3;
  options.coarsening_tolerance = 0.05;
  const TriangleMesh mesh = dual_contour(f, grid, options);
  expect_closed_manifold(mesh);
  const std::vector<SurfaceComponent> components = surface_components(mesh);
  ASSERT_EQ(components.size(), 2u);
  double smallest = INFINITY;
  for (const auto& component : components) smallest = std::min(smallest, std::abs(component.volume));
  const double expected = 4.0 / 3.0 * M_PI * small * small * small;
  // The finest level alone, on the same samples, sees the same ball.
  const std::vector<SurfaceComponent> finest = surface_components(dual_contour(f, grid));
  ASSERT_EQ(finest.size(), 2u);
  const double finest_volume = std::min(std::abs(finest[0].volume), std::abs(finest[1].volume));
  std::printf("small ball: volume %.4f Å³ adaptive, %.4f Å³ uniform at h, %.4f Å³ exact\n", smallest, finest_volume,
              expected);
  // A ball 7 h across, contoured on cells of up to 2 h, loses a sagitta's worth of volume to its
  // chords.
  EXPECT_NEAR(smallest / expected, 1.0, 0.2);

  // The coarse grid alone does not see it.
  GridSpec coarse = grid;
  coarse.origin = grid.origin - Eigen::Vector3d::Constant(1.0);
  coarse.spacing = 1.0;
  coarse.counts = {17, 17, 17};
  EXPECT_EQ(surface_components(dual_contour(f, coarse)).size(), 1u);
}

TEST(AdaptiveContouring, IsIdenticalForAnyThreadCount) {
  const Molecule globule = testing::random_globule(300);
  const GaussianDensity density = GaussianDensity::with_decay(globule, -0.3);
  const GridSpec grid = grid_covering(density.bounding_box(), 0.4, 0.8);
  DualContouringOptions one;
  one.coarsening_levels = 2;
  one.coarsening_tolerance = 0.1;
  one.refinement_regions.push_back({globule.atoms[0].position, 4.0});
  DualContouringOptions two = one;
  one.threads = 1;
  two.threads = 2;
  const TriangleMesh a = dual_contour(density, grid, one), b = dual_contour(density, grid, two);
  expect_closed_manifold(a);
  EXPECT_EQ(a.triangles, b.triangles);
  EXPECT_TRUE(a.vertices == b.vertices);
}

TEST(AdaptiveContouring, ImpossibleOptionsAreRefused) {
  const Molecule atom = molecule_of({make_atom(0, 0, 0, 2.0)});
  const GaussianDensity density = GaussianDensity::with_decay(atom, -0.5);
  const GridSpec grid = grid_covering(density.bounding_box(), 0.5, 1.0);
  DualContouringOptions options;
  options.coarsening_levels = max_coarsening_levels + 1;
  EXPECT_THROW(dual_contour(density, grid, options), InputError);
  options.coarsening_levels = 1;
  options.coarsening_tolerance = 0.0;
  EXPECT_THROW(dual_contour(density, grid, options), InputError);
  options.coarsening_tolerance = 0.1;
  options.refinement_regions.push_back({Eigen::Vector3d::Zero(), -1.0});
  EXPECT_THROW(dual_contour(density, grid, options), InputError);
}

// mAChE's Gaussian surface at 0.5 Å: the adaptive surface (two levels, 0.1 Å) is closed, free of
// crossings, the same for 1 and 2 threads, encloses the uniform surface's volume and area within
// half a percent with far fewer vertices; the edge flips then raise its worst triangles without
// changing its topology, vertices or volume.
TEST(AdaptiveContouring, MacheMatchesTheUniformSurfaceWithFewerVertices) {
  const std::string path = testing::structure_path("mache.pqr");
  MOLMESH_REQUIRE_FILE(path, "mache.pqr");
  const Molecule molecule = read_structure(path);
  const GaussianDensity density = GaussianDensity::with_decay(molecule, -0.262346);
  const GridSpec grid = grid_covering(density.bounding_box(), 0.5, 1.0);
  const TriangleMesh uniform = dual_contour(density, grid);
  DualContouringOptions one;
  one.coarsening_levels = 2;
  one.coarsening_tolerance = 0.1;
  DualContouringOptions two = one;
  one.threads = 1;
  two.threads = 2;
  DualContouringReport report;
  TriangleMesh mesh = dual_contour(density, grid, two, &report);
  const TriangleMesh serial = dual_contour(density, grid, one);
  EXPECT_EQ(mesh.triangles, serial.triangles);
  EXPECT_TRUE(mesh.vertices == serial.vertices);
  expect_closed_manifold(mesh);
  const SurfaceTopology topology = surface_topology(mesh);
  EXPECT_EQ(topology.components, surface_topology(uniform).components);
  EXPECT_EQ(topology.total_genus(), surface_topology(uniform).total_genus());
  const double area_ratio = surface_area(mesh) / surface_area(uniform);
  const double volume_ratio = enclosed_volume(mesh) / enclosed_volume(uniform);
  std::printf("mache 0.5 Å: uniform %zu vertices, adaptive %zu (%.2f); area ratio %.5f, volume ratio %.5f; cells by "
              "edge/h:",
              uniform.vertices.size(), mesh.vertices.size(), double(mesh.vertices.size()) / double(uniform.vertices.size()),
              area_ratio, volume_ratio);
  for (const auto& [size, count] : report.surface_cells_by_size) std::printf(" %g: %zu", size, count);
  std::printf("\n");
  EXPECT_NEAR(area_ratio, 1.0, 0.005);
  EXPECT_NEAR(volume_ratio, 1.0, 0.005);
  EXPECT_LT(double(mesh.vertices.size()), 0.6 * double(uniform.vertices.size()));

  const std::vector<double> before = triangle_aspect_ratios(mesh);
  const double worst_before = *std::min_element(before.begin(), before.end());
  const TriangleMesh contoured = mesh;
  const std::size_t flips = flip_edges_for_aspect_ratio(mesh);
  const std::vector<double> after = triangle_aspect_ratios(mesh);
  const double worst_after = *std::min_element(after.begin(), after.end());
  std::printf("edge flips: %zu, worst aspect ratio %.2e -> %.2e, volume change %.2e\n", flips, worst_before, worst_after,
              enclosed_volume(mesh) / enclosed_volume(contoured) - 1);
  EXPECT_GT(flips, 0u);
  EXPECT_GT(worst_after, 5.0 * worst_before);
  EXPECT_TRUE(mesh.vertices == contoured.vertices);
  EXPECT_EQ(mesh.triangles.size(), contoured.triangles.size());
  expect_closed_manifold(mesh);
  EXPECT_EQ(surface_topology(mesh).total_genus(), topology.total_genus());
  EXPECT_NEAR(enclosed_volume(mesh) / enclosed_volume(contoured), 1.0, 1e-4);

  // A veto on some edges: none of those is flipped, the others still are.
  auto edges_of = [](const TriangleMesh& m) {
    std::set<std::pair<int, int>> edges;
    for (const auto& t : m.triangles)
      for (int k = 0; k < 3; ++k) edges.emplace(std::min(t[k], t[(k + 1) % 3]), std::max(t[k], t[(k + 1) % 3]));
    return edges;
  };
  const auto allowed = [](int a, int b) { return std::min(a, b) % 2 == 0; };
  EdgeFlipOptions vetoed;
  vetoed.may_flip = allowed;
  TriangleMesh partly = contoured;
  EXPECT_GT(flip_edges_for_aspect_ratio(partly, vetoed), 0u);
  const auto kept = edges_of(partly);
  for (const auto& [a, b] : edges_of(contoured))
    if (!kept.count({a, b})) EXPECT_TRUE(allowed(a, b)) << "edge " << a << "-" << b << " was flipped";
  vetoed.may_flip = [](int, int) { return false; };
  TriangleMesh untouched = contoured;
  EXPECT_EQ(flip_edges_for_aspect_ratio(untouched, vetoed), 0u);
  EXPECT_EQ(untouched.triangles, contoured.triangles);
}

}  // namespace
}  // namespace molmesh
