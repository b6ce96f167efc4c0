#pragma once
// The implicit solvation volume models share one interface, so the octree, the projection of
// dual-contouring vertices and the error metrics work with any of them. The molecule is the
// region where value(x) >= isovalue().

#include <Eigen/Core>
#include <cstddef>
#include <vector>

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
  ScalarGrid sample(const GridSpec& grid, int threads) const {
    ScalarGrid result{grid, {}};
    sample_planes(grid, 0, grid.counts[0], result.values, threads);
    return result;
  }

  // The samples of the grid's x-planes [i_begin, i_end), i_begin <= i_end <= grid.counts[0], into
  // `planes`, resized to hold them (z fastest, as in ScalarGrid, from plane i_begin). Each sample is bitwise what sample() gives
  // it, whatever the range and the thread count, so a grid can be sampled a slab at a time.
  virtual void sample_planes(const GridSpec& grid, std::size_t i_begin, std::size_t i_end,
                             std::vector<double>& planes, int threads) const = 0;

  // A box outside which the model is below its isovalue.
  virtual Box bounding_box() const = 0;

  // A continuous function whose zero set is the model's surface, positive inside, with its
  // gradient: what edge crossings, normals and projection onto the surface use. For the Gaussian
  // it is G - 1; for the characteristic function, minus the signed distance to the inflated balls.
  virtual double level(const Eigen::Vector3d& x, Eigen::Vector3d& gradient) const = 0;
};

}  // namespace molmesh
