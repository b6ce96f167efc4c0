#pragma once
// The solver's computational domain: the solvent region of a tetrahedral mesh, read from a Gmsh
// .msh file with molmesh's physical tags (mesher/core/mesh_ids.hpp).
//
// A mesh may hold both regions, solvent (1) and molecule (2); then the molecular surface lies
// between them and deal.II cannot give such an interior face a boundary id. So the solver reads
// the solvent region alone: its tetrahedra, its vertices, and the tagged triangles on its
// boundary, which become deal.II boundary ids.

#include <deal.II/grid/tria.h>

#include <map>
#include <string>

#include "solver/tagged_mesh.hpp"

namespace molmesh {

struct SolventMeshSummary {
  std::size_t tetrahedra = 0;
  std::size_t vertices = 0;
  std::map<int, std::size_t> boundary_faces;  // per boundary id
  std::size_t dropped_molecule_tetrahedra = 0;
  // Solvent pockets that do not reach the outer boundary (cavities sealed inside the molecule).
  std::size_t dropped_cavity_tetrahedra = 0;
  std::map<int, std::size_t> dropped_cavity_faces;  // their tagged faces, per boundary id
};

// Reads the solvent region of `path` (Gmsh MSH 4.1 ASCII, mesher/tetmesh/msh_reader.hpp) into
// `solvent`: its tetrahedra positively oriented with region id 1, its boundary faces tagged,
// and the whole ordered for memory locality (order_for_locality). Throws InputError naming the
// file when it cannot be read, has no physical volume 1 (solvent), holds a flat or repeated
// tetrahedron or a face of more than two, or leaves a boundary face of the solvent without a
// physical surface tag. Solvent cavities that do not connect to the outer boundary are left out
// (no ligand from the bulk reaches them).
SolventMeshSummary read_solvent_mesh(const std::string& path, TetMesh& solvent);

// The same from a mesh in memory; `name` stands for the file in messages.
SolventMeshSummary solvent_region(TaggedTetrahedra mesh, const std::string& name, TetMesh& solvent);

// The deal.II triangulation of a solvent mesh (`triangulation` must be empty): cells in the
// mesh's order, material ids from its regions, boundary ids from its tagged faces.
void create_triangulation(const TetMesh& solvent, dealii::Triangulation<3>& triangulation);

// read_solvent_mesh and create_triangulation together.
SolventMeshSummary read_solvent_mesh(const std::string& path, dealii::Triangulation<3>& triangulation);

}  // namespace molmesh
