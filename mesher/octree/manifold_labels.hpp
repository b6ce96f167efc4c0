#pragma once
// Inside/outside labels of a sampled volume model, repaired so that dual contouring with one
// vertex per grid cell gives a closed 2-manifold: what the octree volume mesher of paper section
// 4.2.2 needs, since it places exactly one vertex (the cell's minimiser) in every cell.
//
// The dual surface is a manifold at a cell's vertex when the cell's sign-change edges form one
// cycle, that is, when its inside corners are connected along the cube's edges and so are its
// outside corners (a face with a checkerboard pattern breaks one of the two). Where a cell fails,
// the grid cannot resolve the neck, tunnel or gap there with one vertex, and a corner outside is
// taken into the molecule: the one next to an inside corner (along a cube edge) with the largest
// model value, the nearest to the surface. Only outside corners turn inside, so the repair ends;
// necks narrower than a cell are joined and gaps narrower than a cell are filled.
//
// Before that, components (6-connected points of one label) of fewer than
// `min_component_points` are relabelled: specks of molecule vanish, bubbles of solvent fill.
// With fill_cavities every solvent component that does not reach the grid's boundary fills;
// with fill_cavities_without_a_cell, every such cavity that holds no whole cell (eight outside
// corners of one cell) fills. Such a cavity is narrower than a cell everywhere, and its flowed
// surface shrinks to needle triangles far below the cell size (five copies of 4jsv at 1 Å have
// one of two samples, at 0.93 and 0.95 of the isovalue, which flowed into a 0.013 Å edge): the
// tetrahedra on them are slivers (0.54° there) that no improvement can open. At 1 Å such a
// cavity could not hold a water molecule either.
// Bubbles left by the repair fill by the same rules (they are solvent).

#include <cstddef>
#include <cstdint>
#include <vector>

#include "mesher/volume/implicit_model.hpp"
#include "mesher/volume/narrow_band_grid.hpp"
#include "mesher/volume/regular_grid.hpp"

namespace molmesh {

struct ManifoldLabelOptions {
  std::size_t min_component_points = 2;
  bool fill_cavities = false;
  bool fill_cavities_without_a_cell = true;
};

struct ManifoldLabelReport {
  std::size_t inside_points = 0;         // after the repair
  std::size_t removed_specks = 0;        // molecule points of small components turned outside
  std::size_t filled_bubble_points = 0;  // solvent points of small, narrow or filled cavities turned inside
  std::size_t joined_points = 0;         // outside corners turned inside for the manifold
  std::size_t repaired_cells = 0;        // cells that failed the manifold test at least once
  std::size_t off_band_lookups = 0;      // values a narrow band lacked, taken from the model
};

// Whether a cell with inside corners `mask` (bit x + 2 y + 4 z for the corner at offset x, y, z)
// is contoured as one disc or not at all.
bool cell_is_manifold(std::uint8_t mask);

// Labels (1 inside, 0 outside) of the samples of `samples` against `isovalue` (inside where
// value >= isovalue), repaired as described above. Every sample on the grid's outer layer must
// lie outside, or InputError is thrown. Deterministic.
std::vector<std::uint8_t> manifold_inside_labels(const ScalarGrid& samples, double isovalue,
                                                 const ManifoldLabelOptions& options = {},
                                                 ManifoldLabelReport* report = nullptr);

// The same from a narrow band's signs and values. Where the repair wanders beyond the band (a
// corner whose brick keeps no value), the value comes from `model`, which samples the corner's
// grid plane again: bitwise the dense grid's value, so the labels are the dense grid's. The report
// counts those lookups.
std::vector<std::uint8_t> manifold_inside_labels(const NarrowBandGrid& samples, const ImplicitModel& model,
                                                 const ManifoldLabelOptions& options = {},
                                                 ManifoldLabelReport* report = nullptr);

}  // namespace molmesh
