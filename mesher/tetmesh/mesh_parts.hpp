#pragma once
// Parts of a tetrahedral mesh worked on apart and put back: the improvement near a few vertices,
// the subvolume decomposition's slabs, and the cavities that are tetrahedralised anew.
//
// A partition is given per tetrahedron (part_of[t]: its part, or -1 where it stays as it is).
// Cutting out copies each part's tetrahedra onto its own vertices, in the mesh's order; putting
// back keeps the other tetrahedra first and in order, then appends each part's.

#include <array>
#include <vector>

#include "mesher/tetmesh/tet_mesh.hpp"

namespace molmesh {

// Part 0: the tetrahedra within `rings` vertex rings of the seeds (rings 1: the seeds' stars);
// -1 the others. Each ring is a pass over the tetrahedra on `threads`: for a few seeds in a large
// mesh that costs less than the mesh's stars would.
std::vector<int> tets_near(const TetMesh& mesh, const std::vector<int>& seeds, int rings, int threads = 1);

// The tetrahedra of the parts (part_of[t] >= 0), ascending.
std::vector<int> tets_in_parts(const std::vector<int>& part_of);

// Renumbers the parts of part_of (0 for the chosen tetrahedra, -1 for the others) by region:
// part k holds the chosen tetrahedra of the k-th smallest region id among them. Returns the
// number of parts.
int split_parts_by_region(const TetMesh& mesh, std::vector<int>& part_of);

// Part p of a mesh: its tetrahedra (part_of[t] == p), with the tagged faces among their faces, on
// its vertices numbered in the mesh's order; global_of maps them back. index_after, filled by
// whoever reworks the part, maps each of the part's vertices (those cut out, then those the work
// added, in order) to its index in the reworked part.mesh, or -1 where the work removed it.
struct MeshPart {
  TetMesh mesh;
  std::vector<int> global_of;
  std::vector<int> index_after;
};

// Parts 0 .. parts - 1 of the mesh; `around`: its stars, or those of the parts' tetrahedra
// alone (tets_around_vertices(mesh, tets_in_parts(part_of))). Each part is gathered from its own
// tetrahedra, so a small part costs about what it holds, besides one pass over the mesh.
std::vector<MeshPart> cut_out_parts(const TetMesh& mesh, const VertexTets& around, const std::vector<int>& part_of,
                                    int parts);

// The reworked parts back into the mesh: their vertices where they went (a vertex on a cut that
// parts share must go to the same place in each), their new vertices appended in part order,
// their tetrahedra after the others. With drop, the vertices the parts' work removed (index_after
// -1; never one on a cut, which other tetrahedra use) go, the rest keep their order; returns the
// map from old to new indices then, else nothing.
std::vector<int> put_back_parts(TetMesh& mesh, const std::vector<int>& part_of, const std::vector<MeshPart>& parts,
                                bool drop);

// Drops the vertices no tetrahedron or face uses, keeping the others' order; returns each old
// vertex's new index, or -1.
std::vector<int> drop_unused_vertices(TetMesh& mesh);

}  // namespace molmesh
