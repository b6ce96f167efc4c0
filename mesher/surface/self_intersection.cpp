#include "mesher/surface/self_intersection.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

#include "mesher/core/parallel.hpp"

namespace molmesh {

namespace {

using Point = Eigen::Vector3d;

// Sign of the volume of tetrahedron (a, b, c, d): which side of plane abc point d lies on.
int orientation(const Point& a, const Point& b, const Point& c, const Point& d) {
  const double volume = (b - a).cross(c - a).dot(d - a);
  return (volume > 0.0) - (volume < 0.0);
}

// Whether the open segment pq crosses the triangle abc at an interior point of both.
bool segment_crosses_triangle(const Point& p, const Point& q, const Point& a, const Point& b, const Point& c) {
  const int sp = orientation(a, b, c, p), sq = orientation(a, b, c, q);
  if (sp == 0 || sq == 0 || sp == sq) return false;
  const int s1 = orientation(p, q, a, b), s2 = orientation(p, q, b, c), s3 = orientation(p, q, c, a);
  return s1 != 0 && s1 == s2 && s2 == s3;
}

bool edges_cross_triangle(const std::array<Point, 3>& edges_of, const std::array<Point, 3>& triangle,
                          const std::array<bool, 3>& edge_used) {
  for (int e = 0; e < 3; ++e)
    if (edge_used[e] && segment_crosses_triangle(edges_of[e], edges_of[(e + 1) % 3], triangle[0], triangle[1], triangle[2]))
      return true;
  return false;
}

bool triangles_intersect(const TriangleMesh& mesh, std::size_t f, std::size_t g) {
  const auto& s = mesh.triangles[f];
  const auto& t = mesh.triangles[g];
  int shared = 0;
  for (int a : s)
    for (int b : t) shared += a == b;
  if (shared >= 2) return false;  // neighbours across an edge meet along it
  const std::array<Point, 3> P{mesh.vertices[s[0]], mesh.vertices[s[1]], mesh.vertices[s[2]]};
  const std::array<Point, 3> Q{mesh.vertices[t[0]], mesh.vertices[t[1]], mesh.vertices[t[2]]};
  // Edges through a shared vertex meet the other triangle there; only the other edges count.
  std::array<bool, 3> use_s{true, true, true}, use_t{true, true, true};
  for (int e = 0; e < 3; ++e) {
    for (int b : t)
      if (s[e] == b || s[(e + 1) % 3] == b) use_s[e] = false;
    for (int a : s)
      if (t[e] == a || t[(e + 1) % 3] == a) use_t[e] = false;
  }
  return edges_cross_triangle(P, Q, use_s) || edges_cross_triangle(Q, P, use_t);
}

// The triangles' boxes, as ranges of the cells of a grid of about two edge lengths and as
// coordinates. Only triangles whose boxes share a cell can meet, and of those only triangles whose
// own boxes overlap (triangles that meet share a point, which lies in both boxes).
struct TriangleBoxes {
  static constexpr int bits_per_axis = 21;
  std::vector<std::array<std::int32_t, 6>> cells;  // lowest cell indices, then highest
  std::vector<std::array<Point, 2>> extents;      // lowest corner, highest corner

