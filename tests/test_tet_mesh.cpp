// The TetGen volume path against closed forms (a ball, the union of two balls, a shell with a
// cavity) and on real structures: mesh invariants (positive orientation, conformity, one id per
// tagged face, closed molecular surface, no unused vertices), region volumes, active-site
// marking, quality measures, and the .msh round trip.

#include <gtest/gtest.h>

#include <random>
#include <gmsh.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <sstream>
#include <unistd.h>

#include "mesher/core/error.hpp"
#include "mesher/core/gmsh_session.hpp"
#include "mesher/core/mesh_ids.hpp"
#include "mesher/molecule/read_structure.hpp"
#include "mesher/surface/dual_contouring.hpp"
#include "mesher/surface/self_intersection.hpp"
#include "mesher/surface/surface_flow.hpp"
#include "mesher/surface/vertex_atoms.hpp"
#include "mesher/tetmesh/active_sites.hpp"
#include "mesher/tetmesh/outer_sphere.hpp"
#include "mesher/tetmesh/tet_mesh.hpp"
#include "mesher/tetmesh/tet_mesh_io.hpp"
#include "mesher/tetmesh/tet_quality.hpp"
#include "mesher/tetmesh/tetgen_mesher.hpp"
#include "mesher/tetmesh/weld_vertices.hpp"
#include "mesher/volume/characteristic_function.hpp"
#include "mesher/volume/gaussian_density.hpp"
#include "mesh_expectations.hpp"
#include "synthetic_molecules.hpp"
#include "test_data.hpp"

