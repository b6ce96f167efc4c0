#include "mesher/tetmesh/pattern_search.hpp"

#include <Eigen/Geometry>
#include <cmath>

#include "mesher/tetmesh/tet_mesh.hpp"

namespace molmesh {

Eigen::Vector3d positive_regular_apex(const std::array<Eigen::Vector3d, 4>& corners, int k) {
  Eigen::Vector3d face[3];
  for (int i = 0, m = 0; i < 4; ++i)
    if (i != k) face[m++] = corners[std::size_t(i)];
  const Eigen::Vector3d centroid = (face[0] + face[1] + face[2]) / 3.0;
  Eigen::Vector3d normal = (face[1] - face[0]).cross(face[2] - face[0]).normalized();
  std::array<Eigen::Vector3d, 4> trial = corners;
  trial[std::size_t(k)] = centroid + normal;
  if (tet_volume6(trial[0], trial[1], trial[2], trial[3]) < 0.0) normal = -normal;
  const double edge = ((face[1] - face[0]).norm() + (face[2] - face[1]).norm() + (face[0] - face[2]).norm()) / 3.0;
  return centroid + normal * (std::sqrt(2.0 / 3.0) * edge);
}

const std::vector<Eigen::Vector3d>& axis_and_diagonal_directions() {
  static const std::vector<Eigen::Vector3d> directions = [] {
    std::vector<Eigen::Vector3d> d;
    for (int axis = 0; axis < 3; ++axis)
      for (double sign : {1.0, -1.0}) d.push_back(sign * Eigen::Vector3d::Unit(axis));
    for (int corner = 0; corner < 8; ++corner)
      d.push_back(Eigen::Vector3d(corner & 1 ? 1 : -1, corner & 2 ? 1 : -1, corner & 4 ? 1 : -1) / std::sqrt(3.0));
    return d;
  }();
  return directions;
}

}  // namespace molmesh
