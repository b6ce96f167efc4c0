// Volume quality improvement (paper section 5: eq. 23 relocation, edge contraction) and radial
// extension from S0 to S1 (section 4.2.1: eq. 17 steps, prisms split into three tetrahedra by
// the vertex-index rule), on TetGen meshes of small molecules and of mache.pqr.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <numeric>
#include <random>
#include <set>

#include "mesher/core/error.hpp"
#include "mesher/core/mesh_ids.hpp"
#include "mesher/molecule/read_structure.hpp"
#include "mesher/surface/dual_contouring.hpp"
#include "mesher/surface/self_intersection.hpp"
#include "mesher/surface/surface_flow.hpp"
#include "mesher/tetmesh/outer_sphere.hpp"
#include "mesher/tetmesh/radial_extension.hpp"
#include "mesher/tetmesh/tet_improvement.hpp"
#include "mesher/tetmesh/tet_mesh.hpp"
#include "mesher/tetmesh/tet_quality.hpp"
#include "mesher/tetmesh/tetgen_mesher.hpp"
#include "mesher/tetmesh/weld_vertices.hpp"
#include "mesher/volume/characteristic_function.hpp"
#include "mesher/volume/gaussian_density.hpp"
#include "synthetic_molecules.hpp"
#include "test_data.hpp"

