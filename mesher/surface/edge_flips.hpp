#pragma once
// Edge flips that raise the aspect ratio (2 r_in / r_circ) of a surface's worst triangles.
//
// Dual contouring leaves "caps" where a vertex sits almost on the edge of the cells' polygon
// opposite it: flat triangles that no vertex move can open without first changing which vertices
// are joined, most of all where coarse and fine cells meet. The edge a-b shared by (a, b, c) and
// (b, a, d) becomes c-d when
//   - c-d is not an edge already (the mesh stays a 2-manifold of the same topology);
//   - a and b keep four triangles or more (a vertex of three is the apex of a tetrahedron with
//     three faces on the surface, a sliver for the volume mesh; see valence_three.hpp);
//   - the two new triangles turn their normals by at most max_normal_turn_deg from the pair's
//     area-weighted normal (the surface keeps its shape and orientation: no fold);
//   - the tetrahedron a b c d is thin, at most max_relative_volume times the pair's area times
//     the new edge's length (the enclosed volume barely moves);
//   - the worse aspect ratio of the pair rises.
// A folded triangle (facing against the three beside it, which contouring leaves where a quad
// of cell vertices is not convex) is flipped with a neighbour into two that face the
// neighbour's way, whatever the aspect ratio and the volume did, as long as the aspect ratio
// stays at unfold_floor or more.
// Triangles below `worse_than`, and folded ones, are visited in index order, pass after pass,
// until a pass flips nothing; every flip removes a fold or raises the pair's minimum, so this
// ends. Vertices do not move, so their
// distance to a level set is kept. Deterministic (serial).

#include <cstddef>
#include <functional>

#include "mesher/surface/triangle_mesh.hpp"

namespace molmesh {

struct EdgeFlipOptions {
  double worse_than = 0.5;            // only triangles of lower aspect ratio start a flip
  double max_normal_turn_deg = 20.0;
  double max_relative_volume = 0.02;
  int max_passes = 20;
  double unfold_floor = 0.01;
  // When set, only edges a-b for which it returns true are flipped: a surface that bounds a
  // volume mesh flips only where the volume can follow (see tetmesh/surface_quads.hpp).
  std::function<bool(int a, int b)> may_flip;
  int threads = 1;  // for finding the triangles that may start a flip; any count, the same flips
};

// Flips edges of `mesh` (closed, oriented) as above; returns the number of flips.
std::size_t flip_edges_for_aspect_ratio(TriangleMesh& mesh, const EdgeFlipOptions& options = {});

}  // namespace molmesh
