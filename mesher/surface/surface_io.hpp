#pragma once
// Surface mesh files: OFF, PLY (with per-vertex atom, residue and chain), binary STL and VTK
// XML unstructured grid (.vtu, with the same labels as point data). Writers are atomic.

#include <string>
#include <vector>

#include "mesher/molecule/molecule.hpp"
#include "mesher/surface/triangle_mesh.hpp"

namespace molmesh {

// Per-vertex labels for colouring a surface by atom, residue or chain.
struct VertexLabels {
  std::vector<int> atom_serial;
  std::vector<int> residue_number;
  std::vector<int> chain_index;          // into chain_names
  std::vector<std::string> chain_names;  // in order of first appearance; "" for no chain id
};

// Labels of each vertex from its owning atom (indices into molecule.atoms).
VertexLabels vertex_labels(const Molecule& molecule, const std::vector<std::size_t>& owners);

void write_off(const std::string& path, const TriangleMesh& mesh);
void write_ply(const std::string& path, const TriangleMesh& mesh, const VertexLabels* labels = nullptr);
void write_stl(const std::string& path, const TriangleMesh& mesh);
void write_vtu(const std::string& path, const TriangleMesh& mesh, const VertexLabels* labels = nullptr);

// Gmsh .msh 4.1 through the Gmsh SDK: one discrete surface in physical group 1,
// "molecular_surface".
void write_surface_msh(const std::string& path, const TriangleMesh& mesh);

}  // namespace molmesh
