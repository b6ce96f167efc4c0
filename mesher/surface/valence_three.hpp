#pragma once
// Removal of surface vertices with three triangles. The three triangles around such a vertex v
// are three faces of the tetrahedron v a b c, so a volume mesher filling the side where they
// are concave makes that tetrahedron, whose dihedral angles at v's edges are the surface's own:
// on a shallow pit or spike it is a sliver no volume operation can mend (every tetrahedralisation
// splits the angle at each of v's edges, which the surface fixes). Replacing the three triangles
// by a b c moves the surface by that tetrahedron only, keeps it a closed oriented manifold of
// the same genus, and every other vertex where it was.
//
// A vertex whose neighbours' triangle a b c would meet the rest of the surface along another
// edge (the whole component a tetrahedron) is kept. Removals that leave a neighbour with three
// triangles are followed by that neighbour's. Deterministic: vertices are visited in index order.

#include <cstddef>

#include "mesher/surface/triangle_mesh.hpp"

namespace molmesh {

// Inputs: mesh, closed oriented 2-manifold. Outputs: mesh without vertices of three triangles,
// vertices renumbered in their order; returns the number removed.
std::size_t remove_valence_three_vertices(TriangleMesh& mesh);

}  // namespace molmesh