namespace molmesh {
namespace {

using testing::make_atom;
using testing::molecule_of;

void expect_valid(const TetMesh& mesh) {
  const TetMeshCheck check = check_tet_mesh(mesh);
  EXPECT_TRUE(check.ok()) << "inverted " << check.inverted << ", degenerate " << check.degenerate << ", unused "
                          << check.unused_vertices << ", overused faces " << check.overused_faces
                          << ", untagged boundary faces " << check.untagged_boundary_faces << ", untagged interfaces "
                          << check.untagged_interfaces << ", stray tagged " << check.stray_tagged_faces
                          << ", tagged interior " << check.tagged_interior_faces;
  for (const auto& c : mesh.tets)
    ASSERT_GT(tet_volume6(mesh.vertices[c[0]], mesh.vertices[c[1]], mesh.vertices[c[2]], mesh.vertices[c[3]]), 0.0);
}

struct Meshed {
  TriangleMesh surface, sphere;
  Eigen::Vector3d center;
  TetMesh mesh;
};

// The TetGen mesh between the characteristic-function surface of `molecule` at `spacing` and a
// sphere of 3 times its circumradius about `center`, as test_tet_mesh builds it.
Meshed tetgen_mesh(const Molecule& molecule, const Eigen::Vector3d& center, double spacing) {
  const CharacteristicFunction f(molecule, 0.0);
  Meshed m;
  m.center = center;
  m.surface = weld_close_vertices(dual_contour(f, grid_covering(f.bounding_box(), spacing, 2.0 * spacing)), 1e-7);
  const double r = circumradius(m.surface.vertices, center);
  m.sphere = geodesic_sphere(center, 3.0 * r, 0.5 * r);
  m.mesh = tetgen_volume_mesh(m.surface, std::vector<int>(m.surface.triangles.size(), mesh_ids::molecular_surface),
                              m.sphere, TetgenOptions{});
  return m;
}

Meshed one_atom() { return tetgen_mesh(molecule_of({make_atom(0.1, -0.2, 0.05, 2.0)}), {0.1, -0.2, 0.05}, 0.4); }
Meshed two_atoms() {
  return tetgen_mesh(molecule_of({make_atom(0, 0, 0, 1.8), make_atom(2.2, 0, 0, 1.5)}), {1.1, 0, 0}, 0.3);
}

// The tagged faces as coordinate triples with their ids: what must not change.
std::vector<std::pair<int, std::array<Eigen::Vector3d, 3>>> tagged_geometry(const TetMesh& mesh) {
  std::vector<std::pair<int, std::array<Eigen::Vector3d, 3>>> faces;
  for (std::size_t f = 0; f < mesh.boundary_faces.size(); ++f) {
    const auto& t = mesh.boundary_faces[f];
    faces.push_back({mesh.boundary_ids[f], {mesh.vertices[t[0]], mesh.vertices[t[1]], mesh.vertices[t[2]]}});
  }
  return faces;
}

void expect_same_surfaces_and_volumes(const TetMesh& before, const TetMesh& after) {
  const auto faces_before = tagged_geometry(before), faces_after = tagged_geometry(after);
  ASSERT_EQ(faces_before.size(), faces_after.size());
  for (std::size_t f = 0; f < faces_before.size(); ++f) {
    EXPECT_EQ(faces_before[f].first, faces_after[f].first);
    for (int k = 0; k < 3; ++k) EXPECT_EQ(faces_before[f].second[k], faces_after[f].second[k]) << "face " << f;
  }
  // TetGen numbers the input (surface, then sphere) first, and interior vertices follow: the
  // boundary keeps its indices too.
  EXPECT_EQ(before.boundary_faces, after.boundary_faces);
  const auto regions_before = region_summaries(before), regions_after = region_summaries(after);
  ASSERT_EQ(regions_before.size(), regions_after.size());
  for (const auto& [id, region] : regions_before)
    EXPECT_NEAR(regions_after.at(id).volume / region.volume, 1.0, 1e-9) << "region " << id;
}

void expect_not_worse(const QualitySummary& before, const QualitySummary& after) {
  EXPECT_EQ(after.inverted, 0u);
  EXPECT_EQ(after.degenerate, 0u);
  EXPECT_GE(after.min_dihedral_deg, before.min_dihedral_deg - 1e-12);
  EXPECT_GE(after.min_joe_liu, before.min_joe_liu);
}

void print_quality(const char* label, const QualitySummary& q) {
  std::printf("%s: %zu tetrahedra, dihedral %.2f-%.2f deg, Joe-Liu min %.4f mean %.4f, radius ratio min %.4f mean %.4f\n",
              label, q.tetrahedra, q.min_dihedral_deg, q.max_dihedral_deg, q.min_joe_liu, q.mean_joe_liu,
              q.min_radius_ratio, q.mean_radius_ratio);
}

void print_histograms(const QualitySummary& before, const QualitySummary& after) {
  std::printf("  Joe-Liu bin      before      after\n");
  for (int b = 0; b < QualitySummary::quality_bins; ++b)
    std::printf("  [%.1f, %.1f)  %10zu %10zu\n", 0.1 * b, 0.1 * (b + 1), before.joe_liu_histogram[std::size_t(b)],
                after.joe_liu_histogram[std::size_t(b)]);
  std::printf("  dihedral bin     before      after\n");
  for (std::size_t b = 0; b < before.dihedral_histogram.size(); ++b)
    std::printf("  [%3zu, %3zu)  %10zu %10zu\n", 10 * b, 10 * (b + 1), before.dihedral_histogram[b],
                after.dihedral_histogram[b]);
}

// Moves free vertices at random (each move kept only if its star stays positive), so the
// improvement has something to undo.
void perturb_free_vertices(TetMesh& mesh, double amplitude, unsigned seed) {
  const std::vector<bool> fixed = fixed_vertices(mesh);
  std::vector<std::vector<int>> stars(mesh.vertices.size());
  for (std::size_t t = 0; t < mesh.tets.size(); ++t)
    for (int c : mesh.tets[t]) stars[std::size_t(c)].push_back(int(t));
  std::mt19937 random(seed);
  std::uniform_real_distribution<double> offset(-amplitude, amplitude);
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
    if (fixed[v]) continue;
    const Eigen::Vector3d old = mesh.vertices[v];
    mesh.vertices[v] += Eigen::Vector3d(offset(random), offset(random), offset(random));
    for (int t : stars[v]) {
      const auto& c = mesh.tets[std::size_t(t)];
      if (tet_volume6(mesh.vertices[c[0]], mesh.vertices[c[1]], mesh.vertices[c[2]], mesh.vertices[c[3]]) <= 0.0) {
        mesh.vertices[v] = old;
        break;
      }
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Building blocks.

TEST(TetImprovement, MassCenterIsEquationTwentyThree) {
  // Vertex 0 inside an irregular octahedron of six points: eight tetrahedra around it.
  TetMesh mesh;
  mesh.vertices = {{0.2, -0.1, 0.15}, {1.1, 0, 0}, {-0.9, 0.1, 0}, {0, 1.3, 0}, {0.1, -1, 0}, {0, 0, 0.8}, {0, 0.1, -1.2}};
  const int x[2] = {1, 2}, y[2] = {3, 4}, z[2] = {5, 6};
  for (int i : x)
    for (int j : y)
      for (int k : z) mesh.tets.push_back({0, i, j, k});
  mesh.tet_regions.assign(mesh.tets.size(), mesh_ids::solvent);
  orient_positively(mesh);
  std::vector<int> star(mesh.tets.size());
  for (std::size_t t = 0; t < star.size(); ++t) star[t] = int(t);
  // Eq. 23 as printed: m = p_i / 4 + sum_j V_ij p_j / (4 V_i).
  double total = 0.0;
  std::map<int, double> edge_volume;
  for (const auto& c : mesh.tets) {
    const double volume = tet_volume6(mesh.vertices[c[0]], mesh.vertices[c[1]], mesh.vertices[c[2]], mesh.vertices[c[3]]) / 6.0;
    ASSERT_GT(volume, 0.0);
    total += volume;
    for (int v : c)
      if (v != 0) edge_volume[v] += volume;
  }
  Eigen::Vector3d expected = 0.25 * mesh.vertices[0];
  for (const auto& [j, volume] : edge_volume) expected += volume * mesh.vertices[std::size_t(j)] / (4.0 * total);
  const Eigen::Vector3d m = star_mass_center(mesh, 0, star);
  EXPECT_NEAR((m - expected).norm(), 0.0, 1e-14);
  // It is not the plain average of the neighbours (the geometric centre the paper sets aside).
  Eigen::Vector3d average = Eigen::Vector3d::Zero();
  for (int v = 1; v <= 6; ++v) average += mesh.vertices[std::size_t(v)] / 6.0;
  EXPECT_GT((m - average).norm(), 1e-3);
}

TEST(TetImprovement, FixedVerticesAreThoseOnBoundariesAndInterfaces) {
  const Meshed m = one_atom();
  const std::vector<bool> fixed = fixed_vertices(m.mesh);
  // TetGen's first vertices are the surface's and the sphere's, all fixed; the Steiner points
  // inside are free.
  const std::size_t boundary_vertices = m.surface.vertices.size() + m.sphere.vertices.size();
  for (std::size_t v = 0; v < boundary_vertices; ++v) EXPECT_TRUE(fixed[v]) << v;
  std::size_t free_count = 0;
  for (std::size_t v = boundary_vertices; v < fixed.size(); ++v) free_count += !fixed[v];
  EXPECT_EQ(free_count, fixed.size() - boundary_vertices);
  // An untagged interface still fixes its vertices.
  TetMesh untagged = m.mesh;
  untagged.boundary_faces.clear();
  untagged.boundary_ids.clear();
  EXPECT_EQ(fixed_vertices(untagged), fixed);
  // One vertex at a time, in any order, the same answers; on one and on two threads too.
  for (const TetMesh* mesh : std::initializer_list<const TetMesh*>{&m.mesh, &untagged}) {
    const VertexTets around = tets_around_vertices(*mesh);
    FixedVertexTest is_fixed(*mesh, around);
    for (std::size_t v = fixed.size(); v-- > 0;) EXPECT_EQ(is_fixed(v), bool(fixed[v])) << v;
    EXPECT_EQ(fixed_vertices(*mesh, 1), fixed_vertices(*mesh, 2));
  }
}

// The star of vertex 0 in a bipyramid over an n-gon: 2 n tetrahedra around it, all of region 1.
TetMesh bipyramid_star(int n) {
  TetMesh mesh;
  mesh.vertices = {{0, 0, 0}, {0, 0, 1}, {0, 0, -1}};
  for (int i = 0; i < n; ++i)
    mesh.vertices.emplace_back(std::cos(2 * M_PI * i / n), std::sin(2 * M_PI * i / n), 0.0);
  for (int i = 0; i < n; ++i) {
    const int a = 3 + i, b = 3 + (i + 1) % n;
    mesh.tets.push_back({0, a, b, 1});
    mesh.tets.push_back({0, b, a, 2});
  }
  mesh.tet_regions.assign(mesh.tets.size(), 1);
  return mesh;
}

// A vertex is free where its link is closed: every link edge in two link triangles. Small stars
// are counted in a table, large ones (here 400 tetrahedra) sorted; both give the same answers.
TEST(TetImprovement, AVertexIsFreeExactlyWhereItsLinkIsClosed) {
  for (const int n : {8, 200}) {
    const TetMesh closed = bipyramid_star(n);
    std::vector<bool> fixed = fixed_vertices(closed, 1);
    EXPECT_FALSE(fixed[0]) << n;
    for (std::size_t v = 1; v < fixed.size(); ++v) EXPECT_TRUE(fixed[v]) << v;  // on the hull
    TetMesh repeated = closed;  // a link triangle twice: its edges in three link triangles
    repeated.tets.push_back(repeated.tets[3]);
    repeated.tet_regions.push_back(1);
    EXPECT_TRUE(fixed_vertices(repeated, 1)[0]) << n;
    TetMesh holed = closed;  // a link triangle missing: its edges in one
    holed.tets.erase(holed.tets.begin() + 3);
    holed.tet_regions.pop_back();
    EXPECT_TRUE(fixed_vertices(holed, 1)[0]) << n;
    TetMesh two_regions = closed;
    two_regions.tet_regions[0] = 2;
    EXPECT_TRUE(fixed_vertices(two_regions, 1)[0]) << n;
    const VertexTets around = tets_around_vertices(repeated);
    FixedVertexTest is_fixed(repeated, around);
    EXPECT_TRUE(is_fixed(0)) << n;
  }
}

TEST(TetImprovement, RejectsInvertedInputAndBadOptions) {
  Meshed m = one_atom();
  TetImprovementOptions bad;
  bad.contract_fraction = 1.5;
  EXPECT_THROW(improve_tet_mesh(m.mesh, bad), InputError);
  std::swap(m.mesh.tets[0][0], m.mesh.tets[0][1]);
  EXPECT_THROW(improve_tet_mesh(m.mesh), InputError);
}

// ---------------------------------------------------------------------------------------------
// Improvement on TetGen meshes.

void expect_improves(const Meshed& m, const char* label) {
  TetMesh mesh = m.mesh;
  const TetImprovementReport report = improve_tet_mesh(mesh);
  expect_valid(mesh);
  expect_same_surfaces_and_volumes(m.mesh, mesh);
  expect_not_worse(report.before, report.after);
  EXPECT_GT(report.after.mean_joe_liu, report.before.mean_joe_liu);
  EXPECT_GT(report.after.mean_radius_ratio, report.before.mean_radius_ratio);
  EXPECT_GT(report.moves, 0u);
  EXPECT_GT(report.free_vertices, 0u);
  // Contractions remove tetrahedra; flips and splits replace some.
  EXPECT_EQ(mesh.tets.size() + report.removed_tetrahedra + report.replaced_tetrahedra,
            m.mesh.tets.size() + report.replacing_tetrahedra);
  // The report's summaries are the mesh's.
  const QualitySummary q = summarize_quality(tet_qualities(mesh));
  EXPECT_EQ(q.min_joe_liu, report.after.min_joe_liu);
  EXPECT_EQ(q.tetrahedra, mesh.tets.size());
  print_quality((std::string(label) + " before").c_str(), report.before);
  print_quality((std::string(label) + " after ").c_str(), report.after);
  std::printf("  %zu free vertices, %zu moves (%zu refused), %zu contractions (%zu onto fixed vertices) of %zu candidates\n",
              report.free_vertices, report.moves, report.refused_moves, report.contractions,
              report.contractions_onto_fixed, report.contraction_candidates);
}

TEST(TetImprovement, OneAtomMeshImprovesAndKeepsItsSurfaces) { expect_improves(one_atom(), "one atom"); }

TEST(TetImprovement, TwoAtomMeshImprovesAndKeepsItsSurfaces) { expect_improves(two_atoms(), "two atoms"); }

TEST(TetImprovement, PerturbedMeshRecoversItsWorstElements) {
  const Meshed m = one_atom();
  TetMesh perturbed = m.mesh;
  perturb_free_vertices(perturbed, 0.3, 11);
  expect_valid(perturbed);
  TetMesh mesh = perturbed;
  TetImprovementOptions options;
  options.smoothing_sweeps = 5;
  const TetImprovementReport report = improve_tet_mesh(mesh, options);
  expect_valid(mesh);
  expect_same_surfaces_and_volumes(perturbed, mesh);
  // The random moves made slivers the relocation can undo: the worst elements improve strictly.
  EXPECT_GT(report.after.min_joe_liu, report.before.min_joe_liu);
  EXPECT_GT(report.after.min_dihedral_deg, report.before.min_dihedral_deg);
  EXPECT_GT(report.after.mean_joe_liu, report.before.mean_joe_liu + 0.01);
}

// The improvement around a few vertices: the mesh stays valid with the same surfaces and
// volumes, every tetrahedron away from them is kept as it was (same corners at the same
// places), and the worst element near them improves as the whole-mesh improvement's does.
TEST(TetImprovement, ImprovementNearSeedsChangesOnlyTheirNeighbourhood) {
  const Meshed m = one_atom();
  TetMesh perturbed = m.mesh;
  perturb_free_vertices(perturbed, 0.3, 11);
  const std::vector<TetQuality> qualities = tet_qualities(perturbed);
  std::size_t worst = 0;
  for (std::size_t t = 1; t < qualities.size(); ++t)
    if (qualities[t].min_dihedral_deg < qualities[worst].min_dihedral_deg) worst = t;
  const std::vector<int> seeds(perturbed.tets[worst].begin(), perturbed.tets[worst].end());
  TetMesh mesh = perturbed;
  const TetImprovementReport report = improve_tet_mesh_near(mesh, seeds, 2);
  expect_valid(mesh);
  expect_same_surfaces_and_volumes(perturbed, mesh);
  EXPECT_GT(report.after.min_dihedral_deg, report.before.min_dihedral_deg);
  EXPECT_LT(report.before.tetrahedra, perturbed.tets.size() / 4);  // a neighbourhood, not the mesh
  // Tetrahedra beyond three rings of the seeds are untouched.
  using Corners = std::array<std::array<double, 3>, 4>;
  auto corners = [](const TetMesh& x, std::size_t t) {
    Corners c{};
    for (int k = 0; k < 4; ++k)
      for (int d = 0; d < 3; ++d) c[std::size_t(k)][std::size_t(d)] = x.vertices[std::size_t(x.tets[t][std::size_t(k)])][d];
    std::sort(c.begin(), c.end());
    return c;
  };
  std::set<int> near(seeds.begin(), seeds.end());
  for (int ring = 0; ring < 3; ++ring) {
    std::set<int> grown = near;
    for (const auto& t : perturbed.tets)
      if (std::any_of(t.begin(), t.end(), [&](int c) { return near.count(c) > 0; })) grown.insert(t.begin(), t.end());
    near = grown;
  }
  std::set<Corners> after;
  for (std::size_t t = 0; t < mesh.tets.size(); ++t) after.insert(corners(mesh, t));
  std::size_t far = 0;
  for (std::size_t t = 0; t < perturbed.tets.size(); ++t) {
    const auto& c = perturbed.tets[t];
    if (std::any_of(c.begin(), c.end(), [&](int v) { return near.count(v) > 0; })) continue;
    ++far;
    EXPECT_TRUE(after.count(corners(perturbed, t))) << "tetrahedron " << t << " changed";
  }
  EXPECT_GT(far, perturbed.tets.size() / 2);
}

// Pulls a free vertex almost onto a neighbour (free, or fixed but inside the mesh, as the
// molecular surface is when both regions are meshed): the tetrahedra around that edge become
// needles, which only a contraction removes. Returns false if no such pair was found.
bool squeeze_an_edge(TetMesh& mesh, bool onto_fixed) {
  const std::vector<bool> fixed = fixed_vertices(mesh);
  std::vector<bool> on_outer(mesh.vertices.size(), false);
  for (std::size_t f = 0; f < mesh.boundary_faces.size(); ++f)
    if (mesh.boundary_ids[f] == mesh_ids::outer_boundary)
      for (int v : mesh.boundary_faces[f]) on_outer[std::size_t(v)] = true;
  for (const auto& c : mesh.tets)
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j) {
        const int v = c[i], w = c[j];
        if (i == j || fixed[v] || fixed[w] != onto_fixed || on_outer[w]) continue;
        const Eigen::Vector3d old = mesh.vertices[v];
        mesh.vertices[v] = mesh.vertices[w] + 0.03 * (old - mesh.vertices[w]);
        const TetMeshCheck check = check_tet_mesh(mesh);
        if (check.inverted == 0 && check.degenerate == 0) return true;
        mesh.vertices[v] = old;
      }
  return false;
}

TEST(TetImprovement, ContractionRemovesAShortInteriorEdge) {
  const Meshed m = one_atom();
  TetMesh mesh = m.mesh;
  ASSERT_TRUE(squeeze_an_edge(mesh, false));
  const TetMesh squeezed_mesh = mesh;
  TetImprovementOptions options;
  options.smoothing_sweeps = 0;
  options.final_sweeps = 0;
  options.contract_fraction = 0.001;
  options.flip_below_dihedral_deg = 0.0;  // contraction alone: the tetrahedron count tells
  options.flip_below_joe_liu = 0.0;
  const TetImprovementReport report = improve_tet_mesh(mesh, options);
  EXPECT_GE(report.contractions, 1u);
  EXPECT_EQ(report.moves, 0u);
  EXPECT_GE(report.removed_vertices, report.contractions);
  EXPECT_GT(report.removed_tetrahedra, 0u);
  EXPECT_EQ(mesh.tets.size(), squeezed_mesh.tets.size() - report.removed_tetrahedra);
  EXPECT_GT(report.after.min_joe_liu, 2.0 * report.before.min_joe_liu);
  expect_not_worse(report.before, report.after);
  expect_valid(mesh);
  expect_same_surfaces_and_volumes(squeezed_mesh, mesh);
}

TEST(TetImprovement, ContractionOntoTheMolecularSurfaceKeepsIt) {
  const Meshed m = one_atom();
  TetMesh squeezed = m.mesh;
  ASSERT_TRUE(squeeze_an_edge(squeezed, true));
  TetImprovementOptions options;
  options.smoothing_sweeps = 0;
  options.final_sweeps = 0;
  options.contract_fraction = 0.001;
  TetMesh mesh = squeezed;
  const TetImprovementReport report = improve_tet_mesh(mesh, options);
  EXPECT_GE(report.contractions, 1u);
  EXPECT_GT(report.after.min_joe_liu, 2.0 * report.before.min_joe_liu);
  expect_not_worse(report.before, report.after);
  expect_valid(mesh);
  expect_same_surfaces_and_volumes(squeezed, mesh);
  // Without them, only edges between free vertices are contracted.
  options.contract_to_fixed = false;
  TetMesh other = squeezed;
  const TetImprovementReport without = improve_tet_mesh(other, options);
  EXPECT_EQ(without.contractions_onto_fixed, 0u);
  expect_not_worse(without.before, without.after);
  expect_valid(other);
  expect_same_surfaces_and_volumes(squeezed, other);
  // The default improvement mends it too (relocation comes first and may do it alone), and the
  // surfaces stay exactly as they were.
  TetMesh improved = squeezed;
  const TetImprovementReport full = improve_tet_mesh(improved);
  EXPECT_GT(full.after.min_joe_liu, 2.0 * full.before.min_joe_liu);
  expect_valid(improved);
  expect_same_surfaces_and_volumes(squeezed, improved);
}

TEST(TetImprovement, ResultDoesNotDependOnThreads) {
  const Meshed m = two_atoms();
  TetMesh a = m.mesh, b = m.mesh;
  TetImprovementOptions options;
  options.threads = 1;
  improve_tet_mesh(a, options);
  options.threads = 2;
  improve_tet_mesh(b, options);
  EXPECT_EQ(a.vertices, b.vertices);
  EXPECT_EQ(a.tets, b.tets);
  EXPECT_EQ(a.tet_regions, b.tet_regions);
}

TEST(TetImprovement, RegionsImprovedApartMergeIntoOneValidMeshWhateverTheThreads) {
  const Meshed m = two_atoms();
  const std::vector<int> ids(m.surface.triangles.size(), mesh_ids::molecular_surface);
  const std::vector<TetMesh> blocks = tetgen_region_meshes(m.surface, ids, m.sphere, TetgenOptions{});
  ASSERT_EQ(blocks.size(), 2u);
  std::vector<TetMesh> one = blocks, two = blocks;
  TetImprovementOptions options;
  options.threads = 1;
  const TetImprovementReport report = improve_tet_meshes(one, options);
  options.threads = 2;
  improve_tet_meshes(two, options);
  for (std::size_t b = 0; b < blocks.size(); ++b) {
    EXPECT_EQ(one[b].vertices, two[b].vertices);
    EXPECT_EQ(one[b].tets, two[b].tets);
    // Each region alone gets what improve_tet_mesh gives it.
    TetMesh alone = blocks[b];
    improve_tet_mesh(alone, options);
    EXPECT_EQ(alone.tets, one[b].tets);
  }
  EXPECT_EQ(report.before.tetrahedra, blocks[0].tets.size() + blocks[1].tets.size());
  EXPECT_EQ(report.after.tetrahedra, one[0].tets.size() + one[1].tets.size());
  expect_not_worse(report.before, report.after);
  const TetMesh merged = merge_conforming_meshes(one, m.surface.vertices.size());
  expect_valid(merged);
  expect_same_surfaces_and_volumes(m.mesh, merged);
}

// Subvolume decomposition: three slabs improved, then their cuts. The mesh is valid with the same
// surfaces and volumes, no worse than it was, and the same for one, two and three threads (the
// slabs go in waves of one, of two then one, and all at once, and so do the cuts' pieces); one
// block is the whole-mesh improvement.
TEST(TetImprovement, BlocksImprovedApartAndMendedAtTheirCutsGiveOneValidMesh) {
  const Meshed m = one_atom();
  TetMesh perturbed = m.mesh;
  perturb_free_vertices(perturbed, 0.3, 11);
  TetMesh one = perturbed, two = perturbed, three = perturbed;
  TetImprovementOptions options;
  options.threads = 1;
  const TetImprovementReport report = improve_tet_mesh_in_blocks(one, 3, 3, options);
  // Contractions renumber the vertices between the waves, and splits append some.
  EXPECT_GT(report.removed_vertices, 0u);
  EXPECT_GT(report.edge_splits, 0u);
  options.threads = 3;
  improve_tet_mesh_in_blocks(three, 3, 3, options);
  options.threads = 2;
  improve_tet_mesh_in_blocks(two, 3, 3, options);
  EXPECT_EQ(one.vertices, two.vertices);
  EXPECT_EQ(one.tets, two.tets);
  EXPECT_EQ(one.vertices, three.vertices);
  EXPECT_EQ(one.tets, three.tets);
  // Two threads a block at a time.
  TetMesh paced = perturbed;
  improve_tet_mesh_in_blocks(paced, 3, 3, options, 1);
  EXPECT_EQ(one.tets, paced.tets);
  expect_valid(one);
  expect_same_surfaces_and_volumes(perturbed, one);
  const QualitySummary after = summarize_quality(tet_qualities(one));
  expect_not_worse(report.before, after);
  EXPECT_GT(after.min_dihedral_deg, report.before.min_dihedral_deg);
  EXPECT_EQ(report.before.tetrahedra, perturbed.tets.size());

  TetMesh single = perturbed, whole = perturbed;
  improve_tet_mesh_in_blocks(single, 1, 3, options);
  improve_tet_mesh(whole, options);
  EXPECT_EQ(single.tets, whole.tets);
  EXPECT_EQ(single.vertices, whole.vertices);
}

// Two tetrahedra on triangle pqr: a flat cap pqrs (s 0.05 above the centroid) and a fat one
// below. No vertex may move (every one is on the hull), so only the 2-3 flip across pqr can mend
// the cap; it must, keeping the volume and the hull.
TEST(TetImprovement, TwoThreeFlipMendsAFlatCap) {
  TetMesh mesh;
  mesh.vertices = {{0, 0, 0}, {1, 0, 0}, {0.5, 0.9, 0}, {0.5, 0.3, 0.05}, {0.5, 0.3, -0.9}};
  mesh.tets = {{0, 1, 2, 3}, {0, 2, 1, 4}};
  mesh.tet_regions = {mesh_ids::solvent, mesh_ids::solvent};
  for (const auto& t : mesh.tets)
    for (int k = 0; k < 4; ++k) {
      std::array<int, 3> face{t[(k + 1) % 4], t[(k + 2) % 4], t[(k + 3) % 4]};
      if (std::find(face.begin(), face.end(), 4) != face.end() || std::find(face.begin(), face.end(), 3) != face.end()) {
        const auto& p = mesh.vertices;
        const Eigen::Vector3d normal = (p[face[1]] - p[face[0]]).cross(p[face[2]] - p[face[0]]);
        if (normal.dot(p[face[0]] - p[t[k]]) < 0.0) std::swap(face[1], face[2]);  // outward
        mesh.boundary_faces.push_back(face);
        mesh.boundary_ids.push_back(mesh_ids::outer_boundary);
      }
    }
  ASSERT_EQ(mesh.boundary_faces.size(), 6u);
  const TetMesh original = mesh;
  TetImprovementOptions options;
  options.contract_fraction = 0.0;
  const TetImprovementReport report = improve_tet_mesh(mesh, options);
  EXPECT_EQ(report.flips_23, 1u);
  EXPECT_EQ(report.moves, 0u);
  EXPECT_EQ(mesh.tets.size(), 3u);
  EXPECT_GT(report.after.min_dihedral_deg, 3.0 * report.before.min_dihedral_deg);
  EXPECT_GT(report.after.min_joe_liu, report.before.min_joe_liu);
  expect_valid(mesh);
  expect_same_surfaces_and_volumes(original, mesh);
  // Flips off: nothing changes.
  TetMesh unflipped = original;
  options.flip_below_dihedral_deg = 0.0;
  options.flip_below_joe_liu = 0.0;
  EXPECT_EQ(improve_tet_mesh(unflipped, options).flips_23, 0u);
  EXPECT_EQ(unflipped.tets, original.tets);
}

// An octahedron around one free vertex pushed almost onto a face: the optimisation alone (no
// sweeps, contraction or flips) brings it back near the centre, where the worst dihedral angle
// is that of a regular octahedron's octant, atan(sqrt 2) = 54.74°.
TEST(TetImprovement, OptimisationLiftsASliverApex) {
  TetMesh mesh;
  mesh.vertices = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}, {0.30, 0.31, 0.33}};
  for (int x : {0, 1})
    for (int y : {2, 3})
      for (int z : {4, 5}) {
        std::array<int, 4> t{6, x, y, z};
        const auto& p = mesh.vertices;
        if (tet_volume6(p[t[0]], p[t[1]], p[t[2]], p[t[3]]) < 0.0) std::swap(t[2], t[3]);
        mesh.tets.push_back(t);
        mesh.tet_regions.push_back(mesh_ids::solvent);
        mesh.boundary_faces.push_back({t[1], t[2], t[3]});  // the face opposite the centre, outward
        mesh.boundary_ids.push_back(mesh_ids::outer_boundary);
      }
  const TetMesh original = mesh;
  TetImprovementOptions options;
  options.smoothing_sweeps = 0;
  options.final_sweeps = 0;
  options.contract_fraction = 0.0;
  options.flip_below_dihedral_deg = 0.0;
  options.flip_below_joe_liu = 0.0;
  const TetImprovementReport report = improve_tet_mesh(mesh, options);
  std::printf("sliver apex: min dihedral %.2f -> %.2f°, Joe-Liu %.3f -> %.3f\n", report.before.min_dihedral_deg,
              report.after.min_dihedral_deg, report.before.min_joe_liu, report.after.min_joe_liu);
  EXPECT_LT(report.before.min_dihedral_deg, 10.0);
  EXPECT_GT(report.after.min_dihedral_deg, 50.0);
  EXPECT_LT(report.after.min_dihedral_deg, std::atan(std::sqrt(2.0)) * 180.0 / M_PI + 1e-9);
  EXPECT_GE(report.optimized_moves, 1u);
  expect_valid(mesh);
  expect_same_surfaces_and_volumes(original, mesh);
  TetMesh off = original;
  options.optimize_below_dihedral_deg = 0.0;
  EXPECT_EQ(improve_tet_mesh(off, options).optimized_moves, 0u);
  EXPECT_EQ(off.vertices, original.vertices);
}

// The volume path's own settings (TetgenOptions and TetImprovementOptions defaults, both regions
// meshed) on mache.pqr at 1 Å: the quality targets. GAMer's pipeline leaves 1-2° slivers here;
// ours must have no dihedral angle below 10° and no Joe-Liu value below 0.2.
TEST(TetImprovement, MacheVolumeMeshMeetsTheQualityTargets) {
  const std::string path = testing::structure_path("mache.pqr");
  MOLMESH_REQUIRE_FILE(path, "mache.pqr");
  const Molecule molecule = read_structure(path);
  const GaussianDensity density = GaussianDensity::with_decay(molecule, -0.262346);
  TriangleMesh surface = dual_contour(density, grid_covering(density.bounding_box(), 1.0, 2.0));
  improve_surface(surface, SurfaceFlowOptions{}, &density);
  surface = weld_close_vertices(surface, 1e-6);
  const Eigen::Vector3d center = molecule_center(molecule);
  const double r = circumradius(surface.vertices, center);
  const TriangleMesh sphere = geodesic_sphere(center, 3.0 * r, 0.6 * r);
  const TetMesh original =
      tetgen_volume_mesh(surface, std::vector<int>(surface.triangles.size(), mesh_ids::molecular_surface), sphere, {});
  TetMesh mesh = original;
  const TetImprovementReport report = improve_tet_mesh(mesh);
  print_quality("mache TetGen", report.before);
  print_quality("mache improved", report.after);
  std::printf("  %zu moves, %zu contractions, %zu 2-3 flips, %zu 3-2 flips, %zu edge splits\n", report.moves,
              report.contractions, report.flips_23, report.flips_32, report.edge_splits);
  expect_valid(mesh);
  expect_same_surfaces_and_volumes(original, mesh);
  expect_not_worse(report.before, report.after);
  EXPECT_GE(report.after.min_dihedral_deg, 10.0);
  EXPECT_GE(report.after.min_joe_liu, 0.2);
  EXPECT_LT(report.before.min_dihedral_deg, 10.0) << "TetGen alone already meets the target: the test shows nothing";
}

TEST(TetImprovement, MacheAtOneAngstrom) {
  const std::string path = testing::structure_path("mache.pqr");
  MOLMESH_REQUIRE_FILE(path, "mache.pqr");
  const auto start = std::chrono::steady_clock::now();
  const Molecule molecule = read_structure(path);
  const GaussianDensity density = GaussianDensity::with_decay(molecule, -0.262346);
  TriangleMesh surface = dual_contour(density, grid_covering(density.bounding_box(), 1.0, 2.0));
  improve_surface(surface, SurfaceFlowOptions{}, &density);
  surface = weld_close_vertices(surface, 1e-6);
  ASSERT_TRUE(surface_topology(surface).closed_oriented_manifold());
  const Eigen::Vector3d center = molecule_center(molecule);
  const double r = circumradius(surface.vertices, center);
  const TriangleMesh sphere = geodesic_sphere(center, 2.0 * r, 0.4 * r);
  TetgenOptions coarse;
  coarse.surface_size_factor = 3.0;
  coarse.max_radius_edge_ratio = 2.0;
  coarse.min_dihedral_deg = 0.0;
  const TetMesh original =
      tetgen_volume_mesh(surface, std::vector<int>(surface.triangles.size(), mesh_ids::molecular_surface), sphere, coarse);
  const double meshed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  TetMesh mesh = original;
  const TetImprovementReport report = improve_tet_mesh(mesh);
  const double improved = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() - meshed;
  expect_valid(mesh);
  expect_same_surfaces_and_volumes(original, mesh);
  expect_not_worse(report.before, report.after);
  EXPECT_GT(report.after.mean_joe_liu, report.before.mean_joe_liu);
  print_quality("mache before", report.before);
  print_quality("mache after ", report.after);
  std::printf("  %zu free vertices, %zu moves (%zu refused), %zu contractions of %zu candidates; mesh %.1f s, improvement %.1f s\n",
              report.free_vertices, report.moves, report.refused_moves, report.contractions,
              report.contraction_candidates, meshed, improved);
  print_histograms(report.before, report.after);
  // What limits the worst elements: how many of their corners may move at all.
  const std::vector<bool> fixed = fixed_vertices(mesh);
  const std::vector<TetQuality> q = tet_qualities(mesh);
  std::vector<std::size_t> order(q.size());
  std::iota(order.begin(), order.end(), std::size_t(0));
  std::sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) { return q[x].joe_liu < q[y].joe_liu; });
  std::size_t free_corners[5] = {0, 0, 0, 0, 0};
  for (std::size_t k = 0; k < std::min<std::size_t>(1000, order.size()); ++k) {
    int n = 0;
    for (int c : mesh.tets[order[k]]) n += !fixed[std::size_t(c)];
    ++free_corners[n];
  }
  std::printf("  the 1000 worst by Joe-Liu after: %zu with no free corner, %zu with 1, %zu with 2, %zu with 3, %zu with 4\n",
              free_corners[0], free_corners[1], free_corners[2], free_corners[3], free_corners[4]);
}

