#include "mesher/surface/triangle_mesh.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <map>
#include <numeric>
#include <utility>

#include "mesher/core/disjoint_sets.hpp"

namespace molmesh {

double surface_area(const TriangleMesh& mesh) {
  double area = 0.0;
  for (const auto& t : mesh.triangles) {
    const auto& a = mesh.vertices[t[0]];
    area += 0.5 * (mesh.vertices[t[1]] - a).cross(mesh.vertices[t[2]] - a).norm();
  }
  return area;
}

double enclosed_volume(const TriangleMesh& mesh) {
  double six_volume = 0.0;
  for (const auto& t : mesh.triangles)
    six_volume += mesh.vertices[t[0]].dot(mesh.vertices[t[1]].cross(mesh.vertices[t[2]]));
  return six_volume / 6.0;
}

std::vector<SurfaceComponent> surface_components(const TriangleMesh& mesh) {
  DisjointSets faces(mesh.triangles.size());
  std::map<std::pair<int, int>, std::size_t> first_triangle_of_edge;
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f)
    for (int e = 0; e < 3; ++e) {
      const auto edge = std::minmax(mesh.triangles[f][e], mesh.triangles[f][(e + 1) % 3]);
      const auto [it, inserted] = first_triangle_of_edge.emplace(edge, f);
      if (!inserted) faces.unite(f, it->second);
    }
  std::map<std::size_t, std::size_t> component_of_root;  // roots in order of first triangle
  std::vector<SurfaceComponent> components;
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
    const auto [it, inserted] = component_of_root.emplace(faces.find(f), components.size());
    if (inserted) components.emplace_back();
    SurfaceComponent& c = components[it->second];
    c.triangles.push_back(f);
    const auto& t = mesh.triangles[f];
    const auto &a = mesh.vertices[t[0]], &b = mesh.vertices[t[1]], &d = mesh.vertices[t[2]];
    c.volume += a.dot(b.cross(d)) / 6.0;
    c.area += 0.5 * (b - a).cross(d - a).norm();
  }
  return components;
}

TriangleMesh kept_triangles(const TriangleMesh& mesh, const std::vector<char>& keep,
                            std::vector<std::size_t>* kept_vertices) {
  std::vector<char> used(mesh.vertices.size(), 0);
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f)
    if (keep[f])
      for (int v : mesh.triangles[f]) used[v] = 1;
  TriangleMesh kept;
  std::vector<int> new_index(mesh.vertices.size(), -1);
  if (kept_vertices) kept_vertices->clear();
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v)
    if (used[v]) {
      new_index[v] = int(kept.vertices.size());
      kept.vertices.push_back(mesh.vertices[v]);
      if (kept_vertices) kept_vertices->push_back(v);
    }
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f)
    if (keep[f]) {
      const auto& t = mesh.triangles[f];
      kept.triangles.push_back({new_index[t[0]], new_index[t[1]], new_index[t[2]]});
    }
  return kept;
}

TriangleMesh without_components(const TriangleMesh& mesh, const std::vector<SurfaceComponent>& components,
                                const std::vector<bool>& drop, std::vector<std::size_t>* kept_vertices) {
  std::vector<char> keep(mesh.triangles.size(), 0);
  for (std::size_t c = 0; c < components.size(); ++c)
    if (!drop[c])
      for (std::size_t f : components[c].triangles) keep[f] = 1;
  return kept_triangles(mesh, keep, kept_vertices);
}

double triangle_aspect_ratio(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const double la = (b - c).norm(), lb = (c - a).norm(), lc = (a - b).norm();
  const double area = 0.5 * (b - a).cross(c - a).norm();
  // r_in = area / s and r_circ = la lb lc / (4 area), so 2 r_in / r_circ = 8 area^2 / (s la lb lc).
  const double product = 0.5 * (la + lb + lc) * la * lb * lc;
  return product > 0.0 ? 8.0 * area * area / product : 0.0;
}

bool quad_cut_along_02(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, const Eigen::Vector3d& p2,
                       const Eigen::Vector3d& p3) {
  // Triangles (a, b, c) and (a, c, d): whether they face the same way, and the worse one.
  auto cut = [](const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                const Eigen::Vector3d& d) {
    const Eigen::Vector3d n1 = (b - a).cross(c - a), n2 = (c - a).cross(d - a);
    const double worse = std::min(triangle_aspect_ratio(a, b, c), triangle_aspect_ratio(a, c, d));
    return std::make_pair(n1.dot(n2) > 0.0, worse);
  };
  const auto first = cut(p0, p1, p2, p3), second = cut(p1, p2, p3, p0);
  if (first.first != second.first) return first.first;
  if (first.second != second.second) return first.second > second.second;
  return (p0 - p2).squaredNorm() <= (p1 - p3).squaredNorm();
}

std::vector<double> triangle_aspect_ratios(const TriangleMesh& mesh) {
  std::vector<double> ratios;
  ratios.reserve(mesh.triangles.size());
  for (const auto& t : mesh.triangles)
    ratios.push_back(triangle_aspect_ratio(mesh.vertices[t[0]], mesh.vertices[t[1]], mesh.vertices[t[2]]));
  return ratios;
}

