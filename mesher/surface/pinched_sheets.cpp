#include "mesher/surface/pinched_sheets.hpp"

#include <algorithm>
#include <array>
#include <climits>
#include <numeric>
#include <stdexcept>
#include <tuple>

namespace molmesh {

namespace {

// One use of an undirected edge (low, high) by a triangle.
struct EdgeUse {
  int low = 0, high = 0;
  int triangle = 0;
  bool operator<(const EdgeUse& o) const {
    return std::tie(low, high, triangle) < std::tie(o.low, o.high, o.triangle);
  }
};

// Triangles around each vertex, as compressed rows.
struct VertexTriangles {
  std::vector<int> offsets, triangles;
  VertexTriangles(const TriangleMesh& mesh) : offsets(mesh.vertices.size() + 1, 0) {
    for (const auto& t : mesh.triangles)
      for (int v : t) ++offsets[std::size_t(v) + 1];
    std::partial_sum(offsets.begin(), offsets.end(), offsets.begin());
    triangles.resize(std::size_t(offsets.back()));
    std::vector<int> next(offsets.begin(), offsets.end() - 1);
    for (std::size_t t = 0; t < mesh.triangles.size(); ++t)
      for (int v : mesh.triangles[t]) triangles[std::size_t(next[std::size_t(v)]++)] = int(t);
  }
};

// The uses of one edge (a, b) used by more than two triangles, regrouped into pairs that belong
// to one sheet; false when the sheets cannot be told apart.
//
// Seen from a, each triangle (a, x, y) is an arc x -> y of a's link, which for a vertex of one
// sheet is a single cycle. Here the link passes through b once per sheet: a triangle leaving b
// starts a walk along the arcs that comes back to b through the triangle of the same sheet.
// Connectivity decides, not geometry, which may be folded where sheets touch. The walk fails
// when the link branches at another vertex too.
bool pair_uses_around_edge(const TriangleMesh& mesh, const VertexTriangles& around, std::vector<EdgeUse>& uses) {
  const int a = uses[0].low, b = uses[0].high;
  std::vector<std::array<int, 3>> arcs;  // from, to, triangle
  for (int n = around.offsets[std::size_t(a)]; n < around.offsets[std::size_t(a) + 1]; ++n) {
    const int t = around.triangles[std::size_t(n)];
    const auto& tri = mesh.triangles[std::size_t(t)];
    int c = 0;
    while (tri[c] != a) ++c;
    arcs.push_back({tri[(c + 1) % 3], tri[(c + 2) % 3], t});
  }
  std::sort(arcs.begin(), arcs.end());
  auto arc_from = [&](int from) -> const std::array<int, 3>* {
    const auto at = std::lower_bound(arcs.begin(), arcs.end(), std::array<int, 3>{from, INT_MIN, INT_MIN});
    if (at == arcs.end() || (*at)[0] != from) return nullptr;
    if (at + 1 != arcs.end() && (*(at + 1))[0] == from) return nullptr;  // the link branches here
    return &*at;
  };
  auto use_of = [&](int triangle) {
    return *std::find_if(uses.begin(), uses.end(), [&](const EdgeUse& u) { return u.triangle == triangle; });
  };
  std::vector<EdgeUse> pairs;
  for (auto arc = std::lower_bound(arcs.begin(), arcs.end(), std::array<int, 3>{b, INT_MIN, INT_MIN});
       arc != arcs.end() && (*arc)[0] == b; ++arc) {
    int at = (*arc)[1];
    const std::array<int, 3>* step = nullptr;
    for (std::size_t walked = 0; at != b; ++walked) {
      step = arc_from(at);
      if (!step || walked > arcs.size()) return false;
      at = (*step)[1];
    }
    if (!step) return false;
    pairs.push_back(use_of((*arc)[2]));
    pairs.push_back(use_of((*step)[2]));
  }
  if (pairs.size() != uses.size()) return false;
  uses = std::move(pairs);
  return true;
}

}  // namespace

PinchSeparation separate_pinched_sheets(TriangleMesh& mesh, std::vector<int>& origin, double separation) {
  if (!(separation > 0.0 && separation < 1.0))
    throw std::invalid_argument("separate_pinched_sheets: the separation must lie in (0, 1)");
  PinchSeparation result;
  const std::size_t vertex_count = mesh.vertices.size();
  origin.resize(vertex_count);
  std::iota(origin.begin(), origin.end(), 0);

  std::vector<EdgeUse> uses;
  uses.reserve(3 * mesh.triangles.size());
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t)
    for (int c = 0; c < 3; ++c) {
      const int a = mesh.triangles[t][c], b = mesh.triangles[t][(c + 1) % 3];
      uses.push_back({std::min(a, b), std::max(a, b), int(t)});
    }
  std::sort(uses.begin(), uses.end());

