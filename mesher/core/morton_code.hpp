#pragma once
// Morton (Z-order) codes of integer 3D coordinates: sorting by them keeps neighbours in space
// near each other in memory, and the cells of an octree node form one contiguous range.

#include <array>
#include <cstdint>

namespace molmesh {

// The low 21 bits of x spread to every third bit.
inline std::uint64_t spread_bits_by_three(std::uint64_t x) {
  x &= 0x1fffff;
  x = (x | x << 32) & 0x1f00000000ffffULL;
  x = (x | x << 16) & 0x1f0000ff0000ffULL;
  x = (x | x << 8) & 0x100f00f00f00f00fULL;
  x = (x | x << 4) & 0x10c30c30c30c30c3ULL;
  x = (x | x << 2) & 0x1249249249249249ULL;
  return x;
}

// Morton code of coordinates in [0, 2^21): x in bit 0, y in bit 1, z in bit 2 of each triple.
inline std::uint64_t morton_code(const std::array<std::int64_t, 3>& cell) {
  return spread_bits_by_three(std::uint64_t(cell[0])) | spread_bits_by_three(std::uint64_t(cell[1])) << 1 |
         spread_bits_by_three(std::uint64_t(cell[2])) << 2;
}

}  // namespace molmesh
