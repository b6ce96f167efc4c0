#pragma once
// Interior and exterior tetrahedral meshes by the primal extraction of paper section 4.2.2, on a
// balanced octree, for the domain of g (eq. 16): the molecule (value >= isovalue) and the solvent
// between the molecular surface and the outer sphere S0.
//
// Construction.
// - Labels. The finest lattice is the sample grid's (spacing h); its points are labelled
//   molecule (repaired as in manifold_labels.hpp), solvent (inside the inner sphere) or outside.
// - Octree. A cube of 2^n finest cells holds the sample grid and S0. Cells with a molecular sign
//   change and every cell meeting a refinement region are at the finest level; cells cutting the
//   inner sphere are at the outer level, whose edge is the largest h 2^k not above outer_cell;
//   the rest grows by balance (balanced_octree.hpp), coarsest halfway between the two surfaces.
// - Inner sphere. The octree contours the sphere 1.5 outer cells inside S0, and one layer of
//   radial prisms (radial_extension.hpp, one layer) joins it to S0, whose vertices are exactly
//   on the sphere. Contouring S0 itself would put a vertex near the faces of every cell S0 clips
//   at a corner, and with it tetrahedra no placement or improvement can open; the inner sphere's
//   vertices need not lie on any sphere, so they stop where their tetrahedra stay good.
// - Minimisers. A cell with sign-change edges on its boundary (a boundary cell) gets one vertex:
//   on the molecular surface, the QEF minimiser of eq. 15 over the exact crossings, projected
//   onto the level set; on the inner sphere, the minimiser over the sphere's crossings. A cell
//   with no sign change gets its centre (the paper's rule for interior cells).
// - Tetrahedra, one set per minimal edge (an edge of a leaf not split by a finer leaf), with
//   the three or four leaves around it in cyclic order, m_0 .. m_{k-1} (Fig. 9):
//   - both ends in one region: (a, b, m_i, m_i+1) for each i, k tetrahedra of that region;
//   - a sign-change edge: the polygon m_0 .. m_{k-1} is a surface quad (cut along its better
//     diagonal, quad_cut_along_02) or triangle, and each end inside the domain is the apex of a
//     pyramid over it, one or two tetrahedra of that end's region. The molecular surface thus
//     separates the molecule's pyramids from the solvent's, and the inner sphere bounds the
//     solvent's.
//   Neighbouring edges' tetrahedra share faces (a, m_i, m_i+1) wherever m_i and m_i+1 are
//   neighbouring leaves, across levels too, so the mesh is conforming; no tetrahedron has more
//   than one face on a surface, since each has a lattice point among its corners.
// - Positions. With every minimiser at its cell's centre the tetrahedra are all positive for any
//   balanced octree (each lies in the wedges of its edge's leaves). From there, lattice points
//   that a molecular crossing passes within surface_clearance of move off it (their pyramids
//   would be flat), then the inner sphere's vertices move towards their minimisers and the prism
//   layer is added. The molecular surface's vertices stay at their cells' centres, for the
//   caller to flow the surface and move them onto it with place_vertices.
//
// Deterministic for any thread count: leaves in Morton order, edges by leaf, all in chunks of
// fixed size.

#include <Eigen/Core>
#include <cstddef>
#include <utility>
#include <vector>

#include "mesher/octree/manifold_labels.hpp"
#include "mesher/octree/vertex_placement.hpp"
#include "mesher/surface/triangle_mesh.hpp"
#include "mesher/tetmesh/radial_extension.hpp"
#include "mesher/tetmesh/tet_mesh.hpp"
#include "mesher/volume/implicit_model.hpp"
#include "mesher/volume/narrow_band_grid.hpp"

namespace molmesh {

struct OctreeMeshOptions {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  // x0, S0's centre
  double outer_radius = 0.0;                         // r0, Å
  double outer_cell = 0.0;                           // Å; the cells cutting the inner sphere (0: 0.2 r0)
  int grading = 1;                                   // cells of each size before the next
  bool mesh_interior = true;
  struct Sphere {
    Eigen::Vector3d center = Eigen::Vector3d::Zero();
    double radius = 0.0;
  };
  std::vector<Sphere> refinement_regions;  // finest cells throughout
  ManifoldLabelOptions labels;
  double singular_value_cutoff = 0.1;  // of the QEF, as in dual contouring
  // Lattice points nearer a surface than this many edge lengths of their sign-change edge move
  // away from it to that distance before the surfaces' vertices are placed.
  double surface_clearance = 0.25;
  int threads = 0;
};


struct OctreeMeshReport {
  int root_level = 0;
  double finest_edge = 0.0, outer_edge = 0.0;                 // Å, cells at the two surfaces
  std::vector<std::pair<double, std::size_t>> leaves_by_edge;  // (edge Å, leaves), ascending
  ManifoldLabelReport labels;
  std::size_t minimal_edges = 0;
  std::size_t molecular_sign_changes = 0, sphere_sign_changes = 0;
  VertexPlacementReport cleared_lattice;         // lattice points moved off the molecular surface
  VertexPlacementReport sphere_placement;        // the inner sphere's vertices towards their minimisers
  RadialExtensionReport sphere_layer;            // the prisms from the inner sphere to S0
  std::size_t sphere_smoothing_moves = 0;        // smooth_sphere_vertices on S0
};

struct OctreePrimalMesh {
  // Valid and positively oriented, the molecular surface's vertices at their cells' centres.
  // Vertices: the molecular surface's first, then the inner sphere's, then lattice points, then
  // interior cells' centres, then S0's (the prism layer's outer corners).
  TetMesh mesh;
  std::size_t surface_vertices = 0;  // mesh vertices [0, surface_vertices)
  std::size_t sphere_vertices = 0;   // then [surface_vertices, surface_vertices + sphere_vertices): inner sphere
  // The molecular faces of `mesh` in their order, on vertices [0, surface_vertices) placed at
  // their targets (the projected minimisers).
  TriangleMesh molecular_surface;
  std::vector<Eigen::Vector3d> sphere_targets;  // per inner-sphere vertex, its minimiser
  OctreeMeshReport report;
};

// The level of the octree's outer cells: the largest k >= 0 with h 2^k not above `outer_cell`.
int octree_outer_level(double h, double outer_cell);

// Meshes the model's domain as described above; `samples` is the model sampled on a grid that
// encloses the molecule (sample_narrow_band: the octree needs the signs everywhere and the values
// only at the surface). Throws InputError where the inner sphere meets the molecule's cells, the
// grid does not enclose the molecule, nothing is inside, or the octree would be too deep.
OctreePrimalMesh octree_primal_mesh(const ImplicitModel& model, const NarrowBandGrid& samples,
                                    const OctreeMeshOptions& options);


}  // namespace molmesh