  // Union-find over the corners (3 t + c) of triangles, joined across the edges they share in
  // pairs: two corners at the same vertex end up together when their triangles are in one fan.
  std::vector<int> parent(3 * mesh.triangles.size());
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int x) {
    while (parent[std::size_t(x)] != x) x = parent[std::size_t(x)] = parent[std::size_t(parent[std::size_t(x)])];
    return x;
  };
  auto corner_of = [&](int triangle, int vertex) {
    const auto& t = mesh.triangles[std::size_t(triangle)];
    for (int c = 0; c < 3; ++c)
      if (t[c] == vertex) return 3 * triangle + c;
    throw std::logic_error("separate_pinched_sheets: a triangle misses its edge's vertex");
  };
  auto join_pair = [&](const EdgeUse& x, const EdgeUse& y) {
    for (int v : {x.low, x.high}) parent[std::size_t(find(corner_of(x.triangle, v)))] = find(corner_of(y.triangle, v));
  };
  const VertexTriangles around(mesh);
  std::vector<EdgeUse> group;
  for (std::size_t e = 0; e < uses.size();) {
    std::size_t f = e;
    while (f < uses.size() && uses[f].low == uses[e].low && uses[f].high == uses[e].high) ++f;
    group.assign(uses.begin() + long(e), uses.begin() + long(f));
    if (group.size() == 2) {
      join_pair(group[0], group[1]);
    } else if (group.size() > 2 && pair_uses_around_edge(mesh, around, group)) {
      for (std::size_t k = 0; k < group.size(); k += 2) join_pair(group[k], group[k + 1]);
      ++result.pinched_edges;
    }
    e = f;
  }

  // The first fan of a vertex (the one holding its lowest corner) keeps it; the others get
  // copies, numbered in the order of their lowest corners.
  std::vector<int> fan_vertex(parent.size(), -1);
  std::vector<char> vertex_claimed(vertex_count, 0);
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t)
    for (int c = 0; c < 3; ++c) {
      const int corner = int(3 * t) + c, root = find(corner), v = mesh.triangles[t][c];
      if (fan_vertex[std::size_t(root)] < 0) {
        if (!vertex_claimed[std::size_t(v)]) {
          vertex_claimed[std::size_t(v)] = 1;
          fan_vertex[std::size_t(root)] = v;
        } else {
          fan_vertex[std::size_t(root)] = int(mesh.vertices.size());
          mesh.vertices.push_back(mesh.vertices[std::size_t(v)]);
          origin.push_back(v);
        }
      }
    }
  result.new_vertices = mesh.vertices.size() - vertex_count;
  if (result.new_vertices == 0) return result;
  std::vector<char> pinched(mesh.vertices.size(), 0);
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t)
    for (int c = 0; c < 3; ++c) {
      const int v = fan_vertex[std::size_t(find(int(3 * t) + c))];
      if (v != mesh.triangles[t][c]) pinched[std::size_t(v)] = pinched[std::size_t(origin[std::size_t(v)])] = 1;
      mesh.triangles[t][c] = v;
    }

  // Draw every copy, and the vertex it copies, into its own fan.
  std::vector<Eigen::Vector3d> ring_sum(mesh.vertices.size(), Eigen::Vector3d::Zero());
  std::vector<int> ring_count(mesh.vertices.size(), 0);
  for (const auto& t : mesh.triangles)
    for (int c = 0; c < 3; ++c) {
      const std::size_t v = std::size_t(t[c]);
      if (!pinched[v]) continue;
      ring_sum[v] += mesh.vertices[std::size_t(t[(c + 1) % 3])] + mesh.vertices[std::size_t(t[(c + 2) % 3])];
      ring_count[v] += 2;
    }
  const std::vector<Eigen::Vector3d> before = mesh.vertices;
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v)
    if (pinched[v] && ring_count[v] > 0)
      mesh.vertices[v] = before[v] + separation * (ring_sum[v] / double(ring_count[v]) - before[v]);
  return result;
}

}  // namespace molmesh
