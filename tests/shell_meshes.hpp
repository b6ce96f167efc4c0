#pragma once
// Spherical shells R < r < b meshed with the Gmsh SDK and tagged with molmesh's physical ids:
// the geometry of the solver's closed-form tests. Independent of the mesher under test.

#include <string>

namespace molmesh::testing {

struct ShellMesh {
  double inner_radius = 1.0;
  double outer_radius = 3.0;
  double inner_size = 0.25;  // target edge length on the inner sphere, Å
  double outer_size = 0.25;  // on the outer sphere; sizes grow linearly in between
  // Boundary id of the inner sphere: an active site (10+i) or the molecular surface (1).
  int inner_id = 10;
  bool with_molecule = false;  // also mesh the ball r < R as the molecule region
  bool tag_solvent = true;     // false leaves the solvent without its physical volume
  // When set, the inner sphere is cut by the plane z = cut_height and its upper cap gets this
  // id (the rest keeps inner_id).
  int upper_hemisphere_id = 0;
  double cut_height = 0.0;  // Å, |cut_height| < inner_radius
};

// Writes the shell to `path` (Gmsh .msh 4.1) and returns `path`.
std::string write_shell_mesh(const std::string& path, const ShellMesh& shell);

// A molecule shell 1 < r < 2 with a solvent cavity r < 1 sealed inside it and the solvent
// 2 < r < 4 outside, both in physical volume 1; the cavity wall gets `cavity_id` and the
// molecule's outer face `surface_id`. Edges of 0.3.
std::string write_sealed_cavity_mesh(const std::string& path, int cavity_id, int surface_id);

}  // namespace molmesh::testing
