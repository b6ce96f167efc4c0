#pragma once
// Interpolation of sampled fields at arbitrary points.
//
// Tricubic Catmull-Rom interpolation is C1, reproduces quadratics exactly and needs no
// prefiltering; its gradient is the interpolant's own, so Newton iterations on it converge.
// Points outside the grid take the value of the nearest boundary samples (clamped indices).

#include <Eigen/Core>

#include "mesher/volume/regular_grid.hpp"

namespace molmesh {

class TricubicInterpolant {
 public:
  explicit TricubicInterpolant(const ScalarGrid& grid) : grid_(grid) {}

  double value(const Eigen::Vector3d& x) const;
  double value_and_gradient(const Eigen::Vector3d& x, Eigen::Vector3d& gradient) const;

 private:
  const ScalarGrid& grid_;
};

}  // namespace molmesh