namespace {

// One side of a triangle as an undirected edge, with whether the triangle runs low -> high.
struct EdgeUse {
  int low, high;
  std::size_t triangle;
  bool forward;
  bool operator<(const EdgeUse& o) const {
    return low != o.low ? low < o.low : high != o.high ? high < o.high : triangle < o.triangle;
  }
  bool same_edge(const EdgeUse& o) const { return low == o.low && high == o.high; }
};

// The triangles' sides, sorted so that the uses of an edge sit together; degenerate triangles
// (a repeated corner) are left out and counted in `degenerate`.
std::vector<EdgeUse> sorted_edge_uses(const TriangleMesh& mesh, std::size_t& degenerate) {
  std::vector<EdgeUse> uses;
  uses.reserve(3 * mesh.triangles.size());
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
    const auto& t = mesh.triangles[f];
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) {
      ++degenerate;
      continue;
    }
    for (int e = 0; e < 3; ++e) {
      const int a = t[e], b = t[(e + 1) % 3];
      uses.push_back({std::min(a, b), std::max(a, b), f, a < b});
    }
  }
  std::sort(uses.begin(), uses.end());
  return uses;
}

}  // namespace

SurfaceTopology surface_topology(const TriangleMesh& mesh) {
  SurfaceTopology topology;
  // Each undirected edge of a closed oriented manifold has two triangles, running it in
  // opposite directions.
  const std::vector<EdgeUse> uses = sorted_edge_uses(mesh, topology.degenerate_triangles);
  std::vector<std::size_t> first_use_of_edge;
  DisjointSets faces(mesh.triangles.size());
  for (std::size_t i = 0; i < uses.size();) {
    std::size_t j = i + 1;
    while (j < uses.size() && uses[j].same_edge(uses[i])) ++j;
    first_use_of_edge.push_back(i);
    if (j - i == 1) ++topology.boundary_edges;
    if (j - i > 2) ++topology.non_manifold_edges;
    if (j - i == 2) {
      faces.unite(uses[i].triangle, uses[i + 1].triangle);
      if (uses[i].forward == uses[i + 1].forward) ++topology.misoriented_edges;
    }
    i = j;
  }

  // A vertex is manifold when its incident triangles, linked through shared edges at the
  // vertex, form a single fan.
  std::vector<std::size_t> incident_start(mesh.vertices.size() + 1, 0);
  for (const auto& t : mesh.triangles)
    for (int v : t) ++incident_start[std::size_t(v) + 1];
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) incident_start[v + 1] += incident_start[v];
  std::vector<std::size_t> incident(incident_start.back());
  {
    std::vector<std::size_t> next(incident_start.begin(), incident_start.end() - 1);
    for (std::size_t f = 0; f < mesh.triangles.size(); ++f)
      for (int v : mesh.triangles[f]) incident[next[std::size_t(v)]++] = f;
  }
  std::size_t used_vertices = 0;
  std::vector<std::pair<int, std::size_t>> neighbours;  // (other corner, index in the fan)
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
    const std::size_t begin = incident_start[v], count = incident_start[v + 1] - begin;
    if (count == 0) continue;
    ++used_vertices;
    DisjointSets fan(count);
    neighbours.clear();
    for (std::size_t n = 0; n < count; ++n)
      for (int w : mesh.triangles[incident[begin + n]])
        if (w != int(v)) neighbours.emplace_back(w, n);
    std::sort(neighbours.begin(), neighbours.end());
    for (std::size_t k = 1; k < neighbours.size(); ++k)
      if (neighbours[k].first == neighbours[k - 1].first) fan.unite(neighbours[k].second, neighbours[k - 1].second);
    std::size_t fans = 0;
    for (std::size_t n = 0; n < count; ++n) fans += fan.find(n) == n;
    if (fans > 1) ++topology.non_manifold_vertices;
  }

  for (std::size_t f = 0; f < mesh.triangles.size(); ++f) topology.components += faces.find(f) == f;
  topology.euler_characteristic =
      long(used_vertices) - long(first_use_of_edge.size()) + long(mesh.triangles.size());

  // Per component: chi = V - E + F = 2 - 2 genus.
  std::map<std::size_t, std::array<long, 4>> per_root;  // V, E, F, first triangle
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
    auto& counts = per_root.try_emplace(faces.find(f), std::array<long, 4>{0, 0, 0, long(f)}).first->second;
    ++counts[2];
  }
  for (const std::size_t i : first_use_of_edge) ++per_root[faces.find(uses[i].triangle)][1];
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v)
    if (incident_start[v + 1] > incident_start[v]) ++per_root[faces.find(incident[incident_start[v]])][0];
  std::vector<std::array<long, 4>> components;
  for (const auto& [root, counts] : per_root) components.push_back(counts);
  std::sort(components.begin(), components.end(), [](const auto& a, const auto& b) {
    return a[2] != b[2] ? a[2] > b[2] : a[3] < b[3];
  });
  for (const auto& c : components) {
    topology.component_genus.push_back((2 - (c[0] - c[1] + c[2])) / 2);
    topology.component_triangles.push_back(std::size_t(c[2]));
  }
  return topology;
}

}  // namespace molmesh
