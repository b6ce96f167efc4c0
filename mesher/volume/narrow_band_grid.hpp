#pragma once
// A sampled model kept as its sign at every grid point and its values only near its isosurface.
//
// The octree mesher (paper section 4.2.2) needs the model's sign at every sample, but its values
// only where the surface passes, where a cell that one vertex cannot contour takes a corner
// inside (manifold_labels.hpp). So the grid is cut into bricks of brick_edge^3 samples, and a brick
// keeps its values only when the brick grown by one sample on every side holds both signs: then
// both ends of every sign-change edge, and every corner of a cell the surface cuts, have values.
// The grid is sampled a slab of brick layers at a time, and a layer's bricks are kept or dropped
// once the next slab's signs are in, so the dense field never exists: the grid costs 1 byte per
// sample, 4 per brick and 8 per sample of the band's bricks, with two slabs of doubles meanwhile,
// where the dense grid costs 8 bytes per sample.

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include "mesher/volume/implicit_model.hpp"
#include "mesher/volume/regular_grid.hpp"

namespace molmesh {

struct NarrowBandGrid {
  static constexpr std::size_t brick_edge = 4;
  static constexpr std::size_t brick_samples = brick_edge * brick_edge * brick_edge;
  static constexpr std::uint32_t no_values = ~std::uint32_t(0);

  GridSpec spec;
  std::vector<std::uint8_t> inside;         // per sample (ScalarGrid's order): 1 where value >= isovalue
  std::array<std::size_t, 3> bricks{};      // bricks along x, y, z (the last ones may be partial)
  // Per brick (z fastest): its slot among its layer's band bricks, or no_values.
  std::vector<std::uint32_t> band_slot;
  // Per layer of bricks (bricks of one x range): brick_samples values per band brick, z fastest
  // within the brick. Layers are allocated apart so that the band grows without copies.
  std::vector<std::vector<double>> band_values;

  // The sample's value where its brick is in the band; nothing elsewhere.
  std::optional<double> value(std::size_t i, std::size_t j, std::size_t k) const;
  std::optional<double> value(std::size_t index) const;  // by ScalarGrid's index
  std::size_t bricks_in_band() const;
  std::size_t bytes() const;
};

// Samples `model` on `grid` into a narrow band (above) with up to `threads` threads. Every sign
// and every value kept is bitwise what model.sample(grid, threads) gives, and the band is the
// same, for any thread count.
NarrowBandGrid sample_narrow_band(const ImplicitModel& model, const GridSpec& grid, int threads);

// What sample_narrow_band takes besides the band's values: the signs, the bricks' slots and the
// two slabs of doubles it holds while sampling.
double narrow_band_bytes_without_values(const GridSpec& grid, int threads);

// The sign of every sample of `model` on `grid` (1 where value >= isovalue, in ScalarGrid's
// order), sampled a slab at a time: all that dual contouring reads of the grid, at 1 byte per
// sample. Bitwise the signs of model.sample(grid, threads).
std::vector<std::uint8_t> sample_signs(const ImplicitModel& model, const GridSpec& grid, int threads);
// Its memory: the signs and the slab of values being sampled.
double sample_signs_bytes(const GridSpec& grid, int threads);

}  // namespace molmesh