// ---------------------------------------------------------------------------------------------
// Radial extension.

TEST(RadialExtension, StepLengthsFollowEquationSeventeen) {
  const double r0 = 12.0, r1 = 300.0;
  for (int n : {1, 2, 5, 13}) {
    const std::vector<double> steps = extension_step_lengths(r0, r1, n);
    const std::vector<double> radii = extension_layer_radii(r0, r1, n);
    ASSERT_EQ(steps.size(), std::size_t(n));
    ASSERT_EQ(radii.size(), std::size_t(n));
    const double h = 2.0 * (r1 - r0) / (n * (n + 1.0));
    double radius = r0, sum = 0.0;
    for (int k = 1; k <= n; ++k) {
      EXPECT_NEAR(steps[std::size_t(k - 1)], k * h, 1e-12 * r1);  // step k is k h
      sum += steps[std::size_t(k - 1)];
      radius += steps[std::size_t(k - 1)];
      EXPECT_NEAR(radii[std::size_t(k - 1)], radius, 1e-12 * r1);
    }
    EXPECT_NEAR(sum, r1 - r0, 1e-12 * r1);  // r0 + h + 2h + ... + nh = r1
    EXPECT_EQ(radii.back(), r1);
  }
  // The default count keeps every layer's prisms closest to as tall as wide: by brute force over
  // n, with heights from the layer radii and widths scaled from S0's edge by radius.
  const auto worst_aspect = [&](int layers) {
    const std::vector<double> radii = extension_layer_radii(r0, r1, layers);
    double inner = r0, worst = 1.0;
    for (const double outer : radii) {
      const double aspect = (outer - inner) / (4.0 * inner / r0);
      worst = std::max({worst, aspect, 1.0 / aspect});
      inner = outer;
    }
    return worst;
  };
  const int n = default_extension_layers(r0, r1, 4.0);
  for (int other = 1; other <= 200; ++other) EXPECT_LE(worst_aspect(n), worst_aspect(other) + 1e-12);
  EXPECT_LT(worst_aspect(n), 2.0);
  EXPECT_THROW(extension_step_lengths(r0, r0, 3), InputError);
  EXPECT_THROW(extension_step_lengths(r0, r1, 0), InputError);
}

