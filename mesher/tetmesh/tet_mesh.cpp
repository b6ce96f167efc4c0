#include "mesher/tetmesh/tet_mesh.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <numeric>
#include <set>
#include <stdexcept>
#include <unordered_map>
#include <unordered_set>
#include <utility>

#include "mesher/core/mesh_ids.hpp"
#include "mesher/core/parallel.hpp"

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

VertexTets tets_around_vertices(const TetMesh& mesh, int threads) {
  // A counting sort of the (corner, tetrahedron) pairs by corner. Each thread counts, then
  // places, the corners of its own run of tetrahedra, and the runs' places in a row follow the
  // runs' order, so every row comes out in increasing order whatever the thread count. (Splitting
  // by vertex instead had every thread read every tetrahedron and branch unpredictably on each
  // corner: two threads were hardly faster than one.)
  const std::size_t n = mesh.vertices.size(), m = mesh.tets.size();
  const std::size_t runs = std::min<std::size_t>(std::size_t(resolve_thread_count(threads)), m / 65536 + 1);
  const std::size_t run_length = (m + runs - 1) / runs;
  std::vector<std::vector<std::size_t>> next(runs);  // per run: its count, then its next place, per vertex
  parallel_for_chunks(runs, 1, threads, [&](std::size_t begin, std::size_t end) {
    for (std::size_t run = begin; run < end; ++run) {
      next[run].assign(n, 0);
      std::size_t* count = next[run].data();
      for (std::size_t t = run * run_length, last = std::min(m, (run + 1) * run_length); t < last; ++t)
        for (const int v : mesh.tets[t]) ++count[v];
    }
  });
  VertexTets around;
  around.offsets.resize(n + 1);
  std::size_t uses = 0;
  for (std::size_t v = 0; v < n; ++v) {
    around.offsets[v] = uses;
    for (std::vector<std::size_t>& counts : next) uses += std::exchange(counts[v], uses);
  }
  around.offsets[n] = uses;
  around.tets.resize(uses);
  parallel_for_chunks(runs, 1, threads, [&](std::size_t begin, std::size_t end) {
    for (std::size_t run = begin; run < end; ++run) {
      std::size_t* place = next[run].data();
      int* row = around.tets.data();
      for (std::size_t t = run * run_length, last = std::min(m, (run + 1) * run_length); t < last; ++t)
        for (const int v : mesh.tets[t]) row[place[v]++] = int(t);
    }
  });
  return around;
}

VertexTets tets_around_vertices(const TetMesh& mesh, const std::vector<int>& tets) {
  // Counts, then the rows' ends, filled back to front so that each ends where the next begins.
  const std::size_t n = mesh.vertices.size();
  VertexTets around;
  around.offsets.assign(n + 1, 0);
  for (const int t : tets)
    for (const int v : mesh.tets[std::size_t(t)]) ++around.offsets[std::size_t(v)];
  for (std::size_t v = 1; v <= n; ++v) around.offsets[v] += around.offsets[v - 1];
  around.tets.resize(around.offsets[n]);
  for (auto t = tets.rbegin(); t != tets.rend(); ++t)
    for (const int v : mesh.tets[std::size_t(*t)]) around.tets[--around.offsets[std::size_t(v)]] = *t;
  return around;
}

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
  std::size_t vertices = shared_vertices, tets = 0;
  for (const TetMesh& mesh : meshes) {
    vertices += mesh.vertices.size() - std::min(mesh.vertices.size(), shared_vertices);
    tets += mesh.tets.size();
  }
  merged.vertices.reserve(vertices);
  merged.tets.reserve(tets);
  merged.tet_regions.reserve(tets);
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

