#include "mesher/volume/regular_grid.hpp"

#include <cmath>
#include <sstream>

#include "mesher/core/error.hpp"

namespace molmesh {

GridSpec grid_covering(const Box& box, double spacing, double margin, std::size_t max_samples) {
  if (!(spacing > 0.0) || !std::isfinite(spacing))
    throw InputError("grid spacing must be a positive number of Å, got " + std::to_string(spacing));
  GridSpec spec;
  spec.spacing = spacing;
  double samples = 1.0;
  for (int axis = 0; axis < 3; ++axis) {
    const double lower = std::floor((box.lower[axis] - margin) / spacing);
    const double upper = std::ceil((box.upper[axis] + margin) / spacing);
    spec.origin[axis] = lower * spacing;
    const double count = upper - lower + 1.0;
    samples *= count;
    spec.counts[axis] = static_cast<std::size_t>(count);
  }
  if (samples > double(max_samples)) {
    std::ostringstream message;
    message << "a grid of spacing " << spacing << " Å over this structure needs " << samples
            << " samples (" << spec.counts[0] << " x " << spec.counts[1] << " x " << spec.counts[2]
            << "), more than the limit of " << max_samples
            << "; choose a coarser spacing";
    throw InputError(message.str());
  }
  return spec;
}

std::size_t isovalue_crossing_edges(const ScalarGrid& grid, double isovalue) {
  const auto& [nx, ny, nz] = grid.spec.counts;
  const std::size_t x_step = ny * nz, y_step = nz;
  std::size_t crossings = 0;
  for (std::size_t i = 0; i < nx; ++i)
    for (std::size_t j = 0; j < ny; ++j)
      for (std::size_t k = 0; k < nz; ++k) {
        const std::size_t p = grid.spec.index(i, j, k);
        const bool inside = grid.values[p] >= isovalue;
        if (i + 1 < nx) crossings += inside != (grid.values[p + x_step] >= isovalue);
        if (j + 1 < ny) crossings += inside != (grid.values[p + y_step] >= isovalue);
        if (k + 1 < nz) crossings += inside != (grid.values[p + 1] >= isovalue);
      }
  return crossings;
}

}  // namespace molmesh
