#include "mesher/surface/self_intersection.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <unordered_map>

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

std::vector<std::pair<std::size_t, std::size_t>> self_intersections(const TriangleMesh& mesh,
                                                                    std::size_t max_pairs) {
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  if (mesh.triangles.empty()) return pairs;
  // Bucket triangles by the cells their bounding boxes overlap; cells of about two edge lengths.
  double edge_sum = 0.0;
  for (const auto& t : mesh.triangles) edge_sum += (mesh.vertices[t[0]] - mesh.vertices[t[1]]).norm();
  const double cell = std::max(1e-9, 2.0 * edge_sum / double(mesh.triangles.size()));
  Eigen::Vector3d lower = mesh.vertices[mesh.triangles[0][0]];
  for (const auto& t : mesh.triangles)
    for (int v : t) lower = lower.cwiseMin(mesh.vertices[v]);
  auto key = [](long i, long j, long k) {
    return (std::uint64_t(i) * 73856093u) ^ (std::uint64_t(j) * 19349663u) ^ (std::uint64_t(k) * 83492791u);
  };
  struct Entry {
    std::array<long, 3> cell;
    std::size_t triangle;
  };
  std::unordered_map<std::uint64_t, std::vector<Entry>> buckets;
  std::vector<std::array<long, 6>> boxes(mesh.triangles.size());
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
    Eigen::Vector3d lo = mesh.vertices[mesh.triangles[f][0]], hi = lo;
    for (int v : mesh.triangles[f]) {
      lo = lo.cwiseMin(mesh.vertices[v]);
      hi = hi.cwiseMax(mesh.vertices[v]);
    }
    for (int a = 0; a < 3; ++a) {
      boxes[f][a] = long(std::floor((lo[a] - lower[a]) / cell));
      boxes[f][3 + a] = long(std::floor((hi[a] - lower[a]) / cell));
    }
    for (long i = boxes[f][0]; i <= boxes[f][3]; ++i)
      for (long j = boxes[f][1]; j <= boxes[f][4]; ++j)
        for (long k = boxes[f][2]; k <= boxes[f][5]; ++k) buckets[key(i, j, k)].push_back({{i, j, k}, f});
  }
  for (const auto& [hash, entries] : buckets)
    for (std::size_t x = 0; x < entries.size(); ++x)
      for (std::size_t y = x + 1; y < entries.size(); ++y) {
        const auto& a = entries[x];
        const auto& b = entries[y];
        if (a.cell != b.cell) continue;  // hash collision
        const std::size_t f = std::min(a.triangle, b.triangle), g = std::max(a.triangle, b.triangle);
        // Test each pair once: in the first cell (lexicographically) both boxes share.
        std::array<long, 3> first{};
        for (int d = 0; d < 3; ++d) first[d] = std::max(boxes[f][d], boxes[g][d]);
        if (first != a.cell) continue;
        if (triangles_intersect(mesh, f, g)) pairs.emplace_back(f, g);
      }
  std::sort(pairs.begin(), pairs.end());
  if (pairs.size() > max_pairs) pairs.resize(max_pairs);
  return pairs;
}

}  // namespace molmesh
