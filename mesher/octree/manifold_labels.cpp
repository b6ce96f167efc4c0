#include "mesher/octree/manifold_labels.hpp"

#include <algorithm>
#include <array>
#include <stdexcept>

#include "mesher/core/error.hpp"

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

// 6-connected components of the points labelled `label`: per point its component (-1 for the
// other label), per component its size and whether it reaches the grid's outer layer.
struct Components {
  std::vector<int> of_point;
  std::vector<std::size_t> size;
  std::vector<char> reaches_boundary;
};

Components label_components(const Lattice& lattice, const std::vector<std::uint8_t>& labels, std::uint8_t label) {
  Components result;
  result.of_point.assign(labels.size(), -1);
  std::vector<std::size_t> stack;
  const std::size_t strides[3] = {lattice.ny * lattice.nz, lattice.nz, 1};
  const std::size_t counts[3] = {lattice.nx, lattice.ny, lattice.nz};
  for (std::size_t seed = 0; seed < labels.size(); ++seed) {
    if (labels[seed] != label || result.of_point[seed] >= 0) continue;
    const int id = int(result.size.size());
    result.size.push_back(0);
    result.reaches_boundary.push_back(0);
    result.of_point[seed] = id;
    stack.assign(1, seed);
    while (!stack.empty()) {
      const std::size_t p = stack.back();
      stack.pop_back();
      ++result.size[id];
      if (lattice.on_boundary(p)) result.reaches_boundary[id] = 1;
      const auto position = lattice.ijk(p);
      for (int axis = 0; axis < 3; ++axis)
        for (int side : {-1, 1}) {
          if ((side < 0 && position[axis] == 0) || (side > 0 && position[axis] + 1 == counts[axis])) continue;
          const std::size_t q = side < 0 ? p - strides[axis] : p + strides[axis];
          if (labels[q] == label && result.of_point[q] < 0) {
            result.of_point[q] = id;
            stack.push_back(q);
          }
        }
    }
  }
  return result;
}

// Per component of `components` (those of `label`), whether it holds a whole cell: the eight
// corners of one cell of the grid. The corners are joined along the cube's edges, so they lie in
// one component.
std::vector<char> components_holding_a_cell(const Lattice& lattice, const std::vector<std::uint8_t>& labels,
                                            const Components& components, std::uint8_t label) {
  std::vector<char> holds(components.size.size(), 0);
  const std::uint8_t all_corners = label ? 0xff : 0x00;
  for (std::size_t p = 0; p < labels.size(); ++p) {
    const int c = components.of_point[p];
    if (c >= 0 && !holds[std::size_t(c)] && lattice.is_cell(p) && cell_mask(lattice, labels, p) == all_corners)
      holds[std::size_t(c)] = 1;
  }
  return holds;
}

// Relabels the components of `components` (those of `label`) that `relabel(c)` selects; returns
// the points changed.
template <class Select>
std::size_t relabel_components(const Components& components, std::vector<std::uint8_t>& labels, std::uint8_t label,
                               Select relabel) {
  std::size_t changed = 0;
  for (std::size_t p = 0; p < labels.size(); ++p) {
    const int c = components.of_point[p];
    if (c >= 0 && relabel(c)) {
      labels[p] = std::uint8_t(1 - label);
      ++changed;
    }
  }
  return changed;
}

// The outside corner of a non-manifold cell to take inside (see the header).
int corner_to_join(const Lattice& lattice, const std::vector<double>& values, std::size_t cell, std::uint8_t mask) {
  int best = -1;
  for (int c = 0; c < 8; ++c) {
    if (mask & (1 << c)) continue;
    const bool beside_inside = (mask & ((1 << (c ^ 1)) | (1 << (c ^ 2)) | (1 << (c ^ 4)))) != 0;
    const std::size_t p = lattice.corner(cell, c);
    if (!beside_inside || lattice.on_boundary(p)) continue;
    if (best < 0 || values[p] > values[lattice.corner(cell, best)]) best = c;
  }
  return best;
}

// Turns outside corners inside until every cell passes cell_is_manifold; returns the corners
// turned.
std::size_t join_until_manifold(const Lattice& lattice, const std::vector<double>& values,
                                std::vector<std::uint8_t>& labels, std::size_t& repaired_cells) {
  std::vector<std::size_t> pending;
  for (std::size_t p = 0; p < labels.size(); ++p)
    if (lattice.is_cell(p) && !cell_is_manifold(cell_mask(lattice, labels, p))) pending.push_back(p);
  std::vector<char> counted(labels.size(), 0);
  std::size_t joined = 0;
  while (!pending.empty()) {
    std::sort(pending.begin(), pending.end());
    pending.erase(std::unique(pending.begin(), pending.end()), pending.end());
    std::vector<std::size_t> next;
    for (const std::size_t cell : pending) {
      const std::uint8_t mask = cell_mask(lattice, labels, cell);
      if (cell_is_manifold(mask)) continue;
      if (!counted[cell]) {
        counted[cell] = 1;
        ++repaired_cells;
      }
      const int c = corner_to_join(lattice, values, cell, mask);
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
  return joined;
}

}  // namespace

bool cell_is_manifold(std::uint8_t mask) { return manifold_table()[mask]; }

std::vector<std::uint8_t> manifold_inside_labels(const ScalarGrid& samples, double isovalue,
                                                 const ManifoldLabelOptions& options, ManifoldLabelReport* report) {
  const Lattice lattice(samples.spec);
  if (lattice.nx < 2 || lattice.ny < 2 || lattice.nz < 2)
    throw InputError("the sample grid needs at least two points along each axis");
  std::vector<std::uint8_t> labels(samples.values.size());
  for (std::size_t p = 0; p < labels.size(); ++p) {
    labels[p] = samples.values[p] >= isovalue ? 1 : 0;
    if (labels[p] && lattice.on_boundary(p))
      throw InputError("the sample grid does not enclose the molecule: enlarge its margin");
  }
  ManifoldLabelReport local;
  const std::size_t limit = options.min_component_points;
  const Components molecule = label_components(lattice, labels, 1);
  local.removed_specks = relabel_components(molecule, labels, 1, [&](int c) { return molecule.size[std::size_t(c)] < limit; });
  auto fill_bubbles = [&] {
    const Components solvent = label_components(lattice, labels, 0);
    const std::vector<char> roomy = options.fill_cavities_without_a_cell
                                        ? components_holding_a_cell(lattice, labels, solvent, 0)
                                        : std::vector<char>{};
    return relabel_components(solvent, labels, 0, [&](int c) {
      const std::size_t k = std::size_t(c);
      const bool narrow = !roomy.empty() && !roomy[k];
      return !solvent.reaches_boundary[k] && (options.fill_cavities || solvent.size[k] < limit || narrow);
    });
  };
  local.filled_bubble_points = fill_bubbles();
  local.joined_points = join_until_manifold(lattice, samples.values, labels, local.repaired_cells);
  // Joining can cut a small bubble off the solvent; filling one keeps every cell manifold, since
  // the outside corners of a manifold cell all belong to one component.
  local.filled_bubble_points += fill_bubbles();
  local.inside_points = std::size_t(std::count(labels.begin(), labels.end(), std::uint8_t(1)));
  if (report) *report = local;
  return labels;
}

}  // namespace molmesh