namespace molmesh {
namespace {

using testing::make_atom;
using testing::molecule_of;

double ball_volume(double r) { return 4.0 / 3.0 * M_PI * r * r * r; }

// The values of the array of a raw appended VTU file whose DataArray element holds `attribute`,
// read by the VTK format's rules (not the writer's code): the element's offset counts from the
// byte after the '_' that opens the appended data, where a UInt64 byte count precedes the values.
template <typename T>
std::vector<T> appended_vtu_array(const std::string& text, const std::string& attribute, const std::string& type) {
  const std::size_t at = text.find(attribute);
  if (at == std::string::npos) throw std::runtime_error("no DataArray with " + attribute);
  const std::size_t begin = text.rfind("<DataArray", at), end = text.find("/>", at);
  const std::string element = text.substr(begin, end - begin);
  if (element.find("type=\"" + type + "\"") == std::string::npos) throw std::runtime_error(element + ": not " + type);
  const std::size_t offset_at = element.find("offset=\"") + 8;
  const std::size_t offset = std::stoull(element.substr(offset_at));
  const std::size_t data = text.find('_', text.find("<AppendedData encoding=\"raw\">")) + 1 + offset;
  std::uint64_t bytes = 0;
  std::memcpy(&bytes, text.data() + data, sizeof bytes);
  if (data + sizeof bytes + bytes > text.size() || bytes % sizeof(T) != 0) throw std::runtime_error(element + ": bad size");
  std::vector<T> values(bytes / sizeof(T));
  std::memcpy(values.data(), text.data() + data + sizeof bytes, bytes);
  return values;
}

// Volume of the union of balls of radii a, b with centres d apart (overlapping).
double two_ball_union_volume(double a, double b, double d) {
  const double x = (d * d + a * a - b * b) / (2 * d);
  const double cap_a = a - x, cap_b = b - (d - x);
  auto cap = [](double r, double h) { return M_PI * h * h * (3 * r - h) / 3; };
  return ball_volume(a) + ball_volume(b) - cap(a, cap_a) - cap(b, cap_b);
}

// The model's surface with near-duplicate vertices welded, as the mesh command prepares it.
TriangleMesh contour(const ImplicitModel& model, double spacing) {
  const TriangleMesh raw = dual_contour(model, grid_covering(model.bounding_box(), spacing, 2.0 * spacing));
  return weld_close_vertices(raw, 1e-7);
}

void expect_valid(const TetMesh& mesh) {
  const TetMeshCheck check = check_tet_mesh(mesh);
  EXPECT_EQ(check.inverted, 0u);
  EXPECT_EQ(check.degenerate, 0u);
  EXPECT_EQ(check.bad_indices, 0u);
  EXPECT_EQ(check.unused_vertices, 0u);
  EXPECT_EQ(check.overused_faces, 0u);
  EXPECT_EQ(check.untagged_boundary_faces, 0u);
  EXPECT_EQ(check.untagged_interfaces, 0u);
  EXPECT_EQ(check.multiply_tagged_faces, 0u);
  EXPECT_EQ(check.stray_tagged_faces, 0u);
  EXPECT_EQ(check.tagged_interior_faces, 0u);
  EXPECT_TRUE(check.molecular_surface_closed);
  EXPECT_TRUE(check.outer_boundary_closed);
  for (std::size_t t = 0; t < mesh.tets.size(); ++t) {
    const auto& c = mesh.tets[t];
    ASSERT_GT(tet_volume6(mesh.vertices[c[0]], mesh.vertices[c[1]], mesh.vertices[c[2]], mesh.vertices[c[3]]), 0.0);
  }
}

struct Meshed {
  TriangleMesh surface, sphere;
  TetMesh mesh;
  TetgenReport report;
};

// Mesh between `surface` and a sphere of `factor` times its circumradius about `center`.
// The sphere's edges are `edge_factor` times r.
Meshed mesh_between(TriangleMesh surface, const Eigen::Vector3d& center, double factor, TetgenOptions options = {},
                    std::vector<int> ids = {}, double edge_factor = 0.5) {
  Meshed m;
  m.surface = std::move(surface);
  const double r = circumradius(m.surface.vertices, center);
  m.sphere = geodesic_sphere(center, factor * r, edge_factor * r);
  if (ids.empty()) ids.assign(m.surface.triangles.size(), mesh_ids::molecular_surface);
  m.mesh = tetgen_volume_mesh(m.surface, ids, m.sphere, options, &m.report);
  return m;
}

// ---------------------------------------------------------------------------------------------
// Building blocks.

TEST(tet_mesh_outer_sphere, IsAClosedOutwardSphereWithTheRequestedEdges) {
  const Eigen::Vector3d center(1, -2, 3);
  for (double edge : {3.0, 1.0, 0.4}) {
    const TriangleMesh sphere = geodesic_sphere(center, 5.0, edge);
    const SurfaceTopology topology = surface_topology(sphere);
    EXPECT_TRUE(topology.closed_oriented_manifold());
    EXPECT_EQ(topology.components, 1u);
    EXPECT_EQ(topology.total_genus(), 0);
    EXPECT_EQ(long(sphere.vertices.size()) - long(sphere.triangles.size()) / 2, 2);  // V - E + F, E = 3F/2
    for (const auto& v : sphere.vertices) EXPECT_NEAR((v - center).norm(), 5.0, 1e-12);
    double longest = 0.0;
    for (const auto& t : sphere.triangles)
      for (int k = 0; k < 3; ++k) longest = std::max(longest, (sphere.vertices[t[k]] - sphere.vertices[t[(k + 1) % 3]]).norm());
    EXPECT_LE(longest, 1.1 * edge);
    EXPECT_GT(longest, 0.4 * edge);
    // Inscribed polyhedron: a little less than the ball, converging as edges shrink.
    const double volume = enclosed_volume(sphere);
    EXPECT_LT(volume, ball_volume(5.0));
    EXPECT_GT(volume, ball_volume(5.0) * (1.0 - 0.5 * edge * edge / 25.0));
    EXPECT_LT(inscribed_radius(sphere, center), 5.0);
    EXPECT_GT(inscribed_radius(sphere, center), 5.0 * (1.0 - 0.3 * edge * edge / 25.0));
  }
}

TEST(tet_mesh_winding_number, IsOneInsideZeroOutsideAndInCavities) {
  TriangleMesh shell = geodesic_sphere(Eigen::Vector3d::Zero(), 3.0, 0.8);
  TriangleMesh inner = geodesic_sphere(Eigen::Vector3d::Zero(), 1.0, 0.5);
  const int offset = int(shell.vertices.size());
  shell.vertices.insert(shell.vertices.end(), inner.vertices.begin(), inner.vertices.end());
  for (auto t : inner.triangles) shell.triangles.push_back({t[0] + offset, t[2] + offset, t[1] + offset});
  EXPECT_NEAR(winding_number(shell, Eigen::Vector3d(2, 0, 0)), 1.0, 1e-9);
  EXPECT_NEAR(winding_number(shell, Eigen::Vector3d(0.1, 0.2, 0)), 0.0, 1e-9);
  EXPECT_NEAR(winding_number(shell, Eigen::Vector3d(5, 1, 0)), 0.0, 1e-9);
}

TEST(tet_mesh_quality, RegularTetrahedronScoresOneAndInvertedOnesAreCounted) {
  const Eigen::Vector3d a(1, 1, 1), b(1, -1, -1), c(-1, 1, -1), d(-1, -1, 1);
  const bool positive = tet_volume6(a, b, c, d) > 0.0;
  const TetQuality q = positive ? tet_quality(a, b, c, d) : tet_quality(a, b, d, c);
  EXPECT_NEAR(q.joe_liu, 1.0, 1e-12);
  EXPECT_NEAR(q.radius_ratio, 1.0, 1e-12);
  EXPECT_NEAR(q.edge_ratio, 1.0, 1e-12);
  EXPECT_NEAR(q.min_dihedral_deg, std::acos(1.0 / 3.0) * 180 / M_PI, 1e-9);
  EXPECT_NEAR(q.max_dihedral_deg, 70.528779365509308, 1e-9);
  EXPECT_NEAR(q.volume, 8.0 / 3.0, 1e-12);

  // A right-corner tetrahedron: dihedral angles 90 (three) and acos(1/sqrt 3) = 54.7356 (three).
  const Eigen::Vector3d o(0, 0, 0), x(1, 0, 0), y(0, 1, 0), z(0, 0, 1);
  const TetQuality corner = tet_quality(o, x, y, z);
  EXPECT_NEAR(corner.max_dihedral_deg, 90.0, 1e-9);
  EXPECT_NEAR(corner.min_dihedral_deg, std::acos(1.0 / std::sqrt(3.0)) * 180 / M_PI, 1e-9);
  EXPECT_NEAR(corner.joe_liu, 12.0 * std::pow(0.5, 2.0 / 3.0) / 9.0, 1e-12);  // V = 1/6, sum l^2 = 3 + 6
  // r = 3V / area = 0.5 / (1.5 + sqrt(3) / 2), R = sqrt(3) / 2.
  EXPECT_NEAR(corner.radius_ratio, 3.0 * (0.5 / (1.5 + std::sqrt(3.0) / 2)) / (std::sqrt(3.0) / 2), 1e-12);
  EXPECT_NEAR(corner.edge_ratio, std::sqrt(2.0), 1e-12);

  const QualitySummary summary = summarize_quality({corner, tet_quality(o, x, z, y)});
  EXPECT_EQ(summary.inverted, 1u);
  EXPECT_EQ(summary.min_joe_liu, 0.0);
  EXPECT_EQ(summary.joe_liu_histogram[0], 1u);
  std::size_t angles = 0;
  for (std::size_t n : summary.dihedral_histogram) angles += n;
  EXPECT_EQ(angles, 12u);
  EXPECT_EQ(summary.dihedral_histogram[9], 6u);  // the 90-degree angles, bin [90, 100)
}

// The corner tetrahedron (smallest angle 54.7°), one flattened to a few degrees, and an
// inverted one: those below a bound are the ones tet_quality puts below it, flat and inverted
// included, and among a subset only the subset's.
TEST(tet_mesh_quality, TetrahedraBelowADihedralBoundAgreeWithTheirQualities) {
  TetMesh mesh;
  mesh.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {0.4, 0.4, 0.02}};
  mesh.tets = {{0, 1, 2, 3}, {0, 1, 2, 4}, {0, 2, 1, 3}, {0, 1, 2, 3}};
  mesh.tet_regions.assign(mesh.tets.size(), 1);
  for (const double bound : {1.0, 10.0, 60.0}) {
    std::vector<int> expected;
    for (std::size_t t = 0; t < mesh.tets.size(); ++t) {
      const auto& c = mesh.tets[t];
      const TetQuality q = tet_quality(mesh.vertices[std::size_t(c[0])], mesh.vertices[std::size_t(c[1])],
                                       mesh.vertices[std::size_t(c[2])], mesh.vertices[std::size_t(c[3])]);
      if (q.min_dihedral_deg < bound) expected.push_back(int(t));
    }
    EXPECT_EQ(tets_below_dihedral(mesh, bound, 2), expected) << bound;
    std::vector<int> expected_among;
    for (const int t : expected)
      if (t != 2) expected_among.push_back(t);
    EXPECT_EQ(tets_below_dihedral(mesh, bound, std::vector<int>{0, 1, 3}, 2), expected_among) << bound;
  }
  EXPECT_EQ(tets_below_dihedral(mesh, 10.0, 1), (std::vector<int>{1, 2}));
  EXPECT_EQ(tets_below_dihedral(mesh, 60.0, 1), (std::vector<int>{0, 1, 2, 3}));
}

TEST(tet_mesh_quality, CombinedSummariesEqualTheSummaryOfAllTetrahedra) {
  const Eigen::Vector3d o(0, 0, 0), x(1, 0, 0), y(0, 1, 0), z(0, 0, 1);
  const std::vector<TetQuality> first = {tet_quality(o, x, y, z), tet_quality(o, x, z, y)};
  const std::vector<TetQuality> second = {tet_quality(o, 2 * x, y, 0.1 * z), tet_quality(o, x, y, Eigen::Vector3d(0.3, 0.3, 2)),
                                          tet_quality(o, x, y, Eigen::Vector3d(1, 1, 0.05))};
  std::vector<TetQuality> all = first;
  all.insert(all.end(), second.begin(), second.end());
  const QualitySummary whole = summarize_quality(all);
  const QualitySummary combined = combine_quality_summaries(summarize_quality(first), summarize_quality(second));
  EXPECT_EQ(combined.tetrahedra, 5u);
  EXPECT_EQ(combined.inverted, whole.inverted);
  EXPECT_EQ(combined.min_dihedral_deg, whole.min_dihedral_deg);
  EXPECT_EQ(combined.max_dihedral_deg, whole.max_dihedral_deg);
  EXPECT_EQ(combined.min_joe_liu, whole.min_joe_liu);
  EXPECT_NEAR(combined.mean_joe_liu, whole.mean_joe_liu, 1e-15);
  EXPECT_NEAR(combined.mean_radius_ratio, whole.mean_radius_ratio, 1e-15);
  EXPECT_EQ(combined.max_edge_ratio, whole.max_edge_ratio);
  EXPECT_EQ(combined.min_volume, whole.min_volume);
  EXPECT_EQ(combined.max_volume, whole.max_volume);
  EXPECT_EQ(combined.joe_liu_histogram, whole.joe_liu_histogram);
  EXPECT_EQ(combined.radius_ratio_histogram, whole.radius_ratio_histogram);
  EXPECT_EQ(combined.dihedral_histogram, whole.dihedral_histogram);
  const QualitySummary none = combine_quality_summaries(QualitySummary(), summarize_quality(first));
  EXPECT_EQ(none.tetrahedra, 2u);
  EXPECT_EQ(none.min_dihedral_deg, summarize_quality(first).min_dihedral_deg);
}

// Every figure of two summaries, bitwise.
void expect_same_summary(const QualitySummary& a, const QualitySummary& b, std::size_t prefix) {
  EXPECT_EQ(a.tetrahedra, b.tetrahedra) << prefix;
  EXPECT_EQ(a.inverted, b.inverted) << prefix;
  EXPECT_EQ(a.degenerate, b.degenerate) << prefix;
  EXPECT_EQ(a.min_dihedral_deg, b.min_dihedral_deg) << prefix;
  EXPECT_EQ(a.max_dihedral_deg, b.max_dihedral_deg) << prefix;
  EXPECT_EQ(a.min_joe_liu, b.min_joe_liu) << prefix;
  EXPECT_EQ(a.mean_joe_liu, b.mean_joe_liu) << prefix;
  EXPECT_EQ(a.min_radius_ratio, b.min_radius_ratio) << prefix;
  EXPECT_EQ(a.mean_radius_ratio, b.mean_radius_ratio) << prefix;
  EXPECT_EQ(a.max_edge_ratio, b.max_edge_ratio) << prefix;
  EXPECT_EQ(a.min_volume, b.min_volume) << prefix;
  EXPECT_EQ(a.max_volume, b.max_volume) << prefix;
  EXPECT_EQ(a.joe_liu_histogram, b.joe_liu_histogram) << prefix;
  EXPECT_EQ(a.radius_ratio_histogram, b.radius_ratio_histogram) << prefix;
  EXPECT_EQ(a.dihedral_histogram, b.dihedral_histogram) << prefix;
}

// n^3 cubes of six positively oriented tetrahedra each, corners jittered by up to 0.15 so that
// the qualities vary; all of region 1.
TetMesh jittered_lattice_mesh(int n, unsigned seed) {
  TetMesh mesh;
  std::mt19937 random(seed);
  std::uniform_real_distribution<double> jitter(-0.15, 0.15);
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j)
      for (int k = 0; k <= n; ++k) mesh.vertices.emplace_back(i + jitter(random), j + jitter(random), k + jitter(random));
  auto index = [n](int i, int j, int k) { return (i * (n + 1) + j) * (n + 1) + k; };
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) {
        const int c[8] = {index(i, j, k),         index(i + 1, j, k),     index(i, j + 1, k),     index(i + 1, j + 1, k),
                          index(i, j, k + 1),     index(i + 1, j, k + 1), index(i, j + 1, k + 1), index(i + 1, j + 1, k + 1)};
        for (const auto& tet : {std::array<int, 4>{c[0], c[1], c[3], c[7]}, {c[0], c[1], c[5], c[7]}, {c[0], c[2], c[3], c[7]},
                                {c[0], c[2], c[6], c[7]}, {c[0], c[4], c[5], c[7]}, {c[0], c[4], c[6], c[7]}}) {
          const auto& p = mesh.vertices;
          const bool positive = tet_volume6(p[std::size_t(tet[0])], p[std::size_t(tet[1])], p[std::size_t(tet[2])],
                                            p[std::size_t(tet[3])]) > 0.0;
          mesh.tets.push_back(positive ? tet : std::array<int, 4>{tet[1], tet[0], tet[2], tet[3]});
          mesh.tet_regions.push_back(1);
        }
      }
  return mesh;
}

