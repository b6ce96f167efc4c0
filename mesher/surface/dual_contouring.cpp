#include "mesher/surface/dual_contouring.hpp"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <iterator>
#include <limits>
#include <map>
#include <stdexcept>
#include <unordered_map>
#include <utility>
#include <vector>

#include "mesher/core/error.hpp"
#include "mesher/core/parallel.hpp"
#include "mesher/surface/level_set_points.hpp"
#include "mesher/surface/pinched_sheets.hpp"
#include "mesher/surface/self_intersection.hpp"
#include "mesher/surface/valence_three.hpp"
#include "mesher/volume/narrow_band_grid.hpp"

namespace molmesh {

namespace {

constexpr std::size_t planes_per_chunk = 2;

// Crossings by grid edge: key 3 * (index of the edge's lower sample) + axis.
using EdgeCrossings = std::unordered_map<std::size_t, Crossing>;
inline std::size_t edge_key(std::size_t start, int axis) { return 3 * start + std::size_t(axis); }

// The crossing on every sign-change edge of the grid, each computed once although it borders
// four cells. Edges start at every sample; those leaving the grid do not exist.
template <class Inside>
EdgeCrossings all_edge_crossings(const ImplicitModel& model, const GridSpec& grid, const Inside& inside,
                                 int threads) {
  const auto [nx, ny, nz] = grid.counts;
  const std::size_t chunk_count = (nx + planes_per_chunk - 1) / planes_per_chunk;
  std::vector<std::vector<std::pair<std::size_t, Crossing>>> found(chunk_count);
  parallel_for_chunks(nx, planes_per_chunk, threads, [&](std::size_t begin, std::size_t end) {
    auto& list = found[begin / planes_per_chunk];
    for (std::size_t i = begin; i < end; ++i)
      for (std::size_t j = 0; j < ny; ++j)
        for (std::size_t k = 0; k < nz; ++k) {
          const std::array<std::size_t, 3> a{i, j, k};
          for (int axis = 0; axis < 3; ++axis) {
            std::array<std::size_t, 3> b = a;
            if (++b[axis] >= grid.counts[axis]) continue;
            const bool in_a = inside(a[0], a[1], a[2]);
            if (in_a == inside(b[0], b[1], b[2])) continue;
            const Eigen::Vector3d pa = grid.point(a[0], a[1], a[2]), pb = grid.point(b[0], b[1], b[2]);
            list.emplace_back(edge_key(grid.index(i, j, k), axis),
                              in_a ? edge_crossing(model, pa, pb) : edge_crossing(model, pb, pa));
          }
        }
  });
  EdgeCrossings crossings;
  std::size_t total = 0;
  for (const auto& list : found) total += list.size();
  crossings.reserve(total);
  for (auto& list : found) crossings.insert(list.begin(), list.end());
  return crossings;
}

// The four edges of the cube face normal to `normal` on side t (0 or 1), in cyclic order, the
// edge from face corner c to corner c + 1 at position c (corners (0,0), (1,0), (1,1), (0,1) along
// the next two axes). Edge e is parallel to axis e / 4, offset by (e / 2) % 2 along axis + 1 and
// e % 2 along axis + 2.
std::array<int, 4> face_edge_cycle(int normal, int t) {
  const int p = (normal + 1) % 3, q = (normal + 2) % 3;
  return {p * 4 + 0 * 2 + t, q * 4 + t * 2 + 1, p * 4 + 1 * 2 + t, q * 4 + t * 2 + 0};
}

// The surface inside one cell, as sheets: the cell's sign-change edges grouped into cycles. On
// each face, sign-change edges pair up; a face with four (diagonal corners alike) is resolved by
// the asymptotic decider on its bilinear interpolant, which both cells sharing the face apply to
// the same four values, so neighbouring cells agree. Edge e is
// parallel to axis e / 4, offset by (e / 2) % 2 along axis + 1 and e % 2 along axis + 2.
struct CellSheets {
  std::size_t index = 0;
  std::vector<Eigen::Vector3d> vertices;      // one per sheet
  std::vector<Eigen::Vector3d> mass_points;   // of each sheet's crossings, for untangling
  std::array<signed char, 12> sheet_of_edge{};  // -1 for edges without a crossing
};

template <class Inside>
CellSheets cell_sheets(const ImplicitModel& model, const GridSpec& grid, const Inside& inside,
                       const EdgeCrossings& crossings,
                       const std::array<std::size_t, 3>& corner, const DualContouringOptions& options) {
  CellSheets cell;
  cell.index = grid.index(corner[0], corner[1], corner[2]);
  cell.sheet_of_edge.fill(-1);
  auto inside_at = [&](const std::array<int, 3>& offset) {
    return inside(corner[0] + std::size_t(offset[0]), corner[1] + std::size_t(offset[1]),
                  corner[2] + std::size_t(offset[2]));
  };
  auto edge_ends = [](int e) {
    const int axis = e / 4, u = (e / 2) % 2, v = e % 2;
    std::array<int, 3> a{0, 0, 0};
    a[(axis + 1) % 3] = u;
    a[(axis + 2) % 3] = v;
    std::array<int, 3> b = a;
    b[axis] = 1;
    return std::make_pair(a, b);
  };
  std::array<bool, 12> crossed{};
  bool any = false;
  for (int e = 0; e < 12; ++e) {
    const auto [a, b] = edge_ends(e);
    crossed[e] = inside_at(a) != inside_at(b);
    any = any || crossed[e];
  }
  if (!any) return cell;

  // Pair the crossed edges face by face.
  std::array<int, 12> parent{};
  for (int e = 0; e < 12; ++e) parent[e] = e;
  auto find = [&](int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  auto link = [&](int a, int b) { parent[find(a)] = find(b); };
  for (int n = 0; n < 3; ++n)
    for (int t = 0; t < 2; ++t) {
      const int p = (n + 1) % 3, q = (n + 2) % 3;
      // Face corners in cyclic order, and the edge leaving each corner towards the next.
      std::array<std::array<int, 3>, 4> corners{};
      const int pq[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
      for (int c = 0; c < 4; ++c) {
        corners[c][n] = t;
        corners[c][p] = pq[c][0];
        corners[c][q] = pq[c][1];
      }
      const std::array<int, 4> edges = face_edge_cycle(n, t);
      std::array<int, 4> crossing_edges{};
      int count = 0;
      for (int c = 0; c < 4; ++c)
        if (crossed[edges[c]]) crossing_edges[count++] = c;
      if (count == 2) {
        link(edges[crossing_edges[0]], edges[crossing_edges[1]]);
      } else if (count == 4) {
        // The decider needs magnitudes; samples of the characteristic function are all +-0.5,
        // so use the level function at the corners, with the samples' signs. Both cells sharing
        // the face evaluate the same corners, so they still agree.
        std::array<double, 4> v{};
        for (int c = 0; c < 4; ++c) {
          const std::array<int, 3>& o = corners[c];
          Eigen::Vector3d unused;
          const double magnitude = std::abs(model.level(
              grid.point(corner[0] + std::size_t(o[0]), corner[1] + std::size_t(o[1]), corner[2] + std::size_t(o[2])), unused));
          v[c] = inside_at(o) ? magnitude : -std::max(magnitude, 1e-300);
        }
        // Saddle of the bilinear interpolant: inside there means the inside corners connect,
        // so the curves cut off the two outside corners.
        const double saddle = (v[0] * v[2] - v[1] * v[3]) / (v[0] + v[2] - v[1] - v[3]);
        const bool inside_connected = saddle >= 0.0;
        // Edge c joins corner c to corner c + 1; cutting off corner c pairs edges c - 1 and c.
        const int first_cut = (v[0] >= 0.0) == inside_connected ? 1 : 0;
        for (int c = first_cut; c < 4; c += 2) link(edges[(c + 3) % 4], edges[c]);
      }
    }

  // One vertex per sheet: the QEF minimiser of its crossings, projected onto the level set.
  std::array<int, 12> sheet_of_root;
  sheet_of_root.fill(-1);
  std::vector<std::vector<Crossing>> sheets;
  for (int e = 0; e < 12; ++e) {
    if (!crossed[e]) continue;
    const int root = find(e);
    if (sheet_of_root[root] < 0) {
      sheet_of_root[root] = int(sheets.size());
      sheets.emplace_back();
    }
    cell.sheet_of_edge[e] = static_cast<signed char>(sheet_of_root[root]);
    const std::array<int, 3> a = edge_ends(e).first;
    const std::size_t start = grid.index(corner[0] + std::size_t(a[0]), corner[1] + std::size_t(a[1]),
                                         corner[2] + std::size_t(a[2]));
    sheets[sheet_of_root[root]].push_back(crossings.at(edge_key(start, e / 4)));
  }
  const Eigen::Vector3d lower = grid.point(corner[0], corner[1], corner[2]);
  for (const auto& sheet : sheets) {
    Eigen::Vector3d x = qef_minimiser(sheet, lower, grid.spacing, options.singular_value_cutoff);
    if (options.project_onto_level_set) x = project_onto_level_set(model, x, grid.spacing);
    cell.vertices.push_back(x);
    cell.mass_points.push_back(mass_point(sheet));
  }
  return cell;
}

// ---------------------------------------------------------------------------------------------
// Topology-driven subdivision. A grid cell may be split uniformly into 2^d x 2^d x 2^d children
// (d up to max_depth). All corners of all cells lie on a lattice with `steps` = 2^max_depth
// lattice steps per grid spacing. Where cells of different sizes meet, the coarser cell sees its
// faces and edges cut at the finer cells' corners, so each cell's boundary is a closed polygonal
// surface made of square "units" (the faces of the finer of the cells on either side) whose sides
// are split at the corners of every cell around them. Every crossing of the level set lies on one
// minimal segment of that subdivision and is computed once; both cells sharing a unit pair its
// crossings the same way, so the sheets of neighbouring cells match and the dual polygons (one
// per crossed minimal segment, through the cells around it) close up.

using Lattice3 = std::array<std::int64_t, 3>;

// Coarsening levels below the grid plus topology-driven splits below the finest level.
constexpr int max_lattice_depth = 6;
constexpr std::int64_t lattice_steps = std::int64_t(1) << max_lattice_depth;
constexpr int max_topology_depth = 3;
static_assert(max_coarsening_levels + max_topology_depth <= max_lattice_depth);

// The finest level of an adaptive contouring: its grid nests in the coarse one (the coarse
// samples are every 2^levels-th of its samples), and its samples and crossings decide the sign
// of every lattice point and the crossing of every segment it holds, so that the coarse cells
// see what the simplicity test saw.
struct FineLevel {
  GridSpec grid;
  std::vector<std::uint8_t> signs;  // per sample, 1 inside (sample_signs)
  EdgeCrossings crossings;
  int levels = 0;
  std::int64_t steps = lattice_steps;  // lattice steps per fine spacing
  bool inside(std::size_t index) const { return signs[index] != 0; }
};

// A cell of the adaptive subdivision: lower lattice corner and edge length in lattice steps.
struct LeafCell {
  Lattice3 lower{};
  std::int64_t size = 0;
};

// Sheets of one subdivided (or subdivision-bordering) cell, like CellSheets but keyed by the
// minimal segments on its boundary.
struct LeafSheets {
  LeafCell cell;
  std::size_t coarse = 0;                                  // grid index of the enclosing grid cell
  std::vector<std::pair<std::uint64_t, int>> sheet_of_segment;  // sorted by segment key
  struct Segment {
    Lattice3 start;
    int axis;
  };
  std::vector<Segment> crossed;  // the crossed minimal segments on the boundary
  std::vector<Eigen::Vector3d> vertices;
  std::vector<Eigen::Vector3d> mass_points;  // of each sheet's crossings, for untangling
  int first_vertex = 0;

  int sheet(std::uint64_t key) const {
    const auto at = std::lower_bound(sheet_of_segment.begin(), sheet_of_segment.end(),
                                     std::make_pair(key, std::numeric_limits<int>::min()));
    return at != sheet_of_segment.end() && at->first == key ? at->second : -1;
  }
};

class AdaptiveCells {
 public:
  AdaptiveCells(const ImplicitModel& model, const GridSpec& grid, const std::vector<std::uint8_t>& signs,
                const EdgeCrossings& crossings, const std::unordered_map<std::size_t, int>& depth,
                const FineLevel* fine, const DualContouringOptions& options)
      : model_(model), grid_(grid), signs_(signs), crossings_(crossings), depth_(depth), fine_(fine),
        options_(options) {
    for (int a = 0; a < 3; ++a) {
      cells_[a] = std::int64_t(grid.counts[a]) - 1;
      size_[a] = cells_[a] * lattice_steps + 1;
    }
  }

  std::uint64_t index(const Lattice3& p) const {
    return (std::uint64_t(p[0]) * std::uint64_t(size_[1]) + std::uint64_t(p[1])) * std::uint64_t(size_[2]) +
           std::uint64_t(p[2]);
  }
  std::uint64_t segment_key(const Lattice3& start, int axis) const { return 3 * index(start) + std::uint64_t(axis); }

  bool on_grid(const Lattice3& p) const {
    return p[0] % lattice_steps == 0 && p[1] % lattice_steps == 0 && p[2] % lattice_steps == 0;
  }
  bool on_fine_grid(const Lattice3& p) const {
    return fine_ && p[0] % fine_->steps == 0 && p[1] % fine_->steps == 0 && p[2] % fine_->steps == 0;
  }
  std::size_t fine_index(const Lattice3& p) const {
    return fine_->grid.index(std::size_t(p[0] / fine_->steps), std::size_t(p[1] / fine_->steps),
                             std::size_t(p[2] / fine_->steps));
  }
  std::size_t grid_index(const Lattice3& p) const {
    return grid_.index(std::size_t(p[0] / lattice_steps), std::size_t(p[1] / lattice_steps),
                       std::size_t(p[2] / lattice_steps));
  }
  // Grid samples keep the exact coordinates the uniform path uses.
  Eigen::Vector3d point(const Lattice3& p) const {
    if (on_grid(p))
      return grid_.point(std::size_t(p[0] / lattice_steps), std::size_t(p[1] / lattice_steps),
                         std::size_t(p[2] / lattice_steps));
    const double s = 1.0 / double(lattice_steps);
    return grid_.origin + grid_.spacing * Eigen::Vector3d(double(p[0]) * s, double(p[1]) * s, double(p[2]) * s);
  }

  // Children per axis of grid cell c (1 where it is not subdivided or lies outside the grid).
  std::int64_t resolution(const Lattice3& c) const {
    for (int a = 0; a < 3; ++a)
      if (c[a] < 0 || c[a] >= cells_[a]) return 1;
    const auto at = depth_.find(grid_.index(std::size_t(c[0]), std::size_t(c[1]), std::size_t(c[2])));
    return at == depth_.end() ? 1 : std::int64_t(1) << at->second;
  }

  // Resolution of the line piece starting at lattice point p along `axis`: the finest of the grid
  // cells whose closure holds it.
  std::int64_t line_resolution(const Lattice3& p, int axis) const {
    const int u = (axis + 1) % 3, w = (axis + 2) % 3;
    std::int64_t best = 1;
    Lattice3 c{};
    c[axis] = p[axis] / lattice_steps;
    for (std::int64_t du = (p[u] % lattice_steps == 0 ? -1 : 0); du <= 0; ++du)
      for (std::int64_t dw = (p[w] % lattice_steps == 0 ? -1 : 0); dw <= 0; ++dw) {
        c[u] = p[u] / lattice_steps + du;
        c[w] = p[w] / lattice_steps + dw;
        best = std::max(best, resolution(c));
      }
    return best;
  }

  // Resolution of the face with lower corner p normal to `normal`: the finer of the cells on
  // either side.
  std::int64_t face_resolution(const Lattice3& p, int normal) const {
    Lattice3 c{p[0] / lattice_steps, p[1] / lattice_steps, p[2] / lattice_steps};
    std::int64_t best = resolution(c);
    if (p[normal] % lattice_steps == 0) {
      --c[normal];
      best = std::max(best, resolution(c));
    }
    return best;
  }

  // The leaf cell containing the unit lattice cube with lower corner q.
  LeafCell leaf_containing(const Lattice3& q) const {
    const Lattice3 c{q[0] / lattice_steps, q[1] / lattice_steps, q[2] / lattice_steps};
    const std::int64_t size = lattice_steps / resolution(c);
    LeafCell leaf;
    leaf.size = size;
    for (int a = 0; a < 3; ++a) leaf.lower[a] = c[a] * lattice_steps + ((q[a] - c[a] * lattice_steps) / size) * size;
    return leaf;
  }

  double level(const Lattice3& p) {
    const auto [at, added] = level_.try_emplace(index(p), 0.0);
    if (added) {
      Eigen::Vector3d unused;
      at->second = model_.level(point(p), unused);
    }
    return at->second;
  }

  // Grid samples decide their own sign, as in the uniform path, and so do the finest level's;
  // other lattice points use the level function.
  bool inside(const Lattice3& p) {
    if (on_grid(p)) return signs_[grid_index(p)] != 0;
    if (on_fine_grid(p)) return fine_->inside(fine_index(p));
    return level(p) >= 0.0;
  }

  const Crossing& crossing(const Lattice3& start, int axis, std::int64_t length) {
    if (length == lattice_steps && on_grid(start)) return crossings_.at(edge_key(grid_index(start), axis));
    if (fine_ && length == fine_->steps && on_fine_grid(start))
      return fine_->crossings.at(edge_key(fine_index(start), axis));
    // A segment is refined as its neighbours are, so its length is part of the key.
    int log_length = 0;
    while ((std::int64_t(1) << log_length) < length) ++log_length;
    const auto [at, added] = fine_crossings_.try_emplace(8 * segment_key(start, axis) + std::uint64_t(log_length));
    if (added) {
      Lattice3 end = start;
      end[axis] += length;
      const Eigen::Vector3d a = point(start), b = point(end);
      at->second = inside(start) ? edge_crossing(model_, a, b) : edge_crossing(model_, b, a);
    }
    return at->second;
  }

  LeafSheets leaf_sheets(const LeafCell& cell);

 private:
  const ImplicitModel& model_;
  const GridSpec& grid_;
  const std::vector<std::uint8_t>& signs_;
  const EdgeCrossings& crossings_;
  const std::unordered_map<std::size_t, int>& depth_;
  const FineLevel* fine_;
  const DualContouringOptions& options_;
  Lattice3 cells_{}, size_{};
  std::unordered_map<std::uint64_t, double> level_;
  std::unordered_map<std::uint64_t, Crossing> fine_crossings_;
};

// The cell's boundary, unit by unit: each unit's sides are walked corner to corner in cyclic
// order, split at the finer cells' corners, and its crossed segments paired so that the curves
// cut off every run of boundary points of one sign. On a plain square (four points) the sign to
// keep connected is the asymptotic decider's, as in the uniform path; on a square with split
// sides, the sign of the level function at its centre. Both cells sharing a unit see the same
// points, so they pair alike.
LeafSheets AdaptiveCells::leaf_sheets(const LeafCell& cell) {
  LeafSheets result;
  result.cell = cell;
  result.coarse = grid_.index(std::size_t(cell.lower[0] / lattice_steps), std::size_t(cell.lower[1] / lattice_steps),
                              std::size_t(cell.lower[2] / lattice_steps));
  std::vector<std::uint64_t> keys;
  std::vector<int> parent;
  std::unordered_map<std::uint64_t, int> id_of;
  auto id = [&](const Lattice3& start, int axis) {
    const std::uint64_t key = segment_key(start, axis);
    const auto [at, added] = id_of.try_emplace(key, int(keys.size()));
    if (added) {
      keys.push_back(key);
      parent.push_back(int(parent.size()));
      result.crossed.push_back({start, axis});
    }
    return at->second;
  };
  auto find = [&](int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  auto link = [&](int a, int b) { parent[find(a)] = find(b); };

  std::vector<Lattice3> points;
  std::vector<Lattice3> starts;
  std::vector<int> axes;
  std::vector<char> signs;
  for (int normal = 0; normal < 3; ++normal)
    for (int t = 0; t < 2; ++t) {
      const int u = (normal + 1) % 3, w = (normal + 2) % 3;
      Lattice3 base = cell.lower;
      base[normal] += t * cell.size;
      const std::int64_t unit = std::min(cell.size, lattice_steps / face_resolution(base, normal));
      const std::int64_t units = cell.size / unit;
      for (std::int64_t i = 0; i < units; ++i)
        for (std::int64_t j = 0; j < units; ++j) {
          std::array<Lattice3, 4> corners;
          const int uw[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
          for (int c = 0; c < 4; ++c) {
            corners[c] = base;
            corners[c][u] += (i + uw[c][0]) * unit;
            corners[c][w] += (j + uw[c][1]) * unit;
          }
          points.clear();
          starts.clear();
          axes.clear();
          for (int side = 0; side < 4; ++side) {
            const int axis = side % 2 == 0 ? u : w;
            const bool forward = side < 2;
            const Lattice3& from = corners[side];
            const Lattice3& lower = forward ? from : corners[(side + 1) % 4];
            const std::int64_t piece = lattice_steps / line_resolution(lower, axis);
            for (std::int64_t s = 0; s < unit / piece; ++s) {
              Lattice3 p = from;
              p[axis] += (forward ? 1 : -1) * s * piece;
              points.push_back(p);
              Lattice3 start = p;
              if (!forward) start[axis] -= piece;
              starts.push_back(start);
              axes.push_back(axis);
            }
          }
          const std::size_t m = points.size();
          signs.resize(m);
          for (std::size_t k = 0; k < m; ++k) signs[k] = inside(points[k]);
          std::vector<int> crossed_at;
          for (std::size_t k = 0; k < m; ++k)
            if (signs[k] != signs[(k + 1) % m]) crossed_at.push_back(int(k));
          if (crossed_at.empty()) continue;
          std::vector<int> ids;
          for (int k : crossed_at) ids.push_back(id(starts[std::size_t(k)], axes[std::size_t(k)]));
          if (ids.size() == 2) {
            link(ids[0], ids[1]);
            continue;
          }
          bool inside_connected;
          if (m == 4) {
            std::array<double, 4> v{};
            for (int c = 0; c < 4; ++c) {
              const double magnitude = std::abs(level(points[std::size_t(c)]));
              v[c] = signs[std::size_t(c)] ? magnitude : -std::max(magnitude, 1e-300);
            }
            inside_connected = (v[0] * v[2] - v[1] * v[3]) / (v[0] + v[2] - v[1] - v[3]) >= 0.0;
          } else {
            Eigen::Vector3d unused;
            const Eigen::Vector3d centre = 0.5 * (point(corners[0]) + point(corners[2]));
            inside_connected = model_.level(centre, unused) >= 0.0;
          }
          // The run after crossing n is cut off when its sign is the one not kept connected.
          for (std::size_t n = 0; n < ids.size(); ++n) {
            const bool run_inside = signs[(std::size_t(crossed_at[n]) + 1) % m];
            if (run_inside != inside_connected) link(ids[n], ids[(n + 1) % ids.size()]);
          }
        }
    }
  if (keys.empty()) return result;

  std::vector<int> sheet_of_root(keys.size(), -1);
  std::vector<std::vector<Crossing>> sheets;
  for (std::size_t s = 0; s < keys.size(); ++s) {
    const int root = find(int(s));
    if (sheet_of_root[std::size_t(root)] < 0) {
      sheet_of_root[std::size_t(root)] = int(sheets.size());
      sheets.emplace_back();
    }
    const int sheet = sheet_of_root[std::size_t(root)];
    result.sheet_of_segment.emplace_back(keys[s], sheet);
    const auto& segment = result.crossed[s];
    const std::int64_t length = lattice_steps / line_resolution(segment.start, segment.axis);
    sheets[std::size_t(sheet)].push_back(crossing(segment.start, segment.axis, length));
  }
  std::sort(result.sheet_of_segment.begin(), result.sheet_of_segment.end());
  const double h = grid_.spacing * double(cell.size) / double(lattice_steps);
  const Eigen::Vector3d lower = point(cell.lower);
  for (const auto& sheet : sheets) {
    Eigen::Vector3d x = qef_minimiser(sheet, lower, h, options_.singular_value_cutoff);
    if (options_.project_onto_level_set) x = project_onto_level_set(model_, x, h);
    result.vertices.push_back(x);
    result.mass_points.push_back(mass_point(sheet));
  }
  return result;
}

// Vertices at which the mesh is not a closed oriented 2-manifold: the ends of edges not used by
// exactly two triangles in opposite directions, and vertices whose triangles form several fans.
std::vector<int> defective_vertices(const TriangleMesh& mesh) {
  std::vector<std::array<int, 3>> edges;  // low, high, +1/-1 direction
  edges.reserve(3 * mesh.triangles.size());
  for (const auto& t : mesh.triangles)
    for (int c = 0; c < 3; ++c) {
      const int a = t[c], b = t[(c + 1) % 3];
      edges.push_back({std::min(a, b), std::max(a, b), a < b ? 1 : -1});
    }
  std::sort(edges.begin(), edges.end());
  std::vector<char> bad(mesh.vertices.size(), 0);
  for (std::size_t e = 0; e < edges.size();) {
    std::size_t f = e;
    while (f < edges.size() && edges[f][0] == edges[e][0] && edges[f][1] == edges[e][1]) ++f;
    if (f - e != 2 || edges[e][2] == edges[e + 1][2]) bad[std::size_t(edges[e][0])] = bad[std::size_t(edges[e][1])] = 1;
    e = f;
  }
  // Fans: triangles around a vertex joined through the edges they share at it.
  std::vector<std::vector<int>> incident(mesh.vertices.size());
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t)
    for (int c = 0; c < 3; ++c) incident[std::size_t(mesh.triangles[t][c])].push_back(int(t));
  std::vector<std::pair<int, int>> around;
  std::vector<int> parent;
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
    if (bad[v] || incident[v].empty()) continue;
    around.clear();
    parent.resize(incident[v].size());
    for (std::size_t n = 0; n < incident[v].size(); ++n) {
      parent[n] = int(n);
      for (int c : mesh.triangles[std::size_t(incident[v][n])])
        if (c != int(v)) around.emplace_back(c, int(n));
    }
    std::sort(around.begin(), around.end());
    auto find = [&](int x) {
      while (parent[std::size_t(x)] != x) x = parent[std::size_t(x)] = parent[std::size_t(parent[std::size_t(x)])];
      return x;
    };
    for (std::size_t n = 1; n < around.size(); ++n)
      if (around[n].first == around[n - 1].first) parent[std::size_t(find(around[n].second))] = find(around[n - 1].second);
    std::size_t fans = 0;
    for (std::size_t n = 0; n < parent.size(); ++n) fans += find(int(n)) == int(n);
    if (fans > 1) bad[v] = 1;
  }
  std::vector<int> result;
  for (std::size_t v = 0; v < bad.size(); ++v)
    if (bad[v]) result.push_back(int(v));
  return result;
}

// The crossing triangle pairs of `mesh`, searched slab by slab along x on up to `threads`
// threads: a pair's bounding boxes overlap, so some slab holds both triangles. The slabs do not
// depend on the thread count, and the pairs come out sorted.
std::vector<std::pair<std::size_t, std::size_t>> crossing_triangles(const TriangleMesh& mesh, int threads) {
  constexpr std::size_t slab_count = 8;
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  if (mesh.triangles.empty()) return pairs;
  double low = INFINITY, high = -INFINITY;
  for (const auto& v : mesh.vertices) {
    low = std::min(low, v.x());
    high = std::max(high, v.x());
  }
  const double width = (high - low) / double(slab_count);
  std::vector<std::vector<std::pair<std::size_t, std::size_t>>> found(slab_count);
  parallel_for_chunks(slab_count, 1, threads, [&](std::size_t begin, std::size_t) {
    const double from = low + double(begin) * width, to = begin + 1 == slab_count ? high : from + width;
    TriangleMesh slab;
    slab.vertices = mesh.vertices;
    std::vector<std::size_t> global;
    for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
      double lo = INFINITY, hi = -INFINITY;
      for (int c : mesh.triangles[t]) {
        lo = std::min(lo, mesh.vertices[std::size_t(c)].x());
        hi = std::max(hi, mesh.vertices[std::size_t(c)].x());
      }
      if (hi < from || lo > to) continue;
      slab.triangles.push_back(mesh.triangles[t]);
      global.push_back(t);
    }
    for (const auto& [a, b] : self_intersections(slab, std::numeric_limits<std::size_t>::max()))
      found[begin].emplace_back(global[a], global[b]);
  });
  for (const auto& list : found) pairs.insert(pairs.end(), list.begin(), list.end());
  std::sort(pairs.begin(), pairs.end());
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
  return pairs;
}

// Where triangles still cross once subdivision is done, their vertices retreat from the QEF
// minimiser (creases: the concave circles where the characteristic function's balls meet) to the
// mass point of their sheet's crossings projected onto the level set, and where a pair still
// crosses, to the mass point itself, which lies in the convex hull of the crossings inside the
// cell; each round moves only vertices of pairs still crossing. Connectivity is untouched, so the
// mesh stays a closed manifold, and vertices elsewhere keep the QEF's placement. Returns the
// number of vertices moved.
std::size_t untangle_crossing_triangles(TriangleMesh& mesh, const std::vector<Eigen::Vector3d>& mass_points,
                                 const std::vector<double>& cell_edges, const ImplicitModel& model,
                                 const DualContouringOptions& options) {
  constexpr signed char last_retreat = 2;
  std::vector<signed char> retreat(mesh.vertices.size(), 0);
  std::size_t moved_vertices = 0;
  for (;;) {
    const auto pairs = crossing_triangles(mesh, options.threads);
    if (pairs.empty()) return moved_vertices;
    std::vector<int> involved;
    for (const auto& [a, b] : pairs)
      for (int c = 0; c < 3; ++c) {
        involved.push_back(mesh.triangles[a][c]);
        involved.push_back(mesh.triangles[b][c]);
      }
    std::sort(involved.begin(), involved.end());
    involved.erase(std::unique(involved.begin(), involved.end()), involved.end());
    bool moved = false;
    for (const int v : involved) {
      const std::size_t i = std::size_t(v);
      if (retreat[i] == last_retreat) continue;
      moved_vertices += retreat[i] == 0;
      ++retreat[i];
      moved = true;
      const bool project = retreat[i] == 1 && options.project_onto_level_set;
      mesh.vertices[i] = project ? project_onto_level_set(model, mass_points[i], cell_edges[i]) : mass_points[i];
    }
    if (!moved) return moved_vertices;
  }
}

// Adds a quad (in cyclic order) as the two triangles of its better cut, or adds a triangle;
// `flip` reverses.
void add_polygon(TriangleMesh& mesh, std::array<int, 4> q, int corners, bool flip) {
  if (corners == 3) {
    if (flip) std::swap(q[1], q[2]);
    mesh.triangles.push_back({q[0], q[1], q[2]});
    return;
  }
  if (flip) std::swap(q[1], q[3]);
  const auto& p = mesh.vertices;
  const bool take_first = quad_cut_along_02(p[q[0]], p[q[1]], p[q[2]], p[q[3]]);
  if (take_first) {
    mesh.triangles.push_back({q[0], q[1], q[2]});
    mesh.triangles.push_back({q[0], q[2], q[3]});
  } else {
    mesh.triangles.push_back({q[0], q[1], q[3]});
    mesh.triangles.push_back({q[1], q[2], q[3]});
  }
}

// Throws unless every sample on the grid's outer layer lies outside the surface.
void require_enclosed(const GridSpec& grid, const std::vector<std::uint8_t>& signs) {
  const auto [nx, ny, nz] = grid.counts;
  for (std::size_t i = 0; i < nx; ++i)
    for (std::size_t j = 0; j < ny; ++j)
      for (std::size_t k = 0; k < nz; ++k)
        if ((i == 0 || j == 0 || k == 0 || i == nx - 1 || j == ny - 1 || k == nz - 1) && signs[grid.index(i, j, k)])
          throw InputError("the contouring grid does not enclose the surface: enlarge its margin");
}

// Reports the grid's sign-change edges and hands them to options.before_contouring.
void announce_size(const GridSpec& grid, const std::vector<std::uint8_t>& signs, const DualContouringOptions& options,
                   DualContouringReport* report) {
  const std::size_t crossings = sign_change_edges(grid, signs);
  if (report) report->sign_change_edges = crossings;
  if (options.before_contouring) options.before_contouring(crossings);
}

// ---------------------------------------------------------------------------------------------
// Coarsening: the depth at which each coarse cell is contoured, chosen top-down.

// The grids of an adaptive contouring: a coarse grid 2^levels times coarser than `finest`, padded
// by one coarse cell below and two above so that no cell carrying surface lies on its outer layer
// (those are never split), and the finest level nested in it with the same origin.
std::pair<GridSpec, GridSpec> nested_grids(const GridSpec& finest, int levels) {
  const std::size_t ratio = std::size_t(1) << levels;
  GridSpec coarse;
  coarse.spacing = finest.spacing * double(ratio);
  coarse.origin = finest.origin - Eigen::Vector3d::Constant(coarse.spacing);
  for (int a = 0; a < 3; ++a) coarse.counts[a] = (finest.counts[a] - 1 + ratio - 1) / ratio + 3;
  GridSpec fine = coarse;
  fine.spacing = finest.spacing;
  for (int a = 0; a < 3; ++a) fine.counts[a] = (coarse.counts[a] - 1) * ratio + 1;
  return {coarse, fine};
}

// The signs of every 2^levels-th sample of the finest level.
std::vector<std::uint8_t> coarse_signs(const FineLevel& fine, const GridSpec& coarse) {
  const std::size_t ratio = std::size_t(1) << fine.levels;
  std::vector<std::uint8_t> signs(coarse.size());
  for (std::size_t i = 0; i < coarse.counts[0]; ++i)
    for (std::size_t j = 0; j < coarse.counts[1]; ++j)
      for (std::size_t k = 0; k < coarse.counts[2]; ++k)
        signs[coarse.index(i, j, k)] = fine.signs[fine.grid.index(i * ratio, j * ratio, k * ratio)];
  return signs;
}

enum class CellVerdict { no_surface, one_cell, split, split_for_region };

// Signs of the finest level's samples in the closure of a cube of `size` fine spacings.
class CubeSigns {
 public:
  CubeSigns(const FineLevel& fine, const std::array<std::size_t, 3>& lower, std::size_t size)
      : n_(size + 1), inside_(n_ * n_ * n_) {
    for (std::size_t a = 0; a < n_; ++a)
      for (std::size_t b = 0; b < n_; ++b)
        for (std::size_t c = 0; c < n_; ++c)
          inside_[at({a, b, c})] = fine.inside(fine.grid.index(lower[0] + a, lower[1] + b, lower[2] + c));
  }
  std::size_t samples_per_axis() const { return n_; }
  std::size_t at(const std::array<std::size_t, 3>& p) const { return (p[0] * n_ + p[1]) * n_ + p[2]; }
  bool inside(const std::array<std::size_t, 3>& p) const { return inside_[at(p)]; }
  bool both_signs() const {
    const auto first = inside_.front();
    return std::any_of(inside_.begin(), inside_.end(), [&](char x) { return x != first; });
  }

  // Sign changes along the cube edge parallel to `axis` at offsets u, w (0 or 1) along the others.
  int edge_changes(int axis, int u, int w) const {
    std::array<std::size_t, 3> p{};
    p[(axis + 1) % 3] = std::size_t(u) * (n_ - 1);
    p[(axis + 2) % 3] = std::size_t(w) * (n_ - 1);
    int changes = 0;
    bool previous = inside(p);
    for (std::size_t t = 1; t < n_; ++t) {
      p[axis] = t;
      changes += inside(p) != previous;
      previous = inside(p);
    }
    return changes;
  }

  // Whether the face normal to `normal` on side t (0 or 1) is cut by at most one curve: at most
  // two sign changes around its perimeter, and every sample linked to the perimeter through
  // samples of its own sign.
  bool face_has_one_curve(int normal, int t) const {
    const int u = (normal + 1) % 3, w = (normal + 2) % 3;
    const std::size_t last = n_ - 1;
    auto sample = [&](std::size_t x, std::size_t y) {
      std::array<std::size_t, 3> p{};
      p[normal] = std::size_t(t) * last;
      p[u] = x;
      p[w] = y;
      return p;
    };
    std::vector<std::array<std::size_t, 2>> loop;
    for (std::size_t x = 0; x < last; ++x) loop.push_back({x, 0});
    for (std::size_t y = 0; y < last; ++y) loop.push_back({last, y});
    for (std::size_t x = last; x > 0; --x) loop.push_back({x, last});
    for (std::size_t y = last; y > 0; --y) loop.push_back({0, y});
    int changes = 0;
    for (std::size_t m = 0; m < loop.size(); ++m) {
      const auto& a = loop[m];
      const auto& b = loop[(m + 1) % loop.size()];
      changes += inside(sample(a[0], a[1])) != inside(sample(b[0], b[1]));
    }
    if (changes > 2) return false;
    std::vector<char> reached(n_ * n_, 0);
    std::vector<std::array<std::size_t, 2>> stack(loop.begin(), loop.end());
    for (const auto& q : loop) reached[q[0] * n_ + q[1]] = 1;
    while (!stack.empty()) {
      const auto q = stack.back();
      stack.pop_back();
      const bool sign = inside(sample(q[0], q[1]));
      const std::array<std::array<long, 2>, 4> steps{{{1, 0}, {-1, 0}, {0, 1}, {0, -1}}};
      for (const auto& d : steps) {
        const long x = long(q[0]) + d[0], y = long(q[1]) + d[1];
        if (x < 0 || y < 0 || x > long(last) || y > long(last)) continue;
        const std::size_t r = std::size_t(x) * n_ + std::size_t(y);
        if (reached[r] || inside(sample(std::size_t(x), std::size_t(y))) != sign) continue;
        reached[r] = 1;
        stack.push_back({std::size_t(x), std::size_t(y)});
      }
    }
    return std::all_of(reached.begin(), reached.end(), [](char x) { return x != 0; });
  }

  // Whether every sample is linked to the cube's boundary through samples of its own sign (no
  // pocket of one sign enclosed by the other inside the cube).
  bool no_enclosed_pocket() const {
    std::vector<char> reached(inside_.size(), 0);
    std::vector<std::array<std::size_t, 3>> stack;
    const std::size_t last = n_ - 1;
    for (std::size_t a = 0; a < n_; ++a)
      for (std::size_t b = 0; b < n_; ++b)
        for (std::size_t c = 0; c < n_; ++c)
          if (a == 0 || b == 0 || c == 0 || a == last || b == last || c == last) {
            reached[at({a, b, c})] = 1;
            stack.push_back({a, b, c});
          }
    while (!stack.empty()) {
      const auto q = stack.back();
      stack.pop_back();
      for (int axis = 0; axis < 3; ++axis)
        for (int step : {-1, 1}) {
          std::array<std::size_t, 3> r = q;
          if ((step < 0 && r[axis] == 0) || (step > 0 && r[axis] == last)) continue;
          r[axis] = std::size_t(long(r[axis]) + step);
          if (reached[at(r)] || inside(r) != inside(q)) continue;
          reached[at(r)] = 1;
          stack.push_back(r);
        }
    }
    return std::all_of(reached.begin(), reached.end(), [](char x) { return x != 0; });
  }

  // Sheets the cube's own corners give (each face cut by at most one curve, so the crossed
  // edges of every face pair up).
  int corner_sheets() const {
    const std::size_t last = n_ - 1;
    auto corner = [&](int axis, int u, int w, int along) {
      std::array<std::size_t, 3> p{};
      p[axis] = std::size_t(along) * last;
      p[(axis + 1) % 3] = std::size_t(u) * last;
      p[(axis + 2) % 3] = std::size_t(w) * last;
      return inside(p);
    };
    std::array<bool, 12> crossed{};
    for (int e = 0; e < 12; ++e) crossed[e] = corner(e / 4, (e / 2) % 2, e % 2, 0) != corner(e / 4, (e / 2) % 2, e % 2, 1);
    std::array<int, 12> parent{};
    for (int e = 0; e < 12; ++e) parent[e] = e;
    auto find = [&](int x) {
      while (parent[x] != x) x = parent[x] = parent[parent[x]];
      return x;
    };
    for (int normal = 0; normal < 3; ++normal)
      for (int t = 0; t < 2; ++t) {
        const std::array<int, 4> edges = face_edge_cycle(normal, t);
        int first = -1;
        for (int e : edges)
          if (crossed[e]) {
            if (first < 0) first = e;
            else parent[find(e)] = find(first);
          }
      }
    int sheets = 0;
    for (int e = 0; e < 12; ++e) sheets += crossed[e] && find(e) == e;
    return sheets;
  }

 private:
  std::size_t n_;
  std::vector<char> inside_;
};

// Whether the cube of `size` fine spacings at fine-grid corner `lower` may be contoured as one
// cell: simple (one disc of surface that its corners see) and flat within the tolerance.
CellVerdict cube_verdict(const FineLevel& fine, const std::array<std::size_t, 3>& lower, std::size_t size,
                         const DualContouringOptions& options) {
  const CubeSigns signs(fine, lower, size);
  if (!signs.both_signs()) return CellVerdict::no_surface;
  const Eigen::Vector3d low = fine.grid.point(lower[0], lower[1], lower[2]);
  const double edge = fine.grid.spacing * double(size);
  for (const auto& region : options.refinement_regions) {
    const Eigen::Vector3d nearest = region.center.cwiseMax(low).cwiseMin(low + Eigen::Vector3d::Constant(edge));
    if ((nearest - region.center).squaredNorm() <= region.radius * region.radius) return CellVerdict::split_for_region;
  }
  for (int axis = 0; axis < 3; ++axis)
    for (int u = 0; u < 2; ++u)
      for (int w = 0; w < 2; ++w)
        if (signs.edge_changes(axis, u, w) > 1) return CellVerdict::split;
  for (int normal = 0; normal < 3; ++normal)
    for (int t = 0; t < 2; ++t)
      if (!signs.face_has_one_curve(normal, t)) return CellVerdict::split;
  if (!signs.no_enclosed_pocket() || signs.corner_sheets() != 1) return CellVerdict::split;

  std::vector<Crossing> crossings;
  const std::size_t n = signs.samples_per_axis();
  for (std::size_t a = 0; a < n; ++a)
    for (std::size_t b = 0; b < n; ++b)
      for (std::size_t c = 0; c < n; ++c)
        for (int axis = 0; axis < 3; ++axis) {
          std::array<std::size_t, 3> p{a, b, c}, q = p;
          if (++q[axis] >= n || signs.inside(p) == signs.inside(q)) continue;
          const std::size_t start = fine.grid.index(lower[0] + a, lower[1] + b, lower[2] + c);
          crossings.push_back(fine.crossings.at(edge_key(start, axis)));
        }
  const Eigen::Vector3d x = qef_minimiser(crossings, low, edge, options.singular_value_cutoff);
  for (const Crossing& crossing : crossings)
    if (std::abs(crossing.normal.dot(x - crossing.point)) > options.coarsening_tolerance) return CellVerdict::split;
  return CellVerdict::one_cell;
}

// The depth (0 to fine.levels) at which coarse cell `cell` is contoured: the least at which every
// child is one cell or empty. `for_region` tells whether a refinement region forced a split.
int coarse_cell_depth(const FineLevel& fine, const std::array<std::size_t, 3>& cell,
                      const DualContouringOptions& options, bool& for_region) {
  const std::size_t ratio = std::size_t(1) << fine.levels;
  for (int d = 0; d < fine.levels; ++d) {
    const std::size_t children = std::size_t(1) << d, size = ratio >> d;
    bool simple = true;
    for (std::size_t a = 0; a < children && simple; ++a)
      for (std::size_t b = 0; b < children && simple; ++b)
        for (std::size_t c = 0; c < children && simple; ++c) {
          const std::array<std::size_t, 3> lower{cell[0] * ratio + a * size, cell[1] * ratio + b * size,
                                                 cell[2] * ratio + c * size};
          const CellVerdict verdict = cube_verdict(fine, lower, size, options);
          if (verdict == CellVerdict::split_for_region) for_region = true;
          simple = verdict == CellVerdict::no_surface || verdict == CellVerdict::one_cell;
        }
    if (simple) return d;
  }
  return fine.levels;
}

// Coarse cells whose closure holds a sign change of the finest level, sorted.
std::vector<std::size_t> cells_with_surface(const FineLevel& fine, const GridSpec& coarse) {
  const std::size_t ratio = std::size_t(1) << fine.levels;
  const std::size_t ny = fine.grid.counts[1], nz = fine.grid.counts[2];
  std::vector<std::size_t> cells;
  for (const auto& entry : fine.crossings) {
    const int axis = int(entry.first % 3);
    const std::size_t start = entry.first / 3;
    const std::array<std::size_t, 3> p{start / (ny * nz), (start / nz) % ny, start % nz};
    std::array<std::array<std::size_t, 2>, 3> range{};  // coarse indices along each axis
    for (int a = 0; a < 3; ++a) {
      const std::size_t c = p[a] / ratio;
      range[a] = {c, c};
      if (a != axis && p[a] % ratio == 0 && c > 0) range[a][0] = c - 1;
    }
    for (std::size_t i = range[0][0]; i <= range[0][1]; ++i)
      for (std::size_t j = range[1][0]; j <= range[1][1]; ++j)
        for (std::size_t k = range[2][0]; k <= range[2][1]; ++k)
          if (i + 1 < coarse.counts[0] && j + 1 < coarse.counts[1] && k + 1 < coarse.counts[2])
            cells.push_back(coarse.index(i, j, k));
  }
  std::sort(cells.begin(), cells.end());
  cells.erase(std::unique(cells.begin(), cells.end()), cells.end());
  return cells;
}

// The initial depth of every coarse cell the surface crosses below the top level.
std::unordered_map<std::size_t, int> coarsening_depths(const FineLevel& fine, const GridSpec& coarse,
                                                       const DualContouringOptions& options,
                                                       std::size_t& refined_for_regions) {
  const std::vector<std::size_t> cells = cells_with_surface(fine, coarse);
  std::vector<int> depths(cells.size(), 0);
  std::vector<char> for_region(cells.size(), 0);
  const std::size_t cy = coarse.counts[1], cz = coarse.counts[2];
  parallel_for_chunks(cells.size(), 256, options.threads, [&](std::size_t begin, std::size_t end) {
    for (std::size_t n = begin; n < end; ++n) {
      const std::size_t cell = cells[n];
      bool region = false;
      depths[n] = coarse_cell_depth(fine, {cell / (cy * cz), (cell / cz) % cy, cell % cz}, options, region);
      for_region[n] = region;
    }
  });
  std::unordered_map<std::size_t, int> depth;
  refined_for_regions = 0;
  for (std::size_t n = 0; n < cells.size(); ++n) {
    if (depths[n] > 0) depth.emplace(cells[n], depths[n]);
    refined_for_regions += for_region[n] != 0;
  }
  return depth;
}

// Raises depths until any two cells that carry surface and share a face, edge or corner differ
// by one level at most, so that cell sizes grade 2:1 along the surface instead of a coarse
// cell's vertex fanning out to a row of much finer ones. `carrying` is sorted. Raising is
// always safe (finer cells see at least as much), and the least balanced depths are unique, so
// the order of the work does not matter.
void balance_depths(std::unordered_map<std::size_t, int>& depth, const GridSpec& grid,
                    const std::vector<std::size_t>& carrying) {
  const auto [nx, ny, nz] = grid.counts;
  std::vector<std::size_t> work;
  for (const auto& [cell, d] : depth)
    if (d >= 2) work.push_back(cell);
  std::sort(work.begin(), work.end());
  while (!work.empty()) {
    const std::size_t cell = work.back();
    work.pop_back();
    const int d = depth.at(cell);
    const std::size_t i = cell / (ny * nz), j = (cell / nz) % ny, k = cell % nz;
    for (int n = 0; n < 27; ++n) {
      const std::size_t a = i + std::size_t(n / 9) - 1, b = j + std::size_t((n / 3) % 3) - 1, c = k + std::size_t(n % 3) - 1;
      if (a == 0 || b == 0 || c == 0 || a + 2 >= nx || b + 2 >= ny || c + 2 >= nz) continue;  // never split
      const std::size_t neighbour = grid.index(a, b, c);
      if (!std::binary_search(carrying.begin(), carrying.end(), neighbour)) continue;
      int& other = depth[neighbour];
      if (other >= d - 1) continue;
      other = d - 1;
      if (other >= 2) work.push_back(neighbour);
    }
  }
  for (auto at = depth.begin(); at != depth.end();) at = at->second == 0 ? depth.erase(at) : std::next(at);
}

// Dual contouring on `grid` (the coarse grid of an adaptive contouring, with its finest level
// `fine`, or the only grid when `fine` is null) from the subdivision depths `depth`, refined
// further where the topology asks for it.
TriangleMesh contour_cells(const ImplicitModel& model, const GridSpec& grid, const std::vector<std::uint8_t>& signs,
                           std::unordered_map<std::size_t, int> depth, const FineLevel* fine,
                           const DualContouringOptions& options, DualContouringReport* report) {
  const auto [nx, ny, nz] = grid.counts;
  auto inside = [&](std::size_t i, std::size_t j, std::size_t k) { return signs[grid.index(i, j, k)] != 0; };
  // Each cell the surface crosses gets one vertex per sheet of surface inside it (see
  // cell_sheets); cells are indexed like their lower corner.
  const EdgeCrossings crossings = all_edge_crossings(model, grid, inside, options.threads);
  const std::size_t chunk_count = (nx - 1 + planes_per_chunk - 1) / planes_per_chunk;
  std::vector<std::vector<CellSheets>> chunk_cells(chunk_count);
  parallel_for_chunks(nx - 1, planes_per_chunk, options.threads, [&](std::size_t begin, std::size_t end) {
    auto& cells = chunk_cells[begin / planes_per_chunk];
    for (std::size_t i = begin; i < end; ++i)
      for (std::size_t j = 0; j + 1 < ny; ++j)
        for (std::size_t k = 0; k + 1 < nz; ++k) {
          CellSheets cell = cell_sheets(model, grid, inside, crossings, {i, j, k}, options);
          if (!cell.vertices.empty()) cells.push_back(std::move(cell));
        }
  });

  // Subdivision depth of the grid cells split so far, and the cells whose sheets must be found
  // on a subdivided boundary: the split cells and every cell sharing a face, edge or corner
  // with one. All other ("plain") cells keep the uniform path's sheets and quads.
  const int levels = fine ? fine->levels : 0;
  const int max_depth = levels + std::clamp(options.max_subdivision_depth, 0, max_topology_depth);
  // Cells carrying surface: those with vertices on the coarse grid and those the finest level
  // showed surface in. Only adaptive contouring grades them; the uniform path stays as it was.
  std::vector<std::size_t> carrying;
  if (levels > 0) {
    for (const auto& cells : chunk_cells)
      for (const auto& cell : cells) carrying.push_back(cell.index);
    for (const auto& entry : depth) carrying.push_back(entry.first);
    std::sort(carrying.begin(), carrying.end());
    carrying.erase(std::unique(carrying.begin(), carrying.end()), carrying.end());
    balance_depths(depth, grid, carrying);
  }
  AdaptiveCells adaptive(model, grid, signs, crossings, depth, fine, options);
  // Sign-change grid edges in grid order (key order), so that quads come out in the same order
  // whatever the rounds.
  std::vector<std::size_t> crossed_edges;
  crossed_edges.reserve(crossings.size());
  for (const auto& entry : crossings) crossed_edges.push_back(entry.first);
  std::sort(crossed_edges.begin(), crossed_edges.end());
  TriangleMesh mesh;
  std::vector<Eigen::Vector3d> mass_point_of_vertex;
  std::vector<double> cell_edge_of_vertex;  // Å
  std::unordered_map<std::size_t, std::pair<std::array<int, 27>, std::vector<LeafSheets>>> leaf_cache;
  for (int round = 0;; ++round) {
    std::vector<std::size_t> subdivided;  // sorted grid indices of non-plain cells
    for (const auto& [cell, d] : depth) {
      const std::size_t i = cell / (ny * nz), j = (cell / nz) % ny, k = cell % nz;
      for (int di = -1; di <= 1; ++di)
        for (int dj = -1; dj <= 1; ++dj)
          for (int dk = -1; dk <= 1; ++dk)
            subdivided.push_back(grid.index(i + std::size_t(di), j + std::size_t(dj), k + std::size_t(dk)));
    }
    std::sort(subdivided.begin(), subdivided.end());
    subdivided.erase(std::unique(subdivided.begin(), subdivided.end()), subdivided.end());
    auto plain = [&](std::size_t cell) { return !std::binary_search(subdivided.begin(), subdivided.end(), cell); };

    // Vertices numbered cell by cell in grid order, then leaf by leaf of the non-plain cells,
    // whatever the thread count.
    mesh = TriangleMesh();
    mass_point_of_vertex.clear();
    cell_edge_of_vertex.clear();
    std::vector<std::size_t> coarse_of_vertex;
    std::unordered_map<std::size_t, std::pair<int, std::array<signed char, 12>>> sheets_of;
    for (auto& cells : chunk_cells)
      for (auto& cell : cells) {
        if (!plain(cell.index)) continue;
        sheets_of.emplace(cell.index, std::make_pair(int(mesh.vertices.size()), cell.sheet_of_edge));
        mesh.vertices.insert(mesh.vertices.end(), cell.vertices.begin(), cell.vertices.end());
        mass_point_of_vertex.insert(mass_point_of_vertex.end(), cell.mass_points.begin(), cell.mass_points.end());
        cell_edge_of_vertex.insert(cell_edge_of_vertex.end(), cell.vertices.size(), grid.spacing);
        coarse_of_vertex.insert(coarse_of_vertex.end(), cell.vertices.size(), cell.index);
      }
    std::vector<LeafSheets> leaves;
    std::unordered_map<std::uint64_t, std::size_t> leaf_at;  // by lattice index of the lower corner
    for (std::size_t cell : subdivided) {
      const Lattice3 c{std::int64_t(cell / (ny * nz)), std::int64_t((cell / nz) % ny), std::int64_t(cell % nz)};
      // A cell's leaves depend only on its own depth and its neighbours': reuse them from the
      // previous round when none of these changed.
      std::array<int, 27> around{};
      for (int n = 0; n < 27; ++n) {
        const Lattice3 d{c[0] + n / 9 - 1, c[1] + (n / 3) % 3 - 1, c[2] + n % 3 - 1};
        around[std::size_t(n)] = int(adaptive.resolution(d));
      }
      auto& cached = leaf_cache[cell];
      if (cached.first != around || cached.second.empty()) {
        cached.first = around;
        cached.second.clear();
        const std::int64_t n = adaptive.resolution(c), size = lattice_steps / n;
        for (std::int64_t a = 0; a < n; ++a)
          for (std::int64_t b = 0; b < n; ++b)
            for (std::int64_t e = 0; e < n; ++e) {
              LeafCell leaf;
              leaf.size = size;
              leaf.lower = {c[0] * lattice_steps + a * size, c[1] * lattice_steps + b * size,
                            c[2] * lattice_steps + e * size};
              LeafSheets sheets = adaptive.leaf_sheets(leaf);
              if (!sheets.vertices.empty()) cached.second.push_back(std::move(sheets));
            }
        // An empty list would be recomputed every round; an empty leaf marks it as done.
        if (cached.second.empty()) cached.second.emplace_back();
      }
      for (const LeafSheets& cached_leaf : cached.second) {
        if (cached_leaf.vertices.empty()) continue;
        LeafSheets sheets = cached_leaf;
        sheets.first_vertex = int(mesh.vertices.size());
        mesh.vertices.insert(mesh.vertices.end(), sheets.vertices.begin(), sheets.vertices.end());
        mass_point_of_vertex.insert(mass_point_of_vertex.end(), sheets.mass_points.begin(), sheets.mass_points.end());
        cell_edge_of_vertex.insert(cell_edge_of_vertex.end(), sheets.vertices.size(),
                                   grid.spacing * double(sheets.cell.size) / double(lattice_steps));
        coarse_of_vertex.insert(coarse_of_vertex.end(), sheets.vertices.size(), cell);
        leaf_at.emplace(adaptive.index(sheets.cell.lower), leaves.size());
        leaves.push_back(std::move(sheets));
      }
    }
    auto vertex_on = [&](std::size_t cell, int local_edge) {
      const auto& [first, sheet_of_edge] = sheets_of.at(cell);
      return first + sheet_of_edge[local_edge];
    };

    // One quad per sign-change grid edge between four plain cells, in the cyclic order whose
    // right-hand normal is +axis; reversed when the outside lies at the edge's lower end.
    // Boundary samples are outside, so an edge crossing the surface has its other two indices
    // inside the grid and four cells around.
    const int offsets[4][2] = {{-1, -1}, {0, -1}, {0, 0}, {-1, 0}};
    for (const std::size_t key : crossed_edges) {
      const int axis = int(key % 3);
      const std::size_t start = key / 3, i = start / (ny * nz), j = (start / nz) % ny, k = start % nz;
      // Cells around the edge: offsets (-1 or 0) along the two other axes, in cyclic order.
      const int u = (axis + 1) % 3, w = (axis + 2) % 3;
      std::array<int, 4> quad{};
      bool all_plain = true;
      for (int c = 0; c < 4 && all_plain; ++c) {
        std::array<std::size_t, 3> cell{i, j, k};
        cell[u] = std::size_t(long(cell[u]) + offsets[c][0]);
        cell[w] = std::size_t(long(cell[w]) + offsets[c][1]);
        const std::size_t index = grid.index(cell[0], cell[1], cell[2]);
        if (!plain(index)) {
          all_plain = false;
          break;
        }
        // The edge seen from that cell: parallel to `axis`, at offsets -offsets along u, w.
        quad[c] = vertex_on(index, axis * 4 + (-offsets[c][0]) * 2 + (-offsets[c][1]));
      }
      if (all_plain) add_polygon(mesh, quad, 4, !inside(i, j, k));
    }

    // One polygon per crossed minimal segment with a non-plain cell around it, emitted by the
    // first such cell in cyclic order; cells appearing twice in a row (a coarse cell whose face
    // holds the segment) give a triangle.
    for (const LeafSheets& leaf : leaves)
      for (const auto& segment : leaf.crossed) {
        const int axis = segment.axis, u = (axis + 1) % 3, w = (axis + 2) % 3;
        std::array<LeafCell, 4> around;
        std::array<bool, 4> around_plain{};
        int emitter = -1;
        for (int c = 0; c < 4; ++c) {
          Lattice3 q = segment.start;
          q[u] += offsets[c][0];
          q[w] += offsets[c][1];
          around[c] = adaptive.leaf_containing(q);
          const Lattice3& l = around[c].lower;
          around_plain[c] = plain(grid.index(std::size_t(l[0] / lattice_steps), std::size_t(l[1] / lattice_steps),
                                             std::size_t(l[2] / lattice_steps)));
          if (emitter < 0 && !around_plain[c]) emitter = c;
        }
        if (around[emitter].lower != leaf.cell.lower) continue;
        const std::uint64_t key = adaptive.segment_key(segment.start, axis);
        std::array<int, 4> polygon{};
        int corners = 0;
        for (int c = 0; c < 4; ++c) {
          if (around[c].lower == around[(c + 3) % 4].lower) continue;
          const Lattice3& l = around[c].lower;
          if (around_plain[c]) {
            const std::size_t cell = grid.index(std::size_t(l[0] / lattice_steps), std::size_t(l[1] / lattice_steps),
                                                std::size_t(l[2] / lattice_steps));
            polygon[corners++] = vertex_on(cell, axis * 4 + (-offsets[c][0]) * 2 + (-offsets[c][1]));
          } else {
            const LeafSheets& other = leaves[leaf_at.at(adaptive.index(l))];
            const int sheet = other.sheet(key);
            if (sheet < 0) throw std::logic_error("dual contouring: a cell misses a crossing of its boundary");
            polygon[corners++] = other.first_vertex + sheet;
          }
        }
        if (corners >= 3) add_polygon(mesh, polygon, corners, !adaptive.inside(segment.start));
      }
    if (report) {
      std::map<double, std::size_t> cells_by_size;
      const double plain_size = double(std::int64_t(1) << levels);
      if (!sheets_of.empty()) cells_by_size[plain_size] = sheets_of.size();  // plain cells all carry vertices
      for (const LeafSheets& leaf : leaves) ++cells_by_size[plain_size * double(leaf.cell.size) / double(lattice_steps)];
      report->surface_cells_by_size.assign(cells_by_size.begin(), cells_by_size.end());
    }

    if (max_depth == 0 || round >= 3 * max_depth + 1) break;
    // Split the cells of the defective vertices once more, up to the depth allowed for the kind
    // of defect; a cell is split at most once per round however many of its vertices are
    // involved. Cells on the grid's outer layer stay whole, so that every minimal segment keeps
    // four cells around it.
    std::vector<std::pair<std::size_t, int>> requests;  // cell, depth limit
    for (int v : defective_vertices(mesh)) requests.emplace_back(coarse_of_vertex[std::size_t(v)], max_depth);
    const int crossing_depth = std::min(max_depth, levels + std::max(options.self_intersection_depth, 0));
    // Crossings are looked for in the first rounds only, one per level they may split, which
    // bounds the cost of the search over the whole mesh.
    if (round < crossing_depth)
      for (const auto& [a, b] : crossing_triangles(mesh, options.threads))
        for (int c = 0; c < 3; ++c) {
          requests.emplace_back(coarse_of_vertex[std::size_t(mesh.triangles[a][c])], crossing_depth);
          requests.emplace_back(coarse_of_vertex[std::size_t(mesh.triangles[b][c])], crossing_depth);
        }
    std::sort(requests.begin(), requests.end());
    bool changed = false;
    for (std::size_t r = 0; r < requests.size(); ++r) {
      // Sorted by cell, then limit: the last request for a cell carries its largest limit.
      if (r + 1 < requests.size() && requests[r + 1].first == requests[r].first) continue;
      const auto [cell, limit] = requests[r];
      const std::size_t i = cell / (ny * nz), j = (cell / nz) % ny, k = cell % nz;
      if (i == 0 || j == 0 || k == 0 || i + 2 >= nx || j + 2 >= ny || k + 2 >= nz) continue;
      const auto at = depth.find(cell);
      const int d = at == depth.end() ? 0 : at->second;
      if (d >= limit) continue;
      depth[cell] = d + 1;
      changed = true;
    }
    if (!changed) break;
    if (levels > 0) balance_depths(depth, grid, carrying);
  }
  // Defects subdivision could not resolve are necks and gaps narrower than the finest cells.
  std::vector<int> origin;
  const PinchSeparation pinches = separate_pinched_sheets(mesh, origin);
  for (std::size_t v = mass_point_of_vertex.size(); v < origin.size(); ++v) {
    mass_point_of_vertex.push_back(mass_point_of_vertex[std::size_t(origin[v])]);
    cell_edge_of_vertex.push_back(cell_edge_of_vertex[std::size_t(origin[v])]);
  }
  const std::size_t retreated =
      untangle_crossing_triangles(mesh, mass_point_of_vertex, cell_edge_of_vertex, model, options);
  const std::size_t spikes = remove_valence_three_vertices(mesh);
  if (report) {
    report->separated_pinches = pinches.pinched_edges;
    report->retreated_vertices = retreated;
    report->removed_valence_three = spikes;
  }
  return mesh;
}

}  // namespace

TriangleMesh dual_contour(const ImplicitModel& model, const GridSpec& grid, const DualContouringOptions& options,
                          DualContouringReport* report) {
  const auto [nx, ny, nz] = grid.counts;
  if (nx < 3 || ny < 3 || nz < 3) throw InputError("dual contouring needs a grid of at least 3 samples per axis");
  if (options.coarsening_levels < 0 || options.coarsening_levels > max_coarsening_levels)
    throw InputError("the number of coarsening levels must lie between 0 and " + std::to_string(max_coarsening_levels));
  if (options.coarsening_levels > 0 && !(options.coarsening_tolerance > 0.0))
    throw InputError("the coarsening tolerance must be a positive distance in Å");
  for (const auto& region : options.refinement_regions)
    if (!(region.radius > 0.0) || !region.center.allFinite())
      throw InputError("a refinement region needs a finite centre and a positive radius");

  if (options.coarsening_levels == 0) {
    const std::vector<std::uint8_t> signs = sample_signs(model, grid, options.threads);
    require_enclosed(grid, signs);
    announce_size(grid, signs, options, report);
    return contour_cells(model, grid, signs, {}, nullptr, options, report);
  }
  const auto [coarse, finest] = nested_grids(grid, options.coarsening_levels);
  FineLevel fine;
  fine.grid = finest;
  fine.levels = options.coarsening_levels;
  fine.steps = lattice_steps >> options.coarsening_levels;
  fine.signs = sample_signs(model, finest, options.threads);
  require_enclosed(finest, fine.signs);
  announce_size(finest, fine.signs, options, report);
  fine.crossings = all_edge_crossings(
      model, finest, [&](std::size_t i, std::size_t j, std::size_t k) { return fine.inside(finest.index(i, j, k)); },
      options.threads);
  std::size_t refined_for_regions = 0;
  std::unordered_map<std::size_t, int> depth = coarsening_depths(fine, coarse, options, refined_for_regions);
  if (report) report->refined_for_regions = refined_for_regions;
  return contour_cells(model, coarse, coarse_signs(fine, coarse), std::move(depth), &fine, options, report);
}

}  // namespace molmesh
