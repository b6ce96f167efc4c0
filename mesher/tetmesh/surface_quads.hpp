#pragma once
// Quads of a tagged surface inside a tetrahedral mesh whose diagonal can be swapped in the
// surface and the volume together.
//
// Boundary faces (a, b, c) and (b, a, d) of one id, sharing the edge a-b, form a quad when, on
// each side of the surface, a-b lies in exactly two tetrahedra, {a, b, c, x} and {a, b, d, x},
// with a common apex x (one side may have none, where it is not meshed). The primal octree
// gives such quads on every sign-change edge with four cells around it: the two pyramids of
// paper Fig. 9 over the edge's polygon, cut along one diagonal. Swapping a-b for c-d replaces,
// on each side, the two tetrahedra by {c, d, a, x} and {c, d, b, x}; the quad's sides, and
// every other element, stay as they are, so the mesh stays conforming. Which diagonal is better
// is the surface's business (flip_edges_for_aspect_ratio with EdgeFlipOptions::may_flip): the
// octree cuts each quad where the contour puts its corners, before the flow moves them.

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "mesher/surface/triangle_mesh.hpp"
#include "mesher/tetmesh/tet_mesh.hpp"

namespace molmesh {

struct SurfaceQuad {
  std::array<int, 2> diagonal{};        // a, b: the edge the two faces share
  std::array<int, 2> other_diagonal{};  // c, d
  std::array<std::size_t, 2> faces{};   // the boundary faces (a, b, c) and (b, a, d)
  // Per side, the tetrahedra {a, b, c, x} and {a, b, d, x}; no_tet where the side is unmeshed.
  std::array<std::size_t, 4> tets{};
  static constexpr std::size_t no_tet = std::size_t(-1);
};

// The quads of the faces with `boundary_id`, in the order of their first face. A face is in at
// most one quad. Only quads whose other cut also gives positively oriented tetrahedra at the
// mesh's current vertex positions are listed, so swapping any of them keeps the mesh valid.
std::vector<SurfaceQuad> surface_quads(const TetMesh& mesh, int boundary_id);

// Swaps the quad's diagonal in `mesh`: its faces become (c, a, d) and (d, b, c) (orientation
// kept), its tetrahedra are rewritten in place, positively oriented, and `quad` is updated to
// describe the swapped state (so a second call swaps back).
void swap_quad_diagonal(TetMesh& mesh, SurfaceQuad& quad);

// Whether a-b is either diagonal of one of the quads: for EdgeFlipOptions::may_flip, so that a
// copy of the surface flips only edges the volume can follow.
class QuadDiagonals {
 public:
  explicit QuadDiagonals(const std::vector<SurfaceQuad>& quads);
  bool operator()(int a, int b) const;

 private:
  std::vector<std::uint64_t> keys_;  // sorted
};

// Makes the quads' cuts in `mesh` those of `surface`, a copy of the quads' boundary whose face
// f is triangle triangle_of_face[f] and which has flipped only quad diagonals: each quad whose
// first face no longer holds its diagonal there is swapped. Returns how many were.
std::size_t follow_quad_cuts(TetMesh& mesh, std::vector<SurfaceQuad>& quads, const TriangleMesh& surface,
                             const std::vector<std::size_t>& triangle_of_face);

}  // namespace molmesh
