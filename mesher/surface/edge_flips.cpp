#include "mesher/surface/edge_flips.hpp"

#include "mesher/core/parallel.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <climits>
#include <stdexcept>
#include <vector>

namespace molmesh {

namespace {

using Triangle = std::array<int, 3>;

// The mesh with, for every triangle f and corner c, the triangle across the edge from corner c
// to c + 1: the two triangles of a flip and their four outer neighbours are all a flip touches.
class FlipMesh {
 public:
  explicit FlipMesh(TriangleMesh& mesh) : mesh_(mesh), neighbour_(3 * mesh.triangles.size()) {
    std::vector<std::array<int, 3>> edges;  // from, to, 3 f + c
    edges.reserve(neighbour_.size());
    for (std::size_t f = 0; f < mesh.triangles.size(); ++f)
      for (int c = 0; c < 3; ++c)
        edges.push_back({mesh.triangles[f][c], mesh.triangles[f][(c + 1) % 3], int(3 * f) + c});
    std::sort(edges.begin(), edges.end());
    for (const auto& [from, to, slot] : edges) {
      const auto twin = std::lower_bound(edges.begin(), edges.end(), std::array<int, 3>{to, from, INT_MIN});
      if (twin == edges.end() || (*twin)[0] != to || (*twin)[1] != from ||
          (twin + 1 != edges.end() && (*(twin + 1))[0] == to && (*(twin + 1))[1] == from))
        throw std::invalid_argument("flip_edges_for_aspect_ratio: the mesh is not a closed oriented manifold");
      neighbour_[std::size_t(slot)] = std::size_t((*twin)[2] / 3);
    }
  }

  double aspect(const Triangle& t) const {
    return triangle_aspect_ratio(mesh_.vertices[std::size_t(t[0])], mesh_.vertices[std::size_t(t[1])],
                                 mesh_.vertices[std::size_t(t[2])]);
  }
  // The triangle across the edge from corner c of triangle f to corner c + 1.
  std::size_t across(std::size_t f, int c) const { return neighbour_[3 * f + std::size_t(c)]; }

  // Whether u and v are joined by an edge: some triangle around u holds v.
  bool has_edge(std::size_t f, int u, int v) const {
    bool joined = false;
    const bool closed = walk_fan(f, u, [&](const Triangle& t) {
      joined = joined || std::find(t.begin(), t.end(), v) != t.end();
      return !joined;
    });
    return joined || !closed;  // not a fan: treat as joined, so no flip is made
  }

  // The number of triangles around u.
  std::size_t valence(std::size_t f, int u) const {
    std::size_t count = 0;
    walk_fan(f, u, [&](const Triangle&) { return ++count, true; });
    return count;
  }

  // Replaces triangles f and g, which share an edge, by t and u, which share another.
  void replace_pair(std::size_t f, const Triangle& t, std::size_t g, const Triangle& u) {
    std::array<std::size_t, 8> candidates{f, g};
    for (int c = 0; c < 3; ++c) {
      candidates[std::size_t(2 + c)] = across(f, c);
      candidates[std::size_t(5 + c)] = across(g, c);
    }
    mesh_.triangles[f] = t;
    mesh_.triangles[g] = u;
    for (const std::size_t x : {f, g})
      for (int c = 0; c < 3; ++c) {
        const int from = mesh_.triangles[x][c], to = mesh_.triangles[x][(c + 1) % 3];
        for (const std::size_t y : candidates) {
          const Triangle& other = mesh_.triangles[y];
          const int k = corner(other, to);
          if (k < 0 || other[(k + 1) % 3] != from) continue;
          neighbour_[3 * x + std::size_t(c)] = y;
          neighbour_[3 * y + std::size_t(k)] = x;
          break;
        }
      }
  }

 private:
  // Visits the triangles around vertex u, starting at triangle f, which holds it, while `visit`
  // returns true; false if the walk does not close within the mesh's size (not a fan).
  template <class Visit>
  bool walk_fan(std::size_t f, int u, Visit visit) const {
    std::size_t x = f;
    for (std::size_t steps = 0; steps < mesh_.triangles.size(); ++steps) {
      if (!visit(mesh_.triangles[x])) return true;
      x = across(x, corner(mesh_.triangles[x], u));
      if (x == f) return true;
    }
    return false;
  }

  static int corner(const Triangle& t, int v) {
    for (int c = 0; c < 3; ++c)
      if (t[c] == v) return c;
    return -1;
  }