  // Each cell as one key: its indices (from 0 at the lowest corner of the mesh) packed so that
  // the keys sort as the index triples do.
  static std::uint64_t key_of(std::int64_t i, std::int64_t j, std::int64_t k) {
    return std::uint64_t(i) << (2 * bits_per_axis) | std::uint64_t(j) << bits_per_axis | std::uint64_t(k);
  }
  // The first cell (in key order) that the boxes of f and g share, if they share one.
  std::uint64_t first_shared_cell(std::size_t f, std::size_t g) const {
    return key_of(std::max(cells[f][0], cells[g][0]), std::max(cells[f][1], cells[g][1]),
                  std::max(cells[f][2], cells[g][2]));
  }
  bool extents_overlap(std::size_t f, std::size_t g) const {
    const auto &a = extents[f], &b = extents[g];
    return !((a[1].array() < b[0].array()).any() || (b[1].array() < a[0].array()).any());
  }
  template <class Visit>
  void for_each_cell(std::size_t f, Visit&& visit) const {
    for (std::int64_t i = cells[f][0]; i <= cells[f][3]; ++i)
      for (std::int64_t j = cells[f][1]; j <= cells[f][4]; ++j)
        for (std::int64_t k = cells[f][2]; k <= cells[f][5]; ++k) visit(key_of(i, j, k));
  }
};

TriangleBoxes triangle_boxes(const TriangleMesh& mesh, int threads) {
  double edge_sum = 0.0;
  for (const auto& t : mesh.triangles) edge_sum += (mesh.vertices[t[0]] - mesh.vertices[t[1]]).norm();
  Eigen::Vector3d lower = mesh.vertices[mesh.triangles[0][0]];
  for (const auto& t : mesh.triangles)
    for (int v : t) lower = lower.cwiseMin(mesh.vertices[v]);
  const double extent = [&] {
    double largest = 0.0;
    for (const auto& t : mesh.triangles)
      for (int v : t) largest = std::max(largest, (mesh.vertices[v] - lower).maxCoeff());
    return largest;
  }();
  const double cell = std::max({1e-9, 2.0 * edge_sum / double(mesh.triangles.size()),
                                extent / double((std::int64_t(1) << TriangleBoxes::bits_per_axis) - 2)});
  TriangleBoxes boxes;
  boxes.cells.resize(mesh.triangles.size());
  boxes.extents.resize(mesh.triangles.size());
  parallel_for_chunks(mesh.triangles.size(), 16384, threads, [&](std::size_t begin, std::size_t end) {
    for (std::size_t f = begin; f < end; ++f) {
      Eigen::Vector3d lo = mesh.vertices[mesh.triangles[f][0]], hi = lo;
      for (int v : mesh.triangles[f]) {
        lo = lo.cwiseMin(mesh.vertices[v]);
        hi = hi.cwiseMax(mesh.vertices[v]);
      }
      boxes.extents[f] = {lo, hi};
      for (int a = 0; a < 3; ++a) {
        boxes.cells[f][a] = std::int32_t(std::floor((lo[a] - lower[a]) / cell));
        boxes.cells[f][3 + a] = std::int32_t(std::floor((hi[a] - lower[a]) / cell));
      }
    }
  });
  return boxes;
}

struct CellEntry {
  std::uint64_t cell;
  std::uint64_t triangle;
  bool operator<(const CellEntry& other) const {
    return cell != other.cell ? cell < other.cell : triangle < other.triangle;
  }
};

// (cell, triangle) for every cell the box of each triangle with take(f) meets, sorted.
template <class Take>
std::vector<CellEntry> cell_entries(const TriangleBoxes& boxes, Take&& take, int threads) {
  std::vector<CellEntry> entries;
  entries.reserve(2 * boxes.cells.size());
  for (std::size_t f = 0; f < boxes.cells.size(); ++f)
    if (take(f)) boxes.for_each_cell(f, [&](std::uint64_t key) { entries.push_back({key, f}); });
  parallel_sort(entries, threads);
  return entries;
}

using Pairs = std::vector<std::pair<std::size_t, std::size_t>>;

Pairs sorted_and_cut(std::vector<Pairs>& found, std::size_t max_pairs) {
  Pairs pairs;
  for (const auto& chunk : found) pairs.insert(pairs.end(), chunk.begin(), chunk.end());
  std::sort(pairs.begin(), pairs.end());
  if (pairs.size() > max_pairs) pairs.resize(max_pairs);
  return pairs;
}

}  // namespace

std::vector<std::pair<std::size_t, std::size_t>> self_intersections(const TriangleMesh& mesh, std::size_t max_pairs,
                                                                    int threads) {
  if (mesh.triangles.empty()) return {};
  const TriangleBoxes boxes = triangle_boxes(mesh, threads);
  const std::vector<CellEntry> entries = cell_entries(boxes, [](std::size_t) { return true; }, threads);
  // Cells start where the cell changes; chunks of cells are tested apart and their pairs joined.
  std::vector<std::size_t> cell_starts;
  for (std::size_t e = 0; e < entries.size(); ++e)
    if (e == 0 || entries[e].cell != entries[e - 1].cell) cell_starts.push_back(e);
  cell_starts.push_back(entries.size());
  constexpr std::size_t cells_per_chunk = 4096;
  const std::size_t cells = cell_starts.size() - 1;
  std::vector<Pairs> found((cells + cells_per_chunk - 1) / cells_per_chunk);
  parallel_for_chunks(cells, cells_per_chunk, threads, [&](std::size_t begin, std::size_t end) {
    Pairs& out = found[begin / cells_per_chunk];
    for (std::size_t c = begin; c < end; ++c)
      for (std::size_t x = cell_starts[c]; x < cell_starts[c + 1]; ++x)
        for (std::size_t y = x + 1; y < cell_starts[c + 1]; ++y) {
          const std::size_t f = entries[x].triangle, g = entries[y].triangle;  // f < g: sorted
          // Each pair is tested once: in the first cell both boxes share.
          if (boxes.first_shared_cell(f, g) != entries[x].cell || !boxes.extents_overlap(f, g)) continue;
          if (triangles_intersect(mesh, f, g)) out.emplace_back(f, g);
        }
  });
  return sorted_and_cut(found, max_pairs);
}

std::vector<std::pair<std::size_t, std::size_t>> self_intersections_involving(const TriangleMesh& mesh,
                                                                              const std::vector<char>& involved,
                                                                              int threads) {
  if (mesh.triangles.empty()) return {};
  const TriangleBoxes boxes = triangle_boxes(mesh, threads);
  const std::vector<CellEntry> entries = cell_entries(boxes, [&](std::size_t f) { return involved[f] != 0; }, threads);
  if (entries.empty()) return {};
  constexpr std::size_t chunk = 16384;
  std::vector<Pairs> found((mesh.triangles.size() + chunk - 1) / chunk);
  parallel_for_chunks(mesh.triangles.size(), chunk, threads, [&](std::size_t begin, std::size_t end) {
    Pairs& out = found[begin / chunk];
    for (std::size_t g = begin; g < end; ++g)
      boxes.for_each_cell(g, [&](std::uint64_t key) {
        auto it = std::lower_bound(entries.begin(), entries.end(), CellEntry{key, 0});
        for (; it != entries.end() && it->cell == key; ++it) {
          const std::size_t f = it->triangle;
          // A pair of two involved triangles is met from both sides; it is tested from the lower.
          if (f == g || (involved[g] && f < g)) continue;
          if (boxes.first_shared_cell(f, g) != key || !boxes.extents_overlap(f, g)) continue;
          if (triangles_intersect(mesh, f, g)) out.emplace_back(std::min(f, g), std::max(f, g));
        }
      });
  });
  return sorted_and_cut(found, std::numeric_limits<std::size_t>::max());
}

}  // namespace molmesh
