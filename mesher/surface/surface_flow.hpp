#pragma once
// Surface quality improvement (paper section 5, eqs. 18-22): surface diffusion flow, which
// removes bumps while preserving enclosed volume and spheres, plus a tangential move of every
// vertex towards the mass centre of its triangles, which regularises the triangles; then, where
// the volume model is known, projection of the vertices back onto its level set.
//
// Discretisation. With the cotangent Laplace-Beltrami operator Delta = M^-1 L (L the symmetric
// cotangent stiffness matrix, cotangents clamped to [-10, 10] so slivers stay well conditioned;
// M the mixed-Voronoi vertex areas of Meyer et al., which give an obtuse triangle's corners half
// and quarters of its area instead of Voronoi parts that can be negative), the scalar mean
// curvature is H = -n . Delta x / 2 (1/R on a sphere of radius R with outward normal n). The
// normal velocity of eq. 18 is Delta H. One step moves each vertex by w_i n_i, w_i = tau_i (Delta
// H')_i with the curvature taken at the new position, linearised as H' = H - Delta w / 2, which
// gives one symmetric positive definite system per step,
//     (M T^-1 + L M^-1 L / 2) w = L H,       T = diag(tau_i),
// solved by conjugate gradients (diagonal preconditioner, the operator applied as two sparse
// products with L, warm-started from the previous step, relative residual 1e-5): the implicit
// bi-Laplacian part damps grid-scale noise unconditionally, where an explicit step would need
// tau ~ h^4 / 100.
//
// Time step: tau_i = step_scale * l_i^4, l_i the mean length of the edges at vertex i, so the step
// follows the local mesh size. Surface diffusion damps a mode of wavelength lambda at the rate
// (2 pi / lambda)^4 / 2 (with H the mean of the principal curvatures), so with step_scale = 0.1 a
// mode two edges long loses about 80 % per step while one ten edges long (an atom's cap at 1 A
// spacing) loses under 1 %: noise goes, the molecule's shape stays.
//
// Tangential term (eqs. 20-22): each step also moves vertex i by tangential_rate times the
// tangential part of m_i - x_i, m_i the area-weighted mass centre of its triangles (eq. 22).
// (Eq. 19 multiplies it by tau as well; with tau ~ l^4 that would make it vanish on fine meshes,
// so its rate is set on its own.)
//
// Volume: the flow is volume preserving in the continuum but not once discretised: on mache.pqr
// at 1 A, 8 steps lose 1.2e-3 of the volume, and small cavities up to 11 % of theirs. So after
// each step every component (outer surface, cavity, separate chain) is offset uniformly along
// its vertex normals by (V_0 - V) / A, which restores its enclosed volume to first order: the
// drift is then 2e-6 overall and 6e-4 for the worst component.
//
// Projection: with a model, the vertices then go back onto level = 0 by Newton steps along the
// gradient, bounded by max_projection_fraction * l_i, in up to three safeguarded passes (a vertex
// stopped short tries again once its neighbours have moved).
//
// Safeguards. Every move (flow step, volume offset, projection pass) is bounded per vertex by a
// fraction of l_i and then checked triangle by triangle: a triangle whose normal turns by 90
// degrees or more, that comes to face away from the surface around it (the sum of its vertices'
// normals), or whose aspect ratio falls below both its previous value and the floor (the larger
// of `aspect_ratio_floor` and the worst aspect ratio before the flow, so the worst triangle never
// gets worse), halves the moves of its three vertices, up to `halvings` times, after which those
// vertices stay put. A triangle whose vertices all stay is unchanged, so this always ends. After
// the flow and projection the mesh is checked for self-intersections; vertices of triangles in
// pairs that were not there before are returned, with their neighbours, to where they were before
// the flow, ring by ring until no new pair and no fold remains.
//
// Deterministic: the model evaluations run on fixed chunks of vertices, one vertex at a time, and
// everything else is serial with every sum in a fixed order, so the same bytes for any thread
// count.

#include <cstddef>
#include <limits>
#include <vector>

#include "mesher/surface/triangle_mesh.hpp"
#include "mesher/volume/implicit_model.hpp"

