// Dual contouring on a uniform grid against closed forms: spheres and unions of two balls, with
// the mesh invariants (closed, oriented, manifold, genus 0) and convergence under refinement.

#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>

#include "mesher/core/error.hpp"
#include "mesher/surface/dual_contouring.hpp"
#include "mesher/surface/self_intersection.hpp"
#include "mesher/surface/surface_io.hpp"
#include "mesher/core/gmsh_session.hpp"
#include <gmsh.h>
#include "mesher/surface/triangle_mesh.hpp"
#include "mesher/volume/characteristic_function.hpp"
#include "mesher/volume/gaussian_density.hpp"
#include "mesher/molecule/read_structure.hpp"
#include "synthetic_molecules.hpp"
#include "test_data.hpp"

namespace molmesh {
namespace {

using testing::make_atom;
using testing::molecule_of;

// Area and volume of the union of balls of radii a, b with centres d apart (overlapping).
std::pair<double, double> two_ball_union(double a, double b, double d) {
  const double x = (d * d + a * a - b * b) / (2 * d);  // intersection plane, from a's centre
  const double cap_a = a - x, cap_b = b - (d - x);     // heights of the caps inside the other ball
  const double area = 4 * M_PI * (a * a + b * b) - 2 * M_PI * (a * cap_a + b * cap_b);
  auto cap_volume = [](double r, double height) { return M_PI * height * height * (3 * r - height) / 3; };
  const double volume = 4.0 / 3.0 * M_PI * (a * a * a + b * b * b) - cap_volume(a, cap_a) - cap_volume(b, cap_b);
  return {area, volume};
}

// Adds `other`'s vertices and triangles to `mesh`, its triangles reversed when `flip`.
void append_mesh(TriangleMesh& mesh, const TriangleMesh& other, bool flip = false) {
  const int offset = int(mesh.vertices.size());
  mesh.vertices.insert(mesh.vertices.end(), other.vertices.begin(), other.vertices.end());
  for (auto t : other.triangles) {
    if (flip) std::swap(t[1], t[2]);
    mesh.triangles.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
  }
}

void expect_closed_sphere_like(const TriangleMesh& mesh) {
  const SurfaceTopology topology = surface_topology(mesh);
  EXPECT_TRUE(topology.closed_oriented_manifold())
      << topology.boundary_edges << " boundary, " << topology.non_manifold_edges << " non-manifold, "
      << topology.misoriented_edges << " misoriented edges; " << topology.non_manifold_vertices
      << " non-manifold vertices";
  EXPECT_EQ(topology.components, 1u);
  EXPECT_EQ(topology.total_genus(), 0);
  EXPECT_GT(enclosed_volume(mesh), 0.0);  // outward orientation
}

TEST(DualContouring, GaussianSphereConvergesToItsArea) {
  const double r = 1.7;
  const Molecule atom = molecule_of({make_atom(0.1, -0.2, 0.3, r)});
  const GaussianDensity density = GaussianDensity::with_decay(atom, -0.5);
  double previous = INFINITY;
  std::printf("Gaussian sphere r = %.1f: h, relative area error (observed order), relative volume error\n", r);
  for (double h : {0.4, 0.2, 0.1}) {
    const TriangleMesh mesh = dual_contour(density, grid_covering(density.bounding_box(), h, 2 * h));
    expect_closed_sphere_like(mesh);
    const double area_error = std::abs(surface_area(mesh) / (4 * M_PI * r * r) - 1);
    const double volume_error = std::abs(enclosed_volume(mesh) / (4.0 / 3.0 * M_PI * r * r * r) - 1);
    const double order = std::log2(previous / area_error);
    if (std::isfinite(order)) std::printf("  %.2f  %.2e (%.2f)  %.2e\n", h, area_error, order, volume_error);
    else std::printf("  %.2f  %.2e (-)  %.2e\n", h, area_error, volume_error);
    EXPECT_LT(area_error, 0.03);
    EXPECT_LT(volume_error, 0.03);
    // Vertices lie on the sphere, so only the chords' sagitta remains: second order.
    if (std::isfinite(order)) EXPECT_GT(order, 1.8);
    previous = area_error;
    for (const auto& v : mesh.vertices) ASSERT_NEAR((v - atom.atoms[0].position).norm(), r, 1e-8);
  }
}

TEST(DualContouring, UnionOfTwoBallsMatchesTheClosedForm) {
  const double a = 1.5, b = 2.0, d = 2.4, sigma = 0.4;
  const Molecule pair = molecule_of({make_atom(0, 0, 0, a), make_atom(d, 0, 0, b)});
  const CharacteristicFunction f(pair, sigma);
  const auto [area, volume] = two_ball_union(a + sigma, b + sigma, d);
  for (double h : {0.2, 0.1}) {
    const TriangleMesh mesh = dual_contour(f, grid_covering(f.bounding_box(), h, 2 * h));
    expect_closed_sphere_like(mesh);
    // The crease where the spheres meet is cut by the chords of the mesh, so the error is O(h).
    EXPECT_NEAR(surface_area(mesh) / area, 1.0, 0.25 * h) << "h = " << h;
    EXPECT_NEAR(enclosed_volume(mesh) / volume, 1.0, 0.1 * h) << "h = " << h;
  }
}

TEST(SelfIntersection, FindsCrossingSurfacesAndNoneOnASphere) {
  const Molecule atom = molecule_of({make_atom(0, 0, 0, 1.6)});
  const CharacteristicFunction f(atom, 0.0);
  const TriangleMesh sphere = dual_contour(f, grid_covering(f.bounding_box(), 0.3, 0.6));
  EXPECT_TRUE(self_intersections(sphere).empty());
  // Two spheres meshed apart and put into one mesh cross along a circle.
  const Molecule other = molecule_of({make_atom(1.5, 0, 0, 1.6)});
  const CharacteristicFunction g(other, 0.0);
  TriangleMesh both = sphere;
  const TriangleMesh second = dual_contour(g, grid_covering(g.bounding_box(), 0.3, 0.6));
  append_mesh(both, second);
  const auto pairs = self_intersections(both);
  EXPECT_GT(pairs.size(), 20u);
  for (const auto& [a, b] : pairs) {
    EXPECT_LT(a, sphere.triangles.size());  // every crossing pairs one triangle of each sphere
    EXPECT_GE(b, sphere.triangles.size());
  }
  // A vertex pushed through the opposite side of the sphere makes its fan cross that side.
  TriangleMesh poked = sphere;
  poked.vertices[0] = -1.2 * poked.vertices[0];
  EXPECT_FALSE(self_intersections(poked).empty());
}

TEST(SelfIntersection, InvolvingSearchGivesTheFullSearchsPairsAtTheFlaggedTriangles) {
  // Three spheres meshed apart and put into one mesh: the first crosses the other two.
  const CharacteristicFunction f(molecule_of({make_atom(0, 0, 0, 1.6)}), 0.0);
  TriangleMesh all = dual_contour(f, grid_covering(f.bounding_box(), 0.3, 0.6));
  for (const double x : {1.5, -1.9}) {
    const CharacteristicFunction g(molecule_of({make_atom(x, 0.3, 0, 1.4)}), 0.0);
    append_mesh(all, dual_contour(g, grid_covering(g.bounding_box(), 0.3, 0.6)));
  }
  const auto pairs = self_intersections(all, std::size_t(1) << 40);
  ASSERT_GT(pairs.size(), 40u);
  // Flags on every seventh triangle, then on both triangles of some crossing pairs, then on none.
  std::vector<char> involved(all.triangles.size(), 0);
  for (std::size_t t = 0; t < involved.size(); t += 7) involved[t] = 1;
  for (std::size_t p = 0; p < pairs.size(); p += 5) involved[pairs[p].first] = involved[pairs[p].second] = 1;
  for (const int threads : {1, 2}) {
    std::vector<std::pair<std::size_t, std::size_t>> expected;
    for (const auto& pair : pairs)
      if (involved[pair.first] || involved[pair.second]) expected.push_back(pair);
    EXPECT_EQ(self_intersections_involving(all, involved, threads), expected);
    EXPECT_TRUE(self_intersections_involving(all, std::vector<char>(involved.size(), 0), threads).empty());
  }
}

TEST(SurfaceComponents, CavitiesEncloseNegativeVolumeAndCanBeDropped) {
  // A ball of radius 3 with a spherical cavity of radius 1: the cavity's surface faces inward.
  const CharacteristicFunction outer(molecule_of({make_atom(0, 0, 0, 3.0)}), 0.0);
  const CharacteristicFunction inner(molecule_of({make_atom(0.2, 0, 0, 1.0)}), 0.0);
  TriangleMesh shell = dual_contour(outer, grid_covering(outer.bounding_box(), 0.2, 0.4));
  const std::size_t outer_vertices = shell.vertices.size();
  const TriangleMesh cavity = dual_contour(inner, grid_covering(inner.bounding_box(), 0.2, 0.4));
  append_mesh(shell, cavity, true);

  const auto components = surface_components(shell);
  ASSERT_EQ(components.size(), 2u);
  EXPECT_NEAR(components[0].volume / (4.0 / 3.0 * M_PI * 27.0), 1.0, 0.01);
  EXPECT_NEAR(components[1].volume / (-4.0 / 3.0 * M_PI), 1.0, 0.03);
  EXPECT_NEAR(enclosed_volume(shell) / (4.0 / 3.0 * M_PI * 26.0), 1.0, 0.01);
  std::vector<std::size_t> kept;
  const TriangleMesh solid = without_components(shell, components, {false, true}, &kept);
  EXPECT_EQ(solid.vertices.size(), outer_vertices);
  EXPECT_EQ(kept.back(), outer_vertices - 1);
  EXPECT_TRUE(surface_topology(solid).closed_oriented_manifold());
  EXPECT_EQ(surface_topology(solid).components, 1u);
}

TEST(SurfaceFiles, GmshReadsTheSurfaceMshBackWithItsPhysicalGroup) {
  const CharacteristicFunction f(molecule_of({make_atom(0, 0, 0, 1.5)}), 0.0);
  const TriangleMesh mesh = dual_contour(f, grid_covering(f.bounding_box(), 0.3, 0.6));
  const std::string path = testing::scratch_directory("surface_msh") + "/sphere.msh";
  write_surface_msh(path, mesh);
  const GmshSession session;
  gmsh::open(path);
  std::vector<std::size_t> node_tags;
  std::vector<double> coordinates, parametric;
  gmsh::model::mesh::getNodes(node_tags, coordinates, parametric);
  EXPECT_EQ(node_tags.size(), mesh.vertices.size());
  std::vector<std::size_t> element_tags, element_nodes;
  gmsh::model::mesh::getElementsByType(2, element_tags, element_nodes);
  EXPECT_EQ(element_tags.size(), mesh.triangles.size());
  std::string name;
  gmsh::model::getPhysicalName(2, 1, name);
  EXPECT_EQ(name, "molecular_surface");
  // The first triangle keeps its vertices and their order.
  for (int c = 0; c < 3; ++c) {
    const std::size_t node = element_nodes[std::size_t(c)];
    const auto at = std::find(node_tags.begin(), node_tags.end(), node) - node_tags.begin();
    const Eigen::Vector3d p(coordinates[3 * at], coordinates[3 * at + 1], coordinates[3 * at + 2]);
    EXPECT_NEAR((p - mesh.vertices[mesh.triangles[0][c]]).norm(), 0.0, 1e-12);
  }
}

TEST(DualContouring, SeparateAtomsGiveSeparateComponents) {
  const Molecule far = molecule_of({make_atom(0, 0, 0, 1.5), make_atom(10, 0, 0, 1.5), make_atom(0, 9, 0, 1.2)});
  const CharacteristicFunction f(far, 0.0);
  const TriangleMesh mesh = dual_contour(f, grid_covering(f.bounding_box(), 0.25, 0.5));
  const SurfaceTopology topology = surface_topology(mesh);
  EXPECT_TRUE(topology.closed_oriented_manifold());
  EXPECT_EQ(topology.components, 3u);
  EXPECT_EQ(topology.total_genus(), 0);
}

TEST(DualContouring, IsIdenticalForAnyThreadCount) {
  const Molecule globule = testing::random_globule(300);
  const GaussianDensity density = GaussianDensity::with_decay(globule, -0.3);
  const GridSpec grid = grid_covering(density.bounding_box(), 0.5, 1.0);
  DualContouringOptions one, two;
  one.threads = 1;
  two.threads = 2;
  const TriangleMesh a = dual_contour(density, grid, one), b = dual_contour(density, grid, two);
  EXPECT_EQ(a.triangles, b.triangles);
  ASSERT_EQ(a.vertices.size(), b.vertices.size());
  for (std::size_t v = 0; v < a.vertices.size(); ++v) ASSERT_EQ(a.vertices[v], b.vertices[v]);
}

// Every real structure: the Gaussian surface (C = C_max of mAChE) at 1 Å is a closed, outward
// oriented 2-manifold without self-intersections, and the same for 1 and 2 threads. On the
// uniform grid alone, 4jsv, 1i9b and 1j06 had non-manifold edges (faces whose two curves meet
// one sheet on both sides) and most large structures crossing triangles; the subdivision of the
// cells involved removes both.
class RealStructure : public ::testing::TestWithParam<const char*> {};

TEST_P(RealStructure, SurfaceIsClosedOrientedAndThreadCountIndependent) {
  const std::string name = GetParam();
  const std::string path = testing::structure_path(name);
  MOLMESH_REQUIRE_FILE(path, name);
  const Molecule molecule = read_structure(path);
  const GaussianDensity density = GaussianDensity::with_decay(molecule, -0.262346);
  const GridSpec grid = grid_covering(density.bounding_box(), 1.0, 2.0);
  DualContouringOptions one, two;
  one.threads = 1;
  two.threads = 2;
  const TriangleMesh mesh = dual_contour(density, grid, two);
  const TriangleMesh serial = dual_contour(density, grid, one);
  EXPECT_EQ(mesh.triangles, serial.triangles);
  EXPECT_TRUE(mesh.vertices == serial.vertices);

  const SurfaceTopology topology = surface_topology(mesh);
  EXPECT_EQ(topology.boundary_edges, 0u);
  EXPECT_EQ(topology.misoriented_edges, 0u);
  EXPECT_EQ(topology.degenerate_triangles, 0u);
  EXPECT_EQ(topology.non_manifold_edges, 0u);
  EXPECT_EQ(topology.non_manifold_vertices, 0u);
  EXPECT_TRUE(topology.closed_oriented_manifold());
  EXPECT_GT(enclosed_volume(mesh), 0.0);
  for (const auto& component : surface_components(mesh)) EXPECT_NE(component.volume, 0.0);
  EXPECT_TRUE(self_intersections(mesh).empty());
  std::printf("%s: %zu vertices, %zu components, genus %ld, area %.0f Å², volume %.0f Å³; "
              "%zu non-manifold edges, %zu non-manifold vertices, %zu self-intersecting pairs\n",
              name.c_str(), mesh.vertices.size(), topology.components, topology.total_genus(), surface_area(mesh),
              enclosed_volume(mesh), topology.non_manifold_edges, topology.non_manifold_vertices,
              self_intersections(mesh).size());
}

INSTANTIATE_TEST_SUITE_P(Structures, RealStructure, ::testing::ValuesIn(testing::real_structure_names()),
                         [](const auto& info) { return testing::test_name_of(info.param); });

// Tighter decay constants make mAChE's Gaussian surface follow the atoms more closely, with
// many narrow necks and tunnels thinner than a grid cell: on the uniform 1 Å grid these gave
// tens of non-manifold edges (C = -1) before the cells involved were subdivided.
class DualContouringTightGaussian : public ::testing::TestWithParam<double> {};

TEST_P(DualContouringTightGaussian, MacheSurfaceIsManifoldAndThreadCountIndependent) {
  const std::string path = testing::structure_path("mache.pqr");
  MOLMESH_REQUIRE_FILE(path, "mache.pqr");
  const Molecule molecule = read_structure(path);
  const GaussianDensity density = GaussianDensity::with_decay(molecule, GetParam());
  const GridSpec grid = grid_covering(density.bounding_box(), 1.0, 2.0);
  DualContouringOptions one, two, uniform;
  one.threads = 1;
  two.threads = 2;
  uniform.max_subdivision_depth = 0;
  const TriangleMesh mesh = dual_contour(density, grid, two);
  const TriangleMesh serial = dual_contour(density, grid, one);
  EXPECT_EQ(mesh.triangles, serial.triangles);
  EXPECT_TRUE(mesh.vertices == serial.vertices);
  const SurfaceTopology topology = surface_topology(mesh);
  EXPECT_TRUE(topology.closed_oriented_manifold())
      << topology.boundary_edges << " boundary, " << topology.non_manifold_edges << " non-manifold, "
      << topology.misoriented_edges << " misoriented edges; " << topology.non_manifold_vertices
      << " non-manifold vertices";
  EXPECT_EQ(topology.degenerate_triangles, 0u);
  EXPECT_GT(enclosed_volume(mesh), 0.0);
  const TriangleMesh flat = dual_contour(density, grid, uniform);
  const SurfaceTopology before = surface_topology(flat);
  // Subdivision is local: at C = -1, with about 1,600 crossing triangle pairs on the grid, it adds
  // about a quarter more vertices.
  EXPECT_LT(double(mesh.vertices.size()), 1.3 * double(flat.vertices.size()));
  std::printf("mache C = %.2f: uniform grid %zu non-manifold edges, %zu vertices, %zu self-intersecting pairs; "
              "subdivided %zu, %zu, %zu; area %.0f / %.0f Å², volume %.0f / %.0f Å³\n",
              GetParam(), before.non_manifold_edges + before.non_manifold_vertices, flat.vertices.size(),
              self_intersections(flat).size(), topology.non_manifold_edges + topology.non_manifold_vertices,
              mesh.vertices.size(), self_intersections(mesh).size(), surface_area(flat), surface_area(mesh),
              enclosed_volume(flat), enclosed_volume(mesh));
  EXPECT_NEAR(enclosed_volume(mesh) / enclosed_volume(flat), 1.0, 0.01);
}

INSTANTIATE_TEST_SUITE_P(Mache, DualContouringTightGaussian, ::testing::Values(-0.5, -1.0), [](const auto& info) {
  return "C" + std::to_string(int(std::lround(-10 * info.param))) + "tenths";
});

// The paper's mAChE meshes use the characteristic function with a 2 Å probe. Its concave creases
// (where inflated balls meet) made the QEF's triangles cross, 206 pairs at 1 Å, while vertices
// were clamped to their cells and stayed on the QEF minimiser; and at 0.5 Å two necks narrower
// than the finest cells left two non-manifold edges before pinched sheets were separated.
class CharacteristicMache : public ::testing::TestWithParam<double> {};

TEST_P(CharacteristicMache, TwoAngstromProbeSurfaceIsAClosedManifoldWithoutCrossings) {
  const std::string path = testing::structure_path("mache.pqr");
  MOLMESH_REQUIRE_FILE(path, "mache.pqr");
  const Molecule molecule = read_structure(path);
  const CharacteristicFunction f(molecule, 2.0);
  const GridSpec grid = grid_covering(f.bounding_box(), GetParam(), 2.0 * GetParam());
  DualContouringOptions two;
  two.threads = 2;
  DualContouringReport report;
  const TriangleMesh mesh = dual_contour(f, grid, two, &report);
  const SurfaceTopology topology = surface_topology(mesh);
  EXPECT_TRUE(topology.closed_oriented_manifold())
      << topology.boundary_edges << " boundary, " << topology.non_manifold_edges << " non-manifold, "
      << topology.misoriented_edges << " misoriented edges; " << topology.non_manifold_vertices
      << " non-manifold vertices";
  EXPECT_EQ(self_intersections(mesh).size(), 0u);
  EXPECT_GT(enclosed_volume(mesh), 0.0);
  // Few vertices move: the QEF keeps every crease it can.
  EXPECT_LT(double(report.retreated_vertices), 0.05 * double(mesh.vertices.size()));
  std::printf("mache, characteristic function, probe 2 Å, spacing %.1f Å: %zu vertices, %zu components, "
              "%zu pinched edges separated, %zu vertices moved off creases\n",
              GetParam(), mesh.vertices.size(), topology.components, report.separated_pinches,
              report.retreated_vertices);
  if (GetParam() < 1.0) return;  // the same code paths, at a quarter of the cost
  DualContouringOptions one;
  one.threads = 1;
  const TriangleMesh serial = dual_contour(f, grid, one);
  EXPECT_EQ(mesh.triangles, serial.triangles);
  EXPECT_TRUE(mesh.vertices == serial.vertices);
}

INSTANTIATE_TEST_SUITE_P(Probe2, CharacteristicMache, ::testing::Values(1.0, 0.5), [](const auto& info) {
  return "spacing" + std::to_string(int(std::lround(10 * info.param))) + "tenths";
});

// Where the uniform grid already gives a manifold, nothing is subdivided: the mesh is the same
// bytes with and without subdivision.
TEST(DualContouring, SubdivisionLeavesManifoldGridMeshesUnchanged) {
  const Molecule pair = molecule_of({make_atom(0, 0, 0, 1.5), make_atom(2.4, 0, 0, 2.0)});
  const CharacteristicFunction f(pair, 0.4);
  const GridSpec grid = grid_covering(f.bounding_box(), 0.2, 0.4);
  DualContouringOptions uniform;
  uniform.max_subdivision_depth = 0;
  const TriangleMesh a = dual_contour(f, grid), b = dual_contour(f, grid, uniform);
  EXPECT_EQ(a.triangles, b.triangles);
  EXPECT_TRUE(a.vertices == b.vertices);
}

TEST(DualContouring, SurfaceOneSampleFromTheGridBoundaryIsStillClosed) {
  // No margin: the ball reaches the second sample of the grid along each axis.
  const CharacteristicFunction f(molecule_of({make_atom(0.05, 0.05, 0.05, 2.0)}), 0.0);
  const TriangleMesh mesh = dual_contour(f, grid_covering(f.bounding_box(), 0.3, 0.0));
  expect_closed_sphere_like(mesh);
}

TEST(DualContouring, GridThatCutsTheSurfaceIsRefused) {
  const Molecule atom = molecule_of({make_atom(0, 0, 0, 2.0)});
  const CharacteristicFunction f(atom, 0.0);
  GridSpec grid;
  grid.origin = Eigen::Vector3d(-1, -1, -1);
  grid.spacing = 0.5;
  grid.counts = {5, 5, 5};
  EXPECT_THROW(dual_contour(f, grid), InputError);
}

}  // namespace
}  // namespace molmesh
