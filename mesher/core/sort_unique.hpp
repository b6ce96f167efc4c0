#pragma once
// Sorting a vector and dropping its repeated values, the set idiom the mesher uses everywhere.

#include <algorithm>
#include <vector>

namespace molmesh {

// Sorts `values` by operator< and keeps one of each run of equal values.
template <class T>
void sort_unique(std::vector<T>& values) {
  std::sort(values.begin(), values.end());
  values.erase(std::unique(values.begin(), values.end()), values.end());
}

}  // namespace molmesh
