#pragma once
// Constrained Delaunay tetrahedralisation (TetGen 1.5) of the domain bounded by the molecular
// surface and the outer sphere S0: the second volume path beside the paper's octree one, with
// the same markers (mesher/core/mesh_ids.hpp).
//
// Choices.
// - The input PLC is the molecular surface (every kept component, cavities included) and the
//   sphere, one facet per triangle; facet markers are the boundary ids (1 or 10+i on the
//   molecular surface, 2 on the sphere).
// - TetGen must not split either surface (switch Y): the volume mesh's boundary triangles are
//   then exactly the input triangles, so per-vertex data of the surface (atoms, residues, active
//   sites) stays valid and both volume paths share one surface. The price is that tetrahedra
//   touching the surface cannot always meet the quality bound; the surface mesh's own quality
//   (eqs. 18-22) is what improves those.
// - Quality (switch q): radius-edge ratio and minimum dihedral angle bounds.
// - Sizing (switch m): a target edge length at every input vertex, the mean length of its
//   surface edges on the molecular surface (times a factor, smaller on active sites, where the
//   paper also meshes finest) and the sphere's edge length on S0;
//   TetGen interpolates it linearly inside, so elements grow from the molecular surface outward.
// - Regions (switch A): a seed on each side of every surface component, a small step from a
//   triangle's centroid along its normal, each verified by the winding number of the surface
//   (1 inside the molecule, 0 in the solvent, internal cavities included).
// - Without the interior, the molecule's seeds become holes.
// - TetGen is loaded with dlopen (libgmsh exports its own, incompatible copy of TetGen's
//   internals) and runs in a child process (its failure path crashes), and its output is
//   checked (check_tet_mesh, and the first vertices must be the input's) before it is returned.

#include <Eigen/Core>
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "mesher/surface/triangle_mesh.hpp"
#include "mesher/tetmesh/tet_mesh.hpp"

namespace molmesh {

struct TetgenOptions {
  double max_radius_edge_ratio = 1.6;  // TetGen's q bound (its default is 2.0)
  double min_dihedral_deg = 10.0;      // TetGen's q/ bound
  // TetGen's o/ bound: its flips and smoothing work on every tetrahedron with a dihedral angle
  // above it. TetGen's default is 165; at 130 the near-flat elements, which have both a tiny and
  // a huge angle, are taken on too (on mache.pqr 10x fewer angles below 20 degrees, no slower).
  double optimize_above_dihedral_deg = 130.0;
  double surface_size_factor = 1.5;    // target edge at the molecular surface / local surface edge
  double active_site_size_factor = 0.75;  // the same on active sites (ids 10+i): finer there, where
                                          // the solver's reactive flux is computed
  double outer_size = 0.0;             // target edge on the sphere, Å (0: the sphere's mean edge)
  double max_volume = 0.0;             // upper bound on any tetrahedron's volume, Å^3 (0: none)
  bool mesh_interior = true;           // mesh the molecule region too
  bool verbose = false;                // TetGen's progress output (else switch Q)
  bool check_input = true;             // run check_meshable first (callers that already did: false)
  int threads = 0;                     // regions meshed at once, each by its own TetGen (0: all cores)
};

struct TetgenReport {
  std::string switches;          // as passed to TetGen
  std::size_t region_seeds = 0;  // regionlist entries
  std::size_t hole_seeds = 0;    // holelist entries
  std::size_t steiner_points = 0;           // vertices TetGen added
  std::size_t reoriented_tetrahedra = 0;    // TetGen's tetrahedra whose corners were swapped
  std::size_t blocks = 0;                   // TetGen runs: the solvent, and the molecule
};

// Signed winding number of the closed, outward-oriented `surface` about `point`: 1 inside,
// 0 outside (inside an internal cavity, too), from the total signed solid angle.
double winding_number(const TriangleMesh& surface, const Eigen::Vector3d& point);

// Vertices of the molecular surface closer than this are near-duplicates TetGen would merge:
// weld them first (weld_close_vertices). A millionth of the coordinates' magnitude (the sphere's
// farthest point from the origin), above the distance at which TetGen merges points (its
// tolerance -T, 1e-8 relative to the domain's size).
double vertex_weld_tolerance(const TriangleMesh& sphere);

// The edge of the regular tetrahedron of `volume` Å³ (V = a³ / (6√2)): the largest size, at the
// surfaces and in TetGen's sizing, that lets a bound of `volume` on every tetrahedron be met.
double regular_tetrahedron_edge(double volume);

// Throws InputError, saying what to change, when TetGen cannot mesh between the surfaces: the
// molecular surface not a closed oriented manifold, self-intersecting, or not inside the sphere;
// std::invalid_argument when it has near-duplicate vertices.
void check_meshable(const TriangleMesh& molecular_surface, const TriangleMesh& sphere);

// Tetrahedralises the region between `molecular_surface` (closed, outward oriented, free of
// self-intersections; `surface_ids[f]` is triangle f's boundary id) and `sphere` (which must
// enclose it), regions tagged solvent (1) and molecule (2), one TetGen run per region
// (subvolume decomposition along the molecular surface): the solvent between the surface and
// the sphere, with the molecule carved out, and with options.mesh_interior the molecule, with
// the solvent's cavities carved out. The runs are independent and take options.threads threads,
// with the same result for any count.
//
// Output: one mesh per region, solvent first. Each starts with the molecular surface's vertices
// in order (the solvent's then the sphere's) and has the input triangles as its tagged faces,
// so the two conform along the surface. Runs check_meshable first (unless told not to). Throws
// InputError when TetGen rejects the input (self-intersections, facets too close) and
// std::runtime_error when a result fails its checks.
std::vector<TetMesh> tetgen_region_meshes(const TriangleMesh& molecular_surface, const std::vector<int>& surface_ids,
                                          const TriangleMesh& sphere, const TetgenOptions& options,
                                          TetgenReport* report = nullptr);

// The region meshes above merged into one (merge_conforming_meshes): the molecular surface's
// vertices first, then the sphere's, in order; its tagged faces are the input triangles.
TetMesh tetgen_volume_mesh(const TriangleMesh& molecular_surface, const std::vector<int>& surface_ids,
                           const TriangleMesh& sphere, const TetgenOptions& options, TetgenReport* report = nullptr);

// A tetrahedralisation of the polyhedron that the triangles `facets` (on `points`) bound, some
// of them possibly inside it, where they stay as faces: a cavity of a mesh with the molecular
// surface's triangles through it, say. No facet is split (switch Y), so the result conforms with
// whatever lies beyond the cavity's hull; TetGen adds points inside as the quality bounds
// (max_radius_edge_ratio, min_dihedral_deg, optimize_above_dihedral_deg of `options`) ask.
// Every input point is a vertex of the result, with its index and exact coordinates, and the
// added points follow; the tetrahedra are positively oriented, without regions or tagged faces.
// Empty where TetGen cannot (facets crossing, say), or changed the input; it runs in a child
// process as above.
std::optional<TetMesh> tetrahedralize_polyhedron(const std::vector<Eigen::Vector3d>& points,
                                                 const std::vector<std::array<int, 3>>& facets,
                                                 const TetgenOptions& options);

}  // namespace molmesh
