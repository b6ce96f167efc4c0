#include "mesher/tetmesh/uniform_refinement.hpp"

#include <algorithm>
#include <cstdint>
#include <limits>
#include <numeric>
#include <unordered_map>

#include "mesher/core/error.hpp"
#include "mesher/core/morton_code.hpp"

namespace molmesh {

namespace {

std::uint64_t edge_key(int a, int b) {
  if (a > b) std::swap(a, b);
  return (std::uint64_t(std::uint32_t(a)) << 32) | std::uint32_t(b);
}

// The midpoints of the refined mesh's edges: one new vertex per edge, numbered after the old
// vertices in order of first request.
class EdgeMidpoints {
 public:
  EdgeMidpoints(TetMesh& refined, const TetMesh& mesh, const std::map<int, CurvedBoundary>& spheres)
      : refined_(refined), first_midpoint_(int(mesh.vertices.size())) {
    midpoint_of_.reserve(mesh.tets.size() * 3 / 2 + mesh.boundary_faces.size());
    for (std::size_t f = 0; f < mesh.boundary_faces.size(); ++f) {
      const auto sphere = spheres.find(mesh.boundary_ids[f]);
      if (sphere == spheres.end()) continue;
      const auto& face = mesh.boundary_faces[f];
      for (int e = 0; e < 3; ++e) sphere_of_edge_[edge_key(face[e], face[(e + 1) % 3])] = &sphere->second;
    }
  }

  int operator()(int a, int b) {
    const auto [it, inserted] = midpoint_of_.emplace(edge_key(a, b), int(refined_.vertices.size()));
    if (inserted) {
      Eigen::Vector3d midpoint = 0.5 * (refined_.vertices[std::size_t(a)] + refined_.vertices[std::size_t(b)]);
      const auto sphere = sphere_of_edge_.find(it->first);
      if (sphere != sphere_of_edge_.end()) {
        const Eigen::Vector3d radial = midpoint - sphere->second->center;
        midpoint = sphere->second->center + sphere->second->radius * radial.normalized();
      }
      refined_.vertices.push_back(midpoint);
      ends_.push_back({a, b});
      on_sphere_.push_back(sphere != sphere_of_edge_.end());
    }
    return it->second;
  }

  // Moves midpoint v back onto its straight edge; false if it is not a midpoint on a sphere.
  bool straighten(int v) {
    if (v < first_midpoint_ || !on_sphere_[std::size_t(v - first_midpoint_)]) return false;
    const auto [a, b] = ends_[std::size_t(v - first_midpoint_)];
    refined_.vertices[std::size_t(v)] = 0.5 * (refined_.vertices[std::size_t(a)] + refined_.vertices[std::size_t(b)]);
    on_sphere_[std::size_t(v - first_midpoint_)] = false;
    return true;
  }

