#pragma once
// Union-find over the integers 0 .. n-1 (path halving). A set's root is its smallest member, so
// the roots depend on the sets only, not on the order of the joins.

#include <algorithm>
#include <cstddef>
#include <numeric>
#include <vector>

namespace molmesh {

class DisjointSets {
 public:
  explicit DisjointSets(std::size_t n) : parent_(n) { std::iota(parent_.begin(), parent_.end(), std::size_t(0)); }
  std::size_t find(std::size_t x) {
    while (parent_[x] != x) x = parent_[x] = parent_[parent_[x]];
    return x;
  }
  // Returns whether a and b were in different sets.
  bool unite(std::size_t a, std::size_t b) {
    a = find(a);
    b = find(b);
    if (a == b) return false;
    parent_[std::max(a, b)] = std::min(a, b);
    return true;
  }

 private:
  std::vector<std::size_t> parent_;
};

}  // namespace molmesh
