#include "solver/solvent_mesh.hpp"

#include <deal.II/grid/grid_tools.h>
#include <deal.II/grid/tria_description.h>

#include <algorithm>
#include <array>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "mesher/core/error.hpp"
#include "mesher/core/mesh_ids.hpp"
#include "mesher/tetmesh/msh_reader.hpp"

namespace molmesh {

namespace {

using TaggedMesh = TaggedTetrahedra;

// The solvent tetrahedra (physical volume 1), the count of the others, and every tagged triangle
// (once per physical surface its entity is in). Elements outside any physical group are ignored.
TaggedMesh read_tagged_mesh(const std::string& path) {
  MshMesh file = read_msh_file(path);
  TaggedMesh mesh;
  for (const MshTetrahedron& tet : file.tetrahedra)
    for (const int tag : file.physical_tags(tet)) {
      if (tag == mesh_ids::solvent)
        mesh.solvent_tets.push_back(tet.nodes);
      else
        ++mesh.other_tets;
    }
  if (mesh.solvent_tets.empty())
    throw InputError(path + ": no tetrahedra in physical volume 1 (solvent); the solver needs the "
                     "solvent region tagged as molmesh mesh writes it");
  for (const MshTriangle& triangle : file.triangles)
    for (const int tag : file.physical_tags(triangle)) mesh.tagged_triangles.emplace_back(triangle.nodes, tag);
  mesh.nodes = std::move(file.nodes);
  return mesh;
}

std::array<std::size_t, 3> sorted(std::array<std::size_t, 3> face) {
  std::sort(face.begin(), face.end());
  return face;
}

struct FaceHash {
  std::size_t operator()(const std::array<std::size_t, 3>& f) const {
    return (f[0] * 73856093u) ^ (f[1] * 19349663u) ^ (f[2] * 83492791u);
  }
};

std::array<std::array<std::size_t, 3>, 4> faces_of(const std::array<std::size_t, 4>& tet) {
  return {sorted({tet[0], tet[1], tet[2]}), sorted({tet[0], tet[1], tet[3]}), sorted({tet[0], tet[2], tet[3]}),
          sorted({tet[1], tet[2], tet[3]})};
}

std::size_t find_root(std::vector<std::size_t>& parent, std::size_t i) {
  while (parent[i] != i) i = parent[i] = parent[parent[i]];
  return i;
}

// Solvent pockets sealed inside the molecule (cavities) hold no ligand that came from the bulk,
// and with only reflective walls their equation has no unique solution: keep the connected
// pieces of the solvent that reach the outer boundary. Returns the number of tetrahedra dropped.
// `cavity_faces` receives the tagged faces of the dropped pockets, by tag.
std::size_t drop_solvent_unreachable_from_bulk(TaggedMesh& mesh, std::map<int, std::size_t>& cavity_faces) {
  std::unordered_map<std::array<std::size_t, 3>, std::size_t, FaceHash> first_tet_of_face;
  std::vector<std::size_t> parent(mesh.solvent_tets.size());
  for (std::size_t t = 0; t < parent.size(); ++t) parent[t] = t;
  for (std::size_t t = 0; t < mesh.solvent_tets.size(); ++t)
    for (const auto& face : faces_of(mesh.solvent_tets[t])) {
      const auto [it, inserted] = first_tet_of_face.emplace(face, t);
      if (!inserted) parent[find_root(parent, t)] = find_root(parent, it->second);
    }
  std::vector<bool> reaches_bulk(parent.size(), false);
  bool any_outer = false;
  for (const auto& [triangle, tag] : mesh.tagged_triangles) {
    if (tag != mesh_ids::outer_boundary) continue;
    const auto it = first_tet_of_face.find(sorted(triangle));
    if (it == first_tet_of_face.end()) continue;
    reaches_bulk[find_root(parent, it->second)] = true;
    any_outer = true;
  }
  if (!any_outer) return 0;  // the caller reports the missing outer boundary
  for (const auto& [triangle, tag] : mesh.tagged_triangles) {
    const auto it = first_tet_of_face.find(sorted(triangle));
    if (it != first_tet_of_face.end() && !reaches_bulk[find_root(parent, it->second)]) ++cavity_faces[tag];
  }
  std::vector<std::array<std::size_t, 4>> kept;
  kept.reserve(mesh.solvent_tets.size());
  for (std::size_t t = 0; t < mesh.solvent_tets.size(); ++t)
    if (reaches_bulk[find_root(parent, t)]) kept.push_back(mesh.solvent_tets[t]);
  const std::size_t dropped = mesh.solvent_tets.size() - kept.size();
  mesh.solvent_tets = std::move(kept);
  return dropped;
}

// A tetrahedron listed twice, or a face shared by more than two tetrahedra, cannot be part of a
// mesh of a region. deal.II would build a triangulation from either without complaint, and the
// solution on it would be wrong.
void reject_repeated_tetrahedra(const std::vector<std::array<std::size_t, 4>>& tets, const std::string& path) {
  struct TetHash {
    std::size_t operator()(const std::array<std::size_t, 4>& t) const {
      return FaceHash()({t[0], t[1], t[2]}) ^ (t[3] * 2654435761u);
    }
  };
  std::unordered_set<std::array<std::size_t, 4>, TetHash> seen;
  for (std::array<std::size_t, 4> tet : tets) {
    std::sort(tet.begin(), tet.end());
    if (!seen.insert(tet).second)
      throw InputError(path + ": the solvent region holds the tetrahedron of nodes " + std::to_string(tet[0]) + " " +
                       std::to_string(tet[1]) + " " + std::to_string(tet[2]) + " " + std::to_string(tet[3]) +
                       " twice; the file is corrupt (write it again with molmesh mesh)");
  }
}

void reject_faces_of_more_than_two_tetrahedra(
    const std::unordered_map<std::array<std::size_t, 3>, int, FaceHash>& face_uses, const std::string& path) {
  for (const auto& [face, uses] : face_uses)
    if (uses > 2)
      throw InputError(path + ": the triangle of nodes " + std::to_string(face[0]) + " " + std::to_string(face[1]) +
                       " " + std::to_string(face[2]) + " is a face of " + std::to_string(uses) +
                       " solvent tetrahedra, where a mesh has at most two; the file is corrupt (write it again "
                       "with molmesh mesh)");
}

}  // namespace

SolventMeshSummary read_solvent_mesh(const std::string& path, dealii::Triangulation<3>& triangulation) {
  return solvent_triangulation(read_tagged_mesh(path), path, triangulation);
}

SolventMeshSummary solvent_triangulation(TaggedTetrahedra mesh, const std::string& path,
                                         dealii::Triangulation<3>& triangulation) {
  if (mesh.solvent_tets.empty())
    throw InputError(path + ": no tetrahedra in region 1 (solvent); the solver needs the solvent region");
  reject_repeated_tetrahedra(mesh.solvent_tets, path);
  std::map<int, std::size_t> cavity_faces;
  const std::size_t dropped_cavity_tetrahedra = drop_solvent_unreachable_from_bulk(mesh, cavity_faces);

  // Vertices of the solvent tetrahedra, renumbered in order of first use.
  std::unordered_map<std::size_t, unsigned> vertex_of;
  std::vector<dealii::Point<3>> vertices;
  std::vector<dealii::CellData<3>> cells;
  cells.reserve(mesh.solvent_tets.size());
  std::unordered_map<std::array<std::size_t, 3>, int, FaceHash> face_uses;  // boundary faces appear once
  for (const auto& tet : mesh.solvent_tets) {
    dealii::CellData<3> cell(4);
    for (int c = 0; c < 4; ++c) {
      const auto found = mesh.nodes.find(tet[c]);
      if (found == mesh.nodes.end()) throw InputError(path + ": a tetrahedron uses node " + std::to_string(tet[c]) + ", which the file does not define");
      const auto [it, inserted] = vertex_of.emplace(tet[c], unsigned(vertices.size()));
      if (inserted) vertices.emplace_back(found->second[0], found->second[1], found->second[2]);
      cell.vertices[c] = it->second;
    }
    // Positive orientation: (v1 - v0) . ((v2 - v0) x (v3 - v0)) > 0.
    const auto &a = vertices[cell.vertices[0]], &b = vertices[cell.vertices[1]],
               &c = vertices[cell.vertices[2]], &d = vertices[cell.vertices[3]];
    const double volume6 = (b - a) * dealii::cross_product_3d(c - a, d - a);
    if (volume6 == 0.0) throw InputError(path + ": the solvent region holds a tetrahedron of zero volume");
    if (volume6 < 0.0) std::swap(cell.vertices[2], cell.vertices[3]);
    cell.material_id = mesh_ids::solvent;
    for (const auto& face : faces_of(tet)) ++face_uses[face];
    cells.push_back(cell);
  }
  reject_faces_of_more_than_two_tetrahedra(face_uses, path);

  // Every face used by one solvent tetrahedron is on the solvent's boundary and needs one tag.
  std::unordered_map<std::array<std::size_t, 3>, int, FaceHash> tag_of;
  for (const auto& [triangle, tag] : mesh.tagged_triangles) {
    const auto key = sorted(triangle);
    const auto uses = face_uses.find(key);
    if (uses == face_uses.end() || uses->second != 1) continue;  // not on the solvent's boundary
    const auto [it, inserted] = tag_of.emplace(key, tag);
    if (!inserted && it->second != tag)
      throw InputError(path + ": a boundary face carries two physical tags (" + std::to_string(it->second) +
                       " and " + std::to_string(tag) + "); each face needs exactly one");
  }
  dealii::SubCellData boundary;
  SolventMeshSummary summary;
  std::size_t untagged = 0;
  for (const auto& [face, uses] : face_uses) {
    if (uses != 1) continue;
    const auto tag = tag_of.find(face);
    if (tag == tag_of.end()) {
      ++untagged;
      continue;
    }
    dealii::CellData<2> triangle(3);
    for (int c = 0; c < 3; ++c) triangle.vertices[c] = vertex_of.at(face[c]);
    triangle.boundary_id = dealii::types::boundary_id(tag->second);
    boundary.boundary_quads.push_back(triangle);
    ++summary.boundary_faces[tag->second];
  }
  if (untagged > 0)
    throw InputError(path + ": " + std::to_string(untagged) + " boundary faces of the solvent region carry no "
                     "physical surface tag; tag them molecular_surface (1), outer_boundary (2) or "
                     "active_site_i (10+i)");

  summary.tetrahedra = cells.size();
  summary.vertices = vertices.size();
  summary.dropped_molecule_tetrahedra = mesh.other_tets;
  summary.dropped_cavity_tetrahedra = dropped_cavity_tetrahedra;
  summary.dropped_cavity_faces = cavity_faces;
  triangulation.create_triangulation(vertices, cells, boundary);
  return summary;
}

}  // namespace molmesh