 private:
  TetMesh& refined_;
  int first_midpoint_;
  std::vector<std::pair<int, int>> ends_;  // per midpoint, its edge
  std::vector<bool> on_sphere_;            // per midpoint
  std::unordered_map<std::uint64_t, int> midpoint_of_;
  std::unordered_map<std::uint64_t, const CurvedBoundary*> sphere_of_edge_;
};

// The octahedron's three diagonals, as pairs of edge-midpoint slots (01 02 03 12 13 23 = 0..5),
// each with the cycle of the other four midpoints around it.
struct OctahedronCut {
  int a, b;
  int cycle[4];
};
constexpr OctahedronCut octahedron_cuts[3] = {
    {0, 5, {1, 2, 4, 3}},  // m01–m23 around m02 m03 m13 m12
    {1, 4, {0, 2, 5, 3}},  // m02–m13 around m01 m03 m23 m12
    {2, 3, {0, 1, 5, 4}},  // m03–m12 around m01 m02 m23 m13
};

// Appends the child with corners `slots` (0-3 the parent's vertices, 4-9 its edge midpoints
// 01 02 03 12 13 23), oriented as the unmoved midpoints `straight` say, which is how the parent is
// divided (a midpoint moved onto a sphere may turn the child's actual corners inside out).
void add_child(TetMesh& refined, const std::array<int, 10>& vertex, const std::array<Eigen::Vector3d, 10>& straight,
               std::array<int, 4> slots, int region) {
  if (tet_volume6(straight[std::size_t(slots[0])], straight[std::size_t(slots[1])], straight[std::size_t(slots[2])],
                  straight[std::size_t(slots[3])]) < 0.0)
    std::swap(slots[2], slots[3]);
  std::array<int, 4> tet;
  for (int c = 0; c < 4; ++c) tet[std::size_t(c)] = vertex[std::size_t(slots[std::size_t(c)])];
  refined.tets.push_back(tet);
  refined.tet_regions.push_back(region);
}

// The parents (children 8t..8t+7) of `refined` with a child of non-positive volume.
std::vector<std::size_t> parents_of_inverted_children(const TetMesh& refined) {
  std::vector<std::size_t> parents;
  const auto& v = refined.vertices;
  for (std::size_t child = 0; child < refined.tets.size(); ++child) {
    const auto& c = refined.tets[child];
    if (tet_volume6(v[std::size_t(c[0])], v[std::size_t(c[1])], v[std::size_t(c[2])], v[std::size_t(c[3])]) > 0.0) continue;
    if (parents.empty() || parents.back() != child / 8) parents.push_back(child / 8);
  }
  return parents;
}

}  // namespace

TetMesh refine_uniformly(const TetMesh& mesh, const std::map<int, CurvedBoundary>& spheres) {
  TetMesh refined;
  refined.vertices.reserve(mesh.vertices.size() + mesh.tets.size() * 3 / 2 + mesh.boundary_faces.size());
  refined.vertices.insert(refined.vertices.end(), mesh.vertices.begin(), mesh.vertices.end());
  refined.tets.reserve(8 * mesh.tets.size());
  refined.tet_regions.reserve(8 * mesh.tets.size());
  EdgeMidpoints midpoint(refined, mesh, spheres);

  constexpr int edges[6][2] = {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}};
  for (std::size_t t = 0; t < mesh.tets.size(); ++t) {
    const int region = mesh.tet_regions[t];
    std::array<int, 10> vertex;
    std::array<Eigen::Vector3d, 10> straight;
    for (int c = 0; c < 4; ++c) {
      vertex[std::size_t(c)] = mesh.tets[t][std::size_t(c)];
      straight[std::size_t(c)] = mesh.vertices[std::size_t(vertex[std::size_t(c)])];
    }
    for (int e = 0; e < 6; ++e) {
      const int a = edges[e][0], b = edges[e][1];
      vertex[std::size_t(4 + e)] = midpoint(vertex[std::size_t(a)], vertex[std::size_t(b)]);
      straight[std::size_t(4 + e)] = 0.5 * (straight[std::size_t(a)] + straight[std::size_t(b)]);
    }
    // The corners: the parent scaled by 1/2 about each of its vertices.
    add_child(refined, vertex, straight, {0, 4, 5, 6}, region);
    add_child(refined, vertex, straight, {4, 1, 7, 8}, region);
    add_child(refined, vertex, straight, {5, 7, 2, 9}, region);
    add_child(refined, vertex, straight, {6, 8, 9, 3}, region);

    const OctahedronCut* cut = &octahedron_cuts[0];
    double shortest = std::numeric_limits<double>::infinity();
    for (const OctahedronCut& candidate : octahedron_cuts) {
      const double length = (refined.vertices[std::size_t(vertex[std::size_t(4 + candidate.a)])] -
                             refined.vertices[std::size_t(vertex[std::size_t(4 + candidate.b)])])
                                 .squaredNorm();
      if (length < shortest) {
        shortest = length;
        cut = &candidate;
      }
    }
    for (int i = 0; i < 4; ++i)
      add_child(refined, vertex, straight, {4 + cut->a, 4 + cut->b, 4 + cut->cycle[i], 4 + cut->cycle[(i + 1) % 4]},
                region);
  }
  refined.boundary_faces.reserve(4 * mesh.boundary_faces.size());
  refined.boundary_ids.reserve(4 * mesh.boundary_faces.size());
  for (std::size_t f = 0; f < mesh.boundary_faces.size(); ++f) {
    const auto& [a, b, c] = mesh.boundary_faces[f];
    const int ab = midpoint(a, b), bc = midpoint(b, c), ca = midpoint(c, a);
    for (const std::array<int, 3>& child :
         {std::array<int, 3>{a, ab, ca}, {ab, b, bc}, {ca, bc, c}, {ab, bc, ca}}) {
      refined.boundary_faces.push_back(child);
      refined.boundary_ids.push_back(mesh.boundary_ids[f]);
    }
  }

