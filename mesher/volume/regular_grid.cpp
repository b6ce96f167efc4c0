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

std::size_t sign_change_edges(const GridSpec& spec, const std::vector<std::uint8_t>& inside) {
  const auto& [nx, ny, nz] = spec.counts;
  const std::size_t x_step = ny * nz, y_step = nz;
  std::size_t crossings = 0;
  for (std::size_t i = 0; i < nx; ++i)
    for (std::size_t j = 0; j < ny; ++j)
      for (std::size_t k = 0; k < nz; ++k) {
        const std::size_t p = spec.index(i, j, k);
        if (i + 1 < nx) crossings += inside[p] != inside[p + x_step];
        if (j + 1 < ny) crossings += inside[p] != inside[p + y_step];
        if (k + 1 < nz) crossings += inside[p] != inside[p + 1];
      }
  return crossings;
}

void write_inside_signs(const double* values, std::size_t count, double isovalue, std::uint8_t* signs) {
  for (std::size_t p = 0; p < count; ++p) signs[p] = values[p] >= isovalue ? 1 : 0;
}

std::vector<std::uint8_t> inside_signs(const ScalarGrid& grid, double isovalue) {
  std::vector<std::uint8_t> signs(grid.values.size());
  write_inside_signs(grid.values.data(), grid.values.size(), isovalue, signs.data());
  return signs;
}

}  // namespace molmesh
