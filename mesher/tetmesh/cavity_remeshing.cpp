#include "mesher/tetmesh/cavity_remeshing.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <optional>
#include <stdexcept>
#include <utility>

#include "mesher/core/disjoint_sets.hpp"
#include "mesher/core/parallel.hpp"
#include "mesher/core/sort_unique.hpp"
#include "mesher/surface/self_intersection.hpp"
#include "mesher/tetmesh/mesh_parts.hpp"
#include "mesher/tetmesh/tet_quality.hpp"
#include "mesher/tetmesh/tetgen_mesher.hpp"

namespace molmesh {

namespace {

using Vec3 = Eigen::Vector3d;
using Tet = std::array<int, 4>;
using Face = std::array<int, 3>;

Face sorted_face(int a, int b, int c) {
  Face f = {a, b, c};
  std::sort(f.begin(), f.end());
  return f;
}

// The face of tetrahedron t opposite its corner k, sorted.
Face face_opposite(const Tet& t, int k) {
  Face f{};
  for (int j = 0, m = 0; j < 4; ++j)
    if (j != k) f[std::size_t(m++)] = t[std::size_t(j)];
  std::sort(f.begin(), f.end());
  return f;
}

// Each face of `tets` with the tetrahedra that have it: (face, tetrahedron) sorted by face.
std::vector<std::pair<Face, int>> faces_of(const std::vector<Tet>& tets) {
  std::vector<std::pair<Face, int>> faces;
  faces.reserve(4 * tets.size());
  for (std::size_t t = 0; t < tets.size(); ++t)
    for (int k = 0; k < 4; ++k) faces.push_back({face_opposite(tets[t], k), int(t)});
  std::sort(faces.begin(), faces.end());
  return faces;
}

// Renumbers the chosen tetrahedra of part_of (0; -1 the others) into the sets connected through
// faces, numbered by their first tetrahedron. Returns their number.
int split_into_face_connected_sets(const TetMesh& mesh, std::vector<int>& part_of) {
  const std::vector<int> chosen = tets_in_parts(part_of);
  std::vector<Tet> tets;
  for (const int t : chosen) tets.push_back(mesh.tets[std::size_t(t)]);
  DisjointSets connected(chosen.size());
  const std::vector<std::pair<Face, int>> faces = faces_of(tets);
  for (std::size_t i = 1; i < faces.size(); ++i)
    if (faces[i].first == faces[i - 1].first)
      connected.unite(std::size_t(faces[i].second), std::size_t(faces[i - 1].second));
  std::vector<int> set_of_root(chosen.size(), -1);
  int sets = 0;
  for (std::size_t i = 0; i < chosen.size(); ++i) {  // roots are the sets' first tetrahedra
    const std::size_t root = connected.find(i);
    if (set_of_root[root] < 0) set_of_root[root] = sets++;
    part_of[std::size_t(chosen[i])] = set_of_root[root];
  }
  return sets;
}

Vec3 corner(const TetMesh& mesh, const Tet& t, int k) { return mesh.vertices[std::size_t(t[std::size_t(k)])]; }

double smallest_dihedral_deg(const TetMesh& mesh) {
  double smallest = 180.0;
  for (const Tet& t : mesh.tets)
    smallest = std::min(
        smallest, tet_quality(corner(mesh, t, 0), corner(mesh, t, 1), corner(mesh, t, 2), corner(mesh, t, 3)).min_dihedral_deg);
  return smallest;
}

double volume6(const TetMesh& mesh, const Tet& t) {
  return tet_volume6(corner(mesh, t, 0), corner(mesh, t, 1), corner(mesh, t, 2), corner(mesh, t, 3));
}

double volume6_sum(const TetMesh& mesh) {
  double sum = 0.0;
  for (const Tet& t : mesh.tets) sum += volume6(mesh, t);
  return sum;
}

// The cavity as TetGen gets it: its hull's faces with the region inside each, and the tagged
// faces inside it, on the points kept (hull, tagged faces, moved vertices) in the part's order.
// Each face's corners are sorted, and so are the hull's faces and the inner ones, each block on
// its own (the points keep the part's order, so sorting on the part's vertices carries over).
struct Cavity {
  std::vector<Face> facets;           // on `points`: the hull's, then the inner tagged faces
  std::vector<int> hull_region;       // per hull facet (the first hull_region.size() facets)
  std::vector<Vec3> points;           // the kept vertices, moved ones at their targets
  std::vector<int> point_of;          // per part vertex: its index in `points`, or -1 (dropped)
};

Cavity cavity_of(const MeshPart& part, const std::vector<std::pair<int, Vec3>>& moves) {
  const TetMesh& m = part.mesh;
  Cavity cavity;
  std::vector<char> kept(m.vertices.size(), 0);
  const std::vector<std::pair<Face, int>> faces = faces_of(m.tets);
  std::vector<Face> hull;
  for (std::size_t i = 0; i < faces.size();) {
    std::size_t j = i + 1;
    while (j < faces.size() && faces[j].first == faces[i].first) ++j;
    if (j - i == 1) {
      hull.push_back(faces[i].first);
      cavity.hull_region.push_back(m.tet_regions[std::size_t(faces[i].second)]);
    }
    i = j;
  }
  std::vector<Face> inner;
  for (const auto& f : m.boundary_faces) {
    const Face key = sorted_face(f[0], f[1], f[2]);
    if (!std::binary_search(hull.begin(), hull.end(), key)) inner.push_back(key);
  }
  sort_unique(inner);
  cavity.facets = hull;
  cavity.facets.insert(cavity.facets.end(), inner.begin(), inner.end());
  for (const Face& f : cavity.facets)
    for (const int c : f) kept[std::size_t(c)] = 1;
  for (const auto& move : moves) kept[std::size_t(move.first)] = 1;
  cavity.point_of.assign(m.vertices.size(), -1);
  for (std::size_t v = 0; v < m.vertices.size(); ++v)
    if (kept[v]) {
      cavity.point_of[v] = int(cavity.points.size());
      cavity.points.push_back(m.vertices[v]);
    }
  for (const auto& move : moves) cavity.points[std::size_t(cavity.point_of[std::size_t(move.first)])] = move.second;
  for (Face& f : cavity.facets)
    for (int& c : f) c = cavity.point_of[std::size_t(c)];
  return cavity;
}

// The regions of `tets`, each the one across the hull from it without crossing a tagged face;
// empty where a set of tetrahedra reaches no hull face or hull faces of two regions, or where a
// facet is missing or a face is used other than once on the hull, twice inside.
std::vector<int> regions_from_hull(const Cavity& cavity, const std::vector<Tet>& tets) {
  const std::vector<std::pair<Face, int>> faces = faces_of(tets);
  DisjointSets connected(tets.size());
  const auto hull_begin = cavity.facets.begin();
  const auto hull_end = hull_begin + std::ptrdiff_t(cavity.hull_region.size());
  const auto inner_end = cavity.facets.end();
  std::vector<std::pair<int, int>> seeds;  // (tetrahedron, region)
  std::size_t inner_found = 0;
  for (std::size_t i = 0; i < faces.size();) {
    std::size_t j = i + 1;
    while (j < faces.size() && faces[j].first == faces[i].first) ++j;
    const Face& face = faces[i].first;
    const auto at = std::lower_bound(hull_begin, hull_end, face);
    if (at != hull_end && *at == face) {
      if (j - i != 1) return {};
      seeds.push_back({faces[i].second, cavity.hull_region[std::size_t(at - hull_begin)]});
    } else {
      if (j - i != 2) return {};
      const bool tagged = std::binary_search(hull_end, inner_end, face);
      inner_found += tagged;
      if (!tagged) connected.unite(std::size_t(faces[i].second), std::size_t(faces[i + 1].second));
    }
    i = j;
  }
  if (seeds.size() != cavity.hull_region.size() || inner_found != std::size_t(inner_end - hull_end)) return {};
  std::vector<int> region_of_root(tets.size(), 0);
  for (const auto& [t, region] : seeds) {
    int& r = region_of_root[connected.find(std::size_t(t))];
    if (r != 0 && r != region) return {};
    r = region;
  }
  std::vector<int> regions(tets.size());
  for (std::size_t t = 0; t < tets.size(); ++t) {
    regions[t] = region_of_root[connected.find(t)];
    if (regions[t] == 0) return {};
  }
  return regions;
}

// Whether `meshed` fills the cavity of `part` exactly once: every tetrahedron positive, their
// volumes adding up to the part's, every input point used. `used` receives which points are.
bool fills_cavity_once(const TetMesh& meshed, const MeshPart& part, std::size_t input_points,
                       std::vector<char>& used) {
  for (const Tet& t : meshed.tets)
    if (!(volume6(meshed, t) > 0.0)) return false;
  const double volume = volume6_sum(part.mesh);
  if (!(std::abs(volume6_sum(meshed) - volume) <= 1e-9 * volume)) return false;
  used.assign(meshed.vertices.size(), 0);
  for (const Tet& t : meshed.tets)
    for (const int c : t) used[std::size_t(c)] = 1;
  return std::count(used.begin(), used.begin() + std::ptrdiff_t(input_points), 0) == 0;
}

// The cavity's new mesh on the part's kept vertices in their order, then TetGen's used points,
// with the part's tagged faces (which keep the improvement off them). index_after receives the
// part's vertices' indices in it (-1: dropped), `kept` how many come from the part.
TetMesh new_cavity_mesh(const TetMesh& meshed, const Cavity& cavity, const MeshPart& part,
                        const std::vector<char>& used, const std::vector<int>& regions,
                        std::vector<int>& index_after, std::size_t& kept) {
  std::vector<int> index_of_point(meshed.vertices.size(), -1);
  index_after.assign(part.mesh.vertices.size(), -1);
  kept = 0;
  for (std::size_t v = 0; v < part.mesh.vertices.size(); ++v)
    if (cavity.point_of[v] >= 0) index_after[v] = index_of_point[std::size_t(cavity.point_of[v])] = int(kept++);
  std::size_t next = kept;
  for (std::size_t p = cavity.points.size(); p < meshed.vertices.size(); ++p)
    if (used[p]) index_of_point[p] = int(next++);
  TetMesh mesh;
  mesh.vertices.resize(next);
  for (std::size_t p = 0; p < meshed.vertices.size(); ++p)
    if (index_of_point[p] >= 0) mesh.vertices[std::size_t(index_of_point[p])] = meshed.vertices[p];
  mesh.tets = meshed.tets;
  for (Tet& t : mesh.tets)
    for (int& c : t) c = index_of_point[std::size_t(c)];
  mesh.tet_regions = regions;
  for (std::size_t f = 0; f < part.mesh.boundary_faces.size(); ++f) {
    std::array<int, 3> face = part.mesh.boundary_faces[f];
    for (int& c : face) c = index_after[std::size_t(c)];
    mesh.boundary_faces.push_back(face);
    mesh.boundary_ids.push_back(part.mesh.boundary_ids[f]);
  }
  return mesh;
}

// Remeshes the part in place (part.mesh, part.index_after) and returns its new worst angle, or
// leaves it as it is and returns nothing.
std::optional<double> remesh_part(MeshPart& part, const std::vector<std::pair<int, Vec3>>& moves,
                                  const CavityRemeshingOptions& options) {
  const Cavity cavity = cavity_of(part, moves);
  // Crossing facets (a target beyond the cavity's hull, or the surface folded onto itself)
  // make no polyhedron, and TetGen may crash on them rather than say so.
  if (!self_intersections(TriangleMesh{cavity.points, cavity.facets}, 1).empty()) return std::nullopt;
  TetgenOptions quality;
  quality.max_radius_edge_ratio = options.max_radius_edge_ratio;
  quality.min_dihedral_deg = options.tetgen_min_dihedral_deg;
  const std::optional<TetMesh> meshed = tetrahedralize_polyhedron(cavity.points, cavity.facets, quality);
  std::vector<char> used;
  if (!meshed || !fills_cavity_once(*meshed, part, cavity.points.size(), used)) return std::nullopt;
  const std::vector<int> regions = regions_from_hull(cavity, meshed->tets);
  if (regions.empty()) return std::nullopt;

  std::vector<int> index_after;
  std::size_t kept = 0;
  TetMesh remeshed = new_cavity_mesh(*meshed, cavity, part, used, regions, index_after, kept);
  if (options.polish.smoothing_sweeps > 0 || options.polish.contract_fraction > 0.0) {
    TetImprovementOptions polish = options.polish;
    polish.summarize_before = polish.summarize_after = false;
    polish.threads = 1;
    improve_tet_mesh(remeshed, polish);  // moves, removes and adds TetGen's points only
  }

  // A cavity whose vertices stay where they are must come out better; one that moves them onto
  // their targets may come out worse than it was, down to min_dihedral_deg.
  const double worst = smallest_dihedral_deg(remeshed);
  const double worst_before = smallest_dihedral_deg(part.mesh);
  bool moving = false;
  for (const auto& [v, target] : moves) moving |= part.mesh.vertices[std::size_t(v)] != target;
  if (worst < std::min(options.min_dihedral_deg, worst_before) || (!moving && !(worst > worst_before)))
    return std::nullopt;

  // put_back_parts appends the vertices after the kept ones as new, and takes the mesh's own
  // tagged faces.
  for (std::size_t v = kept; v < remeshed.vertices.size(); ++v) index_after.push_back(int(v));
  remeshed.boundary_faces.clear();
  remeshed.boundary_ids.clear();
  part.mesh = std::move(remeshed);
  part.index_after = std::move(index_after);
  return worst;
}

// One pass of remesh_onto_targets with cavities of `rings` rings; `refused` receives the
// positions in `vertices` of those whose cavity was not taken.
CavityRemeshingReport remesh_with_rings(TetMesh& mesh, const std::vector<int>& vertices,
                                        const std::vector<Eigen::Vector3d>& targets, const CavityRemeshingOptions& options,
                                        int rings, std::vector<int>& new_index, std::size_t* leading_unchanged,
                                        std::vector<std::size_t>& refused) {
  CavityRemeshingReport report;
  refused.clear();
  new_index.resize(mesh.vertices.size());
  std::iota(new_index.begin(), new_index.end(), 0);
  if (vertices.empty()) return report;

  std::vector<int> part_of = tets_near(mesh, vertices, rings, options.threads);
  // The stars of the cavities' tetrahedra hold the whole stars of `vertices`.
  const VertexTets around = tets_around_vertices(mesh, tets_in_parts(part_of));
  for (const int v : vertices)
    if (around.offsets[std::size_t(v)] == around.offsets[std::size_t(v) + 1])
      throw std::invalid_argument("remesh_onto_targets: a vertex of no tetrahedron");
  const int parts = split_into_face_connected_sets(mesh, part_of);
  report.cavities = std::size_t(parts);
  std::vector<MeshPart> cut = cut_out_parts(mesh, around, part_of, parts);

  // Each vertex moves in the cavity that holds its star.
  std::vector<std::vector<std::pair<int, Vec3>>> moves(cut.size());
  std::vector<int> cavity_of_vertex(vertices.size());
  for (std::size_t i = 0; i < vertices.size(); ++i) {
    const int v = vertices[i];
    const int p = cavity_of_vertex[i] = part_of[std::size_t(around.tets[around.offsets[std::size_t(v)]])];
    const std::vector<int>& global_of = cut[std::size_t(p)].global_of;
    const int local = int(std::lower_bound(global_of.begin(), global_of.end(), v) - global_of.begin());
    moves[std::size_t(p)].push_back({local, targets[i]});
  }

  std::vector<std::optional<double>> worst(cut.size());
  parallel_for_chunks(cut.size(), 1, resolve_thread_count(options.threads), [&](std::size_t begin, std::size_t end) {
    for (std::size_t p = begin; p < end; ++p) worst[p] = remesh_part(cut[p], moves[p], options);
  });

  std::vector<MeshPart> taken;
  std::vector<int> taken_of(cut.size(), -1);
  for (std::size_t p = 0; p < cut.size(); ++p)
    if (worst[p]) {
      taken_of[p] = int(taken.size());
      report.min_new_dihedral_deg = std::min(report.min_new_dihedral_deg, *worst[p]);
      for (const auto& [local, target] : moves[p])
        report.moved_vertices += mesh.vertices[std::size_t(cut[p].global_of[std::size_t(local)])] != target;
      report.added_tetrahedra += cut[p].mesh.tets.size();
      report.added_vertices += cut[p].index_after.size() - cut[p].global_of.size();
      taken.push_back(std::move(cut[p]));
    }
  report.remeshed = taken.size();
  for (std::size_t i = 0; i < vertices.size(); ++i)
    if (!worst[std::size_t(cavity_of_vertex[i])]) refused.push_back(i);
  if (taken.empty()) return report;
  std::size_t removed_in_front = 0;
  for (std::size_t t = 0; t < part_of.size(); ++t) {
    if (part_of[t] >= 0) part_of[t] = taken_of[std::size_t(part_of[t])];
    if (part_of[t] < 0) continue;
    ++report.removed_tetrahedra;
    if (leading_unchanged && t < *leading_unchanged) ++removed_in_front;
  }
  if (leading_unchanged) *leading_unchanged -= removed_in_front;
  const std::size_t vertices_before = mesh.vertices.size();
  new_index = put_back_parts(mesh, part_of, taken, true);
  new_index.resize(vertices_before);  // the map's tail is TetGen's points
  report.removed_vertices = vertices_before + report.added_vertices - mesh.vertices.size();

  for (std::size_t t = mesh.tets.size() - report.added_tetrahedra; t < mesh.tets.size(); ++t)
    for (const int c : mesh.tets[t]) report.reworked_vertices.push_back(c);
  sort_unique(report.reworked_vertices);
  return report;
}

}  // namespace

CavityRemeshingReport remesh_onto_targets(TetMesh& mesh, const std::vector<int>& vertices,
                                          const std::vector<Eigen::Vector3d>& targets,
                                          const CavityRemeshingOptions& options, std::vector<int>& new_index,
                                          std::size_t* leading_unchanged) {
  if (vertices.size() != targets.size())
    throw std::invalid_argument("remesh_onto_targets: one target per vertex expected");
  for (const int v : vertices)
    if (v < 0 || std::size_t(v) >= mesh.vertices.size())
      throw std::invalid_argument("remesh_onto_targets: a vertex outside the mesh");
  std::vector<std::size_t> refused;
  const int rings = std::max(1, options.rings);
  CavityRemeshingReport report =
      remesh_with_rings(mesh, vertices, targets, options, rings, new_index, leading_unchanged, refused);
  // The vertices of cavities refused try again in larger ones, which have more room.
  for (int more_rings = rings + 1; more_rings <= options.max_rings && !refused.empty(); ++more_rings) {
    std::vector<int> again;
    std::vector<Eigen::Vector3d> again_targets;
    for (const std::size_t i : refused) {
      again.push_back(new_index[std::size_t(vertices[i])]);  // still there: a vertex to move is kept
      again_targets.push_back(targets[i]);
    }
    std::vector<int> index_again;
    std::vector<std::size_t> refused_again;
    const CavityRemeshingReport more = remesh_with_rings(mesh, again, again_targets, options, more_rings, index_again,
                                                         leading_unchanged, refused_again);
    for (int& v : new_index)
      if (v >= 0) v = index_again[std::size_t(v)];
    std::vector<int> reworked = more.reworked_vertices;
    for (const int v : report.reworked_vertices)
      if (index_again[std::size_t(v)] >= 0) reworked.push_back(index_again[std::size_t(v)]);
    sort_unique(reworked);
    report.cavities += more.cavities;
    report.remeshed += more.remeshed;
    report.moved_vertices += more.moved_vertices;
    report.removed_tetrahedra += more.removed_tetrahedra;
    report.added_tetrahedra += more.added_tetrahedra;
    report.removed_vertices += more.removed_vertices;
    report.added_vertices += more.added_vertices;
    report.min_new_dihedral_deg = std::min(report.min_new_dihedral_deg, more.min_new_dihedral_deg);
    report.reworked_vertices = std::move(reworked);
    std::vector<std::size_t> still;
    for (const std::size_t k : refused_again) still.push_back(refused[k]);
    refused = std::move(still);
  }
  return report;
}

}  // namespace molmesh
