#pragma once
// Triangle surface meshes and the invariants every molmesh surface must satisfy: closed,
// 2-manifold, consistently oriented (outward), with its area, enclosed volume and topology.

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <vector>

namespace molmesh {

struct TriangleMesh {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<std::array<int, 3>> triangles;  // counter-clockwise seen from outside
};

// Sum of triangle areas, Å^2.
double surface_area(const TriangleMesh& mesh);

// Volume enclosed by a closed, outward-oriented mesh (divergence theorem), Å^3.
double enclosed_volume(const TriangleMesh& mesh);

struct SurfaceTopology {
  std::size_t boundary_edges = 0;       // edges used by one triangle
  std::size_t non_manifold_edges = 0;   // edges used by more than two
  std::size_t misoriented_edges = 0;    // interior edges traversed the same way by both triangles
  std::size_t non_manifold_vertices = 0;  // vertices whose triangles form more than one fan
  std::size_t degenerate_triangles = 0;   // triangles repeating a vertex
  std::size_t components = 0;             // connected components (by shared edges)
  long euler_characteristic = 0;          // V - E + F over used vertices
  std::vector<long> component_genus;      // per component, largest first (closed manifolds)
  std::vector<std::size_t> component_triangles;  // triangles per component, same order
  bool closed_oriented_manifold() const {
    return boundary_edges == 0 && non_manifold_edges == 0 && misoriented_edges == 0 &&
           non_manifold_vertices == 0 && degenerate_triangles == 0;
  }
  // Sum of component genera, from chi = 2 (components - genus), valid for closed manifolds.
  long total_genus() const { return long(components) - euler_characteristic / 2; }
};

SurfaceTopology surface_topology(const TriangleMesh& mesh);

// Connected components (by shared edges) with their signed enclosed volume. For an outward-
// oriented surface, an internal cavity's boundary faces into the cavity, so its volume is
// negative.
struct SurfaceComponent {
  std::vector<std::size_t> triangles;
  double volume = 0.0;  // Å^3, signed
  double area = 0.0;    // Å^2
};
std::vector<SurfaceComponent> surface_components(const TriangleMesh& mesh);

// The mesh of the triangles `keep` selects (one flag per triangle, kept in order), with unused
// vertices removed (kept vertices keep their order). `kept_vertices` receives, for each new
// vertex, its old index.
TriangleMesh kept_triangles(const TriangleMesh& mesh, const std::vector<char>& keep,
                            std::vector<std::size_t>* kept_vertices = nullptr);

// The mesh without the components `drop` selects, with unused vertices removed (kept vertices
// keep their order). `kept_vertices` receives, for each new vertex, its old index.
TriangleMesh without_components(const TriangleMesh& mesh, const std::vector<SurfaceComponent>& components,
                                const std::vector<bool>& drop, std::vector<std::size_t>* kept_vertices = nullptr);

// Aspect ratio 2 r_in / r_circ of the triangle a b c: 1 for equilateral, 0 for degenerate.
double triangle_aspect_ratio(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c);

// The same for each triangle of `mesh`.
std::vector<double> triangle_aspect_ratios(const TriangleMesh& mesh);

// Whether the quadrilateral p0 p1 p2 p3 (in cyclic order) is better cut along p0 p2, into
// (p0, p1, p2) and (p0, p2, p3), than along p1 p3. A cut whose two triangles face apart folds
// the quad; of the others, the one whose worse triangle has the larger aspect ratio (along a
// crease three of the four corners can lie in a row, and one cut then gives a needle), the
// shorter diagonal on a tie.
bool quad_cut_along_02(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, const Eigen::Vector3d& p2,
                       const Eigen::Vector3d& p3);

}  // namespace molmesh