// A mesh of more tetrahedra than mesh_qualities holds at once (36^3 cubes of six, corners
// jittered so that the qualities vary): its summaries are summarize_quality's, bitwise, for the
// whole mesh and for prefixes ending inside, at and past a chunk, and its fields are the
// qualities at a viewer's precision; summarize_mesh_quality's is the whole mesh's too.
TEST(tet_mesh_quality, MeshQualitiesAreTheSummariesAndFieldsOfEveryTetrahedron) {
  TetMesh mesh = jittered_lattice_mesh(36, 3);
  ASSERT_GT(mesh.tets.size(), std::size_t(1) << 18);
  const std::vector<TetQuality> qualities = tet_qualities(mesh, 1);
  for (const std::size_t prefix : {std::size_t(0), std::size_t(1000), std::size_t(1) << 18, std::size_t(270001),
                                   mesh.tets.size(), mesh.tets.size() + 5}) {
    const MeshQualities kept = mesh_qualities(mesh, prefix, 2);
    expect_same_summary(kept.all, summarize_quality(qualities), prefix);
    expect_same_summary(kept.prefix, summarize_quality(qualities, prefix), prefix);
    ASSERT_EQ(kept.fields.size(), mesh.tets.size());
    std::size_t differing = 0;
    for (std::size_t t = 0; t < qualities.size(); ++t) {
      const TetQualityFields& f = kept.fields[t];
      differing += f.min_dihedral_deg != float(qualities[t].min_dihedral_deg) ||
                   f.max_dihedral_deg != float(qualities[t].max_dihedral_deg) ||
                   f.joe_liu != float(qualities[t].joe_liu) || f.radius_ratio != float(qualities[t].radius_ratio);
    }
    EXPECT_EQ(differing, 0u) << prefix;
  }
  expect_same_summary(summarize_mesh_quality(mesh, 2), summarize_quality(qualities), 0);
  // A tetrahedron turned inside out counts as inverted, in the prefix that holds it alone.
  EXPECT_EQ(mesh_qualities(mesh, 10, 1).all.inverted, 0u);
  std::swap(mesh.tets[5][0], mesh.tets[5][1]);
  EXPECT_EQ(mesh_qualities(mesh, 10, 1).prefix.inverted, 1u);
  EXPECT_EQ(mesh_qualities(mesh, 5, 1).prefix.inverted, 0u);
}

TEST(tet_mesh_check, FindsEachKindOfDefect) {
  TetMesh mesh;
  mesh.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {5, 5, 5}};
  mesh.tets = {{0, 1, 2, 3}};
  mesh.tet_regions = {1};
  mesh.boundary_faces = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  mesh.boundary_ids = {1, 1, 1, 1};
  TetMeshCheck check = check_tet_mesh(mesh);
  EXPECT_EQ(check.unused_vertices, 1u);
  EXPECT_EQ(check.inverted, 0u);
  EXPECT_TRUE(check.molecular_surface_closed);
  mesh.vertices.pop_back();
  EXPECT_TRUE(check_tet_mesh(mesh).ok());
  std::swap(mesh.tets[0][2], mesh.tets[0][3]);
  EXPECT_EQ(check_tet_mesh(mesh).inverted, 1u);
  EXPECT_EQ(orient_positively(mesh), 1u);
  mesh.boundary_faces.pop_back();
  mesh.boundary_ids.pop_back();
  check = check_tet_mesh(mesh);
  EXPECT_EQ(check.untagged_boundary_faces, 1u);
  EXPECT_FALSE(check.molecular_surface_closed);
}

// On a TetGen mesh of thousands of vertices the check finds a removed and a repeated
// tetrahedron.
TEST(tet_mesh_check, FindsDefectsOfALargeMesh) {
  const CharacteristicFunction f(molecule_of({make_atom(0.1, -0.2, 0.05, 2.0)}), 0.0);
  const TetMesh mesh = mesh_between(contour(f, 0.4), Eigen::Vector3d(0.1, -0.2, 0.05), 3.0).mesh;
  ASSERT_GT(mesh.vertices.size(), 1000u);
  EXPECT_TRUE(check_tet_mesh(mesh).ok());
  // A tetrahedron removed: its faces inside the mesh are left on one tetrahedron each, untagged.
  TetMesh removed = mesh;
  const std::size_t middle = removed.tets.size() / 2;
  removed.tets.erase(removed.tets.begin() + std::ptrdiff_t(middle));
  removed.tet_regions.erase(removed.tet_regions.begin() + std::ptrdiff_t(middle));
  const TetMeshCheck once = check_tet_mesh(removed);
  EXPECT_FALSE(once.ok());
  EXPECT_GE(once.untagged_boundary_faces, 1u);
  EXPECT_LE(once.untagged_boundary_faces, 4u);
  // The same tetrahedron twice: its faces inside the mesh are used three times.
  TetMesh repeated = mesh;
  repeated.tets.push_back(repeated.tets[middle]);
  repeated.tet_regions.push_back(repeated.tet_regions[middle]);
  const TetMeshCheck twice = check_tet_mesh(repeated);
  EXPECT_FALSE(twice.ok());
  EXPECT_GE(twice.overused_faces, 1u);
  // Threads match the faces in ranges of their smallest corners, each range from the
  // tetrahedra with a face there; the counts do not depend on the split.
  for (const int threads : {2, 3, 16}) {
    EXPECT_TRUE(check_tet_mesh(mesh, threads).ok());
    const TetMeshCheck removed_apart = check_tet_mesh(removed, threads), repeated_apart = check_tet_mesh(repeated, threads);
    EXPECT_EQ(removed_apart.untagged_boundary_faces, once.untagged_boundary_faces);
    EXPECT_EQ(removed_apart.overused_faces, once.overused_faces);
    EXPECT_EQ(repeated_apart.overused_faces, twice.overused_faces);
    EXPECT_EQ(repeated_apart.untagged_boundary_faces, twice.untagged_boundary_faces);
    EXPECT_FALSE(removed_apart.ok());
    EXPECT_FALSE(repeated_apart.ok());
  }
}

