#pragma once
// A linear, 2:1-balanced octree over a cube of 2^root_level finest cells per axis: its leaves in
// Morton order, each covering one contiguous range of the Morton curve, so the leaf containing a
// finest cell is found by one binary search.
//
// Construction is bottom-up from seeds: a seed (level l, cell c) must exist as a node, so its
// ancestors are split. Balance: wherever a node of level l is split, every node of level l
// within `grading` cells of it (across faces, edges and corners) must exist, so their parents
// are split too. Then leaves across faces, edges and corners differ by at most one level, and
// with grading g each size keeps at least g cells before the next: the elements grow outward
// from the seeds geometrically, by 2 every g cells.

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "mesher/core/morton_code.hpp"

namespace molmesh {

struct OctreeCell {
  int level = 0;                      // edge 2^level finest cells
  std::array<std::int64_t, 3> lower{};  // finest-cell coordinates of the lower corner
  std::int64_t size() const { return std::int64_t(1) << level; }
};

constexpr int max_octree_root_level = 19;

class BalancedOctree {
 public:
  // Seeds are cells (level and coordinates at that level) that must become nodes.
  struct Seed {
    int level = 0;
    std::array<std::int64_t, 3> cell{};
  };
  BalancedOctree(int root_level, const std::vector<Seed>& seeds, int grading = 1);

  int root_level() const { return root_level_; }
  const std::vector<OctreeCell>& leaves() const { return leaves_; }

  // Index of the leaf containing finest cell `cell`, or -1 outside the root.
  int leaf_containing(const std::array<std::int64_t, 3>& cell) const;
  // The same, searched outward from leaf `near`: a neighbour's cell is mostly close to it along
  // the Morton curve, so this reads a few leaves beside it instead of a path through them all.
  int leaf_containing(const std::array<std::int64_t, 3>& cell, int near) const;

 private:
  int root_level_;
  std::vector<OctreeCell> leaves_;
  std::vector<std::uint64_t> leaf_codes_;  // Morton codes of the leaves' lower corners, ascending
};

}  // namespace molmesh
