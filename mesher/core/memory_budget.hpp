#pragma once
// Refusing work that would not fit in memory before it starts, with the estimate in the
// message, instead of failing (or swapping) half-way through.

#include <cstddef>
#include <string>
#include <vector>

namespace molmesh {

// Bytes this process may still use: MOLMESH_MEMORY_LIMIT_GB when set (a positive number of
// GB), else the kernel's MemAvailable.
double available_memory_bytes();

// Throws InputError "<what> needs about X GB (<basis>), but only Y GB are available; <fix>"
// when `estimated_bytes` exceeds available_memory_bytes().
void check_memory_budget(const std::string& what, double estimated_bytes, const std::string& basis,
                         const std::string& fix);

// The estimates, from measurements on mache.pqr and 4jsv.pdb (README, Benchmarks).
// A dense sampled grid (molmesh volume's maps): one double per point, and a byte per point for
// what is made of it.
double grid_bytes(std::size_t points);
// The surface from dual contouring through its flow and its files: 1,150 bytes per sign-change
// edge of the grid it is contoured on, on top of 60 MB (molmesh surface's peaks on mache and 4jsv
// at 1 and 0.5 Å, 27,528 to 607,236 edges: within 4% with the grid's signs left out).
double surface_bytes(std::size_t crossing_edges);
// The values a narrow band keeps (narrow_band_grid.hpp): 8 bytes for half the samples. The band's
// bricks held 13-19% of the samples on the shared structures and the five copies of 4jsv at 1 Å.
double narrow_band_values_bytes(std::size_t points);
// Bytes the octree's repair of the samples' signs takes per grid point (manifold_labels.hpp):
// its copy of the signs, a bit per sample for the components and the walks' queues.
double label_repair_bytes(std::size_t points);
// TetGen's output at the default sizing: about 21.5 tetrahedra per molecular-surface vertex
// with both regions meshed, 10.5 for the solvent alone.
double estimated_tetrahedra(std::size_t surface_vertices, bool mesh_interior);
// The tetrahedra a volume bound adds (TetGen's -a, `max_volume` Å³) to a region of `meshed_volume`
// Å³: about 6 times their fewest, meshed_volume / max_volume (mAChE under 200 and 50 Å³, with
// the surface's share above: 12% under and 6% over the count).
double tetrahedra_for_volume_bound(double meshed_volume, double max_volume);
// TetGen and the improvement at their peak: 500 bytes per tetrahedron (TetGen's own structures
// and the mesh it returns).
double volume_mesh_bytes(double tetrahedra);

// What sets the size of the octree's mesh (paper section 4.2.2): finest cells where the
// isosurface crosses the sample grid, graded cells out to S0 in outer cells of edge a, and the
// extension's prisms beyond it.
struct OctreeMeshExtent {
  std::size_t crossing_edges = 0;  // sign_change_edges of the sample grid
  bool mesh_interior = true;
  double outer_radius = 0.0;       // r0, S0's, Å
  double outer_edge = 0.0;         // a, the octree's outer cells', Å
  int extension_layers = 0;        // of prisms from S0 to S1 (0: no extension)
  double finest_edge = 1.0;        // h, the sample grid's spacing, Å
  std::vector<double> refinement_radii;  // Å, of the spheres kept at the finest level throughout
};
// 35.7 tetrahedra per crossing with both regions meshed (19.3 for the solvent alone), 30 per
// 4π r0²/a² for the graded cells, 3 per S0 triangle (about 2.5 per 4π r0²/a²) and layer, and
// for a refinement sphere of radius r, 73 per 4π r²/h² (its grading to the coarser cells around)
// and 1.6 per 4/3 π r³/h³. Measured on crambin, ubiquitin, insulin, barnase, mAChE (at 0.7, 1 and
// 1.5 Å, with outer cells of 4, 8 and 16 Å, and with refinement spheres of 10, 20 and 30 Å),
// 4jsv and five copies of 4jsv.
double estimated_octree_tetrahedra(const OctreeMeshExtent& extent);
double octree_extraction_bytes(double tetrahedra);
// Through the improvement and the writing: 170 bytes per tetrahedron on top of 60 MB (mAChE, 4jsv
// and its five copies at 1 Å peak 11% under to 13% over).
double octree_volume_mesh_bytes(double tetrahedra);
// The same with the improvement in blocks and the .msh written with the tetrahedra on disk
// (molmesh mesh --memory low): 127 bytes per tetrahedron on top of 60 MB (4jsv's peak, 745 MB,
// to 0.01%; the five copies of 4jsv, 3.16 GB, 10% over; both in 8 blocks on two threads).
double octree_low_memory_mesh_bytes(double tetrahedra);

}  // namespace molmesh