TEST(tet_mesh_active_sites, ParsesEveryFormAndRejectsMalformedSpecs) {
  EXPECT_EQ(parse_active_site("all").kind, ActiveSiteSpec::Kind::all);
  const ActiveSiteSpec sphere = parse_active_site("sphere:1,-2.5,3e1,4");
  EXPECT_EQ(sphere.kind, ActiveSiteSpec::Kind::sphere);
  EXPECT_EQ(sphere.center, Eigen::Vector3d(1, -2.5, 30));
  EXPECT_EQ(sphere.radius, 4.0);
  const ActiveSiteSpec residues = parse_active_site("residues:A:200,-3,5-7");
  EXPECT_FALSE(residues.any_chain);
  EXPECT_EQ(residues.chain, "A");
  EXPECT_EQ(residues.residues, (std::vector<int>{-3, 5, 6, 7, 200}));
  EXPECT_TRUE(parse_active_site("residues:14,15").any_chain);
  for (const char* bad : {"", "none", "sphere:1,2,3", "sphere:1,2,3,-1", "sphere:1,2,x,1", "residues:",
                          "residues:A:", "residues::5", "residues:7-5", "residues:1,,2", "box:1,2,3,4"}) {
    try {
      parse_active_site(bad);
      ADD_FAILURE() << "accepted '" << bad << "'";
    } catch (const InputError& error) {
      EXPECT_NE(std::string(error.what()).find("sphere:x,y,z,r"), std::string::npos) << error.what();
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Closed forms.

TEST(tet_mesh_tetgen, SingleAtomGivesBallAndShellVolumes) {
  const double r = 2.0;
  const CharacteristicFunction f(molecule_of({make_atom(0.1, -0.2, 0.05, r)}), 0.0);
  const Meshed m = mesh_between(contour(f, 0.4), Eigen::Vector3d(0.1, -0.2, 0.05), 3.0);
  expect_valid(m.mesh);
  const auto regions = region_summaries(m.mesh);
  ASSERT_EQ(regions.size(), 2u);
  const double molecule = regions.at(mesh_ids::molecule).volume, solvent = regions.at(mesh_ids::solvent).volume;
  // Exact identities (only rounding): the regions are the polyhedra the surfaces enclose.
  EXPECT_NEAR(molecule / enclosed_volume(m.surface), 1.0, 1e-9);
  EXPECT_NEAR((molecule + solvent) / enclosed_volume(m.sphere), 1.0, 1e-9);
  // Closed forms, within the surface discretisation error (a few per cent at h = 0.4 on r = 2)
  // and the inscribed sphere's (edge r/2 on radius 3r: under 1%).
  EXPECT_NEAR(molecule / ball_volume(r), 1.0, 0.03);
  const double R = circumradius(m.sphere.vertices, Eigen::Vector3d(0.1, -0.2, 0.05));
  EXPECT_NEAR(solvent / (ball_volume(R) - ball_volume(r)), 1.0, 0.02);
  // The molecular surface of the volume mesh is the input surface, unsplit.
  const auto boundaries = boundary_summaries(m.mesh);
  EXPECT_EQ(boundaries.at(mesh_ids::molecular_surface).faces, m.surface.triangles.size());
  EXPECT_EQ(boundaries.at(mesh_ids::outer_boundary).faces, m.sphere.triangles.size());
  EXPECT_NEAR(boundaries.at(mesh_ids::molecular_surface).area, surface_area(m.surface), 1e-9 * surface_area(m.surface));
  EXPECT_GT(m.report.steiner_points, 0u);
  // Quality bounds TetGen was asked for hold away from the unsplittable surfaces; overall the
  // mesh has no slivers flatter than a couple of degrees.
  const QualitySummary q = summarize_quality(tet_qualities(m.mesh));
  EXPECT_EQ(q.inverted, 0u);
  EXPECT_GT(q.min_dihedral_deg, 1.0);
  EXPECT_LT(q.max_dihedral_deg, 179.0);
  EXPECT_GT(q.mean_joe_liu, 0.5);
}

TEST(tet_mesh_tetgen, TwoAtomsGiveTheUnionOfTwoBalls) {
  const double a = 1.8, b = 1.5, d = 2.2;
  const CharacteristicFunction f(molecule_of({make_atom(0, 0, 0, a), make_atom(d, 0, 0, b)}), 0.0);
  const Eigen::Vector3d center(d / 2, 0, 0);
  const Meshed m = mesh_between(contour(f, 0.3), center, 3.0);
  expect_valid(m.mesh);
  const auto regions = region_summaries(m.mesh);
  const double molecule = regions.at(mesh_ids::molecule).volume, solvent = regions.at(mesh_ids::solvent).volume;
  EXPECT_NEAR(molecule / enclosed_volume(m.surface), 1.0, 1e-9);
  EXPECT_NEAR((molecule + solvent) / enclosed_volume(m.sphere), 1.0, 1e-9);
  EXPECT_NEAR(molecule / two_ball_union_volume(a, b, d), 1.0, 0.03);
}

// A ball of radius 3 with a cavity of radius 1 off centre (the cavity's sphere is `cavity`).
TriangleMesh ball_with_cavity(TriangleMesh& cavity) {
  TriangleMesh shell = geodesic_sphere(Eigen::Vector3d::Zero(), 3.0, 0.6);
  cavity = geodesic_sphere(Eigen::Vector3d(0.5, 0, 0), 1.0, 0.4);
  const int offset = int(shell.vertices.size());
  shell.vertices.insert(shell.vertices.end(), cavity.vertices.begin(), cavity.vertices.end());
  for (auto t : cavity.triangles) shell.triangles.push_back({t[0] + offset, t[2] + offset, t[1] + offset});
  return shell;
}

TEST(tet_mesh_tetgen, InternalCavityIsSolventAndNoInteriorLeavesAHole) {
  TriangleMesh cavity;
  const TriangleMesh shell = ball_with_cavity(cavity);
  ASSERT_EQ(surface_components(shell).size(), 2u);

  const Meshed full = mesh_between(shell, Eigen::Vector3d::Zero(), 2.5);
  expect_valid(full.mesh);
  auto regions = region_summaries(full.mesh);
  EXPECT_NEAR(regions.at(mesh_ids::molecule).volume / enclosed_volume(shell), 1.0, 1e-9);
  EXPECT_NEAR(regions.at(mesh_ids::molecule).volume / (enclosed_volume(geodesic_sphere(Eigen::Vector3d::Zero(), 3.0, 0.6)) -
                                                       enclosed_volume(cavity)), 1.0, 1e-9);
  // Solvent = sphere - shell, which includes the cavity's volume.
  EXPECT_NEAR(regions.at(mesh_ids::solvent).volume / (enclosed_volume(full.sphere) - enclosed_volume(shell)), 1.0, 1e-9);
  // A tetrahedron at the cavity's centre is solvent.
  bool cavity_solvent = false;
  for (std::size_t t = 0; t < full.mesh.tets.size(); ++t) {
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    for (int c : full.mesh.tets[t]) centroid += full.mesh.vertices[c] / 4.0;
    if ((centroid - Eigen::Vector3d(0.5, 0, 0)).norm() < 0.5) {
      EXPECT_EQ(full.mesh.tet_regions[t], mesh_ids::solvent);
      cavity_solvent = true;
    }
  }
  EXPECT_TRUE(cavity_solvent);

  TetgenOptions solvent_only;
  solvent_only.mesh_interior = false;
  const Meshed hollow = mesh_between(shell, Eigen::Vector3d::Zero(), 2.5, solvent_only);
  expect_valid(hollow.mesh);
  regions = region_summaries(hollow.mesh);
  EXPECT_EQ(regions.count(mesh_ids::molecule), 0u);
  EXPECT_NEAR(regions.at(mesh_ids::solvent).volume / (enclosed_volume(hollow.sphere) - enclosed_volume(shell)), 1.0, 1e-9);
  EXPECT_EQ(hollow.report.hole_seeds, 2u);
}

TEST(tet_mesh_tetgen, RegionsMeshedApartConformAlongTheSurfaceWhateverTheThreads) {
  // The molecule's block must carve the cavity out, the solvent's must fill it.
  TriangleMesh cavity;
  const TriangleMesh shell = ball_with_cavity(cavity);
  const TriangleMesh sphere = geodesic_sphere(Eigen::Vector3d::Zero(), 7.5, 1.5);
  const std::vector<int> ids(shell.triangles.size(), mesh_ids::molecular_surface);

  TetgenOptions one_thread, two_threads;
  one_thread.threads = 1;
  two_threads.threads = 2;
  TetgenReport report;
  const std::vector<TetMesh> blocks = tetgen_region_meshes(shell, ids, sphere, one_thread, &report);
  ASSERT_EQ(blocks.size(), 2u);
  EXPECT_EQ(report.blocks, 2u);
  const int block_region[2] = {mesh_ids::solvent, mesh_ids::molecule};
  for (int b = 0; b < 2; ++b) {
    expect_valid(blocks[std::size_t(b)]);
    for (const int region : blocks[std::size_t(b)].tet_regions) ASSERT_EQ(region, block_region[b]);
    for (std::size_t v = 0; v < shell.vertices.size(); ++v) ASSERT_EQ(blocks[std::size_t(b)].vertices[v], shell.vertices[v]);
  }
  EXPECT_NEAR(region_summaries(blocks[1]).at(mesh_ids::molecule).volume / enclosed_volume(shell), 1.0, 1e-9);
  EXPECT_NEAR(region_summaries(blocks[0]).at(mesh_ids::solvent).volume / (enclosed_volume(sphere) - enclosed_volume(shell)),
              1.0, 1e-9);

  const TetMesh merged = merge_conforming_meshes(blocks, shell.vertices.size());
  expect_valid(merged);
  EXPECT_EQ(merged.tets.size(), blocks[0].tets.size() + blocks[1].tets.size());
  EXPECT_EQ(merged.vertices.size(), blocks[0].vertices.size() + blocks[1].vertices.size() - shell.vertices.size());
  EXPECT_EQ(merged.boundary_faces.size(), shell.triangles.size() + sphere.triangles.size());

  const TetMesh in_parallel = tetgen_volume_mesh(shell, ids, sphere, two_threads);
  EXPECT_EQ(in_parallel.vertices, merged.vertices);
  EXPECT_EQ(in_parallel.tets, merged.tets);
  EXPECT_EQ(in_parallel.boundary_faces, merged.boundary_faces);
}

TEST(tet_mesh_merge, SharedVerticesAndTaggedFacesAppearOnce) {
  // Two tetrahedra on either side of the triangle 0 1 2, meshed apart.
  TetMesh below, above;
  below.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0.2, 0.2, -1}};
  below.tets = {{0, 2, 1, 3}};
  below.tet_regions = {mesh_ids::molecule};
  below.boundary_faces = {{0, 1, 2}};
  below.boundary_ids = {mesh_ids::molecular_surface};
  above.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0.2, 0.2, 1}};
  above.tets = {{0, 1, 2, 3}};
  above.tet_regions = {mesh_ids::solvent};
  above.boundary_faces = {{0, 1, 2}, {0, 1, 3}};
  above.boundary_ids = {mesh_ids::molecular_surface, mesh_ids::outer_boundary};

  const TetMesh merged = merge_conforming_meshes({below, above}, 3);
  ASSERT_EQ(merged.vertices.size(), 5u);
  EXPECT_EQ(merged.vertices[3], Eigen::Vector3d(0.2, 0.2, -1));
  EXPECT_EQ(merged.vertices[4], Eigen::Vector3d(0.2, 0.2, 1));
  EXPECT_EQ(merged.tets, (std::vector<std::array<int, 4>>{{0, 2, 1, 3}, {0, 1, 2, 4}}));
  EXPECT_EQ(merged.tet_regions, (std::vector<int>{mesh_ids::molecule, mesh_ids::solvent}));
  EXPECT_EQ(merged.boundary_faces, (std::vector<std::array<int, 3>>{{0, 1, 2}, {0, 1, 4}}));
  EXPECT_EQ(merged.boundary_ids, (std::vector<int>{mesh_ids::molecular_surface, mesh_ids::outer_boundary}));
  EXPECT_THROW(merge_conforming_meshes({below, above}, 5), std::invalid_argument);
}