std::vector<TetMesh> split_regions(const TetMesh& mesh, std::size_t shared_vertices, int threads) {
  const std::set<int> regions(mesh.tet_regions.begin(), mesh.tet_regions.end());
  const std::vector<int> region_of_part(regions.begin(), regions.end());
  std::unordered_map<FaceKey, std::size_t, FaceKeyHash> tagged;
  // Most tetrahedra have no face whose corners are all on tagged faces; those skip the lookups.
  std::vector<char> on_tagged(mesh.vertices.size(), 0);
  for (std::size_t f = 0; f < mesh.boundary_faces.size(); ++f) {
    const auto& face = mesh.boundary_faces[f];
    tagged.emplace(face_key(face[0], face[1], face[2]), f);
    for (const int v : face) on_tagged[std::size_t(v)] = 1;
  }
  // Each part is gathered on its own thread from a pass over all the tetrahedra.
  std::vector<TetMesh> parts(region_of_part.size());
  parallel_for_chunks(parts.size(), 1, threads, [&](std::size_t begin, std::size_t end) {
    for (std::size_t p = begin; p < end; ++p) {
      TetMesh& part = parts[p];
      std::vector<int> local(mesh.vertices.size(), -1);
      part.vertices.assign(mesh.vertices.begin(), mesh.vertices.begin() + std::ptrdiff_t(shared_vertices));
      for (std::size_t v = 0; v < shared_vertices; ++v) local[v] = int(v);
      std::vector<char> bounds(mesh.boundary_faces.size(), 0);
      for (std::size_t t = 0; t < mesh.tets.size(); ++t) {
        if (mesh.tet_regions[t] != region_of_part[p]) continue;
        const auto& tet = mesh.tets[t];
        std::array<int, 4> corners{};
        for (int c = 0; c < 4; ++c) {
          int& id = local[std::size_t(tet[std::size_t(c)])];
          if (id < 0) {
            id = int(part.vertices.size());
            part.vertices.push_back(mesh.vertices[std::size_t(tet[std::size_t(c)])]);
          }
          corners[std::size_t(c)] = id;
        }
        part.tets.push_back(corners);
        part.tet_regions.push_back(mesh.tet_regions[t]);
        for (int skip = 0; skip < 4; ++skip) {
          const int a = tet[std::size_t((skip + 1) % 4)], b = tet[std::size_t((skip + 2) % 4)],
                    c = tet[std::size_t((skip + 3) % 4)];
          if (!on_tagged[std::size_t(a)] || !on_tagged[std::size_t(b)] || !on_tagged[std::size_t(c)]) continue;
          const auto it = tagged.find(face_key(a, b, c));
          if (it != tagged.end()) bounds[it->second] = 1;
        }
      }
      for (std::size_t f = 0; f < mesh.boundary_faces.size(); ++f) {
        if (!bounds[f]) continue;
        const auto& face = mesh.boundary_faces[f];
        part.boundary_faces.push_back({local[std::size_t(face[0])], local[std::size_t(face[1])], local[std::size_t(face[2])]});
        part.boundary_ids.push_back(mesh.boundary_ids[f]);
      }
    }
  });
  return parts;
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

namespace {

// The counts of check_tet_mesh that come from matching faces: each tetrahedron face's uses, with
// their regions, against the tagged faces.
struct FaceCounts {
  std::size_t overused = 0, untagged_boundary = 0, untagged_interfaces = 0, multiply_tagged = 0, stray_tagged = 0,
              tagged_interior = 0;
};

// The face counts of the faces whose smallest corner is in [low, high), from `tets` (the valid
// tetrahedra with a face there) and the valid tagged faces. Every use of a face sorts next to
// the others (a sort beats a hash map of faces by about 4x on meshes of 10^5-10^6): the uses go
// into buckets by their smallest corner, then each bucket, the few dozen faces at one vertex, is
// sorted, which is about three times faster than sorting all the uses at once.
FaceCounts count_faces_in_range(const TetMesh& mesh, const int* tets_begin, const int* tets_end,
                                const std::vector<FaceKey>& tagged_faces, int low, int high) {
  struct FaceUse {
    FaceKey key;
    int region;
  };
  // Visits each face use with its smallest corner in the range: the faces of a tetrahedron whose
  // corners are sorted are sorted too.
  auto for_each_use = [&](auto&& visit) {
    for (const int* t = tets_begin; t != tets_end; ++t) {
      std::array<int, 4> c = mesh.tets[std::size_t(*t)];
      std::sort(c.begin(), c.end());
      const int region = mesh.tet_regions[std::size_t(*t)];
      for (const FaceKey& key : {FaceKey{c[0], c[1], c[2]}, FaceKey{c[0], c[1], c[3]}, FaceKey{c[0], c[2], c[3]},
                                 FaceKey{c[1], c[2], c[3]}})
        if (key[0] >= low && key[0] < high) visit(key, region);
    }
  };
  const std::size_t span = std::size_t(high - low);
  std::vector<std::size_t> bucket_start(span + 1, 0);
  for_each_use([&](const FaceKey& key, int) { ++bucket_start[std::size_t(key[0] - low) + 1]; });
  std::partial_sum(bucket_start.begin(), bucket_start.end(), bucket_start.begin());
  std::vector<FaceUse> uses(bucket_start[span]);
  {
    std::vector<std::size_t> next(bucket_start.begin(), bucket_start.end() - 1);
    for_each_use([&](const FaceKey& key, int region) { uses[next[std::size_t(key[0] - low)]++] = {key, region}; });
  }
  // Within a bucket the smallest corners are equal.
  for (std::size_t b = 0; b < span; ++b)
    std::sort(uses.begin() + std::ptrdiff_t(bucket_start[b]), uses.begin() + std::ptrdiff_t(bucket_start[b + 1]),
              [](const FaceUse& x, const FaceUse& y) {
                return x.key[1] != y.key[1] ? x.key[1] < y.key[1] : x.key[2] < y.key[2];
              });
  std::vector<FaceKey> tagged;
  for (const FaceKey& key : tagged_faces)
    if (key[0] >= low && key[0] < high) tagged.push_back(key);
  std::sort(tagged.begin(), tagged.end());
  FaceCounts counts;
  for (std::size_t i = 0; i < tagged.size();) {
    std::size_t j = i + 1;
    while (j < tagged.size() && tagged[j] == tagged[i]) ++j;
    if (j - i >= 2) ++counts.multiply_tagged;
    i = j;
  }
  tagged.erase(std::unique(tagged.begin(), tagged.end()), tagged.end());
  // Walk the faces and the tagged faces together, both in key order.
  std::size_t next_tagged = 0;
  for (std::size_t i = 0; i < uses.size();) {
    std::size_t j = i + 1;
    while (j < uses.size() && uses[j].key == uses[i].key) ++j;
    const std::size_t count = j - i;
    const bool interface = count == 2 && uses[i].region != uses[i + 1].region;
    while (next_tagged < tagged.size() && tagged[next_tagged] < uses[i].key) {
      ++counts.stray_tagged;
      ++next_tagged;
    }
    const bool is_tagged = next_tagged < tagged.size() && tagged[next_tagged] == uses[i].key;
    if (is_tagged) {
      ++next_tagged;
      if (count == 2 && !interface) ++counts.tagged_interior;
    }
    if (count > 2) ++counts.overused;
    if (count == 1 && !is_tagged) ++counts.untagged_boundary;
    if (interface && !is_tagged) ++counts.untagged_interfaces;
    i = j;
  }
  counts.stray_tagged += tagged.size() - next_tagged;
  return counts;
}

}  // namespace

TetMeshCheck check_tet_mesh(const TetMesh& mesh, int threads) {
  TetMeshCheck check;
  const int vertex_count = int(mesh.vertices.size());
  std::vector<bool> used(mesh.vertices.size(), false);
  std::vector<char> tet_valid(mesh.tets.size(), 0);
  std::size_t valid_tets = 0;
  // Faces by their smallest corner, to split the matching into ranges of corners of about equal
  // numbers of faces; each range is matched on its own, so any split gives the same counts.
  std::vector<std::size_t> faces_at(mesh.vertices.size() + 1, 0);
  for (std::size_t t = 0; t < mesh.tets.size(); ++t) {
    const auto& tet = mesh.tets[t];
    bool valid = true;
    for (int c : tet)
      if (c < 0 || c >= vertex_count) valid = false;
    if (!valid) {
      ++check.bad_indices;
      continue;
    }
    tet_valid[t] = 1;
    for (int c : tet) used[std::size_t(c)] = true;
    const double volume6 = tet_volume6(mesh, tet);
    if (volume6 < 0.0) ++check.inverted;
    const bool repeated = tet[0] == tet[1] || tet[0] == tet[2] || tet[0] == tet[3] || tet[1] == tet[2] ||
                          tet[1] == tet[3] || tet[2] == tet[3];
    if (volume6 == 0.0 || repeated) ++check.degenerate;
    std::array<int, 4> corners = tet;
    std::sort(corners.begin(), corners.end());
    faces_at[std::size_t(corners[0])] += 3;  // the faces through the smallest corner
    ++faces_at[std::size_t(corners[1])];     // and the one opposite it
    ++valid_tets;
  }
  check.unused_vertices = std::size_t(std::count(used.begin(), used.end(), false));
  std::vector<FaceKey> tagged;
  tagged.reserve(mesh.boundary_faces.size());
  for (const auto& face : mesh.boundary_faces) {
    bool valid = true;
    for (int c : face)
      if (c < 0 || c >= vertex_count) valid = false;
    if (valid)
      tagged.push_back(face_key(face[0], face[1], face[2]));
    else
      ++check.bad_indices;
  }

  // Ranges of smallest corners with about faces_per_range face uses each (at 16 bytes a use),
  // and at least one per thread. Each range is matched on its own, so any split gives the same
  // counts, and the ranges matched at once bound the memory.
  constexpr std::size_t faces_per_range = std::size_t(1) << 22;
  const std::size_t total_faces = 4 * valid_tets;
  const std::size_t parts = std::max<std::size_t>(std::size_t(resolve_thread_count(threads)),
                                                  (total_faces + faces_per_range - 1) / faces_per_range);
  std::vector<int> bounds{0};
  std::vector<int> range_of(mesh.vertices.size(), 0);
  for (std::size_t v = 0, sum = 0; v < mesh.vertices.size(); ++v) {
    range_of[v] = int(bounds.size()) - 1;
    sum += faces_at[v];
    if (bounds.size() < parts && sum * parts >= bounds.size() * total_faces) bounds.push_back(int(v) + 1);
  }
  bounds.push_back(vertex_count);
  const std::size_t ranges = bounds.size() - 1;
  // Each range's tetrahedra: those whose smallest or second smallest corner lies in it, since
  // every face's smallest corner is one of those two.
  auto for_ranges_of = [&](std::size_t t, auto&& visit) {
    std::array<int, 4> corners = mesh.tets[t];
    std::sort(corners.begin(), corners.end());
    const int first = range_of[std::size_t(corners[0])], second = range_of[std::size_t(corners[1])];
    visit(first);
    if (second != first) visit(second);
  };
  std::vector<std::size_t> range_start(ranges + 1, 0);
  for (std::size_t t = 0; t < mesh.tets.size(); ++t)
    if (tet_valid[t]) for_ranges_of(t, [&](int r) { ++range_start[std::size_t(r) + 1]; });
  for (std::size_t r = 0; r < ranges; ++r) range_start[r + 1] += range_start[r];
  std::vector<int> range_tets(range_start.back());
  {
    std::vector<std::size_t> next(range_start.begin(), range_start.end() - 1);
    for (std::size_t t = 0; t < mesh.tets.size(); ++t)
      if (tet_valid[t]) for_ranges_of(t, [&](int r) { range_tets[next[std::size_t(r)]++] = int(t); });
  }
  std::vector<FaceCounts> counts(ranges);
  parallel_for_chunks(ranges, 1, threads, [&](std::size_t begin, std::size_t end) {
    for (std::size_t p = begin; p < end; ++p)
      counts[p] = count_faces_in_range(mesh, range_tets.data() + range_start[p], range_tets.data() + range_start[p + 1],
                                       tagged, bounds[p], bounds[p + 1]);
  });
  for (const FaceCounts& c : counts) {
    check.overused_faces += c.overused;
    check.untagged_boundary_faces += c.untagged_boundary;
    check.untagged_interfaces += c.untagged_interfaces;
    check.multiply_tagged_faces += c.multiply_tagged;
    check.stray_tagged_faces += c.stray_tagged;
    check.tagged_interior_faces += c.tagged_interior;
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
