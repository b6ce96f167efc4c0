#pragma once
// Regular (axis-aligned, equally spaced) sample grids and scalar fields on them.
//
// Values are stored with z fastest, then y, then x: the order of OpenDX files written by APBS,
// and the order in which the separable Gaussian kernel is cheapest to accumulate.

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace molmesh {

struct GridSpec {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  // position of sample (0,0,0), Å
  double spacing = 1.0;                              // Å, the same along x, y and z
  std::array<std::size_t, 3> counts{0, 0, 0};        // samples along x, y, z

  std::size_t size() const { return counts[0] * counts[1] * counts[2]; }
  std::size_t index(std::size_t i, std::size_t j, std::size_t k) const {
    return (i * counts[1] + j) * counts[2] + k;
  }
  Eigen::Vector3d point(std::size_t i, std::size_t j, std::size_t k) const {
    return origin + spacing * Eigen::Vector3d(double(i), double(j), double(k));
  }
};

struct ScalarGrid {
  GridSpec spec;
  std::vector<double> values;  // spec.size() samples, z fastest
};

// The signs of `count` samples against `isovalue` into `signs`: 1 at or above it (the molecule's
// side), 0 below.
void write_inside_signs(const double* values, std::size_t count, double isovalue, std::uint8_t* signs);
// The same for a whole grid, in its order.
std::vector<std::uint8_t> inside_signs(const ScalarGrid& grid, double isovalue);

// The grid's edges (neighbouring samples along x, y or z) with one end inside and the other
// outside, from the samples' signs (`inside`, in ScalarGrid's order): the surface's size in
// cells, which the sizes of meshes built on the grid follow.
std::size_t sign_change_edges(const GridSpec& spec, const std::vector<std::uint8_t>& inside);

// Axis-aligned box.
struct Box {
  Eigen::Vector3d lower = Eigen::Vector3d::Zero();
  Eigen::Vector3d upper = Eigen::Vector3d::Zero();
};

// The grid of the given spacing that covers `box` grown by `margin` on every side, with its
// origin on a multiple of the spacing so that grids of the same spacing share sample points.
// Throws InputError when the spacing is not positive or the grid would exceed `max_samples`.
GridSpec grid_covering(const Box& box, double spacing, double margin,
                       std::size_t max_samples = std::size_t(1) << 28);

}  // namespace molmesh