TEST(tet_mesh_tetgen, SizingFieldCoarsensAwayFromTheSurface) {
  const CharacteristicFunction f(molecule_of({make_atom(0, 0, 0, 2.0)}), 0.0);
  const Meshed m = mesh_between(contour(f, 0.4), Eigen::Vector3d::Zero(), 6.0, {}, {}, 2.0);
  expect_valid(m.mesh);
  // Mean tetrahedron volume near the surface versus near the sphere.
  const double R = circumradius(m.sphere.vertices, Eigen::Vector3d::Zero());
  double near_sum = 0, far_sum = 0;
  std::size_t near_count = 0, far_count = 0;
  for (const auto& t : m.mesh.tets) {
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    for (int c : t) centroid += m.mesh.vertices[c] / 4.0;
    const double v = tet_volume6(m.mesh.vertices[t[0]], m.mesh.vertices[t[1]], m.mesh.vertices[t[2]], m.mesh.vertices[t[3]]) / 6;
    if (centroid.norm() < 3.0) near_sum += v, ++near_count;
    if (centroid.norm() > 0.8 * R) far_sum += v, ++far_count;
  }
  ASSERT_GT(near_count, 0u);
  ASSERT_GT(far_count, 0u);
  EXPECT_GT(far_sum / double(far_count), 20.0 * near_sum / double(near_count));
}

TEST(tet_mesh_tetgen, SelfIntersectingInputIsRejectedBeforeMeshing) {
  // Two overlapping closed spheres: each a closed manifold, together self-intersecting.
  TriangleMesh two = geodesic_sphere(Eigen::Vector3d::Zero(), 1.0, 0.3);
  const TriangleMesh other = geodesic_sphere(Eigen::Vector3d(1.0, 0, 0), 1.0, 0.3);
  const int offset = int(two.vertices.size());
  two.vertices.insert(two.vertices.end(), other.vertices.begin(), other.vertices.end());
  for (auto t : other.triangles) two.triangles.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
  ASSERT_TRUE(surface_topology(two).closed_oriented_manifold());
  const std::size_t pairs = self_intersections(two, 100000).size();
  ASSERT_GT(pairs, 0u);
  try {
    mesh_between(two, Eigen::Vector3d(0.5, 0, 0), 3.0);
    ADD_FAILURE() << "meshed a self-intersecting surface";
  } catch (const InputError& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find("intersects itself (" + std::to_string(pairs) + " pairs"), std::string::npos) << message;
    EXPECT_NE(message.find("--spacing"), std::string::npos) << message;
  }
  // Without the check TetGen itself finds the intersection; its failure (an int it throws) comes
  // back as an InputError too.
  TetgenOptions unchecked;
  unchecked.check_input = false;
  try {
    mesh_between(two, Eigen::Vector3d(0.5, 0, 0), 3.0, unchecked);
    ADD_FAILURE() << "TetGen meshed a self-intersecting surface";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("TetGen"), std::string::npos) << error.what();
  }
}

TEST(tet_mesh_tetgen, OuterSphereMustEncloseTheSurface) {
  const TriangleMesh surface = geodesic_sphere(Eigen::Vector3d::Zero(), 2.0, 0.5);
  // Vertices at radius 2.05 but coarse faces: the polyhedron cuts into the molecular surface.
  const TriangleMesh tight = geodesic_sphere(Eigen::Vector3d::Zero(), 2.05, 1.5);
  ASSERT_LT(inscribed_radius(tight, Eigen::Vector3d::Zero()), 2.0);
  EXPECT_THROW(check_meshable(surface, tight), InputError);
  EXPECT_NO_THROW(check_meshable(surface, geodesic_sphere(Eigen::Vector3d::Zero(), 2.5, 0.5)));
}