  // A midpoint moved onto its sphere can pass through a tetrahedron that lies between the sphere
  // and its chords (a sliver with all four corners on the sphere, say) and turn children inside
  // out. The midpoints of such parents go back onto their straight edges, where the parent's red
  // refinement is valid, and the boundary stays flat there. Neighbours sharing a midpoint are
  // rechecked in the next pass.
  for (std::vector<std::size_t> inverted = parents_of_inverted_children(refined); !inverted.empty();
       inverted = parents_of_inverted_children(refined)) {
    std::size_t straightened = 0;
    for (const std::size_t t : inverted)
      for (std::size_t child = 8 * t; child < 8 * t + 8; ++child)
        for (const int v : refined.tets[child]) straightened += midpoint.straighten(v) ? 1 : 0;
    if (straightened == 0)
      throw InputError("cannot refine the mesh uniformly: " + std::to_string(inverted.size()) +
                       " of its tetrahedra are flat or inverted; mesh it again");
  }
  return refined;
}

void order_for_locality(TetMesh& mesh) {
  if (mesh.tets.empty()) return;
  Eigen::Vector3d low = mesh.vertices.front(), high = low;
  for (const Eigen::Vector3d& p : mesh.vertices) {
    low = low.cwiseMin(p);
    high = high.cwiseMax(p);
  }
  const double extent = std::max((high - low).maxCoeff(), 1e-300);
  const double scale = double((1u << 21) - 1) / extent;
  std::vector<std::uint64_t> code(mesh.tets.size());
  for (std::size_t t = 0; t < mesh.tets.size(); ++t) {
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    for (const int v : mesh.tets[t]) centroid += 0.25 * mesh.vertices[std::size_t(v)];
    const Eigen::Vector3d cell = (centroid - low) * scale;
    code[t] = morton_code({std::int64_t(cell.x()), std::int64_t(cell.y()), std::int64_t(cell.z())});
  }
  std::vector<std::size_t> order(mesh.tets.size());
  std::iota(order.begin(), order.end(), std::size_t(0));
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return code[a] < code[b]; });

  std::vector<int> new_index(mesh.vertices.size(), -1);
  std::vector<Eigen::Vector3d> vertices;
  vertices.reserve(mesh.vertices.size());
  std::vector<std::array<int, 4>> tets;
  std::vector<int> regions;
  tets.reserve(mesh.tets.size());
  regions.reserve(mesh.tets.size());
  for (const std::size_t t : order) {
    std::array<int, 4> tet = mesh.tets[t];
    for (int& v : tet) {
      if (new_index[std::size_t(v)] < 0) {
        new_index[std::size_t(v)] = int(vertices.size());
        vertices.push_back(mesh.vertices[std::size_t(v)]);
      }
      v = new_index[std::size_t(v)];
    }
    tets.push_back(tet);
    regions.push_back(mesh.tet_regions[t]);
  }
  // Vertices no tetrahedron uses keep a place at the end, so tagged faces stay valid.
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v)
    if (new_index[v] < 0) {
      new_index[v] = int(vertices.size());
      vertices.push_back(mesh.vertices[v]);
    }

  std::vector<std::pair<int, std::size_t>> face_order(mesh.boundary_faces.size());
  for (std::size_t f = 0; f < mesh.boundary_faces.size(); ++f) {
    auto& face = mesh.boundary_faces[f];
    for (int& v : face) v = new_index[std::size_t(v)];
    face_order[f] = {*std::min_element(face.begin(), face.end()), f};
  }
  std::sort(face_order.begin(), face_order.end());
  std::vector<std::array<int, 3>> faces;
  std::vector<int> ids;
  faces.reserve(face_order.size());
  ids.reserve(face_order.size());
  for (const auto& [first_vertex, f] : face_order) {
    faces.push_back(mesh.boundary_faces[f]);
    ids.push_back(mesh.boundary_ids[f]);
  }
  mesh.vertices = std::move(vertices);
  mesh.tets = std::move(tets);
  mesh.tet_regions = std::move(regions);
  mesh.boundary_faces = std::move(faces);
  mesh.boundary_ids = std::move(ids);
}

}  // namespace molmesh
