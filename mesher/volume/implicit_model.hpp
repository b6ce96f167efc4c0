#pragma once
// The implicit solvation volume models share one interface, so the octree, the projection of
// dual-contouring vertices and the error metrics work with any of them. The molecule is the
// region where value(x) >= isovalue().

#include <Eigen/Core>

#include "mesher/volume/regular_grid.hpp"

namespace molmesh {

class ImplicitModel {
 public:
  virtual ~ImplicitModel() = default;

  virtual double isovalue() const = 0;

  // Model value at x.
  virtual double value(const Eigen::Vector3d& x) const = 0;

  // Model value at x; its gradient goes to `gradient`.
  virtual double value_and_gradient(const Eigen::Vector3d& x, Eigen::Vector3d& gradient) const = 0;

  // Samples the model on a grid with up to `threads` threads (0 = all); bitwise the same for
  // every thread count.
  virtual ScalarGrid sample(const GridSpec& grid, int threads) const = 0;

  // A box outside which the model is below its isovalue.
  virtual Box bounding_box() const = 0;

  // A continuous function whose zero set is the model's surface, positive inside, with its
  // gradient: what edge crossings, normals and projection onto the surface use. For the Gaussian
  // it is G - 1; for the characteristic function, minus the signed distance to the inflated balls.
  virtual double level(const Eigen::Vector3d& x, Eigen::Vector3d& gradient) const = 0;
};

}  // namespace molmesh