TEST(tet_mesh_tetgen, NearDuplicateVerticesAreWeldedBeforeMeshing) {
  // Split edge ab of a sphere at a point 1e-9 from a: closed and manifold, but TetGen would
  // merge the new vertex into a and renumber its input.
  TriangleMesh sphere = geodesic_sphere(Eigen::Vector3d::Zero(), 2.0, 0.8);
  const TriangleMesh original = sphere;
  const int a = sphere.triangles[0][0], b = sphere.triangles[0][1];
  const int d = int(sphere.vertices.size());
  sphere.vertices.push_back(sphere.vertices[a] + 1e-9 * (sphere.vertices[b] - sphere.vertices[a]).normalized());
  std::vector<std::array<int, 3>> split;
  for (const auto& t : sphere.triangles) {
    int k = 0;
    while (k < 3 && !((t[k] == a && t[(k + 1) % 3] == b) || (t[k] == b && t[(k + 1) % 3] == a))) ++k;
    if (k == 3) {
      split.push_back(t);
      continue;
    }
    const int p = t[k], q = t[(k + 1) % 3], r = t[(k + 2) % 3];
    split.push_back({p, d, r});
    split.push_back({d, q, r});
  }
  sphere.triangles = split;
  ASSERT_EQ(sphere.triangles.size(), original.triangles.size() + 2);
  ASSERT_TRUE(surface_topology(sphere).closed_oriented_manifold());
  EXPECT_THROW(mesh_between(sphere, Eigen::Vector3d::Zero(), 3.0), std::invalid_argument);

  WeldReport report;
  std::vector<std::size_t> kept;
  const TriangleMesh welded = weld_close_vertices(sphere, 1e-6, &report, &kept);
  EXPECT_EQ(report.merged_vertices, 1u);
  EXPECT_EQ(report.collapsed_triangles, 2u);
  EXPECT_EQ(welded.vertices.size(), original.vertices.size());
  EXPECT_EQ(welded.triangles.size(), original.triangles.size());
  EXPECT_EQ(kept.size(), welded.vertices.size());
  EXPECT_TRUE(surface_topology(welded).closed_oriented_manifold());
  EXPECT_NEAR(enclosed_volume(welded), enclosed_volume(original), 1e-12);
  expect_valid(mesh_between(welded, Eigen::Vector3d::Zero(), 3.0).mesh);
}

TEST(tet_mesh_tetgen, SphereActiveSiteTagsBoundaryTen) {
  const Molecule molecule = molecule_of({make_atom(0, 0, 0, 2.0)});
  const CharacteristicFunction f(molecule, 0.0);
  const TriangleMesh surface = contour(f, 0.4);
  const std::vector<ActiveSiteSpec> sites = {parse_active_site("sphere:0,0,2,1.2")};
  const std::vector<int> ids = mark_active_sites(surface, sites, molecule, owning_atoms(molecule, surface.vertices, 1));
  const Meshed m = mesh_between(surface, Eigen::Vector3d::Zero(), 3.0, {}, ids);
  expect_valid(m.mesh);
  const auto boundaries = boundary_summaries(m.mesh);
  ASSERT_EQ(boundaries.count(mesh_ids::first_active_site), 1u);
  const BoundarySummary site = boundaries.at(mesh_ids::first_active_site);
  EXPECT_GT(site.faces, 10u);
  // The cap of the radius-2 sphere inside a ball of radius 1.2 about its pole: area 2 pi R h with
  // h = 1.2^2 / (2 R) = 0.36; the all-vertices-inside rule loses a rim one edge wide.
  const double cap = 2 * M_PI * 2.0 * 0.36;
  EXPECT_LT(site.area, cap);
  EXPECT_GT(site.area, 0.5 * cap);
  EXPECT_EQ(site.faces + boundaries.at(mesh_ids::molecular_surface).faces, surface.triangles.size());
  for (std::size_t face = 0; face < m.mesh.boundary_faces.size(); ++face)
    if (m.mesh.boundary_ids[face] == mesh_ids::first_active_site)
      for (int c : m.mesh.boundary_faces[face]) EXPECT_LE((m.mesh.vertices[c] - Eigen::Vector3d(0, 0, 2)).norm(), 1.2);

  // Finer elements at the site than with the ordinary surface sizing: more tetrahedra near it.
  auto tets_near_site = [](const TetMesh& mesh) {
    std::size_t count = 0;
    for (const auto& t : mesh.tets) {
      Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
      for (int c : t) centroid += mesh.vertices[c] / 4.0;
      count += (centroid - Eigen::Vector3d(0, 0, 2)).norm() < 1.5;
    }
    return count;
  };
  TetgenOptions uniform;
  uniform.active_site_size_factor = uniform.surface_size_factor;
  const Meshed plain = mesh_between(surface, Eigen::Vector3d::Zero(), 3.0, uniform, ids);
  EXPECT_GT(double(tets_near_site(m.mesh)), 1.2 * double(tets_near_site(plain.mesh)));

  // A sphere far from the surface selects nothing: a clear error, not a silent empty site.
  EXPECT_THROW(mark_active_sites(surface, {parse_active_site("sphere:50,0,0,1")}, molecule, {}), InputError);
  // Residues: the only atom has residue number 0.
  EXPECT_THROW(mark_active_sites(surface, {parse_active_site("residues:5")}, molecule,
                                 owning_atoms(molecule, surface.vertices, 1)), InputError);
  const auto all = mark_active_sites(surface, {parse_active_site("residues:0")}, molecule,
                                     owning_atoms(molecule, surface.vertices, 1));
  EXPECT_EQ(std::count(all.begin(), all.end(), mesh_ids::first_active_site), std::ptrdiff_t(surface.triangles.size()));
}

TEST(tet_mesh_io, MshRoundTripKeepsRegionsIdsAndNames) {
  const Molecule molecule = molecule_of({make_atom(0, 0, 0, 2.0)});
  const CharacteristicFunction f(molecule, 0.0);
  const TriangleMesh surface = contour(f, 0.5);
  const std::vector<int> ids =
      mark_active_sites(surface, {parse_active_site("sphere:0,0,2,1.2")}, molecule, owning_atoms(molecule, surface.vertices, 1));
  const Meshed m = mesh_between(surface, Eigen::Vector3d::Zero(), 3.0, {}, ids);
  const std::string dir = testing::scratch_directory("tet_mesh_io");
  const std::string path = dir + "/mesh.msh";
  write_tet_msh(path, m.mesh);
  {
    std::ifstream in(path);
    std::string line;
    std::getline(in, line);
    ASSERT_EQ(line, "$MeshFormat");
    std::getline(in, line);
    EXPECT_EQ(line.substr(0, 7), "4.1 0 8");
  }
  {
    const GmshSession session;
    gmsh::open(path);
    std::string name;
    gmsh::model::getPhysicalName(3, mesh_ids::solvent, name);
    EXPECT_EQ(name, "solvent");
    gmsh::model::getPhysicalName(3, mesh_ids::molecule, name);
    EXPECT_EQ(name, "molecule");
    gmsh::model::getPhysicalName(2, mesh_ids::first_active_site, name);
    EXPECT_EQ(name, "active_site_0");
    gmsh::model::getPhysicalName(2, mesh_ids::outer_boundary, name);
    EXPECT_EQ(name, "outer_boundary");
  }
  const TetMesh back = read_tet_msh(path);
  EXPECT_EQ(back.vertices.size(), m.mesh.vertices.size());
  EXPECT_EQ(back.tets.size(), m.mesh.tets.size());
  expect_valid(back);
  testing::expect_same_regions_and_boundaries(m.mesh, back);

  write_tet_vtu(dir + "/mesh.vtu", m.mesh);
  {
    // Read back as VTK reads the raw appended encoding: the points are the same doubles, the
    // cells the tetrahedra then the tagged triangles, and each cell field has a value per cell.
    std::ifstream vtu(dir + "/mesh.vtu", std::ios::binary);
    const std::string text((std::istreambuf_iterator<char>(vtu)), std::istreambuf_iterator<char>());
    ASSERT_NE(text.find("header_type=\"UInt64\""), std::string::npos);
    const std::vector<double> points = appended_vtu_array<double>(text, "NumberOfComponents=\"3\"", "Float64");
    ASSERT_EQ(points.size(), 3 * m.mesh.vertices.size());
    for (std::size_t v = 0; v < m.mesh.vertices.size(); ++v)
      for (int k = 0; k < 3; ++k) ASSERT_EQ(points[3 * v + std::size_t(k)], m.mesh.vertices[v][k]);
    const std::vector<std::int32_t> connectivity = appended_vtu_array<std::int32_t>(text, "Name=\"connectivity\"", "Int32");
    ASSERT_EQ(connectivity.size(), 4 * m.mesh.tets.size() + 3 * m.mesh.boundary_faces.size());
    for (std::size_t t = 0; t < m.mesh.tets.size(); ++t)
      for (int k = 0; k < 4; ++k) ASSERT_EQ(connectivity[4 * t + std::size_t(k)], m.mesh.tets[t][k]);
    const std::size_t first_face = 4 * m.mesh.tets.size();
    for (std::size_t f = 0; f < m.mesh.boundary_faces.size(); ++f)
      for (int k = 0; k < 3; ++k) ASSERT_EQ(connectivity[first_face + 3 * f + std::size_t(k)], m.mesh.boundary_faces[f][k]);
    const std::size_t cells = m.mesh.tets.size() + m.mesh.boundary_faces.size();
    const std::vector<std::int32_t> offsets = appended_vtu_array<std::int32_t>(text, "Name=\"offsets\"", "Int32");
    ASSERT_EQ(offsets.size(), cells);
    EXPECT_EQ(std::size_t(offsets.back()), connectivity.size());
    const std::vector<std::uint8_t> types = appended_vtu_array<std::uint8_t>(text, "Name=\"types\"", "UInt8");
    ASSERT_EQ(types.size(), cells);
    EXPECT_EQ(types.front(), 10);  // VTK_TETRA
    EXPECT_EQ(types.back(), 5);    // VTK_TRIANGLE
    const std::vector<std::int32_t> boundary = appended_vtu_array<std::int32_t>(text, "Name=\"boundary_id\"", "Int32");
    ASSERT_EQ(boundary.size(), cells);
    for (std::size_t f = 0; f < m.mesh.boundary_faces.size(); ++f)
      EXPECT_EQ(boundary[m.mesh.tets.size() + f], m.mesh.boundary_ids[f]);
    const std::vector<float> joe_liu = appended_vtu_array<float>(text, "Name=\"joe_liu\"", "Float32");
    ASSERT_EQ(joe_liu.size(), cells);
    const std::vector<TetQuality> qualities = tet_qualities(m.mesh);
    for (std::size_t t = 0; t < qualities.size(); ++t) EXPECT_NEAR(joe_liu[t], qualities[t].joe_liu, 1e-6);
  }
  write_tetgen_files(dir + "/mesh", m.mesh);
  for (const char* ext : {".vtu", ".node", ".ele", ".face"}) EXPECT_GT(std::filesystem::file_size(dir + "/mesh" + ext), 0u);
  for (const auto& entry : std::filesystem::directory_iterator(dir))
    EXPECT_EQ(entry.path().string().find(".tmp."), std::string::npos) << entry.path();
  EXPECT_THROW(read_tet_msh(dir + "/missing.msh"), InputError);
  EXPECT_THROW(read_tet_msh(dir + "/mesh.node"), InputError);
}

