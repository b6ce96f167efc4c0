// Surface diffusion flow with the mass-centre term (paper eqs. 18-22): spheres stay spheres of
// the same volume while their triangles get rounder, components and cavities keep their volumes,
// the safeguards keep every triangle unfolded under steps far too large, and on a real protein
// surface (mAChE, paper Fig. 13 left) the aspect ratios improve with the surface kept on the
// Gaussian level set.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <map>
#include <set>

#include "mesher/molecule/read_structure.hpp"
#include "mesher/surface/dual_contouring.hpp"
#include "mesher/surface/self_intersection.hpp"
#include "mesher/surface/surface_flow.hpp"
#include "mesher/surface/triangle_mesh.hpp"
#include "mesher/volume/characteristic_function.hpp"
#include "mesher/volume/gaussian_density.hpp"
#include "synthetic_molecules.hpp"
#include "test_data.hpp"

namespace molmesh {
namespace {

using testing::make_atom;
using testing::molecule_of;

// Icosahedron subdivided `levels` times, vertices on the sphere of radius r about the origin,
// triangles counter-clockwise from outside.
TriangleMesh icosphere(int levels, double r) {
  const double g = (1.0 + std::sqrt(5.0)) / 2.0;
  TriangleMesh mesh;
  for (auto [x, y, z] : std::vector<std::array<double, 3>>{{-1, g, 0}, {1, g, 0}, {-1, -g, 0}, {1, -g, 0},
                                                            {0, -1, g}, {0, 1, g}, {0, -1, -g}, {0, 1, -g},
                                                            {g, 0, -1}, {g, 0, 1}, {-g, 0, -1}, {-g, 0, 1}})
    mesh.vertices.push_back(Eigen::Vector3d(x, y, z).normalized());
  mesh.triangles = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                    {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
                    {3, 8, 9},  {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  for (int level = 0; level < levels; ++level) {
    std::map<std::pair<int, int>, int> midpoint;
    auto middle = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      const auto [it, inserted] = midpoint.emplace(key, int(mesh.vertices.size()));
      if (inserted) mesh.vertices.push_back((mesh.vertices[a] + mesh.vertices[b]).normalized());
      return it->second;
    };
    std::vector<std::array<int, 3>> finer;
    for (const auto& t : mesh.triangles) {
      const int ab = middle(t[0], t[1]), bc = middle(t[1], t[2]), ca = middle(t[2], t[0]);
      finer.push_back({t[0], ab, ca});
      finer.push_back({t[1], bc, ab});
      finer.push_back({t[2], ca, bc});
      finer.push_back({ab, bc, ca});
    }
    mesh.triangles = std::move(finer);
  }
  for (auto& v : mesh.vertices) v *= r;
  return mesh;
}

// Moves every vertex along the sphere by up to `tangential` and off it by up to `radial`
// (both in units of the mean edge length), from a fixed seed.
void perturb_on_sphere(TriangleMesh& mesh, double tangential, double radial, unsigned seed = 3) {
  double edge = 0.0;
  for (const auto& t : mesh.triangles) edge += (mesh.vertices[t[0]] - mesh.vertices[t[1]]).norm();
  edge /= double(mesh.triangles.size());
  std::mt19937 random(seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (auto& v : mesh.vertices) {
    const double r = v.norm();
    Eigen::Vector3d d(unit(random), unit(random), unit(random));
    d -= v.normalized() * v.normalized().dot(d);
    const Eigen::Vector3d moved = (v + tangential * edge * d).normalized() * r;
    v = moved * (1.0 + radial * edge / r * unit(random));
  }
}

std::pair<double, double> radius_range(const TriangleMesh& mesh, const Eigen::Vector3d& centre) {
  double lo = INFINITY, hi = 0.0;
  for (const auto& v : mesh.vertices) {
    lo = std::min(lo, (v - centre).norm());
    hi = std::max(hi, (v - centre).norm());
  }
  return {lo, hi};
}

// The smallest cosine between a triangle's normal and the direction from `centre` to it: below
// zero some triangle faces inward, i.e. is folded over.
double min_outward_cosine(const TriangleMesh& mesh, const Eigen::Vector3d& centre) {
  double lowest = 1.0;
  for (const auto& t : mesh.triangles) {
    const auto &a = mesh.vertices[t[0]], &b = mesh.vertices[t[1]], &c = mesh.vertices[t[2]];
    const Eigen::Vector3d n = (b - a).cross(c - a).normalized();
    lowest = std::min(lowest, n.dot(((a + b + c) / 3.0 - centre).normalized()));
  }
  return lowest;
}

// The smallest cosine between each triangle's normal in `mesh` and in `reference` (same
// connectivity): at or below zero some triangle turned by 90 degrees or more, i.e. folded.
double min_turn_cosine(const TriangleMesh& mesh, const TriangleMesh& reference) {
  double lowest = 1.0;
  for (const auto& t : mesh.triangles) {
    auto normal = [&](const TriangleMesh& m) {
      return Eigen::Vector3d((m.vertices[t[1]] - m.vertices[t[0]]).cross(m.vertices[t[2]] - m.vertices[t[0]]).normalized());
    };
    lowest = std::min(lowest, normal(mesh).dot(normal(reference)));
  }
  return lowest;
}

void print_histograms(const char* title, const SurfaceFlowStatistics& s) {
  std::printf("%s: aspect ratio 2 r_in / r_circ, %zu bins over [0, 1]\n", title, s.aspect_before.histogram.size());
  std::printf("  bin      before    after\n");
  for (std::size_t b = 0; b < s.aspect_before.histogram.size(); ++b)
    std::printf("  %.1f-%.1f %8zu %8zu\n", double(b) / 10.0, double(b + 1) / 10.0, s.aspect_before.histogram[b],
                s.aspect_after.histogram[b]);
  std::printf("  min %.4f -> %.4f, mean %.4f -> %.4f; %d steps, volume drift %.2e (flow alone %.2e), "
              "max displacement %.3f A, %zu halved / %zu frozen / %zu reverted vertices, %.2f s\n",
              s.aspect_before.min, s.aspect_after.min, s.aspect_before.mean, s.aspect_after.mean, s.steps,
              s.volume_drift_relative, s.flow_volume_drift_relative, s.max_displacement, s.halved_moves,
              s.frozen_vertices, s.reverted_vertices, s.seconds);
}

TEST(SurfaceFlow, PerturbedSphereStaysASphereOfTheSameVolume) {
  const double r = 10.0;
  TriangleMesh mesh = icosphere(4, r);  // 2562 vertices, edges about 0.8 r / 10
  perturb_on_sphere(mesh, 0.35, 0.05);
  const auto [lo_before, hi_before] = radius_range(mesh, Eigen::Vector3d::Zero());
  SurfaceFlowOptions options;
  options.steps = 20;
  const SurfaceFlowStatistics s = improve_surface(mesh, options);
  print_histograms("perturbed icosphere", s);
  const auto [lo, hi] = radius_range(mesh, Eigen::Vector3d::Zero());
  std::printf("  radius range [%.4f, %.4f] -> [%.4f, %.4f]\n", lo_before, hi_before, lo, hi);

  // Radial noise of +-5 % of an edge (+-0.04 A) goes, and the sphere neither shrinks nor moves:
  // a sphere is a fixed point of surface diffusion.
  // What remains is the cotangent formula's own error on the still irregular mesh.
  EXPECT_LT(hi - lo, 0.5 * (hi_before - lo_before));
  EXPECT_LT(hi - lo, 4e-3 * r);
  EXPECT_NEAR(0.5 * (hi + lo), r, 2e-3 * r);
  // Volume against the ball's 4/3 pi r^3: the inscribed polyhedron keeps what it had.
  const double ball = 4.0 / 3.0 * M_PI * r * r * r;
  EXPECT_LT(std::abs(s.volume_after - s.volume_before) / ball, 1e-6);
  EXPECT_NEAR(s.volume_after / ball, 1.0, 0.01);
  EXPECT_GT(s.aspect_after.mean, s.aspect_before.mean + 0.05);
  EXPECT_GT(s.aspect_after.min, s.aspect_before.min);
  EXPECT_GT(min_outward_cosine(mesh, Eigen::Vector3d::Zero()), 0.9);
  EXPECT_TRUE(surface_topology(mesh).closed_oriented_manifold());
  EXPECT_EQ(s.self_intersections_after, 0u);
  EXPECT_TRUE(self_intersections(mesh).empty());
}

TEST(SurfaceFlow, ContouredAtomIsProjectedBackOntoItsSphere) {
  // One Gaussian atom: G = 1 exactly on the sphere of its radius, so the distance to the level set
  // is known independently of the model's own level function.
  const double r = 1.8;
  const Eigen::Vector3d centre(0.3, -0.1, 0.2);
  const Molecule atom = molecule_of({make_atom(centre.x(), centre.y(), centre.z(), r)});
  const GaussianDensity density = GaussianDensity::with_decay(atom, -0.5);
  TriangleMesh mesh = dual_contour(density, grid_covering(density.bounding_box(), 0.25, 0.5));
  SurfaceFlowOptions options;
  options.steps = 10;
  const SurfaceFlowStatistics s = improve_surface(mesh, options, &density);
  print_histograms("contoured Gaussian atom", s);
  EXPECT_TRUE(s.projected);
  for (const auto& v : mesh.vertices) ASSERT_NEAR((v - centre).norm(), r, 1e-6);
  EXPECT_LT(s.max_level_set_distance, 1e-6);
  EXPECT_GT(s.aspect_after.mean, s.aspect_before.mean + 0.03);
  EXPECT_GT(s.aspect_after.min, s.aspect_before.min);
  EXPECT_NEAR(s.volume_after / (4.0 / 3.0 * M_PI * r * r * r), 1.0, 0.02);
  EXPECT_TRUE(surface_topology(mesh).closed_oriented_manifold());
  EXPECT_TRUE(self_intersections(mesh).empty());
}

TEST(SurfaceFlow, UnionOfInflatedBallsStaysOnItsSurface) {
  // The characteristic-function model of two overlapping atoms: the surface is the union of two
  // inflated spheres, with a crease where they meet. After flow and projection every vertex is on
  // one sphere and outside the other, checked from the centres and radii alone.
  const double a = 1.5, b = 2.0, d = 2.4, sigma = 0.4;
  const Molecule pair = molecule_of({make_atom(0, 0, 0, a), make_atom(d, 0, 0, b)});
  const CharacteristicFunction f(pair, sigma);
  TriangleMesh mesh = dual_contour(f, grid_covering(f.bounding_box(), 0.2, 0.4));
  const double volume_before = enclosed_volume(mesh);
  const SurfaceFlowStatistics s = improve_surface(mesh, SurfaceFlowOptions{}, &f);
  print_histograms("union of two inflated balls", s);
  const Eigen::Vector3d c0(0, 0, 0), c1(d, 0, 0);
  std::size_t off = 0;
  for (const auto& v : mesh.vertices) {
    const double distance = std::min((v - c0).norm() - (a + sigma), (v - c1).norm() - (b + sigma));
    off += std::abs(distance) > 1e-6;
  }
  EXPECT_LT(double(off), 0.01 * double(mesh.vertices.size())) << off << " vertices off the surface";
  EXPECT_LT(s.max_level_set_distance, 0.1 * 0.2);
  EXPECT_GT(s.aspect_after.mean, s.aspect_before.mean + 0.03);
  EXPECT_GE(s.aspect_after.min, s.aspect_before.min);
  EXPECT_NEAR(enclosed_volume(mesh) / volume_before, 1.0, 5e-3);
  EXPECT_TRUE(surface_topology(mesh).closed_oriented_manifold());
  EXPECT_EQ(surface_topology(mesh).total_genus(), 0);
  EXPECT_TRUE(self_intersections(mesh).empty());
}

TEST(SurfaceFlow, EveryComponentAndCavityKeepsItsVolume) {
  // A ball of radius 6 with a cavity of radius 2.5 (inward facing) and a separate ball of radius
  // 3: three components, each perturbed.
  TriangleMesh mesh = icosphere(4, 6.0);
  perturb_on_sphere(mesh, 0.3, 0.05, 11);
  for (TriangleMesh part : {icosphere(3, 2.5), icosphere(3, 3.0)}) {
    perturb_on_sphere(part, 0.3, 0.05, 5);
    const bool cavity = part.vertices.front().norm() < 2.8;
    const Eigen::Vector3d shift = cavity ? Eigen::Vector3d(0.5, 0.2, 0.0) : Eigen::Vector3d(12.0, 0.0, 0.0);
    const int offset = int(mesh.vertices.size());
    for (const auto& v : part.vertices) mesh.vertices.push_back(v + shift);
    for (auto t : part.triangles) {
      if (cavity) std::swap(t[1], t[2]);
      mesh.triangles.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
    }
  }
  int count = 0;
  const std::vector<int> component = vertex_components(mesh, &count);
  ASSERT_EQ(count, 3);
  const std::vector<double> before = component_volumes(mesh, component, count);
  EXPECT_LT(before[1], 0.0);  // the cavity
  SurfaceFlowOptions options;
  options.steps = 10;
  const SurfaceFlowStatistics s = improve_surface(mesh, options);
  const std::vector<double> after = component_volumes(mesh, component, count);
  for (int c = 0; c < count; ++c) EXPECT_NEAR(after[c] / before[c], 1.0, 1e-5) << "component " << c;
  // And against the closed forms of the three balls (inscribed polyhedra: a little less).
  EXPECT_NEAR(after[0] / (4.0 / 3.0 * M_PI * 216.0), 1.0, 0.01);
  EXPECT_NEAR(after[1] / (-4.0 / 3.0 * M_PI * 15.625), 1.0, 0.02);
  EXPECT_NEAR(after[2] / (4.0 / 3.0 * M_PI * 27.0), 1.0, 0.02);
  EXPECT_GT(s.aspect_after.mean, s.aspect_before.mean);
  EXPECT_TRUE(surface_topology(mesh).closed_oriented_manifold());
  EXPECT_TRUE(self_intersections(mesh).empty());
}

TEST(SurfaceFlow, HugeStepsStayUnfolded) {
  // The implicit step is stable for any time step: a thousand times the default relaxes the mesh
  // instead of blowing it up.
  TriangleMesh mesh = icosphere(3, 5.0);
  perturb_on_sphere(mesh, 0.3, 0.2, 17);
  SurfaceFlowOptions options;
  options.steps = 5;
  options.step_scale = 100.0;
  options.tangential_rate = 1.0;
  options.max_move_fraction = 3.0;
  const SurfaceFlowStatistics s = improve_surface(mesh, options);
  EXPECT_GT(min_outward_cosine(mesh, Eigen::Vector3d::Zero()), 0.9);
  EXPECT_GT(s.aspect_after.min, 0.9);
  EXPECT_TRUE(surface_topology(mesh).closed_oriented_manifold());
  EXPECT_TRUE(self_intersections(mesh).empty());
}

TEST(SurfaceFlow, SafeguardsRefuseFoldsAndSelfIntersections) {
  const double r = 5.0;
  const TriangleMesh sphere = icosphere(3, r);
  // One vertex pushed out through the far side would turn its fan inside out and cross the sphere;
  // halved once it leaves a deep pit, which is allowed.
  {
    TriangleMesh mesh = sphere;
    std::vector<Eigen::Vector3d> move(mesh.vertices.size(), Eigen::Vector3d::Zero());
    move[0] = -2.2 * mesh.vertices[0];
    const SafeguardedMoveReport report = move_vertices_safeguarded(mesh, move);
    EXPECT_EQ(report.halved, 1u);
    EXPECT_GT(min_turn_cosine(mesh, sphere), 0.0);
    EXPECT_GT(mesh.vertices[0].dot(sphere.vertices[0]), -0.5 * r * r);  // well inside the sphere
    EXPECT_TRUE(self_intersections(mesh).empty());
  }
  // A cap moved rigidly down through the opposite side: its triangles keep their normals, so only
  // the rim would fold; what the halving leaves (a pit at most) must not cross the sphere.
  {
    TriangleMesh mesh = sphere;
    std::vector<Eigen::Vector3d> move(mesh.vertices.size(), Eigen::Vector3d::Zero());
    std::size_t cap = 0;
    for (std::size_t v = 0; v < mesh.vertices.size(); ++v)
      if (mesh.vertices[v].z() > 0.7 * r) move[v] = Eigen::Vector3d(0, 0, -1.75 * r), ++cap;
    const SafeguardedMoveReport report = move_vertices_safeguarded(mesh, move);
    std::printf("cap of %zu vertices: %zu halved, %zu frozen, %zu reverted\n", cap, report.halved, report.frozen,
                report.reverted);
    EXPECT_GT(report.halved + report.reverted, 0u);
    EXPECT_GT(min_turn_cosine(mesh, sphere), 0.0);
    EXPECT_TRUE(self_intersections(mesh).empty());
    EXPECT_TRUE(surface_topology(mesh).closed_oriented_manifold());
  }
  // A small move is left alone.
  {
    TriangleMesh mesh = sphere;
    std::vector<Eigen::Vector3d> move(mesh.vertices.size(), Eigen::Vector3d::Zero());
    move[3] = 0.05 * mesh.vertices[3];
    const SafeguardedMoveReport report = move_vertices_safeguarded(mesh, move);
    EXPECT_EQ(report.halved + report.reverted, 0u);
    EXPECT_EQ(mesh.vertices[3], 1.05 * sphere.vertices[3]);
  }
}

// A cap pushed rigidly down through the sphere's far side crosses it; the sphere itself is the
// embedded position. Untangling leaves no pair, keeps the surface closed, moves every vertex
// only along its line from the sphere to where it was pushed, and leaves the untouched ones be.
TEST(SurfaceFlow, UntanglingRemovesEveryIntersectionAlongTheLinesBackToTheEmbeddedSurface) {
  const double r = 5.0;
  const TriangleMesh sphere = icosphere(3, r);
  TriangleMesh mesh = sphere;
  for (auto& x : mesh.vertices)
    if (x.z() > 0.7 * r) x.z() -= 1.75 * r;
  const TriangleMesh tangled = mesh;
  const std::size_t pairs = self_intersections(tangled).size();
  ASSERT_GT(pairs, 0u);
  for (const int threads : {1, 2}) {
    mesh = tangled;
    const SurfaceUntanglingReport report = remove_self_intersections(mesh, sphere.vertices, 0.01, 2, threads);
    EXPECT_EQ(report.pairs_before, pairs);
    EXPECT_EQ(report.pairs_after, 0u);
    EXPECT_TRUE(self_intersections(mesh).empty());
    EXPECT_TRUE(surface_topology(mesh).closed_oriented_manifold());
    EXPECT_GT(report.returned_vertices, 0u);
    std::size_t off = 0;
    for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
      if (mesh.vertices[v] == tangled.vertices[v]) continue;
      ++off;
      const Eigen::Vector3d along = tangled.vertices[v] - sphere.vertices[v];
      const double t = (mesh.vertices[v] - sphere.vertices[v]).dot(along) / along.squaredNorm();
      EXPECT_GE(t, -1e-12);
      EXPECT_LE(t, 1.0 + 1e-12);
      EXPECT_LT((mesh.vertices[v] - (sphere.vertices[v] + t * along)).norm(), 1e-9);
    }
    EXPECT_EQ(off, report.left_off);
    EXPECT_GT(off, 0u);
  }
  // A surface that intersects nowhere is left as it is.
  mesh = sphere;
  const SurfaceUntanglingReport none = remove_self_intersections(mesh, sphere.vertices);
  EXPECT_EQ(none.pairs_before + none.returned_vertices + none.left_off, 0u);
  EXPECT_EQ(mesh.vertices, sphere.vertices);
}

TEST(SurfaceFlow, IsBitwiseIdenticalForOneAndTwoThreads) {
  // A random globule's Gaussian surface: several components and crevices, with projection, so
  // the threaded model evaluations are exercised.
  const Molecule globule = testing::random_globule(150);
  const GaussianDensity density = GaussianDensity::with_decay(globule, -0.4);
  const TriangleMesh contoured = dual_contour(density, grid_covering(density.bounding_box(), 0.7, 1.4));
  ASSERT_GT(contoured.vertices.size(), 2000u);
  TriangleMesh serial = contoured, threaded = contoured;
  SurfaceFlowOptions options;
  options.threads = 1;
  const SurfaceFlowStatistics a = improve_surface(serial, options, &density);
  options.threads = 2;
  const SurfaceFlowStatistics b = improve_surface(threaded, options, &density);
  ASSERT_EQ(serial.vertices.size(), threaded.vertices.size());
  for (std::size_t v = 0; v < serial.vertices.size(); ++v)
    for (int k = 0; k < 3; ++k) ASSERT_EQ(serial.vertices[v][k], threaded.vertices[v][k]) << "vertex " << v;
  EXPECT_EQ(a.max_level_set_distance, b.max_level_set_distance);
  EXPECT_EQ(a.halved_moves, b.halved_moves);
  EXPECT_GT(a.max_displacement, 0.0);  // the flow did move it
}

TEST(SurfaceFlow, ZeroStepsLeaveTheMeshAlone) {
  const Molecule atom = molecule_of({make_atom(0, 0, 0, 1.5)});
  const GaussianDensity density = GaussianDensity::with_decay(atom, -0.5);
  TriangleMesh mesh = dual_contour(density, grid_covering(density.bounding_box(), 0.3, 0.6));
  const TriangleMesh contoured = mesh;
  SurfaceFlowOptions options;
  options.steps = 0;
  const SurfaceFlowStatistics s = improve_surface(mesh, options, &density);
  EXPECT_EQ(mesh.vertices, contoured.vertices);
  EXPECT_EQ(s.steps, 0);
  EXPECT_FALSE(s.projected);
  EXPECT_EQ(s.aspect_after.histogram, s.aspect_before.histogram);
}

TEST(SurfaceFlow, MacheGaussianSurfaceImprovesOnItsLevelSet) {
  const std::string path = testing::structure_path("mache.pqr");
  MOLMESH_REQUIRE_FILE(path, "misc/mache.pqr");
  const Molecule mache = read_structure(path);
  const GaussianDensity density = GaussianDensity::with_decay(mache, -0.262346);
  const double h = 1.0;
  TriangleMesh mesh = dual_contour(density, grid_covering(density.bounding_box(), h, 2 * h));
  const TriangleMesh contoured = mesh;
  ASSERT_TRUE(surface_topology(contoured).closed_oriented_manifold());
  const auto pairs_before = self_intersections(contoured, std::size_t(1) << 30);

  const SurfaceFlowStatistics s = improve_surface(mesh, SurfaceFlowOptions{}, &density);
  print_histograms("mache.pqr, C = -0.262346, H = 1 A (paper Fig. 13, left)", s);
  std::printf("  volume %.1f -> %.1f A^3, area %.1f -> %.1f A^2, level-set distance %.3g -> %.3g A, "
              "self-intersecting pairs %zu -> %zu\n",
              s.volume_before, s.volume_after, s.area_before, s.area_after, s.max_level_set_distance_before,
              s.max_level_set_distance, s.self_intersections_before, s.self_intersections_after);

  EXPECT_GT(s.aspect_after.min, s.aspect_before.min);
  EXPECT_GT(s.aspect_after.mean, s.aspect_before.mean + 0.05);
  // Independent of the statistics: recomputed from the meshes.
  const auto ratios_before = triangle_aspect_ratios(contoured), ratios_after = triangle_aspect_ratios(mesh);
  EXPECT_GT(*std::min_element(ratios_after.begin(), ratios_after.end()),
            *std::min_element(ratios_before.begin(), ratios_before.end()));
  // The flow alone keeps the volume to rounding of the per-component offset; projection returns
  // the vertices to the level set, which moves it by what contouring had left off it.
  EXPECT_LT(std::abs(s.flow_volume_drift_relative), 1e-5);
  EXPECT_NEAR(enclosed_volume(mesh) / enclosed_volume(contoured), 1.0, 1e-3);
  const SurfaceTopology topology = surface_topology(mesh);
  EXPECT_TRUE(topology.closed_oriented_manifold());
  EXPECT_EQ(topology.component_genus, surface_topology(contoured).component_genus);
  // No new self-intersections (connectivity is kept, so pairs compare by index).
  const std::set<std::pair<std::size_t, std::size_t>> old_pairs(pairs_before.begin(), pairs_before.end());
  for (const auto& pair : self_intersections(mesh, std::size_t(1) << 30))
    EXPECT_TRUE(old_pairs.count(pair)) << "new intersecting pair " << pair.first << ", " << pair.second;
  // On the level set: distance |G - 1| / |grad G| from the density itself, every vertex.
  std::size_t off = 0;
  double largest = 0.0;
  for (const auto& v : mesh.vertices) {
    Eigen::Vector3d gradient;
    const double distance = std::abs(density.value_and_gradient(v, gradient) - 1.0) / gradient.norm();
    largest = std::max(largest, distance);
    off += distance > 1e-6;
  }
  std::printf("  %zu of %zu vertices farther than 1e-6 A from the level set, largest %.3g A\n", off,
              mesh.vertices.size(), largest);
  EXPECT_LT(largest, 0.1 * h);
  EXPECT_LT(double(off), 1e-3 * double(mesh.vertices.size()));
}

}  // namespace
}  // namespace molmesh
