#pragma once
// A PNG rendering of a molecular surface, each triangle coloured by a category (chain, residue
// class, reactive patch), with a legend: the picture the meshing paper's figures show.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "mesher/molecule/molecule.hpp"
#include "mesher/surface/triangle_mesh.hpp"

namespace molmesh::report {

struct FaceCategories {
  std::vector<int> face_category;   // per triangle, an index into names
  std::vector<std::string> names;   // legend entries
  std::vector<bool> highlighted;    // per name: drawn in the highlight colour (reactive patches)
};

// Categories of the triangles of `mesh` from the atoms its vertices belong to (owners, eq. 10 of
// the meshing paper): by chain where `molecule` has several, otherwise by residue class (acidic,
// basic, polar, apolar, other). A triangle takes the category two of its corners share, else its
// first corner's. Triangles whose face_ids entry is an active-site id (10 + i) form the
// category "reactive patch" instead; face_ids may be empty.
FaceCategories surface_face_categories(const TriangleMesh& mesh, const std::vector<std::size_t>& owners,
                                       const Molecule& molecule, const std::vector<int>& face_ids);

struct SurfaceView {
  Eigen::Vector3d toward_viewer = Eigen::Vector3d::UnitZ();  // direction from the surface to the eye
  int size = 900;  // pixels of the square picture (the legend is added to the right)
  std::string title;
};

// Writes `path` (atomically): an orthographic view of `mesh` along -view.toward_viewer, fitted
// to the picture, with a depth buffer, smooth Lambert shading and 2x2 supersampling. Triangles
// facing away are culled, so `mesh` must be outward oriented.
void write_surface_png(const std::string& path, const TriangleMesh& mesh, const FaceCategories& categories,
                       const SurfaceView& view);

}  // namespace molmesh::report