// The first line after $MeshFormat of the file at `path`.
std::string msh_version_line(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::string line;
  std::getline(in, line);
  std::getline(in, line);
  return line;
}

TEST(tet_mesh_io, BinaryMshHoldsEveryCoordinateToTheLastBit) {
  const Molecule molecule = molecule_of({make_atom(0, 0, 0, 2.0)});
  const CharacteristicFunction f(molecule, 0.0);
  const TriangleMesh surface = contour(f, 0.5);
  Meshed m = mesh_between(surface, Eigen::Vector3d::Zero(), 3.0, {}, std::vector<int>(surface.triangles.size(), mesh_ids::molecular_surface));
  // A coordinate whose low bytes are a carriage return and a line feed, which a text reader's
  // line-ending repair would turn into one byte; moved by under 1e-11 Å.
  double& x = m.mesh.vertices[0].x();
  std::uint64_t bits = 0;
  std::memcpy(&bits, &x, sizeof bits);
  bits = (bits & ~std::uint64_t(0xffff)) | 0x0a0d;
  std::memcpy(&x, &bits, sizeof bits);
  const std::string dir = testing::scratch_directory("tet_mesh_binary_msh");
  write_tet_msh(dir + "/binary.msh", m.mesh, MshEncoding::binary);
  write_tet_msh(dir + "/ascii.msh", m.mesh);
  EXPECT_EQ(msh_version_line(dir + "/binary.msh").substr(0, 7), "4.1 1 8");
  EXPECT_EQ(msh_version_line(dir + "/ascii.msh").substr(0, 7), "4.1 0 8");

  // Gmsh reads the binary file to the same doubles, as molmesh's reader does.
  {
    const GmshSession session;
    gmsh::open(dir + "/binary.msh");
    std::vector<std::size_t> tags;
    std::vector<double> coordinates, parametric;
    gmsh::model::mesh::getNodes(tags, coordinates, parametric);
    ASSERT_EQ(tags.size(), m.mesh.vertices.size());
    for (std::size_t n = 0; n < tags.size(); ++n)
      for (int k = 0; k < 3; ++k) ASSERT_EQ(coordinates[3 * n + std::size_t(k)], m.mesh.vertices[tags[n] - 1][k]);
  }
  const TetMesh binary = read_tet_msh(dir + "/binary.msh"), ascii = read_tet_msh(dir + "/ascii.msh");
  ASSERT_EQ(binary.vertices.size(), m.mesh.vertices.size());
  for (std::size_t v = 0; v < binary.vertices.size(); ++v) ASSERT_EQ(binary.vertices[v], m.mesh.vertices[v]) << v;
  // ASCII's 16 significant digits do not keep the doubles; the connectivity is the same.
  EXPECT_NE(ascii.vertices[0].x(), m.mesh.vertices[0].x());
  EXPECT_EQ(binary.tets, ascii.tets);
  EXPECT_EQ(binary.tet_regions, ascii.tet_regions);
  EXPECT_EQ(binary.boundary_faces, ascii.boundary_faces);
  EXPECT_EQ(binary.boundary_ids, ascii.boundary_ids);
  expect_valid(binary);
  testing::expect_same_regions_and_boundaries(m.mesh, binary);
}

std::string file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// The .msh written with the tetrahedra on disk is the file written from memory, byte for byte,
// for a mesh of several of the scratch file's runs and two regions, and the mesh comes back as it
// was, with no scratch file left; also when Gmsh cannot write the file.
TEST(tet_mesh_io, MshWrittenWithTheTetrahedraOnDiskIsTheSameFile) {
  TetMesh mesh = jittered_lattice_mesh(33, 5);
  ASSERT_GT(mesh.tets.size(), std::size_t(3) << 16);
  for (std::size_t t = 0; t < mesh.tets.size(); ++t)
    if (mesh.vertices[std::size_t(mesh.tets[t][0])].z() > 13.0) mesh.tet_regions[t] = mesh_ids::molecule;
  mesh.boundary_faces = {{0, 1, 27}, {1, 28, 27}};
  mesh.boundary_ids = {mesh_ids::outer_boundary, mesh_ids::first_active_site};
  const TetMesh before = mesh;
  const std::string dir = testing::scratch_directory("tet_mesh_spilled_msh");
  write_tet_msh(dir + "/memory.msh", mesh);
  write_tet_msh_spilling(dir + "/spilled.msh", mesh);
  EXPECT_EQ(file_bytes(dir + "/memory.msh"), file_bytes(dir + "/spilled.msh"));
  EXPECT_EQ(mesh.tets, before.tets);
  EXPECT_EQ(mesh.tet_regions, before.tet_regions);
  write_tet_msh(dir + "/memory.bin.msh", mesh, MshEncoding::binary);
  write_tet_msh_spilling(dir + "/spilled.bin.msh", mesh, MshEncoding::binary);
  EXPECT_EQ(file_bytes(dir + "/memory.bin.msh"), file_bytes(dir + "/spilled.bin.msh"));
  // Gmsh's temporary file cannot be created where a directory of its name stands.
  const std::string blocked = dir + "/blocked.msh";
  std::filesystem::create_directory(blocked + ".tmp." + std::to_string(::getpid()) + ".msh");
  EXPECT_THROW(write_tet_msh_spilling(blocked, mesh), InputError);
  EXPECT_EQ(mesh.tets, before.tets);
  EXPECT_EQ(mesh.tet_regions, before.tet_regions);
  std::vector<std::string> files;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) files.push_back(entry.path().filename().string());
  std::sort(files.begin(), files.end());
  // (The failed write removes its temporary name, here the empty directory.)
  EXPECT_EQ(files, (std::vector<std::string>{"memory.bin.msh", "memory.msh", "spilled.bin.msh", "spilled.msh"}));
}

