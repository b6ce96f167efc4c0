#include "mesher/surface/valence_three.hpp"

#include <algorithm>
#include <array>
#include <deque>
#include <vector>

namespace molmesh {

namespace {

// The neighbours of v in counter-clockwise order, from its three triangles (v, a, b), (v, b, c),
// (v, c, a); false unless they close up like that.
bool ring_of_three(const TriangleMesh& mesh, int v, const std::vector<int>& triangles, std::array<int, 3>& ring) {
  std::array<std::pair<int, int>, 3> arcs{};  // from, to, seen from v
  for (std::size_t n = 0; n < 3; ++n) {
    const auto& t = mesh.triangles[std::size_t(triangles[n])];
    int c = 0;
    while (t[c] != v) ++c;
    arcs[n] = {t[(c + 1) % 3], t[(c + 2) % 3]};
  }
  ring[0] = arcs[0].first;
  ring[1] = arcs[0].second;
  for (const auto& arc : arcs)
    if (arc.first == ring[1]) ring[2] = arc.second;
  for (const auto& arc : arcs)
    if (!(arc == std::make_pair(ring[0], ring[1]) || arc == std::make_pair(ring[1], ring[2]) ||
          arc == std::make_pair(ring[2], ring[0])))
      return false;
  return ring[0] != ring[1] && ring[1] != ring[2] && ring[2] != ring[0];
}

}  // namespace

std::size_t remove_valence_three_vertices(TriangleMesh& mesh) {
  std::vector<std::vector<int>> around(mesh.vertices.size());
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t)
    for (int v : mesh.triangles[t]) around[std::size_t(v)].push_back(int(t));
  std::vector<char> triangle_alive(mesh.triangles.size(), 1);

  std::deque<int> work;
  for (std::size_t v = 0; v < around.size(); ++v)
    if (around[v].size() == 3) work.push_back(int(v));
  std::size_t removed = 0;
  while (!work.empty()) {
    const int v = work.front();
    work.pop_front();
    auto& star = around[std::size_t(v)];
    std::array<int, 3> ring{};
    // A removed vertex has no triangles left, so it fails the count.
    if (star.size() != 3 || !ring_of_three(mesh, v, star, ring)) continue;
    // If a b c is a triangle already, the component is a tetrahedron: keep it.
    std::sort(star.begin(), star.end());
    bool tetrahedron = false;
    for (int t : around[std::size_t(ring[0])])
      if (!std::binary_search(star.begin(), star.end(), t)) {
        const auto& tri = mesh.triangles[std::size_t(t)];
        tetrahedron = tetrahedron || (std::count(tri.begin(), tri.end(), ring[1]) && std::count(tri.begin(), tri.end(), ring[2]));
      }
    if (tetrahedron) continue;
    const int kept = star[0];
    mesh.triangles[std::size_t(kept)] = {ring[0], ring[1], ring[2]};
    for (int n = 1; n < 3; ++n) triangle_alive[std::size_t(star[std::size_t(n)])] = 0;
    ++removed;
    for (int r : ring) {
      auto& list = around[std::size_t(r)];
      list.erase(std::remove_if(list.begin(), list.end(),
                                [&](int t) { return t != kept && std::binary_search(star.begin(), star.end(), t); }),
                 list.end());
      if (std::find(list.begin(), list.end(), kept) == list.end()) list.push_back(kept);
      if (list.size() == 3) work.push_back(r);
    }
    star.clear();
  }
  if (removed > 0) mesh = kept_triangles(mesh, triangle_alive);
  return removed;
}

}  // namespace molmesh
