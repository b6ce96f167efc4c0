#include "mesher/tetmesh/weld_vertices.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <numeric>
#include <unordered_map>

#include "mesher/core/disjoint_sets.hpp"

namespace molmesh {

TriangleMesh weld_close_vertices(const TriangleMesh& mesh, double tolerance, WeldReport* report,
                                 std::vector<std::size_t>* kept_vertices) {
  const std::size_t n = mesh.vertices.size();
  DisjointSets groups(n);  // each group's root, its smallest vertex, is the one kept

  // Spatial hash with cells of the tolerance: close pairs lie in neighbouring cells.
  struct CellHash {
    std::size_t operator()(const std::array<long, 3>& c) const {
      return std::size_t(c[0] * 73856093L) ^ std::size_t(c[1] * 19349663L) ^ std::size_t(c[2] * 83492791L);
    }
  };
  std::unordered_map<std::array<long, 3>, std::vector<std::size_t>, CellHash> cells;
  cells.reserve(n);
  auto cell_of = [&](const Eigen::Vector3d& p) {
    return std::array<long, 3>{long(std::floor(p.x() / tolerance)), long(std::floor(p.y() / tolerance)),
                               long(std::floor(p.z() / tolerance))};
  };
  for (std::size_t v = 0; v < n; ++v) cells[cell_of(mesh.vertices[v])].push_back(v);
  std::size_t merged = 0;
  for (std::size_t v = 0; v < n; ++v) {
    const auto c = cell_of(mesh.vertices[v]);
    for (long dx = -1; dx <= 1; ++dx)
      for (long dy = -1; dy <= 1; ++dy)
        for (long dz = -1; dz <= 1; ++dz) {
          const auto found = cells.find({c[0] + dx, c[1] + dy, c[2] + dz});
          if (found == cells.end()) continue;
          for (std::size_t w : found->second) {
            if (w <= v || (mesh.vertices[v] - mesh.vertices[w]).norm() >= tolerance) continue;
            if (groups.unite(v, w)) ++merged;
          }
        }
  }

  std::vector<std::array<int, 3>> triangles;
  triangles.reserve(mesh.triangles.size());
  std::size_t collapsed = 0;
  for (const auto& t : mesh.triangles) {
    const std::array<int, 3> u{int(groups.find(std::size_t(t[0]))), int(groups.find(std::size_t(t[1]))),
                               int(groups.find(std::size_t(t[2])))};
    if (u[0] == u[1] || u[1] == u[2] || u[0] == u[2]) {
      ++collapsed;
      continue;
    }
    triangles.push_back(u);
  }
  // Opposite copies of one triangle (a flattened tetrahedral pocket) cancel.
  if (merged > 0) {
    std::map<std::array<int, 3>, std::vector<std::size_t>> by_vertices;
    for (std::size_t f = 0; f < triangles.size(); ++f) {
      auto key = triangles[f];
      std::sort(key.begin(), key.end());
      by_vertices[key].push_back(f);
    }
    std::vector<bool> drop(triangles.size(), false);
    for (const auto& [key, faces] : by_vertices)
      if (faces.size() == 2) {
        drop[faces[0]] = drop[faces[1]] = true;
        collapsed += 2;
      }
    std::vector<std::array<int, 3>> kept;
    for (std::size_t f = 0; f < triangles.size(); ++f)
      if (!drop[f]) kept.push_back(triangles[f]);
    triangles.swap(kept);
  }

  TriangleMesh welded;
  std::vector<int> new_index(n, -1);
  std::vector<bool> used(n, false);
  for (const auto& t : triangles)
    for (int c : t) used[std::size_t(c)] = true;
  if (kept_vertices) kept_vertices->clear();
  for (std::size_t v = 0; v < n; ++v)
    if (used[v]) {
      new_index[v] = int(welded.vertices.size());
      welded.vertices.push_back(mesh.vertices[v]);
      if (kept_vertices) kept_vertices->push_back(v);
    }
  for (auto& t : triangles) {
    for (int& c : t) c = new_index[std::size_t(c)];
    welded.triangles.push_back(t);
  }
  if (report) {
    report->merged_vertices = merged;
    report->collapsed_triangles = collapsed;
  }
  return welded;
}

}  // namespace molmesh
