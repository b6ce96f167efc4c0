#pragma once
// Refusing work that would not fit in memory before it starts, with the estimate in the
// message, instead of failing (or swapping) half-way through.

#include <cstddef>
#include <string>

namespace molmesh {

// Bytes this process may still use: MOLMESH_MEMORY_LIMIT_GB when set (a positive number of
// GB), else the kernel's MemAvailable.
double available_memory_bytes();

// Throws InputError "<what> needs about X GB (<basis>), but only Y GB are available; <fix>"
// when `estimated_bytes` exceeds available_memory_bytes().
void check_memory_budget(const std::string& what, double estimated_bytes, const std::string& basis,
                         const std::string& fix);

// The estimates, from measurements on mache.pqr and 4jsv.pdb (README, Benchmarks).
// A sampled grid: one double per point, and a sign per point for the contouring.
double grid_bytes(std::size_t points);
// TetGen's output at the default sizing: about 21.5 tetrahedra per molecular-surface vertex
// with both regions meshed, 10.5 for the solvent alone.
double estimated_tetrahedra(std::size_t surface_vertices, bool mesh_interior);
// TetGen and the improvement at their peak: 500 bytes per tetrahedron (TetGen's own structures
// and the mesh it returns).
double volume_mesh_bytes(double tetrahedra);

}  // namespace molmesh
