#include "mesher/volume/atom_cell_index.hpp"

#include <algorithm>
#include <limits>

#include "mesher/core/error.hpp"

namespace molmesh {

AtomCellIndex::AtomCellIndex(const std::vector<Eigen::Vector3d>& centers, double cell_size)
    : cell_size_(cell_size) {
  if (centers.size() >= std::numeric_limits<std::uint32_t>::max())
    throw InputError("too many atoms for one spatial index (" + std::to_string(centers.size()) + ")");
  if (!(cell_size > 0.0)) throw InputError("spatial index cell size must be positive");

  Eigen::Vector3d lower = Eigen::Vector3d::Constant(0.0), upper = lower;
  if (!centers.empty()) {
    lower = upper = centers.front();
    for (const auto& c : centers) {
      lower = lower.cwiseMin(c);
      upper = upper.cwiseMax(c);
    }
  }
  origin_ = lower;
  if (!(upper - lower).allFinite() || !lower.allFinite())
    throw InputError("atom coordinates must be finite to index them");

  // Bound the cell count for sparse inputs (atoms far apart) by coarsening the cells.
  const double max_cells =
      std::min(std::max(double(1 << 21), 8.0 * double(centers.size())), double(1u << 31));
  auto cell_total = [&](double size) {
    double total = 1.0;
    for (int a = 0; a < 3; ++a) total *= std::floor((upper[a] - lower[a]) / size) + 1.0;
    return total;
  };
  while (cell_total(cell_size_) > max_cells) cell_size_ *= 2.0;
  for (int a = 0; a < 3; ++a)
    counts_[a] = static_cast<long>(std::floor((upper[a] - lower[a]) / cell_size_)) + 1;

  const std::size_t cell_count = std::size_t(counts_[0]) * counts_[1] * counts_[2];
  std::vector<std::uint32_t> cell_of(centers.size());
  for (std::size_t n = 0; n < centers.size(); ++n) {
    std::array<long, 3> c{};
    for (int a = 0; a < 3; ++a)
      c[a] = std::min(counts_[a] - 1,
                      static_cast<long>(std::floor((centers[n][a] - origin_[a]) / cell_size_)));
    cell_of[n] = static_cast<std::uint32_t>((std::size_t(c[0]) * counts_[1] + c[1]) * counts_[2] + c[2]);
  }

  cell_start_.assign(cell_count + 1, 0);
  for (auto cell : cell_of) ++cell_start_[cell + 1];
  for (std::size_t c = 0; c < cell_count; ++c) {
    max_atoms_per_cell_ = std::max<std::size_t>(max_atoms_per_cell_, cell_start_[c + 1]);
    cell_start_[c + 1] += cell_start_[c];
  }
  order_.resize(centers.size());
  std::vector<std::uint32_t> fill(cell_start_.begin(), cell_start_.end() - 1);
  for (std::size_t n = 0; n < centers.size(); ++n) order_[fill[cell_of[n]]++] = std::uint32_t(n);
}

}  // namespace molmesh
