#pragma once
// Dual contouring of a volume model on a uniform grid (paper section 4.1, without the octree's
// adaptivity yet): one vertex per cell the surface crosses, placed at the minimiser of the
// quadratic error function of eq. 15 built from the exact crossings and normals on the cell's
// sign-change edges, then projected onto the exact level set; one quad (two triangles) per
// sign-change edge, oriented outward.
//
// A cell the surface crosses in several sheets gets one vertex per sheet, and faces with four
// crossings are resolved consistently between neighbouring cells, so real protein surfaces come
// out as closed oriented 2-manifolds. A face whose two curves meet the same sheet on both sides
// can still give a non-manifold edge; the octree's topology-driven subdivision is what removes
// that case. surface_topology() reports it.

#include "mesher/surface/triangle_mesh.hpp"
#include "mesher/volume/implicit_model.hpp"

namespace molmesh {

struct DualContouringOptions {
  int threads = 0;
  bool project_onto_level_set = true;
  // Singular values of the QEF below this fraction of the largest are dropped (rank truncation),
  // so flat and edge-like cells keep their vertex near the mass point of the crossings.
  double singular_value_cutoff = 0.1;
};

// Contours `model` at its isovalue on `grid`. The grid must enclose the model's surface (its
// boundary samples outside), or InputError is thrown. Deterministic for any thread count.
TriangleMesh dual_contour(const ImplicitModel& model, const GridSpec& grid,
                          const DualContouringOptions& options = {});

}  // namespace molmesh
