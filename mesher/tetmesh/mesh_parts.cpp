#include "mesher/tetmesh/mesh_parts.hpp"

#include <algorithm>
#include <mutex>
#include <numeric>
#include <stdexcept>

#include "mesher/core/parallel.hpp"
#include "mesher/core/sort_unique.hpp"

namespace molmesh {

std::vector<int> tets_near(const TetMesh& mesh, const std::vector<int>& seeds, int rings, int threads) {
  std::vector<char> reached(mesh.vertices.size(), 0);
  for (const int v : seeds) reached[std::size_t(v)] = 1;
  std::vector<int> chosen(mesh.tets.size(), -1);
  std::mutex found_lock;
  for (int ring = 0; ring < rings; ++ring) {
    // The ring's tetrahedra are found against the vertices reached before it, then their corners
    // are reached: a set, whatever order the threads find them in.
    std::vector<int> found;
    parallel_for_chunks(mesh.tets.size(), std::size_t(1) << 16, threads, [&](std::size_t begin, std::size_t end) {
      std::vector<int> mine;
      for (std::size_t t = begin; t < end; ++t) {
        if (chosen[t] == 0) continue;
        const std::array<int, 4>& c = mesh.tets[t];
        if (reached[std::size_t(c[0])] | reached[std::size_t(c[1])] | reached[std::size_t(c[2])] | reached[std::size_t(c[3])]) {
          chosen[t] = 0;
          mine.push_back(int(t));
        }
      }
      const std::lock_guard<std::mutex> lock(found_lock);
      found.insert(found.end(), mine.begin(), mine.end());
    });
    for (const int t : found)
      for (const int c : mesh.tets[std::size_t(t)]) reached[std::size_t(c)] = 1;
  }
  return chosen;
}

std::vector<int> tets_in_parts(const std::vector<int>& part_of) {
  std::vector<int> tets;
  for (std::size_t t = 0; t < part_of.size(); ++t)
    if (part_of[t] >= 0) tets.push_back(int(t));
  return tets;
}

std::vector<MeshPart> cut_out_parts(const TetMesh& mesh, const VertexTets& around, const std::vector<int>& part_of,
                                    int parts) {
  std::vector<MeshPart> out(static_cast<std::size_t>(parts));
  std::vector<std::vector<int>> tets_of(out.size());
  for (std::size_t t = 0; t < mesh.tets.size(); ++t)
    if (part_of[t] >= 0) tets_of[std::size_t(part_of[t])].push_back(int(t));
  std::vector<int> local_of(mesh.vertices.size(), -1);
  for (std::size_t p = 0; p < out.size(); ++p) {
    MeshPart& part = out[p];
    for (const int t : tets_of[p])
      for (const int c : mesh.tets[std::size_t(t)])
        if (local_of[std::size_t(c)] < 0) {
          local_of[std::size_t(c)] = 0;
          part.global_of.push_back(c);
        }
    std::sort(part.global_of.begin(), part.global_of.end());  // the mesh's order
    for (std::size_t i = 0; i < part.global_of.size(); ++i) {
      local_of[std::size_t(part.global_of[i])] = int(i);
      part.mesh.vertices.push_back(mesh.vertices[std::size_t(part.global_of[i])]);
    }
    for (const int t : tets_of[p]) {
      std::array<int, 4> local = mesh.tets[std::size_t(t)];
      for (int& c : local) c = local_of[std::size_t(c)];
      part.mesh.tets.push_back(local);
      part.mesh.tet_regions.push_back(mesh.tet_regions[std::size_t(t)]);
    }
    for (const int v : part.global_of) local_of[std::size_t(v)] = -1;
  }
  // A tagged face belongs to each part where one of the part's tetrahedra has it.
  for (std::size_t f = 0; f < mesh.boundary_faces.size(); ++f) {
    const std::array<int, 3>& face = mesh.boundary_faces[f];
    int first_part = -1;
    for (std::size_t k = around.offsets[std::size_t(face[0])]; k < around.offsets[std::size_t(face[0]) + 1]; ++k) {
      const int t = around.tets[k];
      const int p = part_of[std::size_t(t)];
      if (p < 0 || p == first_part || !has_corner(mesh.tets[std::size_t(t)], face[1]) ||
          !has_corner(mesh.tets[std::size_t(t)], face[2]))
        continue;
      first_part = first_part < 0 ? p : first_part;
      MeshPart& part = out[std::size_t(p)];
      auto local = [&](int v) {
        return int(std::lower_bound(part.global_of.begin(), part.global_of.end(), v) - part.global_of.begin());
      };
      part.mesh.boundary_faces.push_back({local(face[0]), local(face[1]), local(face[2])});
      part.mesh.boundary_ids.push_back(mesh.boundary_ids[f]);
    }
  }
  return out;
}

int split_parts_by_region(const TetMesh& mesh, std::vector<int>& part_of) {
  std::vector<int> regions;
  for (std::size_t t = 0; t < mesh.tets.size(); ++t)
    if (part_of[t] >= 0) regions.push_back(mesh.tet_regions[t]);
  sort_unique(regions);
  for (std::size_t t = 0; t < mesh.tets.size(); ++t)
    if (part_of[t] >= 0)
      part_of[t] = int(std::lower_bound(regions.begin(), regions.end(), mesh.tet_regions[t]) - regions.begin());
  return int(regions.size());
}

std::vector<int> put_back_parts(TetMesh& mesh, const std::vector<int>& part_of, const std::vector<MeshPart>& parts,
                                bool drop) {
  std::vector<std::vector<int>> global_after(parts.size());
  std::vector<int> removed;  // vertices the parts' work removed
  for (std::size_t p = 0; p < parts.size(); ++p) {
    const MeshPart& part = parts[p];
    global_after[p].assign(part.mesh.vertices.size(), -1);
    for (std::size_t j = 0; j < part.index_after.size(); ++j) {
      const int after = part.index_after[j];
      if (after < 0) {
        if (j < part.global_of.size()) removed.push_back(part.global_of[j]);
        continue;
      }
      if (j < part.global_of.size()) {
        global_after[p][std::size_t(after)] = part.global_of[j];
      } else {
        global_after[p][std::size_t(after)] = int(mesh.vertices.size());
        mesh.vertices.push_back(part.mesh.vertices[std::size_t(after)]);
      }
    }
    for (std::size_t i = 0; i < part.mesh.vertices.size(); ++i)
      mesh.vertices[std::size_t(global_after[p][i])] = part.mesh.vertices[i];
  }
  // The new indices, where vertices go: the removed ones were used by their parts' tetrahedra
  // alone, so the others' corners only shift down. (Finding the unused vertices instead would
  // take a pass over every tetrahedron of a large mesh for the few a part removed.)
  std::vector<int> new_index;
  if (drop) {
    new_index.resize(mesh.vertices.size());
    std::iota(new_index.begin(), new_index.end(), 0);
    for (const int v : removed) new_index[std::size_t(v)] = -1;
    int next = 0;
    for (std::size_t v = 0; v < mesh.vertices.size(); ++v)
      if (new_index[v] >= 0) {
        new_index[v] = next;
        mesh.vertices[std::size_t(next++)] = mesh.vertices[v];
      }
    mesh.vertices.resize(std::size_t(next));
  }
  auto renumbered = [&](std::array<int, 4> corners) {
    if (drop)
      for (int& c : corners) {
        c = new_index[std::size_t(c)];
        if (c < 0) throw std::logic_error("put_back_parts: a tetrahedron outside the parts uses a vertex they removed");
      }
    return corners;
  };
  std::size_t kept = 0;
  for (std::size_t t = 0; t < mesh.tets.size(); ++t)
    if (part_of[t] < 0) {
      mesh.tets[kept] = renumbered(mesh.tets[t]);
      mesh.tet_regions[kept++] = mesh.tet_regions[t];
    }
  mesh.tets.resize(kept);
  mesh.tet_regions.resize(kept);
  for (std::size_t p = 0; p < parts.size(); ++p)
    for (std::size_t t = 0; t < parts[p].mesh.tets.size(); ++t) {
      std::array<int, 4> global = parts[p].mesh.tets[t];
      for (int& c : global) c = global_after[p][std::size_t(c)];
      mesh.tets.push_back(renumbered(global));
      mesh.tet_regions.push_back(parts[p].mesh.tet_regions[t]);
    }
  if (drop)
    for (auto& face : mesh.boundary_faces)
      for (int& c : face) {
        c = new_index[std::size_t(c)];
        if (c < 0) throw std::logic_error("put_back_parts: a tagged face uses a vertex the parts removed");
      }
  return new_index;
}

std::vector<int> drop_unused_vertices(TetMesh& mesh) {
  std::vector<int> new_index(mesh.vertices.size(), -1);
  for (const auto& t : mesh.tets)
    for (int c : t) new_index[std::size_t(c)] = 0;
  for (const auto& f : mesh.boundary_faces)
    for (int c : f) new_index[std::size_t(c)] = 0;
  int next = 0;
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v)
    if (new_index[v] == 0) {
      new_index[v] = next;
      mesh.vertices[std::size_t(next++)] = mesh.vertices[v];
    }
  mesh.vertices.resize(std::size_t(next));
  for (auto& t : mesh.tets)
    for (int& c : t) c = new_index[std::size_t(c)];
  for (auto& f : mesh.boundary_faces)
    for (int& c : f) c = new_index[std::size_t(c)];
  return new_index;
}

}  // namespace molmesh
