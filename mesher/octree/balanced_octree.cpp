#include "mesher/octree/balanced_octree.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "mesher/core/sort_unique.hpp"

namespace molmesh {

namespace {

// Cells of one level packed as Morton codes of their coordinates at that level.
using CellSet = std::vector<std::uint64_t>;

std::array<std::int64_t, 3> decode(std::uint64_t code) {
  std::array<std::int64_t, 3> cell{0, 0, 0};
  for (int bit = 0; bit < 21; ++bit)
    for (int a = 0; a < 3; ++a) cell[a] |= std::int64_t((code >> (3 * bit + a)) & 1) << bit;
  return cell;
}

bool contains(const CellSet& cells, std::uint64_t code) { return std::binary_search(cells.begin(), cells.end(), code); }

}  // namespace

BalancedOctree::BalancedOctree(int root_level, const std::vector<Seed>& seeds, int grading) : root_level_(root_level) {
  if (root_level < 1 || root_level > max_octree_root_level)
    throw std::invalid_argument("octree root level " + std::to_string(root_level) + " outside 1.." +
                                std::to_string(max_octree_root_level));
  if (grading < 1) throw std::invalid_argument("octree grading must be at least 1");
  // split[l]: the nodes of level l that have children (l = 1..root_level).
  std::vector<CellSet> split(std::size_t(root_level) + 1);
  split[std::size_t(root_level)].push_back(0);
  for (const Seed& seed : seeds) {
    if (seed.level < 0 || seed.level >= root_level) continue;
    const std::int64_t extent = std::int64_t(1) << (root_level - seed.level);
    bool inside = true;
    for (int a = 0; a < 3; ++a) inside = inside && seed.cell[a] >= 0 && seed.cell[a] < extent;
    if (!inside) continue;
    split[std::size_t(seed.level) + 1].push_back(
        morton_code({seed.cell[0] >> 1, seed.cell[1] >> 1, seed.cell[2] >> 1}));
  }
  for (int level = 1; level < root_level; ++level) {
    CellSet& here = split[std::size_t(level)];
    sort_unique(here);
    const std::int64_t extent = std::int64_t(1) << (root_level - level);
    CellSet& parents = split[std::size_t(level) + 1];
    for (const std::uint64_t code : here) {
      const auto c = decode(code);
      for (std::int64_t dx = -grading; dx <= grading; ++dx)
        for (std::int64_t dy = -grading; dy <= grading; ++dy)
          for (std::int64_t dz = -grading; dz <= grading; ++dz) {
            const std::array<std::int64_t, 3> n{c[0] + dx, c[1] + dy, c[2] + dz};
            if (n[0] < 0 || n[1] < 0 || n[2] < 0 || n[0] >= extent || n[1] >= extent || n[2] >= extent) continue;
            parents.push_back(morton_code({n[0] >> 1, n[1] >> 1, n[2] >> 1}));
          }
    }
  }
  sort_unique(split[std::size_t(root_level)]);

  for (int level = root_level; level >= 1; --level) {
    const CellSet& finer = split[std::size_t(level) - 1];
    for (const std::uint64_t code : split[std::size_t(level)]) {
      const auto c = decode(code);
      for (int child = 0; child < 8; ++child) {
        const std::array<std::int64_t, 3> k{2 * c[0] + (child & 1), 2 * c[1] + ((child >> 1) & 1),
                                            2 * c[2] + ((child >> 2) & 1)};
        if (level - 1 >= 1 && contains(finer, morton_code(k))) continue;
        OctreeCell leaf;
        leaf.level = level - 1;
        for (int a = 0; a < 3; ++a) leaf.lower[a] = k[a] << (level - 1);
        leaves_.push_back(leaf);
      }
    }
  }
  std::vector<std::pair<std::uint64_t, OctreeCell>> ordered;
  ordered.reserve(leaves_.size());
  for (const auto& leaf : leaves_) ordered.emplace_back(morton_code(leaf.lower), leaf);
  std::sort(ordered.begin(), ordered.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
  leaves_.clear();
  leaf_codes_.clear();
  for (const auto& [code, leaf] : ordered) {
    leaf_codes_.push_back(code);
    leaves_.push_back(leaf);
  }
}

int BalancedOctree::leaf_containing(const std::array<std::int64_t, 3>& cell) const {
  const std::int64_t extent = std::int64_t(1) << root_level_;
  for (int a = 0; a < 3; ++a)
    if (cell[a] < 0 || cell[a] >= extent) return -1;
  const auto after = std::upper_bound(leaf_codes_.begin(), leaf_codes_.end(), morton_code(cell));
  return int(after - leaf_codes_.begin()) - 1;
}

int BalancedOctree::leaf_containing(const std::array<std::int64_t, 3>& cell, int near) const {
  const std::int64_t extent = std::int64_t(1) << root_level_;
  for (int a = 0; a < 3; ++a)
    if (cell[a] < 0 || cell[a] >= extent) return -1;
  // The leaf is the last whose code is at most the cell's: bracket it by steps doubling away
  // from `near`, then search the bracket.
  const std::uint64_t code = morton_code(cell);
  const std::ptrdiff_t n = std::ptrdiff_t(leaf_codes_.size());
  std::ptrdiff_t low = std::clamp<std::ptrdiff_t>(near, 0, n - 1), high = low + 1;  // codes[low] <= code < codes[high]
  if (leaf_codes_[std::size_t(low)] <= code) {
    for (std::ptrdiff_t step = 1; high < n && leaf_codes_[std::size_t(high)] <= code; step *= 2) {
      low = high;
      high = std::min(n, high + step);
    }
  } else {
    high = low;
    for (std::ptrdiff_t step = 1; low > 0 && leaf_codes_[std::size_t(low)] > code; step *= 2) {
      high = low;
      low = std::max<std::ptrdiff_t>(0, low - step);
    }
  }
  const auto after = std::upper_bound(leaf_codes_.begin() + low, leaf_codes_.begin() + high, code);
  return int(after - leaf_codes_.begin()) - 1;
}

}  // namespace molmesh
