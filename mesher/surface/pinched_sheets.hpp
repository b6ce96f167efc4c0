#pragma once
// Separation of pinched sheets: where two sheets of a surface touch along an edge or at a vertex
// (an edge used by four or more triangles, a vertex whose triangles form several fans), the
// shared vertices are duplicated so that each sheet gets its own copies, and the copies are
// drawn apart into their own sheets. Dual contouring leaves such pinches where a neck or gap of
// the model is narrower than its finest cells (two probe-inflated balls overlapping by a few
// hundredths of an Å): below the mesh's resolution the neck is cut.
//
// At an edge (a, b) used by 2k triangles, the triangles are paired by sheet from a's link: each
// triangle (a, x, y) is an arc x -> y of it, and a walk along the arcs from one triangle leaving b
// returns to b through the other triangle of its sheet. Connectivity decides, not geometry, which
// is often folded where sheets touch. Edges where the walk fails (the link branches elsewhere too)
// are left as they are, and surface_topology reports them. Fans are then the triangles around a
// vertex joined through manifold or paired edges; every fan beyond the first gets a new vertex.
//
// Each copy then moves `separation` of the way towards the centroid of its fan's other vertices,
// so that the sheets no longer share a point. Deterministic: the result depends only on the mesh.

#include <cstddef>
#include <vector>

#include "mesher/surface/triangle_mesh.hpp"

namespace molmesh {

struct PinchSeparation {
  std::size_t pinched_edges = 0;  // edges split between their sheets
  std::size_t new_vertices = 0;
};

// Inputs: mesh, closed and outward oriented except at pinches; separation in (0, 1).
// Outputs: mesh with the pinches separated; origin[v], for every vertex of the new mesh, is the
// vertex of the input it copies (itself for the vertices kept).
PinchSeparation separate_pinched_sheets(TriangleMesh& mesh, std::vector<int>& origin, double separation = 0.25);

}  // namespace molmesh
