#pragma once
// A PNG of a planar cut through a tetrahedral mesh: every tetrahedron the plane crosses, drawn
// as its cross-section (a triangle or a quadrilateral) coloured by region, with its edges. One
// panel shows the whole domain, a second zooms in on the molecule.

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "mesher/tetmesh/tet_mesh.hpp"

namespace molmesh::report {

struct CutPlane {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
};

struct CutView {
  double zoom_radius = 0.0;  // Å about plane.point for the second panel; 0: no second panel
  int panel_size = 700;      // pixels per square panel
  std::string title;
};

// The cross-section of tetrahedron `corners` with the plane: 0, 3 or 4 points in cyclic order.
// A corner exactly on the plane counts as on the positive side.
std::vector<Eigen::Vector3d> tet_plane_section(const std::array<Eigen::Vector3d, 4>& corners, const CutPlane& plane);

// Writes `path` (atomically).
void write_mesh_cut_png(const std::string& path, const TetMesh& mesh, const CutPlane& plane, const CutView& view);

}  // namespace molmesh::report