  TriangleMesh& mesh_;
  std::vector<std::size_t> neighbour_;
};

constexpr std::size_t min_valence = 4;  // triangles a vertex keeps

struct Flip {
  std::size_t other = 0;
  Triangle first{}, second{};
  double worst = -1.0;  // the worse aspect ratio after the flip
};

Eigen::Vector3d area_normal(const TriangleMesh& mesh, const Triangle& t) {
  const auto& p = mesh.vertices;
  return (p[std::size_t(t[1])] - p[std::size_t(t[0])]).cross(p[std::size_t(t[2])] - p[std::size_t(t[0])]);
}

// Whether triangle f faces against the three triangles beside it: a fold that contouring can
// leave where a quad of cell vertices is not convex.
bool folded(const TriangleMesh& mesh, const FlipMesh& flips, std::size_t f) {
  const Triangle& t = mesh.triangles[f];
  Eigen::Vector3d around = Eigen::Vector3d::Zero();
  for (int c = 0; c < 3; ++c) around += area_normal(mesh, mesh.triangles[flips.across(f, c)]).normalized();
  return area_normal(mesh, t).dot(around) < 0.0;
}

// The flip of the edge from corner c to c + 1 of triangle f, if the rules allow it. For a folded
// f the reference normal is its neighbour's, and the flip need only unfold the pair into
// triangles of aspect ratio unfold_floor or more.
bool flip_of_edge(const TriangleMesh& mesh, const FlipMesh& flips, std::size_t f, int c, bool f_folded,
                  const EdgeFlipOptions& options, Flip& flip) {
  const Triangle& t = mesh.triangles[f];
  const int a = t[c], b = t[(c + 1) % 3], apex = t[(c + 2) % 3];
  if (options.may_flip && !options.may_flip(a, b)) return false;
  const std::size_t g = flips.across(f, c);
  const Triangle& u = mesh.triangles[g];
  int d = -1;
  for (int k : u)
    if (k != a && k != b) d = k;
  if (d < 0 || d == apex || flips.has_edge(f, apex, d)) return false;
  // a and b each lose a triangle; at three, one would be the apex of a surface pit or spike
  // whose tetrahedron has three faces on the surface (see valence_three.hpp).
  if (flips.valence(f, a) <= min_valence || flips.valence(f, b) <= min_valence) return false;
  const auto& p = mesh.vertices;
  const Eigen::Vector3d &pa = p[std::size_t(a)], &pb = p[std::size_t(b)], &pc = p[std::size_t(apex)],
                        &pd = p[std::size_t(d)];
  const Eigen::Vector3d n1 = (pb - pa).cross(pc - pa), n2 = (pa - pb).cross(pd - pb);
  if (f_folded && folded(mesh, flips, g)) return false;
  const Eigen::Vector3d reference = f_folded ? n2 : Eigen::Vector3d(n1 + n2);
  if (reference.squaredNorm() == 0.0) return false;
  const Eigen::Vector3d unit = reference.normalized();
  const Triangle first{apex, a, d}, second{d, b, apex};
  const Eigen::Vector3d m1 = (pa - pc).cross(pd - pc), m2 = (pb - pd).cross(pc - pd);
  const double cos_limit = std::cos(options.max_normal_turn_deg * M_PI / 180.0);
  if (m1.squaredNorm() == 0.0 || m2.squaredNorm() == 0.0) return false;
  if (m1.normalized().dot(unit) < cos_limit || m2.normalized().dot(unit) < cos_limit) return false;
  const double volume = std::abs((pb - pa).cross(pc - pa).dot(pd - pa)) / 6.0;
  const double area = 0.5 * (n1.norm() + n2.norm());
  // Unfolding corrects the volume the fold got wrong, so the thin-tetrahedron rule is not for it.
  if (!f_folded && volume > options.max_relative_volume * area * (pc - pd).norm()) return false;
  const double before = std::min(flips.aspect(t), flips.aspect(u));
  const double after = std::min(flips.aspect(first), flips.aspect(second));
  // A margin against flipping back and forth on rounding. (An unfolding flip ends in triangles
  // that face the same way, so it cannot be undone by either rule.)
  if (f_folded ? !(after >= options.unfold_floor) : !(after > before * (1.0 + 1e-9) + 1e-12)) return false;
  flip = {g, first, second, after};
  return true;
}

}  // namespace

std::size_t flip_edges_for_aspect_ratio(TriangleMesh& mesh, const EdgeFlipOptions& options) {
  FlipMesh flips(mesh);
  std::size_t total = 0;
  // Whether triangle f may start a flip depends on it and the three beside it. So the triangles
  // that may at a pass's start are found on the threads, and in the pass a triangle is looked at
  // again only if it or one beside it has flipped since: the same flips as looking at every one.
  auto may_start = [&](std::size_t f) {
    return folded(mesh, flips, f) || flips.aspect(mesh.triangles[f]) < options.worse_than;
  };
  std::vector<char> starts(mesh.triangles.size()), changed(mesh.triangles.size());
  for (int pass = 0; pass < options.max_passes; ++pass) {
    parallel_for_chunks(mesh.triangles.size(), 4096, options.threads, [&](std::size_t begin, std::size_t end) {
      for (std::size_t f = begin; f < end; ++f) starts[f] = may_start(f);
    });
    std::fill(changed.begin(), changed.end(), 0);
    std::size_t flipped = 0;
    for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
      if (!starts[f] && !changed[f]) continue;
      const bool f_folded = folded(mesh, flips, f);
      if (!f_folded && flips.aspect(mesh.triangles[f]) >= options.worse_than) continue;
      Flip best;
      for (int c = 0; c < 3; ++c) {
        Flip candidate;
        if (flip_of_edge(mesh, flips, f, c, f_folded, options, candidate) && candidate.worst > best.worst)
          best = candidate;
      }
      if (best.worst < 0.0) continue;
      for (const std::size_t g : {f, best.other}) {
        changed[g] = 1;
        for (int c = 0; c < 3; ++c) changed[flips.across(g, c)] = 1;
      }
      flips.replace_pair(f, best.first, best.other, best.second);
      ++flipped;
    }
    total += flipped;
    if (flipped == 0) break;
  }
  return total;
}

}  // namespace molmesh
