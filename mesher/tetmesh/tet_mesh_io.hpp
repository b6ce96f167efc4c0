#pragma once
// Tetrahedral mesh files. Every writer is atomic: the file appears complete or not at all.
//   .msh  Gmsh 4.1 ASCII through the Gmsh SDK: one discrete volume per region id and one
//         discrete surface per boundary id, each a physical group with molmesh's tag and name
//         ("solvent", "molecule", "molecular_surface", "outer_boundary", "active_site_i").
//   .vtu  VTK unstructured grid in the raw appended (binary) encoding: tetrahedra with cell
//         fields region, min_dihedral_deg, max_dihedral_deg, joe_liu, radius_ratio; the tagged
//         triangles follow as cells with field boundary_id (0 on tets, region 0 and qualities -1
//         on triangles). Binary because the text form of a multi-million-tetrahedron mesh is
//         twice the size and takes longer to write than the mesh takes to check.
//   TetGen .node/.ele/.face, numbered from 1; .ele carries the region as attribute, .face the
//         boundary id as marker.

#include <string>
#include <vector>

#include "mesher/core/gmsh_session.hpp"
#include "mesher/tetmesh/tet_mesh.hpp"
#include "mesher/tetmesh/tet_quality.hpp"

namespace molmesh {

// Name of a region id: "solvent", "molecule", or "region_<id>".
std::string region_name(int id);

void write_tet_msh(const std::string& path, const TetMesh& mesh, MshEncoding encoding = MshEncoding::ascii);

// The same file, with Gmsh's copy of the tetrahedra the only one in memory while Gmsh builds and
// writes it: the mesh's tetrahedra and regions go to a scratch file beside `path` first and come
// back, unchanged, once the file is written (or the writing failed). For a mesh too large to be
// held twice; the vertices and tagged faces stay where they are.
void write_tet_msh_spilling(const std::string& path, TetMesh& mesh, MshEncoding encoding = MshEncoding::ascii);

// `qualities` may be empty (then computed here) or hold one entry per tetrahedron.
void write_tet_vtu(const std::string& path, const TetMesh& mesh, const std::vector<TetQualityFields>& qualities = {});

// Writes PREFIX.node, PREFIX.ele, PREFIX.face.
void write_tetgen_files(const std::string& prefix, const TetMesh& mesh);

// Reads the tetrahedra (first-order, or the corners of second-order ones) and tagged triangles
// of a Gmsh MSH 4.1 file, ASCII or binary (msh_reader.hpp). A tetrahedron's region is the tag of its entity's physical volume
// (0 without one); a triangle is kept when its entity has a physical surface, with that tag.
// Vertices are renumbered 0.. in node tag order, unused nodes dropped. Throws InputError naming
// the file when it cannot be read or holds no tetrahedra.
TetMesh read_tet_msh(const std::string& path);

}  // namespace molmesh
