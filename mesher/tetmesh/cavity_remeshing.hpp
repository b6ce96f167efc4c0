#pragma once
// Moving vertices onto their targets where no motion of the mesh around them can: the
// tetrahedra near them are cut out and the cavity tetrahedralised anew (TetGen), with the
// vertices at their targets. Where the octree mesh's lattice lies so that a molecular-surface
// vertex cannot reach the flowed surface without flattening a tetrahedron whatever its free
// neighbours do, a new triangulation of the cavity has room for it.
//
// What stays: the cavity's hull (so the rest of the mesh is untouched and conforms), every
// tagged face inside the cavity (the molecular surface goes through it unchanged but for the
// moved vertices), and every vertex on either. The cavity's other vertices are free ones and
// are dropped; TetGen adds what quality asks for inside. A tetrahedron's region is the one
// across the hull from it, reached without crossing a tagged face.
//
// A cavity is taken only when the result is complete and good: TetGen succeeded, kept every
// input point, left no tagged face out, filled the cavity's volume exactly once, gave every
// part a region that agrees on all its hull faces, and, once the improvement has gone over the
// new tetrahedra (TetGen's points are the only ones free to move), left no tetrahedron below
// min_dihedral_deg (or below the cavity's worst before, where that was lower; a cavity whose
// vertices stay where they are must come out better than it was). Otherwise the cavity stays
// as it was, its vertices where they were. A target beyond the cavity's hull, or one that folds
// the tagged faces onto each other, is refused before TetGen sees it.
//
// Deterministic: cavities are independent and ordered by their first tetrahedron; any thread
// count gives the same mesh.

#include <Eigen/Core>
#include <cstddef>
#include <vector>

#include "mesher/tetmesh/tet_improvement.hpp"
#include "mesher/tetmesh/tet_mesh.hpp"

namespace molmesh {

struct CavityRemeshingOptions {
  int rings = 2;                        // the cavity: the tetrahedra within this many vertex rings
  int max_rings = 3;                    // refused cavities try again with a ring more, up to this
  // The least angle a cavity's new tetrahedra may have, once `polish` has improved them.
  double min_dihedral_deg = 10.0;
  // The improvement of each new cavity on its own (its hull and tagged faces fixed, so only
  // TetGen's points move), before it is judged; no sweeps and no contraction: none.
  TetImprovementOptions polish;
  double max_radius_edge_ratio = 1.4;   // TetGen's quality bounds inside the cavity (switch q)
  double tetgen_min_dihedral_deg = 18.0;
  int threads = 1;                      // cavities meshed at once (0: all cores)
};

struct CavityRemeshingReport {
  std::size_t cavities = 0;             // connected sets of tetrahedra cut out
  std::size_t remeshed = 0;             // of which taken
  std::size_t moved_vertices = 0;       // vertices put on targets other than where they were
  std::size_t removed_tetrahedra = 0, added_tetrahedra = 0;
  std::size_t removed_vertices = 0, added_vertices = 0;
  double min_new_dihedral_deg = 180.0;  // over the cavities taken
  // The vertices of the cavities taken, in the mesh's new numbering, increasing.
  std::vector<int> reworked_vertices;
};

// Puts vertices[i] of `mesh` on targets[i] by remeshing the tetrahedra within options.rings
// rings of it, as described above; the vertices of a cavity refused try again in one with a
// ring more, up to options.max_rings. Returns each old vertex's new index (or -1) in new_index
// (vertices dropped from cavities go; the others keep their order; TetGen's come last).
// leading_unchanged, if given, holds a count of the mesh's first tetrahedra on entry and how
// many of those are left on return: the tetrahedra outside the cavities taken keep their order
// at the front. Throws std::invalid_argument for mismatched inputs or a vertex of no tetrahedron.
CavityRemeshingReport remesh_onto_targets(TetMesh& mesh, const std::vector<int>& vertices,
                                          const std::vector<Eigen::Vector3d>& targets,
                                          const CavityRemeshingOptions& options, std::vector<int>& new_index,
                                          std::size_t* leading_unchanged = nullptr);

}  // namespace molmesh
