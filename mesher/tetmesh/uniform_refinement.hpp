#pragma once
// Uniform refinement and cache-friendly ordering of tetrahedral meshes, for the solver's
// convergence studies. Free of deal.II.
//
// deal.II 9.4's refine_global does not cut the tetrahedra's inner octahedra along their
// shortest diagonals, and its meshes degrade level by level: on a Gmsh shell the smallest
// dihedral angle falls 13.7° → 9.5° → 6.4° over two refinements, and the AMG iteration counts
// rise with it. Cutting each octahedron along its shortest diagonal kept 13.7° at every level
// (tests/test_solvent_mesh.cpp).

#include <Eigen/Core>
#include <map>

#include "mesher/tetmesh/tet_mesh.hpp"

namespace molmesh {

struct CurvedBoundary {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  double radius = 0.0;
};

// Red refinement of `mesh`: each tetrahedron becomes the 4 at its corners and the 4 of its inner
// octahedron cut along the octahedron's shortest diagonal; each tagged face becomes 4 with its
// id; regions carry over.
//
// Inputs:
//   mesh      positively oriented tetrahedra with tagged faces (check_tet_mesh holds)
//   spheres   boundary id -> sphere: midpoints of edges of faces with that id move radially onto
//             the sphere, as a curved boundary refines, except where that would turn a child
//             inside out (a tetrahedron with all four corners on the sphere): those stay on
//             their straight edges
// Output: the refined mesh. The old vertices keep their indices; the 8 children of tetrahedron t
//   are tetrahedra 8t..8t+7 and the 4 children of face f are faces 4f..4f+3, so an ordering of
//   the parent carries over to the children. Throws InputError if `mesh` holds a flat or
//   inverted tetrahedron.
TetMesh refine_uniformly(const TetMesh& mesh, const std::map<int, CurvedBoundary>& spheres = {});

// Reorders `mesh` in place for memory locality: tetrahedra by the Morton code of their
// centroids, vertices by first use in that order, tagged faces by their smallest new vertex.
// Assembly, the AMG set-up and every matrix-vector product touch neighbouring rows together
// afterwards, since deal.II numbers degrees of freedom in cell order. Deterministic: ties keep the
// input order.
void order_for_locality(TetMesh& mesh);

}  // namespace molmesh
