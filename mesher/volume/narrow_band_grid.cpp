#include "mesher/volume/narrow_band_grid.hpp"

#include <algorithm>

#include "mesher/core/parallel.hpp"

namespace molmesh {

namespace {

constexpr std::size_t edge = NarrowBandGrid::brick_edge;

std::size_t bricks_along(std::size_t samples) { return (samples + edge - 1) / edge; }

// Brick layers per slab: enough planes for every thread (the sampling splits a slab's planes
// among them), and a few layers at least, so that the passes over the atoms stay few. Any choice
// gives the same samples.
std::size_t layers_per_slab(int threads) { return std::max<std::size_t>(4, std::size_t(resolve_thread_count(threads))); }

std::size_t slab_planes(int threads) { return layers_per_slab(threads) * edge; }

std::size_t slab_count(const GridSpec& grid, int threads) {
  return (grid.counts[0] + slab_planes(threads) - 1) / slab_planes(threads);
}

// The bytes of one slab of doubles.
double slab_bytes(const GridSpec& grid, int threads) {
  return double(std::min(grid.counts[0], slab_planes(threads)) * grid.counts[1] * grid.counts[2]) * sizeof(double);
}

// Samples slab `slab`'s planes into `values` and their signs into `inside` (the whole grid's).
void sample_slab(const ImplicitModel& model, const GridSpec& grid, std::size_t slab, std::vector<double>& values,
                 std::vector<std::uint8_t>& inside, int threads) {
  const std::size_t i_begin = slab * slab_planes(threads);
  const std::size_t i_end = std::min(grid.counts[0], i_begin + slab_planes(threads));
  model.sample_planes(grid, i_begin, i_end, values, threads);
  write_inside_signs(values.data(), values.size(), model.isovalue(),
                     inside.data() + i_begin * grid.counts[1] * grid.counts[2]);
}

// Whether the brick (bi, bj, bk), grown by one sample on every side, holds both signs.
bool brick_closure_has_both_signs(const NarrowBandGrid& grid, std::size_t bi, std::size_t bj, std::size_t bk) {
  const auto& counts = grid.spec.counts;
  const std::size_t brick[3] = {bi, bj, bk};
  std::size_t lo[3], hi[3];
  for (int a = 0; a < 3; ++a) {
    lo[a] = brick[a] * edge == 0 ? 0 : brick[a] * edge - 1;
    hi[a] = std::min(counts[a], (brick[a] + 1) * edge + 1);
  }
  const std::uint8_t first = grid.inside[grid.spec.index(lo[0], lo[1], lo[2])];
  for (std::size_t i = lo[0]; i < hi[0]; ++i)
    for (std::size_t j = lo[1]; j < hi[1]; ++j) {
      const std::uint8_t* row = grid.inside.data() + grid.spec.index(i, j, 0);
      for (std::size_t k = lo[2]; k < hi[2]; ++k)
        if (row[k] != first) return true;
    }
  return false;
}

// Per brick of layer `layer` (bj major), whether it is in the band; the signs must be in up to
// the layer's next plane.
std::vector<char> band_bricks_of_layer(const NarrowBandGrid& grid, std::size_t layer, int threads) {
  const std::size_t by = grid.bricks[1], bz = grid.bricks[2];
  std::vector<char> in_band(by * bz, 0);
  parallel_for_chunks(by, 1, threads, [&](std::size_t begin, std::size_t end) {
    for (std::size_t bj = begin; bj < end; ++bj)
      for (std::size_t bk = 0; bk < bz; ++bk) in_band[bj * bz + bk] = brick_closure_has_both_signs(grid, layer, bj, bk);
  });
  return in_band;
}

// Copies the samples of brick (bj, bk) of the layer whose planes `planes` holds (from the layer's
// first plane, `plane_count` of them) into `brick`; samples beyond the grid stay 0.
void copy_brick_values(const GridSpec& spec, const double* planes, std::size_t plane_count, std::size_t bj,
                       std::size_t bk, double* brick) {
  const std::size_t j_end = std::min(spec.counts[1], (bj + 1) * edge), k_end = std::min(spec.counts[2], (bk + 1) * edge);
  for (std::size_t i = 0; i < plane_count; ++i)
    for (std::size_t j = bj * edge; j < j_end; ++j)
      for (std::size_t k = bk * edge; k < k_end; ++k)
        brick[(i * edge + (j - bj * edge)) * edge + (k - bk * edge)] = planes[(i * spec.counts[1] + j) * spec.counts[2] + k];
}

// Keeps the values of layer `layer`'s band bricks from `planes` (the layer's samples from its
// first plane). Bricks take their slots in order, so the layout is the same for every thread count.
void keep_band_bricks(NarrowBandGrid& grid, std::size_t layer, const double* planes, int threads) {
  const std::vector<char> in_band = band_bricks_of_layer(grid, layer, threads);
  const std::size_t plane_count = std::min(grid.spec.counts[0], (layer + 1) * edge) - layer * edge;
  std::vector<double>& values = grid.band_values[layer];
  values.assign(std::size_t(std::count(in_band.begin(), in_band.end(), 1)) * NarrowBandGrid::brick_samples, 0.0);
  std::size_t slot = 0;
  for (std::size_t bj = 0; bj < grid.bricks[1]; ++bj)
    for (std::size_t bk = 0; bk < grid.bricks[2]; ++bk) {
      if (!in_band[bj * grid.bricks[2] + bk]) continue;
      grid.band_slot[(layer * grid.bricks[1] + bj) * grid.bricks[2] + bk] = std::uint32_t(slot);
      copy_brick_values(grid.spec, planes, plane_count, bj, bk, values.data() + slot++ * NarrowBandGrid::brick_samples);
    }
}

}  // namespace

std::optional<double> NarrowBandGrid::value(std::size_t i, std::size_t j, std::size_t k) const {
  const std::uint32_t slot = band_slot[((i / edge) * bricks[1] + j / edge) * bricks[2] + k / edge];
  if (slot == no_values) return std::nullopt;
  return band_values[i / edge][std::size_t(slot) * brick_samples + ((i % edge) * edge + j % edge) * edge + k % edge];
}

std::optional<double> NarrowBandGrid::value(std::size_t index) const {
  const std::size_t plane = spec.counts[1] * spec.counts[2];
  return value(index / plane, (index % plane) / spec.counts[2], index % spec.counts[2]);
}

std::size_t NarrowBandGrid::bricks_in_band() const {
  std::size_t values = 0;
  for (const auto& layer : band_values) values += layer.size();
  return values / brick_samples;
}

std::size_t NarrowBandGrid::bytes() const {
  std::size_t bytes = inside.capacity() + band_slot.capacity() * sizeof(std::uint32_t);
  for (const auto& layer : band_values) bytes += layer.capacity() * sizeof(double);
  return bytes;
}

NarrowBandGrid sample_narrow_band(const ImplicitModel& model, const GridSpec& grid, int threads) {
  NarrowBandGrid result;
  result.spec = grid;
  for (int a = 0; a < 3; ++a) result.bricks[a] = bricks_along(grid.counts[a]);
  result.inside.assign(grid.size(), 0);
  result.band_slot.assign(result.bricks[0] * result.bricks[1] * result.bricks[2], NarrowBandGrid::no_values);
  result.band_values.resize(result.bricks[0]);
  // A layer's bricks are known to be in the band once the next layer's signs are in, so two
  // slabs of values are held at a time.
  const std::size_t plane = grid.counts[1] * grid.counts[2];
  const std::size_t slabs = slab_count(grid, threads), layers = layers_per_slab(threads);
  std::vector<double> held, sampled;
  for (std::size_t slab = 0; slab <= slabs; ++slab) {
    if (slab < slabs) sample_slab(model, grid, slab, sampled, result.inside, threads);
    if (slab > 0) {
      const std::size_t first_layer = (slab - 1) * layers;
      for (std::size_t layer = first_layer; layer < std::min(result.bricks[0], first_layer + layers); ++layer)
        keep_band_bricks(result, layer, held.data() + (layer - first_layer) * edge * plane, threads);
    }
    held.swap(sampled);
  }
  return result;
}

double narrow_band_bytes_without_values(const GridSpec& grid, int threads) {
  double bricks = 1.0;
  for (int a = 0; a < 3; ++a) bricks *= double(bricks_along(grid.counts[a]));
  return double(grid.size()) + bricks * sizeof(std::uint32_t) + 2.0 * slab_bytes(grid, threads);
}

std::vector<std::uint8_t> sample_signs(const ImplicitModel& model, const GridSpec& grid, int threads) {
  std::vector<std::uint8_t> inside(grid.size(), 0);
  std::vector<double> values;
  for (std::size_t slab = 0; slab < slab_count(grid, threads); ++slab)
    sample_slab(model, grid, slab, values, inside, threads);
  return inside;
}

double sample_signs_bytes(const GridSpec& grid, int threads) {
  return double(grid.size()) + slab_bytes(grid, threads);
}

}  // namespace molmesh