TEST(RadialExtension, FitsTheSphereCentre) {
  const TriangleMesh sphere = geodesic_sphere({1.5, -2.0, 0.25}, 7.0, 2.0);
  const FittedSphere fit = fit_sphere(sphere.vertices);
  EXPECT_NEAR((fit.center - Eigen::Vector3d(1.5, -2.0, 0.25)).norm(), 0.0, 1e-10);
  EXPECT_NEAR(fit.radius, 7.0, 1e-10);
  EXPECT_LT(fit.max_deviation, 1e-10);
}

// Faces of the tetrahedra with how many use each.
std::map<std::array<int, 3>, int> face_uses(const TetMesh& mesh) {
  std::map<std::array<int, 3>, int> uses;
  for (const auto& c : mesh.tets)
    for (int skip = 0; skip < 4; ++skip) {
      std::array<int, 3> f{};
      int n = 0;
      for (int k = 0; k < 4; ++k)
        if (k != skip) f[std::size_t(n++)] = c[k];
      std::sort(f.begin(), f.end());
      ++uses[f];
    }
  return uses;
}

std::set<std::pair<int, int>> edges_of(const TetMesh& mesh) {
  std::set<std::pair<int, int>> edges;
  for (const auto& c : mesh.tets)
    for (int i = 0; i < 4; ++i)
      for (int j = i + 1; j < 4; ++j) edges.insert({std::min(c[i], c[j]), std::max(c[i], c[j])});
  return edges;
}

