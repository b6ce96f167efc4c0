#include "mesher/surface/self_intersection.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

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

}  // namespace

std::vector<std::pair<std::size_t, std::size_t>> self_intersections(const TriangleMesh& mesh, std::size_t max_pairs,
                                                                    int threads) {
  using Pair = std::pair<std::size_t, std::size_t>;
  std::vector<Pair> pairs;
  if (mesh.triangles.empty()) return pairs;
  // Triangles by the cells of a grid of about two edge lengths that their bounding boxes overlap;
  // only triangles sharing a cell can meet.
  double edge_sum = 0.0;
  for (const auto& t : mesh.triangles) edge_sum += (mesh.vertices[t[0]] - mesh.vertices[t[1]]).norm();
  Eigen::Vector3d lower = mesh.vertices[mesh.triangles[0][0]];
  for (const auto& t : mesh.triangles)
    for (int v : t) lower = lower.cwiseMin(mesh.vertices[v]);
  // Each triangle's box as cell ranges, and each cell as one key: its indices (from 0, since
  // `lower` is the corner) packed so that the keys sort as the index triples do.
  constexpr int bits_per_axis = 21;
  const double extent = [&] {
    double largest = 0.0;
    for (const auto& t : mesh.triangles)
      for (int v : t) largest = std::max(largest, (mesh.vertices[v] - lower).maxCoeff());
    return largest;
  }();
  const double cell = std::max({1e-9, 2.0 * edge_sum / double(mesh.triangles.size()),
                                extent / double((std::int64_t(1) << bits_per_axis) - 2)});
  auto key_of = [](std::int64_t i, std::int64_t j, std::int64_t k) {
    return std::uint64_t(i) << (2 * bits_per_axis) | std::uint64_t(j) << bits_per_axis | std::uint64_t(k);
  };
  std::vector<std::array<std::int32_t, 6>> boxes(mesh.triangles.size());
  // The triangles' own boxes: most pairs that share a cell are apart, which comparing their boxes
  // shows without a predicate (triangles that meet share a point, which lies in both boxes).
  std::vector<std::array<Eigen::Vector3d, 2>> extents(mesh.triangles.size());
  parallel_for_chunks(mesh.triangles.size(), 16384, threads, [&](std::size_t begin, std::size_t end) {
    for (std::size_t f = begin; f < end; ++f) {
      Eigen::Vector3d lo = mesh.vertices[mesh.triangles[f][0]], hi = lo;
      for (int v : mesh.triangles[f]) {
        lo = lo.cwiseMin(mesh.vertices[v]);
        hi = hi.cwiseMax(mesh.vertices[v]);
      }
      extents[f] = {lo, hi};
      for (int a = 0; a < 3; ++a) {
        boxes[f][a] = std::int32_t(std::floor((lo[a] - lower[a]) / cell));
        boxes[f][3 + a] = std::int32_t(std::floor((hi[a] - lower[a]) / cell));
      }
    }
  });
  struct Entry {
    std::uint64_t cell;
    std::uint64_t triangle;
    bool operator<(const Entry& other) const {
      return cell != other.cell ? cell < other.cell : triangle < other.triangle;
    }
  };
  std::vector<Entry> entries;
  entries.reserve(2 * mesh.triangles.size());
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f)
    for (std::int64_t i = boxes[f][0]; i <= boxes[f][3]; ++i)
      for (std::int64_t j = boxes[f][1]; j <= boxes[f][4]; ++j)
        for (std::int64_t k = boxes[f][2]; k <= boxes[f][5]; ++k) entries.push_back({key_of(i, j, k), f});
  parallel_sort(entries, threads);
  // Cells start where the cell changes; chunks of cells are tested apart and their pairs joined.
  std::vector<std::size_t> cell_starts;
  for (std::size_t e = 0; e < entries.size(); ++e)
    if (e == 0 || entries[e].cell != entries[e - 1].cell) cell_starts.push_back(e);
  cell_starts.push_back(entries.size());
  constexpr std::size_t cells_per_chunk = 4096;
  const std::size_t cells = cell_starts.size() - 1;
  std::vector<std::vector<Pair>> found((cells + cells_per_chunk - 1) / cells_per_chunk);
  parallel_for_chunks(cells, cells_per_chunk, threads, [&](std::size_t begin, std::size_t end) {
    std::vector<Pair>& out = found[begin / cells_per_chunk];
    for (std::size_t c = begin; c < end; ++c)
      for (std::size_t x = cell_starts[c]; x < cell_starts[c + 1]; ++x)
        for (std::size_t y = x + 1; y < cell_starts[c + 1]; ++y) {
          const std::size_t f = entries[x].triangle, g = entries[y].triangle;  // f < g: sorted
          // Test each pair once: in the first cell (lexicographically) both boxes share.
          const std::uint64_t first = key_of(std::max(boxes[f][0], boxes[g][0]), std::max(boxes[f][1], boxes[g][1]),
                                             std::max(boxes[f][2], boxes[g][2]));
          if (first != entries[x].cell) continue;
          const auto &box_f = extents[f], &box_g = extents[g];
          if ((box_f[1].array() < box_g[0].array()).any() || (box_g[1].array() < box_f[0].array()).any()) continue;
          if (triangles_intersect(mesh, f, g)) out.emplace_back(f, g);
        }
  });
  for (const auto& chunk : found) pairs.insert(pairs.end(), chunk.begin(), chunk.end());
  std::sort(pairs.begin(), pairs.end());
  if (pairs.size() > max_pairs) pairs.resize(max_pairs);
  return pairs;
}

}  // namespace molmesh