TEST(tet_mesh_io, MalformedBinaryMshNamesTheByte) {
  const Molecule molecule = molecule_of({make_atom(0, 0, 0, 2.0)});
  const CharacteristicFunction f(molecule, 0.0);
  const TriangleMesh surface = contour(f, 0.5);
  const Meshed m = mesh_between(surface, Eigen::Vector3d::Zero(), 3.0, {}, std::vector<int>(surface.triangles.size(), mesh_ids::molecular_surface));
  const std::string dir = testing::scratch_directory("tet_mesh_bad_binary_msh");
  write_tet_msh(dir + "/mesh.msh", m.mesh, MshEncoding::binary);
  std::string bytes;
  {
    std::ifstream in(dir + "/mesh.msh", std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  auto error_of = [&](const std::string& name, const std::string& content) {
    const std::string path = dir + "/" + name;
    std::ofstream(path, std::ios::binary) << content;
    try {
      read_tet_msh(path);
    } catch (const InputError& error) {
      return std::string(error.what());
    }
    return std::string("no error");
  };
  // The $Nodes header's node count, the second size_t after the section's line, one too many.
  const std::size_t count_at = bytes.find("$Nodes\n") + 7 + sizeof(std::size_t);
  std::string wrong_count = bytes;
  std::size_t nodes = 0;
  std::memcpy(&nodes, wrong_count.data() + count_at, sizeof nodes);
  ++nodes;
  std::memcpy(wrong_count.data() + count_at, &nodes, sizeof nodes);
  const std::string count_error = error_of("wrong_count.msh", wrong_count);
  EXPECT_NE(count_error.find("wrong_count.msh: byte "), std::string::npos) << count_error;
  EXPECT_NE(count_error.find("announces " + std::to_string(nodes) + " nodes"), std::string::npos) << count_error;

  // Cut inside the node tags, and closed as if complete.
  const std::string cut = error_of("cut.msh", bytes.substr(0, count_at + 200) + "\n$EndNodes\n");
  EXPECT_NE(cut.find("cut.msh: byte "), std::string::npos) << cut;

  // Counts of another width, and another byte order.
  std::string narrow = bytes;
  narrow.replace(narrow.find("4.1 1 8"), 7, "4.1 1 4");
  EXPECT_NE(error_of("narrow.msh", narrow).find("8-byte ones"), std::string::npos);
  std::string swapped = bytes;
  const std::size_t one_at = swapped.find("4.1 1 8\n") + 8;
  std::reverse(swapped.begin() + std::ptrdiff_t(one_at), swapped.begin() + std::ptrdiff_t(one_at + 4));
  EXPECT_NE(error_of("swapped.msh", swapped).find("other byte order"), std::string::npos);
}

// ---------------------------------------------------------------------------------------------
// Real structures: the Gaussian surface at about 1 Å, meshed coarsely to keep the test quick.

void expect_real_structure_meshes(const std::string& name, double decay) {
  const std::string path = testing::structure_path(name);
  if (path.empty()) GTEST_SKIP() << "test data not found: " << name << " (install apbs, or provide ../shared/data/pdb)";
  const auto start = std::chrono::steady_clock::now();
  const Molecule molecule = read_structure(path);
  const GaussianDensity density = GaussianDensity::with_decay(molecule, decay);
  // As `molmesh mesh` builds it: contour at 1 Å, components enclosing less than (H/2)^3 left
  // out as below the grid's resolution (4jsv has one of 8 triangles enclosing 1e-4 Å^3), quality
  // flow (which also removes the raw surface's self-intersections), weld.
  TriangleMesh surface = dual_contour(density, grid_covering(density.bounding_box(), 1.0, 2.0));
  {
    const std::vector<SurfaceComponent> components = surface_components(surface);
    std::vector<bool> drop(components.size());
    for (std::size_t c = 0; c < components.size(); ++c) drop[c] = std::abs(components[c].volume) < 0.125;
    surface = without_components(surface, components, drop);
  }
  improve_surface(surface, SurfaceFlowOptions{}, &density);
  surface = weld_close_vertices(surface, 1e-6);
  ASSERT_TRUE(surface_topology(surface).closed_oriented_manifold());
  ASSERT_TRUE(self_intersections(surface, 1).empty());
  TetgenOptions coarse;
  coarse.surface_size_factor = 3.0;
  coarse.max_radius_edge_ratio = 2.0;
  coarse.min_dihedral_deg = 0.0;
  const Eigen::Vector3d center = molecule_center(molecule);
  const double r = circumradius(surface.vertices, center);
  const TriangleMesh sphere = geodesic_sphere(center, 2.0 * r, 0.4 * r);
  TetgenReport report;
  const TetMesh mesh =
      tetgen_volume_mesh(surface, std::vector<int>(surface.triangles.size(), mesh_ids::molecular_surface), sphere, coarse, &report);
  expect_valid(mesh);
  const auto regions = region_summaries(mesh);
  EXPECT_NEAR(regions.at(mesh_ids::molecule).volume / enclosed_volume(surface), 1.0, 1e-8);
  EXPECT_NEAR((regions.at(mesh_ids::molecule).volume + regions.at(mesh_ids::solvent).volume) / enclosed_volume(sphere), 1.0, 1e-8);
  const QualitySummary q = summarize_quality(tet_qualities(mesh));
  EXPECT_EQ(q.inverted, 0u);
  EXPECT_GT(q.min_dihedral_deg, 0.0);
  std::printf("%s: %zu surface triangles, %zu vertices, %zu tetrahedra (%zu solvent, %zu molecule), dihedral %.2f-%.2f deg, "
              "min Joe-Liu %.3f, %.1f s\n",
              name.c_str(), surface.triangles.size(), mesh.vertices.size(), mesh.tets.size(),
              regions.at(mesh_ids::solvent).tetrahedra, regions.at(mesh_ids::molecule).tetrahedra, q.min_dihedral_deg,
              q.max_dihedral_deg, q.min_joe_liu,
              std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
}

TEST(tet_mesh_real_structures, Lysozyme2lzt) { expect_real_structure_meshes("2lzt_apbs.pqr", -0.3); }

// Every structure of the shared set (the octree path's counterpart is in test_octree_mesher).
class TetgenStructure : public ::testing::TestWithParam<const char*> {};
TEST_P(TetgenStructure, GivesAValidMesh) { expect_real_structure_meshes(GetParam(), -0.262346); }
INSTANTIATE_TEST_SUITE_P(SharedSet, TetgenStructure, ::testing::ValuesIn(testing::real_structure_names()),
                         [](const auto& info) { return testing::test_name_of(info.param); });

}  // namespace
}  // namespace molmesh

// The stars against the plain definition, on a table of 300,000 tetrahedra (several runs of the
// counting sort) with scattered corners, for several thread counts.
TEST(tet_mesh_vertex_tets, RowsHoldEachVertexsTetrahedraInIncreasingOrderForAnyThreadCount) {
  molmesh::TetMesh mesh;
  mesh.vertices.assign(7001, Eigen::Vector3d::Zero());  // the last vertex is in no tetrahedron
  std::uint64_t state = 12345;
  auto next_corner = [&] {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return int((state >> 33) % 7000);
  };
  for (int t = 0; t < 300000; ++t) mesh.tets.push_back({next_corner(), next_corner(), next_corner(), next_corner()});
  std::vector<std::vector<int>> expected(mesh.vertices.size());
  for (std::size_t t = 0; t < mesh.tets.size(); ++t)
    for (int c : mesh.tets[t]) expected[std::size_t(c)].push_back(int(t));  // a corner twice: listed twice
  for (int threads : {1, 2, 3, 8}) {
    const molmesh::VertexTets around = molmesh::tets_around_vertices(mesh, threads);
    ASSERT_EQ(around.offsets.size(), mesh.vertices.size() + 1) << threads << " threads";
    for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
      const std::vector<int> row(around.tets.begin() + std::ptrdiff_t(around.offsets[v]),
                                 around.tets.begin() + std::ptrdiff_t(around.offsets[v + 1]));
      ASSERT_EQ(row, expected[v]) << "vertex " << v << ", " << threads << " threads";
    }
  }
}