TEST(RadialExtension, ExtendsFromSZeroToSOneConformingly) {
  const Meshed m = one_atom();
  TetMesh mesh = m.mesh;
  const double r0 = circumradius(m.sphere.vertices, m.center), r1 = 10.0 * r0;
  RadialExtensionOptions options;
  options.outer_radius = r1;
  options.layers = 5;
  const RadialExtensionReport report = extend_radially(mesh, options);
  expect_valid(mesh);

  // The fitted centre and radius are S0's.
  EXPECT_NEAR((report.center - m.center).norm(), 0.0, 1e-9 * r0);
  EXPECT_NEAR(report.inner_radius, r0, 1e-9 * r0);
  EXPECT_EQ(report.layers, 5);
  const std::size_t sv = m.sphere.vertices.size(), st = m.sphere.triangles.size();
  EXPECT_EQ(report.sphere_vertices, sv);
  EXPECT_EQ(report.sphere_triangles, st);
  EXPECT_EQ(report.added_vertices, 5 * sv);
  EXPECT_EQ(report.added_tetrahedra, 3 * st * 5);
  EXPECT_EQ(mesh.tets.size(), m.mesh.tets.size() + 3 * st * 5);
  EXPECT_EQ(mesh.vertices.size(), m.mesh.vertices.size() + 5 * sv);

  // Eq. 17: every layer's vertices on its sphere, the outer boundary on r1.
  const std::vector<double> radii = extension_layer_radii(report.inner_radius, r1, 5);
  for (int k = 1; k <= 5; ++k)
    for (std::size_t s = 0; s < sv; ++s) {
      const Eigen::Vector3d& p = mesh.vertices[m.mesh.vertices.size() + std::size_t(k - 1) * sv + s];
      EXPECT_NEAR((p - report.center).norm() / radii[std::size_t(k - 1)], 1.0, 1e-12);
    }
  std::size_t outer_faces = 0;
  for (std::size_t f = 0; f < mesh.boundary_faces.size(); ++f) {
    if (mesh.boundary_ids[f] != mesh_ids::outer_boundary) continue;
    ++outer_faces;
    for (int v : mesh.boundary_faces[f]) EXPECT_NEAR((mesh.vertices[std::size_t(v)] - m.center).norm() / r1, 1.0, 1e-9);
  }
  EXPECT_EQ(outer_faces, st);
  // The molecular surface is untouched.
  for (std::size_t f = 0; f < mesh.boundary_faces.size(); ++f)
    if (mesh.boundary_ids[f] != mesh_ids::outer_boundary) EXPECT_EQ(mesh.boundary_faces[f], m.mesh.boundary_faces[f]);

  // Volumes: the prisms are frusta of the cones from the centre, so the added volume is
  // ((r1 / r0)^3 - 1) times S0's, which is also S1's polyhedron minus S0's.
  const TriangleMesh s1 = tagged_surface(mesh, [](int id) { return id == mesh_ids::outer_boundary; });
  const double v0 = enclosed_volume(m.sphere), v1 = enclosed_volume(s1);
  EXPECT_NEAR(report.added_volume / (std::pow(r1 / report.inner_radius, 3) - 1.0) / v0, 1.0, 1e-9);
  EXPECT_NEAR(report.added_volume / (v1 - v0), 1.0, 1e-9);
  const auto before = region_summaries(m.mesh), after = region_summaries(mesh);
  EXPECT_NEAR(after.at(mesh_ids::molecule).volume, before.at(mesh_ids::molecule).volume, 1e-12 * v0);
  EXPECT_NEAR((after.at(mesh_ids::solvent).volume - before.at(mesh_ids::solvent).volume) / report.added_volume, 1.0, 1e-9);
  EXPECT_NEAR((after.at(mesh_ids::molecule).volume + after.at(mesh_ids::solvent).volume) / v1, 1.0, 1e-9);
  EXPECT_EQ(after.at(mesh_ids::solvent).tetrahedra, before.at(mesh_ids::solvent).tetrahedra + 3 * st * 5);

  // Conformity: each face in one tetrahedron (exactly the tagged outer faces and nothing else
  // in the solvent-only extension) or two; S0's old faces are now interior.
  const auto uses = face_uses(mesh);
  std::set<std::array<int, 3>> tagged;
  for (const auto& f : mesh.boundary_faces) {
    auto key = f;
    std::sort(key.begin(), key.end());
    tagged.insert(key);
  }
  for (const auto& [face, count] : uses) {
    EXPECT_LE(count, 2);
    if (count == 1) EXPECT_TRUE(tagged.count(face)) << "an untagged face of one tetrahedron";
  }
  for (auto face : m.sphere.triangles) {
    std::array<int, 3> key{face[0] + int(m.surface.vertices.size()), face[1] + int(m.surface.vertices.size()),
                           face[2] + int(m.surface.vertices.size())};
    std::sort(key.begin(), key.end());
    EXPECT_EQ(uses.at(key), 2) << "S0 face not interior";
  }
  // The vertex-index rule: the side quadrilateral over S0 edge (i, j), i < j, between layers
  // k - 1 and k is cut by the diagonal from i's inner copy to j's outer copy, never the other,
  // and both of its triangles are shared by the two prisms that meet there.
  const auto edges = edges_of(mesh);
  const int first = int(m.mesh.vertices.size());
  auto copy = [&](int sphere_vertex, int layer) {
    return layer == 0 ? sphere_vertex + int(m.surface.vertices.size()) : first + (layer - 1) * int(sv) + sphere_vertex;
  };
  std::size_t quads = 0;
  for (const auto& t : m.sphere.triangles)
    for (int e = 0; e < 3; ++e) {
      const int i = std::min(t[e], t[(e + 1) % 3]), j = std::max(t[e], t[(e + 1) % 3]);
      for (int k = 1; k <= 5; ++k) {
        const int ui = copy(i, k - 1), uj = copy(j, k - 1), vi = copy(i, k), vj = copy(j, k);
        EXPECT_TRUE(edges.count({std::min(ui, vj), std::max(ui, vj)}));
        EXPECT_FALSE(edges.count({std::min(uj, vi), std::max(uj, vi)}));
        for (std::array<int, 3> f : {std::array<int, 3>{ui, uj, vj}, std::array<int, 3>{ui, vi, vj}}) {
          std::sort(f.begin(), f.end());
          EXPECT_EQ(uses.count(f) ? uses.at(f) : 0, 2);
        }
        ++quads;
      }
    }
  EXPECT_EQ(quads, 3 * st * 5);  // each quadrilateral seen from both of its prisms

  // Positive, reasonably shaped elements.
  const QualitySummary q = summarize_quality(tet_qualities(mesh));
  EXPECT_EQ(q.inverted, 0u);
  EXPECT_EQ(q.degenerate, 0u);
}

