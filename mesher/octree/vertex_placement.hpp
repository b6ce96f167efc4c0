#pragma once
// Moving chosen vertices of a valid tetrahedral mesh onto target positions without leaving it
// invalid: the octree mesher's lattice points off the surfaces, its inner sphere's vertices
// towards their minimisers, and the molecular surface's vertices onto the flowed surface.
//
// Quality throughout is the volume-length measure q = 6 sqrt(2) V / l_rms^3 (1 for the regular
// tetrahedron, negative for an inverted one). Each tetrahedron has a floor (quality_floor, or
// floor_without_free_corner for one no later improvement can mend), and a move keeps the moving
// vertex's star at its floors, or no further below them than it was, so a valid mesh stays valid.
// Deterministic: vertices go in index order, or in an order with the same result.

#include <Eigen/Core>
#include <cstddef>
#include <vector>

#include "mesher/tetmesh/tet_mesh.hpp"

namespace molmesh {

struct VertexPlacementReport {
  std::size_t vertices = 0;         // asked to move
  std::size_t short_of_target = 0;  // stopped before their target
  double max_shortfall = 0.0;       // Å, largest distance left to a target
  int passes = 0;
  std::size_t untangled = 0;         // put on their targets by untangle_onto_targets
  std::size_t untangling_moves = 0;  // free vertices it moved to make room
};

// q of tetrahedron abcd.
double volume_length_quality(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                             const Eigen::Vector3d& d);

// Moves vertices [first, first + targets.size()) of `mesh` towards their targets, in index order
// and over up to max_passes passes, each as far as its star keeps the floor; a refused
// move is halved up to five times. After each pass the free vertices (fixed_vertices) of the
// tetrahedra around a vertex short of its target move towards the mass centre of their star
// (eq. 23) where the floor allows, which makes room. The passes end early once one (after the
// first) takes fewer than min_pass_progress of the vertices short of their targets onto them.
// Those still short then go to untangle_onto_targets. The passes run on the threads in an
// order that gives the serial loop's result (parallel_in_conflict_order), and so the same mesh
// for any thread count.
struct VertexPlacementOptions {
  double quality_floor = 0.02;
  // The floor of the tetrahedra with no free corner (all four fixed or among the vertices
  // placed), where it is above quality_floor: no improvement after can mend those.
  double floor_without_free_corner = 0.0;
  int max_passes = 30;
  // 0: the passes go on while any vertex moves.
  double min_pass_progress = 0.0;
  int threads = 1;
};
VertexPlacementReport place_vertices(TetMesh& mesh, std::size_t first, const std::vector<Eigen::Vector3d>& targets,
                                     const VertexPlacementOptions& options = {});

// Puts every vertex of [first, first + targets.size()) that is short of its target on it at
// once, which may invert the tetrahedra between it and the lattice beyond, and then moves the
// free vertices of the tetrahedra below their floors (pattern search, raising their star's worst
// q) until none is. Here each tetrahedron has a floor of its own: quality_floor, or its q at the
// call's start where that was lower. This is untangling by local optimisation: the mesh's validity depends on the
// positions only, not on the path there. Where some tetrahedron stays below its floor, the
// targeted vertices among its corners go back and the free ones try again; what still fails
// goes back to where it started, neighbourhood by neighbourhood. Fills report.untangled and
// report.untangling_moves.
void untangle_onto_targets(TetMesh& mesh, std::size_t first, const std::vector<Eigen::Vector3d>& targets,
                           double quality_floor, VertexPlacementReport& report);

// Moves each of `vertices` along its line `directions[i]` (a unit vector) to the point among
// +-reach / 2^k (k = 0 .. 4) from it whose star's smallest dihedral angle is largest, if that
// beats its star's now, and again from there up to four times: where a surface vertex on its
// target leaves a tetrahedron that no improvement mends (the surface thinner than the mesh's
// cells), a step off the surface along its normal lets the mesh be good. Returns the vertices
// that moved, in the order given. The stars are gathered on `threads` threads (0: all cores).
std::vector<int> step_along_lines(TetMesh& mesh, const std::vector<int>& vertices,
                                  const std::vector<Eigen::Vector3d>& directions, double reach, int threads = 1);

// How far vertices [first, first + targets.size()) of `mesh` are from `targets` (passes 0).
VertexPlacementReport placement_shortfall(const TetMesh& mesh, std::size_t first,
                                          const std::vector<Eigen::Vector3d>& targets);

// Laplacian smoothing of vertices [first, first + count) of `mesh`, which lie on the sphere of
// `radius` about `center`: each moves towards the mean of its neighbours on the tagged faces,
// projected back onto the sphere, by the largest of 1, 1/2, 1/4, 1/8 of the way that keeps its
// star's worst q at the floor; up to `sweeps` sweeps in index order. Returns the moves. The
// stars are gathered on `threads` threads (0: all cores).
std::size_t smooth_sphere_vertices(TetMesh& mesh, std::size_t first, std::size_t count, const Eigen::Vector3d& center,
                                   double radius, double quality_floor, int sweeps, int threads = 1);

}  // namespace molmesh
