#include "mesher/octree/manifold_labels.hpp"

#include <algorithm>
#include <array>
#include <deque>
#include <functional>
#include <stdexcept>

#include "mesher/core/error.hpp"
#include "mesher/core/sort_unique.hpp"

namespace molmesh {

namespace {

// Components of one label among a cell's corners, joined along the cube's edges.
int corner_components(std::uint8_t mask, bool inside) {
  std::uint8_t left = inside ? mask : std::uint8_t(~mask);
  int components = 0;
  while (left) {
    ++components;
    std::uint8_t front = std::uint8_t(left & -left);
    while (front) {
      left = std::uint8_t(left & ~front);
      std::uint8_t grown = 0;
      for (int c = 0; c < 8; ++c)
        if (front & (1 << c)) grown |= std::uint8_t((1 << (c ^ 1)) | (1 << (c ^ 2)) | (1 << (c ^ 4)));
      front = std::uint8_t(grown & left);
    }
  }
  return components;
}

const std::array<bool, 256>& manifold_table() {
  static const std::array<bool, 256> table = [] {
    std::array<bool, 256> t{};
    for (int mask = 0; mask < 256; ++mask)
      t[mask] = corner_components(std::uint8_t(mask), true) <= 1 && corner_components(std::uint8_t(mask), false) <= 1;
    return t;
  }();
  return table;
}

struct Lattice {
  const GridSpec& spec;
  std::size_t nx, ny, nz;
  explicit Lattice(const GridSpec& s) : spec(s), nx(s.counts[0]), ny(s.counts[1]), nz(s.counts[2]) {}
  std::array<std::size_t, 3> ijk(std::size_t p) const { return {p / (ny * nz), (p / nz) % ny, p % nz}; }
  bool on_boundary(std::size_t p) const {
    const auto [i, j, k] = ijk(p);
    return i == 0 || j == 0 || k == 0 || i == nx - 1 || j == ny - 1 || k == nz - 1;
  }
  // The point at corner c (bit 0 x, 1 y, 2 z) of the cell whose lower corner is point p.
  std::size_t corner(std::size_t p, int c) const {
    return p + ((c & 1) ? ny * nz : 0) + ((c & 2) ? nz : 0) + ((c & 4) ? 1 : 0);
  }
  bool is_cell(std::size_t p) const {
    const auto [i, j, k] = ijk(p);
    return i + 1 < nx && j + 1 < ny && k + 1 < nz;
  }
};

std::uint8_t cell_mask(const Lattice& lattice, const std::vector<std::uint8_t>& labels, std::size_t cell) {
  std::uint8_t mask = 0;
  for (int c = 0; c < 8; ++c)
    if (labels[lattice.corner(cell, c)]) mask |= std::uint8_t(1 << c);
  return mask;
}

// One 6-connected component of the points labelled like `seed`: its size, whether it reaches the
// grid's outer layer and whether it holds a whole cell (eight corners of one cell, which are joined
// along the cube's edges and so lie in one component).
struct Component {
  std::size_t size = 0;
  bool reaches_boundary = false;
  bool holds_a_cell = false;
};

// Calls f(q) for each of the up to six neighbours q of point p along the grid's axes.
template <class F>
void for_each_axis_neighbour(const Lattice& lattice, std::size_t p, F f) {
  const std::size_t strides[3] = {lattice.ny * lattice.nz, lattice.nz, 1};
  const std::size_t counts[3] = {lattice.nx, lattice.ny, lattice.nz};
  const auto position = lattice.ijk(p);
  for (int axis = 0; axis < 3; ++axis) {
    if (position[axis] > 0) f(p - strides[axis]);
    if (position[axis] + 1 < counts[axis]) f(p + strides[axis]);
  }
}

// The walks go breadth first: their queue holds a front through the component, where a depth-first
// stack holds up to 40% of the grid (4jsv's solvent at 1 Å).
using WalkQueue = std::deque<std::size_t>;

// The component of `seed`, its points marked in `seen`.
Component measure_component(const Lattice& lattice, const std::vector<std::uint8_t>& labels, std::size_t seed,
                            std::vector<bool>& seen, WalkQueue& queue) {
  const std::uint8_t label = labels[seed];
  const std::uint8_t all_corners = label ? 0xff : 0x00;
  Component component;
  seen[seed] = true;
  queue.assign(1, seed);
  while (!queue.empty()) {
    const std::size_t p = queue.front();
    queue.pop_front();
    ++component.size;
    component.reaches_boundary = component.reaches_boundary || lattice.on_boundary(p);
    component.holds_a_cell =
        component.holds_a_cell || (lattice.is_cell(p) && cell_mask(lattice, labels, p) == all_corners);
    for_each_axis_neighbour(lattice, p, [&](std::size_t q) {
      if (labels[q] == label && !seen[q]) {
        seen[q] = true;
        queue.push_back(q);
      }
    });
  }
  return component;
}

// Gives the component of `seed` the other label, by a flood fill (a relabelled point no longer
// matches, so it needs no mark).
void relabel_component(const Lattice& lattice, std::vector<std::uint8_t>& labels, std::size_t seed,
                       WalkQueue& queue) {
  const std::uint8_t label = labels[seed];
  labels[seed] = std::uint8_t(1 - label);
  queue.assign(1, seed);
  while (!queue.empty()) {
    const std::size_t p = queue.front();
    queue.pop_front();
    for_each_axis_neighbour(lattice, p, [&](std::size_t q) {
      if (labels[q] == label) {
        labels[q] = std::uint8_t(1 - label);
        queue.push_back(q);
      }
    });
  }
}

// Relabels every component of the points labelled `label` that relabel(component) selects;
// returns the points changed. One bit per point marks the components measured. Relabelling one
// component changes no other (they are apart, and a whole cell lies in one), so the result is
// that of deciding them all first.
template <class Select>
std::size_t relabel_components(const Lattice& lattice, std::vector<std::uint8_t>& labels, std::uint8_t label,
                               Select relabel) {
  std::vector<bool> seen(labels.size(), false);
  WalkQueue queue;
  std::size_t changed = 0;
  for (std::size_t seed = 0; seed < labels.size(); ++seed) {
    if (labels[seed] != label || seen[seed]) continue;
    const Component component = measure_component(lattice, labels, seed, seen, queue);
    if (!relabel(component)) continue;
    relabel_component(lattice, labels, seed, queue);
    changed += component.size;
  }
  return changed;
}

// The model's value at a sample, by its index.
using SampleValue = std::function<double(std::size_t)>;

// The outside corner of a non-manifold cell to take inside (see the header).
int corner_to_join(const Lattice& lattice, const SampleValue& value, std::size_t cell, std::uint8_t mask) {
  int best = -1;
  double best_value = 0.0;
  for (int c = 0; c < 8; ++c) {
    if (mask & (1 << c)) continue;
    const bool beside_inside = (mask & ((1 << (c ^ 1)) | (1 << (c ^ 2)) | (1 << (c ^ 4)))) != 0;
    const std::size_t p = lattice.corner(cell, c);
    if (!beside_inside || lattice.on_boundary(p)) continue;
    const double v = value(p);
    if (best < 0 || v > best_value) {
      best = c;
      best_value = v;
    }
  }
  return best;
}

// Turns outside corners inside until every cell passes cell_is_manifold; returns the corners
// turned.
std::size_t join_until_manifold(const Lattice& lattice, const SampleValue& value, std::vector<std::uint8_t>& labels,
                                std::size_t& repaired_cells) {
  std::vector<std::size_t> pending, repaired;
  for (std::size_t p = 0; p < labels.size(); ++p)
    if (lattice.is_cell(p) && !cell_is_manifold(cell_mask(lattice, labels, p))) pending.push_back(p);
  std::size_t joined = 0;
  while (!pending.empty()) {
    std::sort(pending.begin(), pending.end());
    pending.erase(std::unique(pending.begin(), pending.end()), pending.end());
    std::vector<std::size_t> next;
    for (const std::size_t cell : pending) {
      const std::uint8_t mask = cell_mask(lattice, labels, cell);
      if (cell_is_manifold(mask)) continue;
      repaired.push_back(cell);
      const int c = corner_to_join(lattice, value, cell, mask);
      if (c < 0) throw std::runtime_error("manifold label repair found no corner to join at the grid's boundary");
      const std::size_t p = lattice.corner(cell, c);
      labels[p] = 1;
      ++joined;
      // The cells around p, p being corner 7 - d of the cell at p minus offset d.
      const auto [i, j, k] = lattice.ijk(p);
      for (int d = 0; d < 8; ++d) {
        const std::size_t di = (d & 1) ? 1 : 0, dj = (d & 2) ? 1 : 0, dk = (d & 4) ? 1 : 0;
        if (i < di || j < dj || k < dk) continue;
        const std::size_t around = lattice.spec.index(i - di, j - dj, k - dk);
        if (lattice.is_cell(around)) next.push_back(around);
      }
    }
    pending.swap(next);
  }
  sort_unique(repaired);
  repaired_cells += repaired.size();
  return joined;
}

// Repairs the samples' signs `labels` of a grid `spec` as the header describes; `value` gives the
// model's values where a non-manifold cell chooses its corner.
std::vector<std::uint8_t> repaired_labels(const GridSpec& spec, std::vector<std::uint8_t> labels,
                                          const SampleValue& value, const ManifoldLabelOptions& options,
                                          ManifoldLabelReport* report) {
  const Lattice lattice(spec);
  if (lattice.nx < 2 || lattice.ny < 2 || lattice.nz < 2)
    throw InputError("the sample grid needs at least two points along each axis");
  for (std::size_t p = 0; p < labels.size(); ++p)
    if (labels[p] && lattice.on_boundary(p))
      throw InputError("the sample grid does not enclose the molecule: enlarge its margin");
  ManifoldLabelReport local;
  const std::size_t limit = options.min_component_points;
  local.removed_specks =
      relabel_components(lattice, labels, 1, [&](const Component& c) { return c.size < limit; });
  auto fill_bubbles = [&] {
    return relabel_components(lattice, labels, 0, [&](const Component& c) {
      const bool narrow = options.fill_cavities_without_a_cell && !c.holds_a_cell;
      return !c.reaches_boundary && (options.fill_cavities || c.size < limit || narrow);
    });
  };
  local.filled_bubble_points = fill_bubbles();
  local.joined_points = join_until_manifold(lattice, value, labels, local.repaired_cells);
  // Joining can cut a small bubble off the solvent; filling one keeps every cell manifold, since
  // the outside corners of a manifold cell all belong to one component.
  local.filled_bubble_points += fill_bubbles();
  local.inside_points = std::size_t(std::count(labels.begin(), labels.end(), std::uint8_t(1)));
  if (report) *report = local;
  return labels;
}

}  // namespace

bool cell_is_manifold(std::uint8_t mask) { return manifold_table()[mask]; }

std::vector<std::uint8_t> manifold_inside_labels(const ScalarGrid& samples, double isovalue,
                                                 const ManifoldLabelOptions& options, ManifoldLabelReport* report) {
  return repaired_labels(samples.spec, inside_signs(samples, isovalue), [&](std::size_t p) { return samples.values[p]; },
                         options, report);
}

std::vector<std::uint8_t> manifold_inside_labels(const NarrowBandGrid& samples, const ImplicitModel& model,
                                                 const ManifoldLabelOptions& options, ManifoldLabelReport* report) {
  const GridSpec& spec = samples.spec;
  const std::size_t plane = spec.counts[1] * spec.counts[2];
  std::size_t off_band = 0;
  // Off the band, the sample's plane is sampled again (the last one kept), so that its value is
  // bitwise the dense grid's and the repair's choices are the same.
  std::size_t resampled_plane = spec.counts[0];
  std::vector<double> plane_values;
  const SampleValue value = [&](std::size_t p) {
    if (const std::optional<double> kept = samples.value(p)) return *kept;
    ++off_band;
    const std::size_t i = p / plane;
    if (i != resampled_plane) {
      model.sample_planes(spec, i, i + 1, plane_values, 1);
      resampled_plane = i;
    }
    return plane_values[p % plane];
  };
  std::vector<std::uint8_t> labels = repaired_labels(spec, samples.inside, value, options, report);
  if (report) report->off_band_lookups = off_band;
  return labels;
}

}  // namespace molmesh
