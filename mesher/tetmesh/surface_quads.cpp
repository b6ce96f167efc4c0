#include "mesher/tetmesh/surface_quads.hpp"

#include <algorithm>
#include <cstdint>
#include <utility>

namespace molmesh {

namespace {

std::uint64_t edge_key(int u, int v) {
  const auto lo = std::uint64_t(std::min(u, v)), hi = std::uint64_t(std::max(u, v));
  return lo << 32 | hi;
}

bool holds(const std::array<int, 4>& tet, int v) { return std::find(tet.begin(), tet.end(), v) != tet.end(); }

std::array<int, 4> replaced(std::array<int, 4> tet, int from, int to) {
  for (int& v : tet)
    if (v == from) v = to;
  return tet;
}

double volume6(const TetMesh& mesh, const std::array<int, 4>& t) {
  const auto& p = mesh.vertices;
  return tet_volume6(p[std::size_t(t[0])], p[std::size_t(t[1])], p[std::size_t(t[2])], p[std::size_t(t[3])]);
}

// The apex of a tetrahedron holding a, b and `corner`.
int apex_of(const std::array<int, 4>& tet, int a, int b, int corner) {
  for (const int v : tet)
    if (v != a && v != b && v != corner) return v;
  return -1;
}

// Fills quad.tets from the tetrahedra around a-b, if they are one pair with a common apex per
// side; false otherwise.
bool pair_tets_by_side(const TetMesh& mesh, const std::vector<std::size_t>& around, int c, int d, SurfaceQuad& quad) {
  const int a = quad.diagonal[0], b = quad.diagonal[1];
  std::vector<std::size_t> with_c, with_d;
  for (const std::size_t t : around) {
    const bool has_c = holds(mesh.tets[t], c), has_d = holds(mesh.tets[t], d);
    if (has_c == has_d) return false;  // a tetrahedron across the quad, or beside it
    (has_c ? with_c : with_d).push_back(t);
  }
  if (with_c.size() != with_d.size() || with_c.empty() || with_c.size() > 2) return false;
  quad.tets.fill(SurfaceQuad::no_tet);
  for (std::size_t s = 0; s < with_c.size(); ++s) {
    const int apex = apex_of(mesh.tets[with_c[s]], a, b, c);
    const auto partner = std::find_if(with_d.begin(), with_d.end(), [&](std::size_t t) {
      return apex_of(mesh.tets[t], a, b, d) == apex;
    });
    if (partner == with_d.end()) return false;
    quad.tets[2 * s] = with_c[s];
    quad.tets[2 * s + 1] = *partner;
  }
  return with_c.size() == 1 || apex_of(mesh.tets[with_c[0]], a, b, c) != apex_of(mesh.tets[with_c[1]], a, b, c);
}

// The two tetrahedra that replace the side pair {a, b, c, x}, {a, b, d, x}: {c, d, a, x} (from
// the first with b -> d) and {c, d, b, x} (with a -> d), oriented as the first.
std::pair<std::array<int, 4>, std::array<int, 4>> swapped_side(const TetMesh& mesh, const SurfaceQuad& quad,
                                                               std::size_t side) {
  const std::array<int, 4>& with_c = mesh.tets[quad.tets[2 * side]];
  const int a = quad.diagonal[0], b = quad.diagonal[1], d = quad.other_diagonal[1];
  return {replaced(with_c, b, d), replaced(with_c, a, d)};
}

bool other_cut_is_positive(const TetMesh& mesh, const SurfaceQuad& quad) {
  for (std::size_t side = 0; side < 2; ++side) {
    if (quad.tets[2 * side] == SurfaceQuad::no_tet) continue;
    const auto [first, second] = swapped_side(mesh, quad, side);
    if (!(volume6(mesh, first) > 0.0) || !(volume6(mesh, second) > 0.0)) return false;
  }
  return true;
}

}  // namespace

std::vector<SurfaceQuad> surface_quads(const TetMesh& mesh, int boundary_id) {
  std::vector<std::pair<std::uint64_t, std::size_t>> edge_faces;
  for (std::size_t f = 0; f < mesh.boundary_faces.size(); ++f)
    if (mesh.boundary_ids[f] == boundary_id)
      for (int k = 0; k < 3; ++k) edge_faces.emplace_back(edge_key(mesh.boundary_faces[f][k], mesh.boundary_faces[f][(k + 1) % 3]), f);
  std::sort(edge_faces.begin(), edge_faces.end());
  auto faces_on = [&](std::uint64_t key) {
    const auto lo = std::lower_bound(edge_faces.begin(), edge_faces.end(), std::make_pair(key, std::size_t(0)));
    auto hi = lo;
    while (hi != edge_faces.end() && hi->first == key) ++hi;
    return std::make_pair(lo, hi);
  };
  const VertexTets stars = tets_around_vertices(mesh);
  std::vector<char> used(mesh.boundary_faces.size(), 0);
  std::vector<SurfaceQuad> quads;
  std::vector<std::size_t> around;
  for (std::size_t f = 0; f < mesh.boundary_faces.size(); ++f) {
    if (mesh.boundary_ids[f] != boundary_id || used[f]) continue;
    const auto& face = mesh.boundary_faces[f];
    for (int k = 0; k < 3; ++k) {
      const int a = face[std::size_t(k)], b = face[std::size_t((k + 1) % 3)], c = face[std::size_t((k + 2) % 3)];
      const auto [lo, hi] = faces_on(edge_key(a, b));
      if (hi - lo != 2) continue;
      const std::size_t g = lo->second == f ? (lo + 1)->second : lo->second;
      if (used[g]) continue;
      const auto& other = mesh.boundary_faces[g];
      int d = -1;
      for (int j = 0; j < 3; ++j)  // (b, a, d) up to rotation: the orientations agree
        if (other[std::size_t(j)] == b && other[std::size_t((j + 1) % 3)] == a) d = other[std::size_t((j + 2) % 3)];
      if (d < 0 || d == c) continue;
      around.clear();
      for (std::size_t i = stars.offsets[std::size_t(a)]; i < stars.offsets[std::size_t(a) + 1]; ++i)
        if (holds(mesh.tets[std::size_t(stars.tets[i])], b)) around.push_back(std::size_t(stars.tets[i]));
      SurfaceQuad quad;
      quad.diagonal = {a, b};
      quad.other_diagonal = {c, d};
      quad.faces = {f, g};
      if (!pair_tets_by_side(mesh, around, c, d, quad) || !other_cut_is_positive(mesh, quad)) continue;
      used[f] = used[g] = 1;
      quads.push_back(quad);
      break;
    }
  }
  return quads;
}

void swap_quad_diagonal(TetMesh& mesh, SurfaceQuad& quad) {
  const int a = quad.diagonal[0], b = quad.diagonal[1], c = quad.other_diagonal[0], d = quad.other_diagonal[1];
  for (std::size_t side = 0; side < 2; ++side) {
    if (quad.tets[2 * side] == SurfaceQuad::no_tet) continue;
    const auto [with_a, with_b] = swapped_side(mesh, quad, side);
    mesh.tets[quad.tets[2 * side]] = with_a;
    mesh.tets[quad.tets[2 * side + 1]] = with_b;
  }
  mesh.boundary_faces[quad.faces[0]] = {c, a, d};
  mesh.boundary_faces[quad.faces[1]] = {d, b, c};
  // (c, a, d) is (d, c, a) and (d, b, c) is (c, d, b): the shared edge is now d-c, with a on
  // the first face and b on the second, which is where the new tetrahedra went.
  quad.diagonal = {d, c};
  quad.other_diagonal = {a, b};
}

QuadDiagonals::QuadDiagonals(const std::vector<SurfaceQuad>& quads) {
  keys_.reserve(2 * quads.size());
  for (const SurfaceQuad& quad : quads) {
    keys_.push_back(edge_key(quad.diagonal[0], quad.diagonal[1]));
    keys_.push_back(edge_key(quad.other_diagonal[0], quad.other_diagonal[1]));
  }
  std::sort(keys_.begin(), keys_.end());
}

bool QuadDiagonals::operator()(int a, int b) const {
  return std::binary_search(keys_.begin(), keys_.end(), edge_key(a, b));
}

std::size_t follow_quad_cuts(TetMesh& mesh, std::vector<SurfaceQuad>& quads, const TriangleMesh& surface,
                             const std::vector<std::size_t>& triangle_of_face) {
  std::size_t swapped = 0;
  for (SurfaceQuad& quad : quads) {
    const auto& first = surface.triangles[triangle_of_face[quad.faces[0]]];
    const bool holds_diagonal = std::find(first.begin(), first.end(), quad.diagonal[0]) != first.end() &&
                                std::find(first.begin(), first.end(), quad.diagonal[1]) != first.end();
    if (holds_diagonal) continue;
    swap_quad_diagonal(mesh, quad);
    ++swapped;
  }
  return swapped;
}

}  // namespace molmesh
