#pragma once
// Tetrahedral meshes with molmesh's markers (mesher/core/mesh_ids.hpp): a region id per
// tetrahedron and tagged boundary triangles, and the invariants every such mesh must satisfy.

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <functional>
#include <map>
#include <vector>

#include "mesher/core/default_init_allocator.hpp"
#include "mesher/surface/triangle_mesh.hpp"

namespace molmesh {

struct TetMesh {
  std::vector<Eigen::Vector3d> vertices;
  // Corners with (v1 - v0) . ((v2 - v0) x (v3 - v0)) > 0 (Gmsh's and deal.II's convention).
  std::vector<std::array<int, 4>> tets;
  std::vector<int> tet_regions;  // one region id per tetrahedron
  // Tagged triangles: the outer boundary, and the molecular surface (which lies inside the mesh,
  // between solvent and molecule, when both regions are meshed). Oriented as the molecular
  // surface is: counter-clockwise seen from the solvent side; outer boundary outward.
  std::vector<std::array<int, 3>> boundary_faces;
  std::vector<int> boundary_ids;  // one boundary id per face
};

// Whether v is one of tetrahedron t's corners.
inline bool has_corner(const std::array<int, 4>& t, int v) { return t[0] == v || t[1] == v || t[2] == v || t[3] == v; }

// Six times the signed volume of tetrahedron abcd (positive for the convention above).
double tet_volume6(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                   const Eigen::Vector3d& d);

// The tetrahedra around every vertex in compressed rows: those of vertex v are
// tets[offsets[v]], ..., tets[offsets[v + 1] - 1], in increasing order. On `threads` threads
// (0: all cores), each placing the corners of its own run of tetrahedra; the same rows for any
// count.
struct VertexTets {
  std::vector<std::size_t> offsets;
  std::vector<int, DefaultInitAllocator<int>> tets;  // every entry is written, none zeroed first
};
VertexTets tets_around_vertices(const TetMesh& mesh, int threads = 1);
// The same rows restricted to `tets` (ascending): each vertex's tetrahedra among them, in
// increasing order. It costs what `tets` holds and one pass over the vertices, where the whole
// mesh's stars cost a pass over every tetrahedron's corners.
VertexTets tets_around_vertices(const TetMesh& mesh, const std::vector<int>& tets);

// Swaps two corners of every negatively oriented tetrahedron; returns how many were swapped.
// Tetrahedra of zero volume are left as they are (check_tet_mesh counts them).
std::size_t orient_positively(TetMesh& mesh);

// Per region id: number of tetrahedra and volume (sum of |signed volumes|), Å^3.
struct RegionSummary {
  std::size_t tetrahedra = 0;
  double volume = 0.0;
};
std::map<int, RegionSummary> region_summaries(const TetMesh& mesh);

// Per boundary id: number of faces and area, Å^2.
struct BoundarySummary {
  std::size_t faces = 0;
  double area = 0.0;
};
std::map<int, BoundarySummary> boundary_summaries(const TetMesh& mesh);

// The tagged faces whose id satisfies `select`, as a triangle mesh on all of mesh's vertices
// (unused ones removed).
TriangleMesh tagged_surface(const TetMesh& mesh, const std::function<bool(int)>& select);

// Joins meshes that conform along shared vertices: the first `shared_vertices` vertices of
// every mesh are the same points in the same order, and no other vertex is shared. The result
// has those first, then each mesh's others in turn; the tetrahedra of each mesh in turn; and
// each tagged face once (the first mesh's copy where several list it).
TetMesh merge_conforming_meshes(const std::vector<TetMesh>& meshes, std::size_t shared_vertices);

// The inverse of merge_conforming_meshes: one mesh per region id (ascending), each with the
// first `shared_vertices` vertices of `mesh` first and in order (every region must use them all,
// as both regions use the molecular surface's), then its other vertices in order of first use,
// its tetrahedra in order, and the tagged faces of its tetrahedra in order. The regions are
// gathered on up to `threads` threads at once (0: all cores).
std::vector<TetMesh> split_regions(const TetMesh& mesh, std::size_t shared_vertices, int threads = 1);

// Violations of the invariants; all zero (and molecular_surface_closed) for a valid mesh.
struct TetMeshCheck {
  std::size_t inverted = 0;                 // signed volume < 0
  std::size_t degenerate = 0;               // signed volume 0, or corners repeated
  std::size_t bad_indices = 0;              // corners outside the vertex list
  std::size_t unused_vertices = 0;          // vertices no tetrahedron uses
  std::size_t overused_faces = 0;           // faces shared by more than two tetrahedra
  std::size_t untagged_boundary_faces = 0;  // faces of one tetrahedron without a tag
  std::size_t untagged_interfaces = 0;      // faces between two regions without a tag
  std::size_t multiply_tagged_faces = 0;    // faces listed more than once among tagged faces
  std::size_t stray_tagged_faces = 0;       // tagged faces that are no face of any tetrahedron
  std::size_t tagged_interior_faces = 0;    // tagged faces inside one region (not an interface)
  bool molecular_surface_closed = true;     // faces with ids other than outer_boundary
  bool outer_boundary_closed = true;        // faces with id outer_boundary
  bool ok() const {
    return inverted == 0 && degenerate == 0 && bad_indices == 0 && unused_vertices == 0 &&
           overused_faces == 0 && untagged_boundary_faces == 0 && untagged_interfaces == 0 &&
           multiply_tagged_faces == 0 && stray_tagged_faces == 0 && tagged_interior_faces == 0 &&
           molecular_surface_closed && outer_boundary_closed;
  }
};
TetMeshCheck check_tet_mesh(const TetMesh& mesh, int threads = 1);  // the same for any thread count

}  // namespace molmesh
