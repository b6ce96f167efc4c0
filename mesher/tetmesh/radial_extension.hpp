#pragma once
// Radial extension of a tetrahedral mesh from its outer sphere S0 to a larger sphere S1 (paper
// section 4.2.1, Fig. 10): the far field of the bulk condition meshed with few, large elements.
//
// Construction.
// - S0 is the mesh's outer boundary (id outer_boundary, 2): triangles whose vertices lie on a
//   sphere of radius r0 about a centre c (given, or fitted to those vertices).
// - Layers. Eq. 17: r0 + h + 2h + ... + nh = r1, so h = 2 (r1 - r0) / (n (n + 1)); step k has
//   length k h and layer k lies on the sphere of radius r_k = r0 + h k (k + 1) / 2 (r_n = r1).
//   The steps grow outward as the triangles widen, but linearly, while the width grows with
//   r_k: the prisms are flattest at S0 and S1 and tallest in between. The default n balances
//   the two (default_extension_layers); a first step equal to S0's edge would make the middle layers'
//   prisms 2.5 times as tall as wide (mache), and over S0's least regular triangles those give
//   8° slivers.
// - Each layer is a copy of S0's triangulation projected radially: vertex u of S0 gives
//   c + r_k (u - c) / |u - c| on layer k. A triangle u0 u1 u2 of S0 and its copies on layers
//   k - 1 and k bound a prism (a frustum of the cone from c, so its side faces are planar).
// - Prism split (the vertex-index rule of Fig. 10). Sort the triangle's corners by their index
//   in the mesh, a < b < c, and write u for a corner on the inner layer, v on the outer one. Every
//   side quadrilateral u_i u_j v_j v_i (i < j) is cut by the diagonal u_i v_j, from the inner
//   corner of lower index to the outer corner of higher index. The three tetrahedra
//       (u_a, u_b, u_c, v_c), (u_a, u_b, v_b, v_c), (u_a, v_a, v_b, v_c)
//   use exactly these three diagonals. The diagonal of a quadrilateral depends only on the two
//   indices of its S0 edge, so the two prisms sharing it cut it the same way and the mesh is
//   conforming; the ordering by index is what rules out the cyclic choice no split can satisfy.
//   Corners are then ordered for positive orientation.
// - The new vertices are appended layer by layer, each layer in the order of S0's vertices; the
//   new tetrahedra (region solvent) are appended prism by prism. The outer boundary faces keep
//   their place in the face list and move to S1 (same orientation, outward); the S0 triangles
//   become interior faces of the solvent.

#include <Eigen/Core>
#include <cstddef>
#include <optional>
#include <vector>

#include "mesher/tetmesh/tet_mesh.hpp"

namespace molmesh {

// Eq. 17: the n step lengths k h, k = 1..n, from radius r0 to r1 (they sum to r1 - r0).
std::vector<double> extension_step_lengths(double r0, double r1, int layers);

// The radii r_1..r_n of the layers (r_n = r1 exactly).
std::vector<double> extension_layer_radii(double r0, double r1, int layers);

// The largest |log(step / width)| over the layers of eq. 17 with `layers` steps: how far the
// tallest or flattest prism is from being as tall as it is wide, a triangle of S0 with mean edge
// `edge` being width edge r / r0 on the layer of radius r.
double worst_prism_aspect_misfit(double r0, double r1, double edge, int layers);

// The number of layers with the least worst_prism_aspect_misfit, so that no layer's prisms are
// much taller or flatter than wide (mache, r1 = 6.7 r0: 12 layers, heights 0.55-1.8 widths).
int default_extension_layers(double r0, double r1, double edge);

// Least-squares centre and radius of the sphere through `points` (at least 4, not coplanar).
struct FittedSphere {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  double radius = 0.0;
  double max_deviation = 0.0;  // largest | |p - center| - radius |
};
FittedSphere fit_sphere(const std::vector<Eigen::Vector3d>& points);

struct RadialExtensionOptions {
  double outer_radius = 0.0;               // r1, Å; must exceed r0
  int layers = 0;                          // n; 0: default_extension_layers
  std::optional<Eigen::Vector3d> center;   // c; unset: fitted to S0's vertices
  double sphere_tolerance = 1e-6;          // S0's vertices must lie within r0 (1 +- this)
};

struct RadialExtensionReport {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  double inner_radius = 0.0;   // r0 (mean distance of S0's vertices from c)
  double outer_radius = 0.0;   // r1
  int layers = 0;
  std::vector<double> step_lengths;  // k h, k = 1..n
  std::size_t sphere_vertices = 0, sphere_triangles = 0;  // of S0
  std::size_t added_vertices = 0, added_tetrahedra = 0;
  double added_volume = 0.0;  // Å^3, sum of the new tetrahedra
};

// Extends `mesh` from its outer boundary S0 to the sphere of radius options.outer_radius, as
// described above. Throws InputError when the mesh has no outer boundary, S0 is not a sphere
// about the centre within the tolerance, r1 <= r0, or the layer count is out of range.
RadialExtensionReport extend_radially(TetMesh& mesh, const RadialExtensionOptions& options);

}  // namespace molmesh