TEST(RadialExtension, DefaultLayersAndImprovementCompose) {
  Meshed m = two_atoms();
  improve_tet_mesh(m.mesh);
  const double r0 = circumradius(m.sphere.vertices, m.center);
  RadialExtensionOptions options;
  options.outer_radius = 30.0 * r0 / 3.0;  // 30 times the molecule's circumradius
  options.center = m.center;
  const RadialExtensionReport report = extend_radially(m.mesh, options);
  expect_valid(m.mesh);
  EXPECT_GE(report.layers, 2);
  double edge = 0.0;
  for (const auto& t : m.sphere.triangles)
    for (int k = 0; k < 3; ++k) edge += (m.sphere.vertices[t[k]] - m.sphere.vertices[t[(k + 1) % 3]]).norm();
  edge /= 3.0 * double(m.sphere.triangles.size());
  // No layer's prisms are more than twice as tall as wide, or half as tall.
  double inner = r0;
  for (const double step : report.step_lengths) {
    const double width = edge * inner / r0;
    EXPECT_GT(step, width / 2.0);
    EXPECT_LT(step, width * 2.0);
    inner += step;
  }
  EXPECT_NEAR(std::accumulate(report.step_lengths.begin(), report.step_lengths.end(), 0.0), options.outer_radius - r0,
              1e-9 * r0);
}

TEST(RadialExtension, RejectsWhatItCannotExtend) {
  Meshed m = one_atom();
  const double r0 = circumradius(m.sphere.vertices, m.center);
  RadialExtensionOptions options;
  options.outer_radius = 0.5 * r0;
  EXPECT_THROW(extend_radially(m.mesh, options), InputError);  // r1 < r0
  options.outer_radius = 5.0 * r0;
  options.center = m.center + Eigen::Vector3d(0.5, 0, 0);
  EXPECT_THROW(extend_radially(m.mesh, options), InputError);  // not a sphere about that centre
  TetMesh no_outer = m.mesh;
  for (std::size_t f = 0; f < no_outer.boundary_ids.size(); ++f)
    if (no_outer.boundary_ids[f] == mesh_ids::outer_boundary) no_outer.boundary_ids[f] = mesh_ids::molecular_surface;
  options.center.reset();
  EXPECT_THROW(extend_radially(no_outer, options), InputError);
}

}  // namespace
}  // namespace molmesh
