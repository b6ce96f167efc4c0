#pragma once
// A box of unit cubes around a cube-shaped molecule, for tests of the tetrahedral mesh's parts and
// cavities: every count and volume in it is known in closed form.

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <map>
#include <utility>
#include <vector>

#include "mesher/core/mesh_ids.hpp"
#include "mesher/tetmesh/tet_mesh.hpp"

namespace molmesh {

// The box [0, n]^3 of unit cubes, each cut into the six tetrahedra along its main diagonal
// (which conform across cubes), the molecule the cube [lo, hi]^3 inside it and the solvent
// around. The molecule's faces are tagged molecular_surface (counter-clockwise seen from the
// solvent), the box's outer_boundary (outward). Each unit square of those faces is cut along a
// diagonal, the same way on parallel faces, so an inner vertex of a face has six triangles
// around it, over area 3.
inline TetMesh box_around_cube(int n, int lo, int hi) {
  TetMesh mesh;
  auto index = [n](int i, int j, int k) { return (i * (n + 1) + j) * (n + 1) + k; };
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j)
      for (int k = 0; k <= n; ++k) mesh.vertices.push_back(Eigen::Vector3d(i, j, k));
  const std::array<std::array<int, 3>, 6> orders = {{{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}}};
  auto inside = [&](int x) { return lo <= x && x < hi; };
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k)
        for (const auto& order : orders) {
          std::array<int, 3> at = {i, j, k};
          std::array<int, 4> tet{};
          tet[0] = index(at[0], at[1], at[2]);
          for (int step = 0; step < 3; ++step) {
            ++at[std::size_t(order[std::size_t(step)])];
            tet[std::size_t(step) + 1] = index(at[0], at[1], at[2]);
          }
          const auto& p = mesh.vertices;
          if (tet_volume6(p[std::size_t(tet[0])], p[std::size_t(tet[1])], p[std::size_t(tet[2])], p[std::size_t(tet[3])]) < 0)
            std::swap(tet[2], tet[3]);
          mesh.tets.push_back(tet);
          mesh.tet_regions.push_back(inside(i) && inside(j) && inside(k) ? mesh_ids::molecule : mesh_ids::solvent);
        }
  // Each face with the tetrahedra that have it, oriented away from each.
  std::map<std::array<int, 3>, std::vector<std::pair<int, std::array<int, 3>>>> faces;
  for (std::size_t t = 0; t < mesh.tets.size(); ++t)
    for (int skip = 0; skip < 4; ++skip) {
      const auto& tet = mesh.tets[t];
      std::array<int, 3> face{};
      for (int c = 0, m = 0; c < 4; ++c)
        if (c != skip) face[std::size_t(m++)] = tet[std::size_t(c)];
      const auto& p = mesh.vertices;
      const Eigen::Vector3d normal =
          (p[std::size_t(face[1])] - p[std::size_t(face[0])]).cross(p[std::size_t(face[2])] - p[std::size_t(face[0])]);
      if (normal.dot(p[std::size_t(tet[std::size_t(skip)])] - p[std::size_t(face[0])]) > 0.0) std::swap(face[1], face[2]);
      std::array<int, 3> key = face;
      std::sort(key.begin(), key.end());
      faces[key].push_back({int(t), face});
    }
  for (const auto& [key, uses] : faces) {
    if (uses.size() == 1) {
      mesh.boundary_faces.push_back(uses[0].second);
      mesh.boundary_ids.push_back(mesh_ids::outer_boundary);
    } else {
      for (const auto& [t, away] : uses)
        if (mesh.tet_regions[std::size_t(t)] == mesh_ids::molecule &&
            mesh.tet_regions[std::size_t(uses[0].first == t ? uses[1].first : uses[0].first)] == mesh_ids::solvent) {
          mesh.boundary_faces.push_back(away);
          mesh.boundary_ids.push_back(mesh_ids::molecular_surface);
        }
    }
  }
  return mesh;
}

}  // namespace molmesh
