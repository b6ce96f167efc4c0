// The solver's mesh import: solvent region, boundary ids and orientation, on spherical shells
// meshed here with the Gmsh SDK, checked against the shells' closed-form volume and areas.

#include <deal.II/grid/tria.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numeric>
#include <random>
#include <set>

#include "mesher/core/error.hpp"
#include "mesher/core/mesh_ids.hpp"
#include "mesher/tetmesh/tet_quality.hpp"
#include "mesher/tetmesh/uniform_refinement.hpp"
#include "shell_meshes.hpp"
#include "solver/solvent_mesh.hpp"
#include "test_data.hpp"

namespace molmesh {
namespace {

constexpr double inner_radius = 1.0, outer_radius = 3.0;

// A shell R < r < b of 0.25 Å edges, with the inner sphere tagged as an active site or, when
// `with_molecule`, the ball r < R meshed too as the molecule region.
std::string write_shell_mesh(const std::string& name, bool with_molecule, bool tag_volume = true) {
  testing::ShellMesh shell;
  shell.inner_radius = inner_radius, shell.outer_radius = outer_radius;
  shell.inner_id = with_molecule ? mesh_ids::molecular_surface : mesh_ids::first_active_site;
  shell.with_molecule = with_molecule;
  shell.tag_solvent = tag_volume;
  return testing::write_shell_mesh(testing::scratch_directory("solvent_mesh_" + name) + "/" + name + ".msh", shell);
}

// Sum of cell measures (GridTools::volume's default mapping is for hexahedra only).
double mesh_volume(const dealii::Triangulation<3>& triangulation) {
  double volume = 0.0;
  for (const auto& cell : triangulation.active_cell_iterators()) volume += cell->measure();
  return volume;
}

double boundary_area(const dealii::Triangulation<3>& triangulation, dealii::types::boundary_id id) {
  double area = 0.0;
  for (const auto& cell : triangulation.active_cell_iterators())
    for (const auto face : cell->face_iterators())
      if (face->at_boundary() && face->boundary_id() == id) area += face->measure();
  return area;
}

TEST(SolventMesh, ShellKeepsItsVolumeAreasAndBoundaryIds) {
  const std::string path = write_shell_mesh("shell", false);
  dealii::Triangulation<3> triangulation;
  const SolventMeshSummary summary = read_solvent_mesh(path, triangulation);
  EXPECT_EQ(triangulation.n_active_cells(), summary.tetrahedra);
  EXPECT_GT(summary.tetrahedra, 1000u);
  EXPECT_EQ(summary.boundary_faces.size(), 2u);
  // Inscribed polyhedra of 0.25 Å edges lose about (h/r)^2 / 4 of their sphere's area.
  const double shell_volume = 4.0 / 3.0 * M_PI * (std::pow(outer_radius, 3) - std::pow(inner_radius, 3));
  EXPECT_NEAR(mesh_volume(triangulation) / shell_volume, 1.0, 0.01);
  EXPECT_NEAR(boundary_area(triangulation, mesh_ids::outer_boundary) / (4 * M_PI * outer_radius * outer_radius), 1.0, 0.01);
  EXPECT_NEAR(boundary_area(triangulation, mesh_ids::first_active_site) / (4 * M_PI * inner_radius * inner_radius), 1.0, 0.02);
  for (const auto& cell : triangulation.active_cell_iterators()) {
    ASSERT_TRUE(cell->reference_cell() == dealii::ReferenceCells::Tetrahedron);
    ASSERT_GT(cell->measure(), 0.0);
    ASSERT_EQ(cell->material_id(), mesh_ids::solvent);
  }
}

TEST(SolventMesh, BothRegionsGiveTheSolventAloneWithTheMolecularSurfaceAsBoundary) {
  const std::string path = write_shell_mesh("two_regions", true);
  dealii::Triangulation<3> triangulation;
  const SolventMeshSummary summary = read_solvent_mesh(path, triangulation);
  EXPECT_GT(summary.dropped_molecule_tetrahedra, 0u);
  EXPECT_EQ(summary.boundary_faces.count(mesh_ids::molecular_surface), 1u);
  EXPECT_EQ(summary.boundary_faces.count(mesh_ids::outer_boundary), 1u);
  const double shell_volume = 4.0 / 3.0 * M_PI * (std::pow(outer_radius, 3) - std::pow(inner_radius, 3));
  EXPECT_NEAR(mesh_volume(triangulation) / shell_volume, 1.0, 0.01);
}

TEST(SolventMesh, SolventCavitySealedInsideTheMoleculeIsLeftOut) {
  const std::string path = testing::write_sealed_cavity_mesh(
      testing::scratch_directory("solvent_mesh_cavity") + "/cavity.msh", mesh_ids::molecular_surface,
      mesh_ids::first_active_site);
  dealii::Triangulation<3> triangulation;
  const SolventMeshSummary summary = read_solvent_mesh(path, triangulation);
  EXPECT_GT(summary.dropped_cavity_tetrahedra, 0u);
  EXPECT_EQ(summary.dropped_cavity_faces.count(mesh_ids::molecular_surface), 1u);
  // Only the shell 2 < r < 4 remains.
  const double shell_volume = 4.0 / 3.0 * M_PI * (64.0 - 8.0);
  EXPECT_NEAR(mesh_volume(triangulation) / shell_volume, 1.0, 0.02);
  EXPECT_EQ(boundary_area(triangulation, mesh_ids::molecular_surface), 0.0);
}

TEST(SolventMesh, MissingSolventRegionOrFileIsAClearError) {
  const std::string path = write_shell_mesh("untagged", false, false);
  dealii::Triangulation<3> triangulation;
  try {
    read_solvent_mesh(path, triangulation);
    FAIL() << "expected an error";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("physical volume 1"), std::string::npos) << error.what();
  }
  EXPECT_THROW(read_solvent_mesh(path + ".missing", triangulation), InputError);
  const std::string garbage = testing::scratch_directory("solvent_mesh_garbage") + "/garbage.msh";
  std::ofstream(garbage) << "$MeshFormat\nnot a mesh\n";
  EXPECT_THROW(read_solvent_mesh(garbage, triangulation), InputError);
}

// ---------------------------------------------------------------------------------------------
// Uniform refinement (mesher/tetmesh/uniform_refinement.hpp), on the solvent of a Gmsh shell.

// The shell of write_shell_mesh with 0.4 Å edges, so that two refinements stay small.
TetMesh shell_solvent(const std::string& name) {
  testing::ShellMesh shell;
  shell.inner_radius = inner_radius, shell.outer_radius = outer_radius;
  shell.inner_size = shell.outer_size = 0.4;
  TetMesh solvent;
  read_solvent_mesh(testing::write_shell_mesh(testing::scratch_directory("solvent_mesh_" + name) + "/" + name + ".msh", shell),
                    solvent);
  return solvent;
}

double total_volume(const TetMesh& mesh) {
  double volume = 0.0;
  for (const auto& [region, summary] : region_summaries(mesh)) volume += summary.volume;
  return volume;
}

double smallest_dihedral(const TetMesh& mesh) { return summarize_quality(tet_qualities(mesh)).min_dihedral_deg; }

TEST(UniformRefinement, KeepsTheSmallestDihedralAngleOverTwoLevels) {
  const TetMesh coarse = shell_solvent("refine_quality");
  TetMesh fine = refine_uniformly(refine_uniformly(coarse));
  ASSERT_TRUE(check_tet_mesh(fine).ok());
  EXPECT_EQ(fine.tets.size(), 64 * coarse.tets.size());
  EXPECT_EQ(fine.boundary_faces.size(), 16 * coarse.boundary_faces.size());
  EXPECT_NEAR(total_volume(fine) / total_volume(coarse), 1.0, 1e-12);  // flat faces: the same polyhedron
  for (std::size_t t = 0; t < fine.tets.size(); ++t) ASSERT_EQ(fine.tet_regions[t], coarse.tet_regions[t / 64]);
  // Every corner child is similar to its parent, and the shortest cut keeps the octahedron's
  // children close to it; deal.II's refine_global takes this shell from 13.7° to 6.4°.
  EXPECT_GE(smallest_dihedral(fine), 0.95 * smallest_dihedral(coarse));
}

TEST(UniformRefinement, PutsCurvedBoundariesOnTheirSpheresAndConvergesToTheShell) {
  TetMesh mesh = shell_solvent("refine_curved");
  const std::map<int, CurvedBoundary> spheres = {{mesh_ids::outer_boundary, {Eigen::Vector3d::Zero(), outer_radius}},
                                                 {mesh_ids::first_active_site, {Eigen::Vector3d::Zero(), inner_radius}}};
  const double shell_volume = 4.0 / 3.0 * M_PI * (std::pow(outer_radius, 3) - std::pow(inner_radius, 3));
  double error = std::abs(total_volume(mesh) - shell_volume);
  for (int level = 1; level <= 2; ++level) {
    mesh = refine_uniformly(mesh, spheres);
    ASSERT_TRUE(check_tet_mesh(mesh).ok()) << "level " << level;
    // Gmsh leaves a few slivers with all four corners on the inner sphere; their midpoints stay
    // straight, every other boundary vertex is on its sphere.
    std::set<int> boundary_vertices, off_sphere;
    for (std::size_t f = 0; f < mesh.boundary_faces.size(); ++f) {
      const double radius = mesh.boundary_ids[f] == mesh_ids::outer_boundary ? outer_radius : inner_radius;
      for (const int v : mesh.boundary_faces[f]) {
        boundary_vertices.insert(v);
        if (std::abs(mesh.vertices[std::size_t(v)].norm() - radius) > 1e-12) off_sphere.insert(v);
      }
    }
    EXPECT_LT(off_sphere.size(), boundary_vertices.size() / 1000) << "level " << level;
    // Inscribed polyhedra miss the shell by O(h^2): a quarter per halving of h.
    const double refined_error = std::abs(total_volume(mesh) - shell_volume);
    EXPECT_LT(refined_error, error / 3.0) << "level " << level;
    error = refined_error;
  }
}

TEST(UniformRefinement, KeepsMidpointsStraightWhereCurvingWouldInvertAChild) {
  // One tetrahedron whose top face would bulge onto a sphere centred far below it, past the
  // vertex under that face.
  TetMesh mesh;
  mesh.vertices = {{0, 0, 1}, {1, 0, 1}, {0, 1, 1}, {0.2, 0.2, 0.9}};
  mesh.tets = {{0, 2, 1, 3}};
  mesh.tet_regions = {mesh_ids::solvent};
  mesh.boundary_faces = {{0, 1, 2}};
  mesh.boundary_ids = {mesh_ids::outer_boundary};
  ASSERT_GT(tet_volume6(mesh.vertices[0], mesh.vertices[2], mesh.vertices[1], mesh.vertices[3]), 0.0);
  const std::map<int, CurvedBoundary> spheres = {{mesh_ids::outer_boundary, {Eigen::Vector3d(0.3, 0.3, 0.0), 0.8}}};
  const TetMesh refined = refine_uniformly(mesh, spheres);
  EXPECT_EQ(summarize_quality(tet_qualities(refined)).inverted, 0u);
  EXPECT_NEAR(total_volume(refined), total_volume(mesh), 1e-15);  // the straight refinement

  // A flat tetrahedron has no valid refinement at all.
  mesh.vertices[3] = {0.2, 0.2, 1.0};
  EXPECT_THROW(refine_uniformly(mesh), InputError);
}

// Mean index span of the tetrahedra: how far apart in memory a cell's vertices lie.
double mean_vertex_span(const TetMesh& mesh) {
  double span = 0.0;
  for (const auto& tet : mesh.tets) span += *std::max_element(tet.begin(), tet.end()) - *std::min_element(tet.begin(), tet.end());
  return span / double(mesh.tets.size());
}

TEST(OrderForLocality, KeepsTheMeshAndBringsEachCellsVerticesTogether) {
  TetMesh mesh = shell_solvent("locality");
  // Scatter the numbering as a mesher without any order might leave it.
  std::mt19937 random(7);
  std::vector<int> permutation(mesh.vertices.size());
  std::iota(permutation.begin(), permutation.end(), 0);
  std::shuffle(permutation.begin(), permutation.end(), random);
  TetMesh scattered = mesh;
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) scattered.vertices[std::size_t(permutation[v])] = mesh.vertices[v];
  for (auto& tet : scattered.tets)
    for (int& v : tet) v = permutation[std::size_t(v)];
  for (auto& face : scattered.boundary_faces)
    for (int& v : face) v = permutation[std::size_t(v)];
  std::shuffle(scattered.tets.begin(), scattered.tets.end(), random);

  TetMesh ordered = scattered;
  order_for_locality(ordered);
  ASSERT_TRUE(check_tet_mesh(ordered).ok());
  EXPECT_EQ(ordered.tets.size(), mesh.tets.size());
  EXPECT_NEAR(total_volume(ordered) / total_volume(mesh), 1.0, 1e-12);
  const auto areas = boundary_summaries(mesh), ordered_areas = boundary_summaries(ordered);
  for (const auto& [id, summary] : areas) {
    EXPECT_EQ(ordered_areas.at(id).faces, summary.faces);
    EXPECT_NEAR(ordered_areas.at(id).area / summary.area, 1.0, 1e-12);
  }
  EXPECT_LT(mean_vertex_span(ordered), mean_vertex_span(scattered) / 5.0)
      << mean_vertex_span(ordered) << " against " << mean_vertex_span(scattered);
  TetMesh again = scattered;
  order_for_locality(again);
  EXPECT_EQ(again.tets, ordered.tets);
  EXPECT_EQ(again.vertices, ordered.vertices);
}

}  // namespace
}  // namespace molmesh
