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
#include "mesher/tetmesh/uniform_refinement.hpp"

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

// How many solvent tetrahedra have a face, and the vertex of the last one opposite it.
struct FaceUse {
  int uses = 0;
  int opposite_vertex = -1;
};
using FaceUses = std::unordered_map<std::array<std::size_t, 3>, FaceUse, FaceHash>;

void reject_faces_of_more_than_two_tetrahedra(const FaceUses& face_uses, const std::string& path) {
  for (const auto& [face, use] : face_uses)
    if (const int uses = use.uses; uses > 2)
      throw InputError(path + ": the triangle of nodes " + std::to_string(face[0]) + " " + std::to_string(face[1]) +
                       " " + std::to_string(face[2]) + " is a face of " + std::to_string(uses) +
                       " solvent tetrahedra, where a mesh has at most two; the file is corrupt (write it again "
                       "with molmesh mesh)");
}

}  // namespace

SolventMeshSummary read_solvent_mesh(const std::string& path, TetMesh& solvent) {
  return solvent_region(read_tagged_mesh(path), path, solvent);
}

SolventMeshSummary solvent_region(TaggedTetrahedra mesh, const std::string& path, TetMesh& solvent) {
  if (mesh.solvent_tets.empty())
    throw InputError(path + ": no tetrahedra in region 1 (solvent); the solver needs the solvent region");
  reject_repeated_tetrahedra(mesh.solvent_tets, path);
  std::map<int, std::size_t> cavity_faces;
  const std::size_t dropped_cavity_tetrahedra = drop_solvent_unreachable_from_bulk(mesh, cavity_faces);

  // Vertices of the solvent tetrahedra, renumbered in order of first use.
  std::unordered_map<std::size_t, int> vertex_of;
  solvent = TetMesh();
  solvent.tets.reserve(mesh.solvent_tets.size());
  FaceUses face_uses;  // boundary faces appear once
  for (const auto& tet : mesh.solvent_tets) {
    std::array<int, 4> cell;
    for (int c = 0; c < 4; ++c) {
      const auto found = mesh.nodes.find(tet[c]);
      if (found == mesh.nodes.end()) throw InputError(path + ": a tetrahedron uses node " + std::to_string(tet[c]) + ", which the file does not define");
      const auto [it, inserted] = vertex_of.emplace(tet[c], int(solvent.vertices.size()));
      if (inserted) solvent.vertices.emplace_back(found->second[0], found->second[1], found->second[2]);
      cell[c] = it->second;
    }
    const auto faces = faces_of(tet);
    for (int f = 0; f < 4; ++f) {
      FaceUse& use = face_uses[faces[std::size_t(f)]];
      ++use.uses;
      use.opposite_vertex = cell[std::size_t(3 - f)];  // faces_of lists the face opposite corner 3 first
    }
    const auto& v = solvent.vertices;
    const double volume6 = tet_volume6(v[cell[0]], v[cell[1]], v[cell[2]], v[cell[3]]);
    if (volume6 == 0.0) throw InputError(path + ": the solvent region holds a tetrahedron of zero volume");
    if (volume6 < 0.0) std::swap(cell[2], cell[3]);
    solvent.tets.push_back(cell);
    solvent.tet_regions.push_back(mesh_ids::solvent);
  }
  reject_faces_of_more_than_two_tetrahedra(face_uses, path);

  // Every face used by one solvent tetrahedron is on the solvent's boundary and needs one tag.
  std::unordered_map<std::array<std::size_t, 3>, int, FaceHash> tag_of;
  for (const auto& [triangle, tag] : mesh.tagged_triangles) {
    const auto key = sorted(triangle);
    const auto uses = face_uses.find(key);
    if (uses == face_uses.end() || uses->second.uses != 1) continue;  // not on the solvent's boundary
    const auto [it, inserted] = tag_of.emplace(key, tag);
    if (!inserted && it->second != tag)
      throw InputError(path + ": a boundary face carries two physical tags (" + std::to_string(it->second) +
                       " and " + std::to_string(tag) + "); each face needs exactly one");
  }
  SolventMeshSummary summary;
  std::size_t untagged = 0;
  for (const auto& [face, use] : face_uses) {
    if (use.uses != 1) continue;
    const auto tag = tag_of.find(face);
    if (tag == tag_of.end()) {
      ++untagged;
      continue;
    }
    std::array<int, 3> triangle = {vertex_of.at(face[0]), vertex_of.at(face[1]), vertex_of.at(face[2])};
    // TetMesh's convention: the outer boundary faces out of the solvent, the molecular surface
    // and its patches into it.
    const auto& v = solvent.vertices;
    const bool faces_into_tet = tet_volume6(v[std::size_t(triangle[0])], v[std::size_t(triangle[1])],
                                            v[std::size_t(triangle[2])], v[std::size_t(use.opposite_vertex)]) > 0.0;
    if (faces_into_tet == (tag->second == mesh_ids::outer_boundary)) std::swap(triangle[1], triangle[2]);
    solvent.boundary_faces.push_back(triangle);
    solvent.boundary_ids.push_back(tag->second);
    ++summary.boundary_faces[tag->second];
  }
  if (untagged > 0)
    throw InputError(path + ": " + std::to_string(untagged) + " boundary faces of the solvent region carry no "
                     "physical surface tag; tag them molecular_surface (1), outer_boundary (2) or "
                     "active_site_i (10+i)");

  summary.tetrahedra = solvent.tets.size();
  summary.vertices = solvent.vertices.size();
  summary.dropped_molecule_tetrahedra = mesh.other_tets;
  summary.dropped_cavity_tetrahedra = dropped_cavity_tetrahedra;
  summary.dropped_cavity_faces = cavity_faces;
  // The faces came out of a hash map; the ordering makes the mesh independent of its iteration
  // order as well as local.
  order_for_locality(solvent);
  return summary;
}

void create_triangulation(const TetMesh& solvent, dealii::Triangulation<3>& triangulation) {
  std::vector<dealii::Point<3>> vertices;
  vertices.reserve(solvent.vertices.size());
  for (const Eigen::Vector3d& p : solvent.vertices) vertices.emplace_back(p.x(), p.y(), p.z());
  std::vector<dealii::CellData<3>> cells;
  cells.reserve(solvent.tets.size());
  for (std::size_t t = 0; t < solvent.tets.size(); ++t) {
    dealii::CellData<3> cell(4);
    for (int c = 0; c < 4; ++c) cell.vertices[c] = unsigned(solvent.tets[t][c]);
    cell.material_id = dealii::types::material_id(solvent.tet_regions[t]);
    cells.push_back(cell);
  }
  dealii::SubCellData boundary;
  boundary.boundary_quads.reserve(solvent.boundary_faces.size());
  for (std::size_t f = 0; f < solvent.boundary_faces.size(); ++f) {
    dealii::CellData<2> triangle(3);
    for (int c = 0; c < 3; ++c) triangle.vertices[c] = unsigned(solvent.boundary_faces[f][c]);
    triangle.boundary_id = dealii::types::boundary_id(solvent.boundary_ids[f]);
    boundary.boundary_quads.push_back(triangle);
  }
  triangulation.create_triangulation(vertices, cells, boundary);
}

SolventMeshSummary read_solvent_mesh(const std::string& path, dealii::Triangulation<3>& triangulation) {
  TetMesh solvent;
  const SolventMeshSummary summary = read_solvent_mesh(path, solvent);
  create_triangulation(solvent, triangulation);
  return summary;
}

}  // namespace molmesh
