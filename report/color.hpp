#pragma once
// An RGB colour with components in [0, 1], and the palette the report images share.

#include <cstddef>

namespace molmesh::report {

struct Color {
  double r = 0.0, g = 0.0, b = 0.0;
};

// Distinguishable colours for categories (chains, series), in order; after eight they repeat
// darker.
Color category_color(std::size_t index);

constexpr Color background_color{1.0, 1.0, 1.0};
constexpr Color ink_color{0.1, 0.1, 0.1};
constexpr Color grid_color{0.87, 0.87, 0.87};

}  // namespace molmesh::report