namespace molmesh {

struct SurfaceFlowOptions {
  int steps = 8;                   // 0 leaves the mesh as it is (no flow, no projection)
  double step_scale = 0.1;         // tau_i = step_scale * l_i^4
  double tangential_rate = 0.5;    // fraction of the tangential move to the mass centre per step
  double max_move_fraction = 0.3;  // bound on a vertex's move per step, in units of l_i
  bool preserve_volume = true;     // per-component uniform normal offset after each step
  double aspect_ratio_floor = 0.01;  // see Safeguards above
  int halvings = 4;
  // Projection onto the model's level set after the flow.
  bool project = true;
  int newton_steps = 10;
  double max_projection_fraction = 0.75;  // bound on a vertex's projection move, in units of l_i
  int threads = 0;  // for the model evaluations (0 = all cores); results do not depend on it
};

// Minimum, mean and a histogram over [0, 1] of the aspect ratios 2 r_in / r_circ.
struct AspectRatioStatistics {
  double min = 0.0;
  double mean = 0.0;
  std::vector<std::size_t> histogram;  // `bins` equal bins over [0, 1]
};
AspectRatioStatistics aspect_ratio_statistics(const TriangleMesh& mesh, int bins = 10);

struct SurfaceFlowStatistics {
  int steps = 0;                 // flow steps taken
  std::size_t halved_moves = 0;  // vertex moves halved by the fold safeguard (all steps)
  std::size_t frozen_vertices = 0;   // vertex moves refused outright by the fold safeguard
  std::size_t reverted_vertices = 0;  // vertices returned to their start by the intersection check
  double volume_before = 0.0, volume_after = 0.0;           // A^3, whole mesh
  double volume_after_flow = 0.0;                           // before projection
  double area_before = 0.0, area_after = 0.0;               // A^2
  double volume_drift_relative = 0.0;       // (after - before) / before, whole pipeline
  double flow_volume_drift_relative = 0.0;  // same, flow only (before projection)
  double max_component_drift_relative = 0.0;  // largest |dV / V| over components of 10 A^3 or more, flow only
  AspectRatioStatistics aspect_before, aspect_after;
  double max_displacement = 0.0;  // A, largest |x_after - x_before|
  std::size_t self_intersections_before = 0, self_intersections_after = 0;
  bool projected = false;
  // Largest |level| / |grad level| over the vertices: a first-order distance to the level set, A.
  double max_level_set_distance_before = std::numeric_limits<double>::quiet_NaN();
  double max_level_set_distance = std::numeric_limits<double>::quiet_NaN();
  double seconds = 0.0;
};

// Runs options.steps flow steps on `mesh` (closed, outward oriented; any number of components),
// then, when `model` is given and options.project is set, projects the vertices onto
// model.level = 0. Connectivity is kept; only vertex positions change.
SurfaceFlowStatistics improve_surface(TriangleMesh& mesh, const SurfaceFlowOptions& options,
                                      const ImplicitModel* model = nullptr);

// The building blocks, for tests and other callers.

// Moves each vertex v by displacement[v] as far as the safeguards of the header allow: moves are
// halved where a triangle would fold or degenerate, and vertices are returned where the mesh
// would gain a self-intersection. Connectivity is kept.
struct SafeguardedMoveReport {
  std::size_t halved = 0;    // vertices whose move was cut
  std::size_t frozen = 0;    // of which cut to nothing
  std::size_t reverted = 0;  // vertices returned to their start against new self-intersections
};
SafeguardedMoveReport move_vertices_safeguarded(TriangleMesh& mesh, const std::vector<Eigen::Vector3d>& displacement,
                                                double aspect_ratio_floor = 0.01, int halvings = 4);

// Removes the self-intersections a surface kept through the flow (those of its contouring): the
// vertices of every intersecting pair, with their neighbours, go back to `embedded` (positions
// at which the mesh intersects nowhere, such as the faces of a valid volume mesh), ring by ring,
// until no pair is left. Then each goes back towards where it was in advance_steps steps, half
// the way and at last the rest, wherever that brings no fold and no intersection (halving
// against folds, giving up a step against intersections). Connectivity is kept.
struct SurfaceUntanglingReport {
  std::size_t pairs_before = 0;
  std::size_t returned_vertices = 0;  // sent to `embedded`
  std::size_t left_off = 0;           // of which not back where they were
  std::size_t pairs_after = 0;        // none, unless `embedded` intersects itself
};
SurfaceUntanglingReport remove_self_intersections(TriangleMesh& mesh, const std::vector<Eigen::Vector3d>& embedded,
                                                  double aspect_ratio_floor = 0.01, int advance_steps = 2,
                                                  int threads = 1);

// The component of each vertex (by shared edges) and their count.
std::vector<int> vertex_components(const TriangleMesh& mesh, int* count = nullptr);

// Signed enclosed volume of each component of `component_of_vertex`.
std::vector<double> component_volumes(const TriangleMesh& mesh, const std::vector<int>& component_of_vertex,
                                      int count);

}  // namespace molmesh
