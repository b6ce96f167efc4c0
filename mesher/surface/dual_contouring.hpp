#pragma once
// Dual contouring of a volume model (paper section 4.1) on a uniform grid with topology-driven
// subdivision: one vertex per sheet of surface in each cell, placed at the minimiser of the
// quadratic error function of eq. 15 built from the exact crossings and normals on the cell's
// sign-change edges (or at the crossings' mass point where the minimiser leaves the cell: clamped
// to the cell, neighbours' vertices met at shared corners) and projected onto the exact level
// set; one polygon per sign-change edge through the cells around it, oriented outward.
//
// Faces with four crossings are resolved consistently between neighbouring cells. Where a thin
// neck or tunnel still makes two curves of one face meet a single sheet on both sides (a
// non-manifold edge or vertex), the grid cells of the defective vertices are split into
// 2 x 2 x 2 children with exact model values at the new corners, and again where the defect
// persists, up to max_subdivision_depth. The cells bordering split ones find their sheets on
// their boundary as cut by the finer cells' corners, so the dual mesh stays conforming: a
// minimal segment between a coarse and finer cells gives a triangle. Cells of crossing triangles
// are split likewise, up to self_intersection_depth.
//
// What subdivision cannot resolve is settled without it. Sheets that still touch along an edge
// or at a vertex (a neck or gap narrower than the finest cells) are separated (see
// pinched_sheets.hpp). Vertices of triangles that still cross retreat from the QEF minimiser,
// which rebuilds a crease so faithfully that the triangles on either side of it pass through
// each other, to the mass point of their crossings: first projected onto the level set, then,
// where a pair still crosses, the mass point itself. On mAChE's characteristic function with a
// 2 Å probe this leaves a closed oriented manifold without crossings at 1 Å and 0.5 Å. Last,
// vertices of three triangles are removed, since each would make a tetrahedron with three faces
// on the surface (see valence_three.hpp).
//
// Adaptivity: with coarsening_levels = L > 0 the given grid is the finest level and the surface
// is contoured on a grid 2^L times coarser whose cells are split, top-down, into 2, 4, ... 2^L
// children per axis until every child is simple and flat: the finest level's samples inside it
// show one disc of surface that its own corners see (each edge changes sign at most once, each
// face is cut by at most one curve, no sample is cut off from the cell's boundary, one sheet),
// and the tangent plane of every finest-level crossing in it passes within coarsening_tolerance
// of its QEF minimiser. Cells meeting a refinement region, and cells whose surface is not
// simple, go down to the finest level. Topology-driven subdivision then works on top, as on a
// uniform grid.

#include <Eigen/Core>
#include <cstddef>
#include <functional>
#include <utility>
#include <vector>

#include "mesher/surface/triangle_mesh.hpp"
#include "mesher/volume/implicit_model.hpp"

namespace molmesh {

struct DualContouringOptions {
  int threads = 0;
  bool project_onto_level_set = true;
  // Singular values of the QEF below this fraction of the largest are dropped (rank truncation),
  // so flat and edge-like cells keep their vertex near the mass point of the crossings.
  double singular_value_cutoff = 0.1;
  // Where the uniform grid would give a non-manifold edge or vertex, the grid cells involved are
  // split into 2 x 2 x 2 children, recursively up to this depth (at most 3); 0 keeps the grid.
  int max_subdivision_depth = 3;
  // Cells of triangles that cross other triangles are split too, up to this depth (0: never).
  int self_intersection_depth = 2;
  // Levels of coarsening above the grid's spacing (0: a uniform surface at the grid's spacing;
  // at most max_coarsening_levels).
  int coarsening_levels = 0;
  // Largest distance, Å, between the vertex of a coarsened cell and the tangent plane at any
  // finest-level crossing inside it.
  double coarsening_tolerance = 0.05;
  // Balls in which the surface keeps the finest level.
  struct Sphere {
    Eigen::Vector3d center = Eigen::Vector3d::Zero();
    double radius = 0.0;
  };
  std::vector<Sphere> refinement_regions;
  // Called with the count of the (finest) grid's sign-change edges once its signs are sampled and
  // before any cell is contoured: the surface's size in cells, which is what the contouring's
  // memory follows, for a caller that refuses a surface too large (by throwing).
  std::function<void(std::size_t)> before_contouring;
};

constexpr int max_coarsening_levels = 3;

// What the contouring did: cells that carry surface vertices, by edge length in grid spacings
// of the finest level (1, 2, 4, ... for coarsened cells; 1/2, 1/4, ... where topology split them).
struct DualContouringReport {
  std::vector<std::pair<double, std::size_t>> surface_cells_by_size;  // (edge / spacing, cells), ascending
  std::size_t refined_for_regions = 0;   // coarse cells kept at the finest level by a refinement region
  std::size_t separated_pinches = 0;     // edges where sheets touched below the finest cells
  std::size_t retreated_vertices = 0;    // vertices of crossing triangles moved to their mass points
  std::size_t removed_valence_three = 0;  // vertices of three triangles removed (valence_three.hpp)
  std::size_t sign_change_edges = 0;     // of the (finest) grid
};

// Contours `model` at its isovalue on `grid`. The grid must enclose the model's surface (its
// boundary samples outside), or InputError is thrown. Deterministic for any thread count.
TriangleMesh dual_contour(const ImplicitModel& model, const GridSpec& grid,
                          const DualContouringOptions& options = {}, DualContouringReport* report = nullptr);

}  // namespace molmesh
