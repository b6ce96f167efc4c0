#pragma once
// A uniform-cell spatial index of atom centres for "which atoms are near x" queries.
//
// Atoms are stored cell by cell (cell-major, then by original index), so a query walks memory
// contiguously. Models keep their per-atom data in the index's storage order (slot order, see
// order()) and visit slots; the visiting order is fixed, which keeps sums deterministic.

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

namespace molmesh {

class AtomCellIndex {
 public:
  AtomCellIndex() = default;

  // Indexes `centers` with cubic cells of side `cell_size` (Å). When far-apart atoms would need
  // more than max(2^21, 8 N) cells, the cell size grows so memory stays bounded.
  AtomCellIndex(const std::vector<Eigen::Vector3d>& centers, double cell_size);

  // order()[slot] is the index into the constructor's `centers` of the atom stored at `slot`.
  const std::vector<std::uint32_t>& order() const { return order_; }

  double cell_size() const { return cell_size_; }
  std::size_t max_atoms_per_cell() const { return max_atoms_per_cell_; }

  // Calls visit(slot) for every atom stored in a cell that meets the cube of half-width
  // `radius` around x: a superset of the atoms within `radius` of x. Callers test the distance.
  template <class Visit>
  void for_each_candidate(const Eigen::Vector3d& x, double radius, Visit&& visit) const {
    std::array<long, 3> lo{}, hi{};
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::max(0L, static_cast<long>(std::floor((x[a] - radius - origin_[a]) / cell_size_)));
      hi[a] = std::min(counts_[a] - 1,
                       static_cast<long>(std::floor((x[a] + radius - origin_[a]) / cell_size_)));
      if (lo[a] > hi[a]) return;
    }
    for (long i = lo[0]; i <= hi[0]; ++i)
      for (long j = lo[1]; j <= hi[1]; ++j) {
        const std::size_t row = (std::size_t(i) * counts_[1] + j) * counts_[2];
        const std::uint32_t first = cell_start_[row + lo[2]];
        const std::uint32_t last = cell_start_[row + hi[2] + 1];
        for (std::uint32_t slot = first; slot < last; ++slot) visit(slot);
      }
  }

 private:
  Eigen::Vector3d origin_ = Eigen::Vector3d::Zero();
  double cell_size_ = 1.0;
  std::array<long, 3> counts_{0, 0, 0};
  std::vector<std::uint32_t> cell_start_;  // CSR offsets, one per cell plus the end
  std::vector<std::uint32_t> order_;
  std::size_t max_atoms_per_cell_ = 0;
};

}  // namespace molmesh
