#include "mesher/tetmesh/tet_mesh.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <stdexcept>
#include <unordered_map>
#include <unordered_set>

#include "mesher/core/mesh_ids.hpp"

namespace molmesh {

double tet_volume6(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                   const Eigen::Vector3d& d) {
  return (b - a).dot((c - a).cross(d - a));
}

namespace {

double tet_volume6(const TetMesh& mesh, const std::array<int, 4>& t) {
  return molmesh::tet_volume6(mesh.vertices[std::size_t(t[0])], mesh.vertices[std::size_t(t[1])],
                              mesh.vertices[std::size_t(t[2])], mesh.vertices[std::size_t(t[3])]);
}

using FaceKey = std::array<int, 3>;

FaceKey face_key(int a, int b, int c) {
  FaceKey key{a, b, c};
  std::sort(key.begin(), key.end());
  return key;
}

struct FaceKeyHash {
  std::size_t operator()(const FaceKey& f) const {
    std::size_t h = std::size_t(f[0]);
    h = h * 1000003u ^ std::size_t(f[1]);
    h = h * 1000003u ^ std::size_t(f[2]);
    return h;
  }
};

}  // namespace

std::size_t orient_positively(TetMesh& mesh) {
  std::size_t swapped = 0;
  for (auto& t : mesh.tets)
    if (tet_volume6(mesh, t) < 0.0) {
      std::swap(t[2], t[3]);
      ++swapped;
    }
  return swapped;
}

TetMesh merge_conforming_meshes(const std::vector<TetMesh>& meshes, std::size_t shared_vertices) {
  TetMesh merged;
  std::unordered_set<FaceKey, FaceKeyHash> tagged;
  for (const TetMesh& mesh : meshes) {
    if (mesh.vertices.size() < shared_vertices)
      throw std::invalid_argument("merge_conforming_meshes: a mesh has fewer vertices than are shared");
    if (&mesh == &meshes.front())
      merged.vertices.assign(mesh.vertices.begin(), mesh.vertices.begin() + std::ptrdiff_t(shared_vertices));
    const int offset = int(merged.vertices.size()) - int(shared_vertices);
    auto merged_index = [&](int v) { return std::size_t(v) < shared_vertices ? v : v + offset; };
    merged.vertices.insert(merged.vertices.end(), mesh.vertices.begin() + std::ptrdiff_t(shared_vertices), mesh.vertices.end());
    for (const auto& tet : mesh.tets)
      merged.tets.push_back({merged_index(tet[0]), merged_index(tet[1]), merged_index(tet[2]), merged_index(tet[3])});
    merged.tet_regions.insert(merged.tet_regions.end(), mesh.tet_regions.begin(), mesh.tet_regions.end());
    for (std::size_t f = 0; f < mesh.boundary_faces.size(); ++f) {
      const auto& face = mesh.boundary_faces[f];
      const std::array<int, 3> renumbered = {merged_index(face[0]), merged_index(face[1]), merged_index(face[2])};
      if (!tagged.insert(face_key(renumbered[0], renumbered[1], renumbered[2])).second) continue;
      merged.boundary_faces.push_back(renumbered);
      merged.boundary_ids.push_back(mesh.boundary_ids[f]);
    }
  }
  return merged;
}

std::map<int, RegionSummary> region_summaries(const TetMesh& mesh) {
  std::map<int, RegionSummary> regions;
  for (std::size_t t = 0; t < mesh.tets.size(); ++t) {
    RegionSummary& region = regions[mesh.tet_regions[t]];
    ++region.tetrahedra;
    region.volume += std::abs(tet_volume6(mesh, mesh.tets[t])) / 6.0;
  }
  return regions;
}

std::map<int, BoundarySummary> boundary_summaries(const TetMesh& mesh) {
  std::map<int, BoundarySummary> boundaries;
  for (std::size_t f = 0; f < mesh.boundary_faces.size(); ++f) {
    const auto& face = mesh.boundary_faces[f];
    const Eigen::Vector3d &a = mesh.vertices[std::size_t(face[0])], &b = mesh.vertices[std::size_t(face[1])],
                          &c = mesh.vertices[std::size_t(face[2])];
    BoundarySummary& boundary = boundaries[mesh.boundary_ids[f]];
    ++boundary.faces;
    boundary.area += 0.5 * (b - a).cross(c - a).norm();
  }
  return boundaries;
}

TriangleMesh tagged_surface(const TetMesh& mesh, const std::function<bool(int)>& select) {
  TriangleMesh surface;
  std::vector<int> new_index(mesh.vertices.size(), -1);
  for (std::size_t f = 0; f < mesh.boundary_faces.size(); ++f) {
    if (!select(mesh.boundary_ids[f])) continue;
    std::array<int, 3> triangle{};
    for (int c = 0; c < 3; ++c) {
      const int old_index = mesh.boundary_faces[f][c];
      if (old_index < 0 || std::size_t(old_index) >= mesh.vertices.size()) continue;
      int& index = new_index[std::size_t(old_index)];
      if (index < 0) {
        index = int(surface.vertices.size());
        surface.vertices.push_back(mesh.vertices[std::size_t(old_index)]);
      }
      triangle[c] = index;
    }
    surface.triangles.push_back(triangle);
  }
  return surface;
}

TetMeshCheck check_tet_mesh(const TetMesh& mesh) {
  TetMeshCheck check;
  const int vertex_count = int(mesh.vertices.size());
  std::vector<bool> used(mesh.vertices.size(), false);
  // Per face: how many tetrahedra use it and the regions on its two sides.
  struct FaceUse {
    int count = 0;
    int region[2] = {0, 0};
  };
  std::unordered_map<FaceKey, FaceUse, FaceKeyHash> faces;
  faces.reserve(2 * mesh.tets.size() + 16);
  for (std::size_t t = 0; t < mesh.tets.size(); ++t) {
    const auto& tet = mesh.tets[t];
    bool valid = true;
    for (int c : tet)
      if (c < 0 || c >= vertex_count) valid = false;
    if (!valid) {
      ++check.bad_indices;
      continue;
    }
    for (int c : tet) used[std::size_t(c)] = true;
    const double volume6 = tet_volume6(mesh, tet);
    if (volume6 < 0.0) ++check.inverted;
    const bool repeated = tet[0] == tet[1] || tet[0] == tet[2] || tet[0] == tet[3] || tet[1] == tet[2] ||
                          tet[1] == tet[3] || tet[2] == tet[3];
    if (volume6 == 0.0 || repeated) ++check.degenerate;
    for (const FaceKey& key : {face_key(tet[0], tet[1], tet[2]), face_key(tet[0], tet[1], tet[3]),
                               face_key(tet[0], tet[2], tet[3]), face_key(tet[1], tet[2], tet[3])}) {
      FaceUse& use = faces[key];
      if (use.count < 2) use.region[use.count] = mesh.tet_regions[t];
      ++use.count;
    }
  }
  check.unused_vertices = std::size_t(std::count(used.begin(), used.end(), false));

  std::unordered_map<FaceKey, int, FaceKeyHash> tag_count;
  for (const auto& face : mesh.boundary_faces) {
    bool valid = true;
    for (int c : face)
      if (c < 0 || c >= vertex_count) valid = false;
    if (!valid) {
      ++check.bad_indices;
      continue;
    }
    const FaceKey key = face_key(face[0], face[1], face[2]);
    if (++tag_count[key] == 2) ++check.multiply_tagged_faces;
    const auto found = faces.find(key);
    if (found == faces.end()) {
      ++check.stray_tagged_faces;
    } else if (found->second.count == 2 && found->second.region[0] == found->second.region[1]) {
      ++check.tagged_interior_faces;
    }
  }
  for (const auto& [key, use] : faces) {
    if (use.count > 2) ++check.overused_faces;
    const bool tagged = tag_count.count(key) != 0;
    if (use.count == 1 && !tagged) ++check.untagged_boundary_faces;
    if (use.count == 2 && use.region[0] != use.region[1] && !tagged) ++check.untagged_interfaces;
  }

  const SurfaceTopology molecular =
      surface_topology(tagged_surface(mesh, [](int id) { return id != mesh_ids::outer_boundary; }));
  check.molecular_surface_closed = molecular.closed_oriented_manifold();
  const SurfaceTopology outer =
      surface_topology(tagged_surface(mesh, [](int id) { return id == mesh_ids::outer_boundary; }));
  check.outer_boundary_closed = outer.closed_oriented_manifold();
  return check;
}

}  // namespace molmesh
