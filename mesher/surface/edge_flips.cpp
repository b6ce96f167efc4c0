#include "mesher/surface/edge_flips.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <unordered_map>

namespace molmesh {

namespace {

using Triangle = std::array<int, 3>;

std::uint64_t directed_key(int from, int to) { return (std::uint64_t(std::uint32_t(from)) << 32) | std::uint32_t(to); }

class FlipMesh {
 public:
  explicit FlipMesh(TriangleMesh& mesh) : mesh_(mesh) {
    owner_.reserve(3 * mesh.triangles.size());
    for (std::size_t f = 0; f < mesh.triangles.size(); ++f) attach(f);
  }

  double aspect(const Triangle& t) const {
    return triangle_aspect_ratio(mesh_.vertices[std::size_t(t[0])], mesh_.vertices[std::size_t(t[1])],
                                 mesh_.vertices[std::size_t(t[2])]);
  }
  bool has_edge(int u, int v) const { return owner_.count(directed_key(u, v)) || owner_.count(directed_key(v, u)); }
  std::size_t across(int from, int to) const {
    const auto at = owner_.find(directed_key(to, from));
    if (at == owner_.end()) throw std::invalid_argument("flip_edges_for_aspect_ratio: the mesh is not closed");
    return at->second;
  }

  // The two triangles of a flip share an edge before and after, so both leave the edge map
  // before either comes back.
  void replace_pair(std::size_t f, const Triangle& t, std::size_t g, const Triangle& u) {
    detach(f);
    detach(g);
    mesh_.triangles[f] = t;
    mesh_.triangles[g] = u;
    attach(f);
    attach(g);
  }

 private:
  void attach(std::size_t f) {
    const Triangle& t = mesh_.triangles[f];
    for (int c = 0; c < 3; ++c) owner_[directed_key(t[c], t[(c + 1) % 3])] = f;
  }
  void detach(std::size_t f) {
    const Triangle& t = mesh_.triangles[f];
    for (int c = 0; c < 3; ++c) owner_.erase(directed_key(t[c], t[(c + 1) % 3]));
  }

  TriangleMesh& mesh_;
  std::unordered_map<std::uint64_t, std::size_t> owner_;  // directed edge -> its triangle
};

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
  for (int c = 0; c < 3; ++c) around += area_normal(mesh, mesh.triangles[flips.across(t[c], t[(c + 1) % 3])]).normalized();
  return area_normal(mesh, t).dot(around) < 0.0;
}

// The flip of the edge from corner c to c + 1 of triangle f, if the rules allow it. For a folded
// f the reference normal is its neighbour's, and the flip need only unfold the pair into
// triangles of aspect ratio unfold_floor or more.
bool flip_of_edge(const TriangleMesh& mesh, const FlipMesh& flips, std::size_t f, int c, bool f_folded,
                  const EdgeFlipOptions& options, Flip& flip) {
  const Triangle& t = mesh.triangles[f];
  const int a = t[c], b = t[(c + 1) % 3], apex = t[(c + 2) % 3];
  const std::size_t g = flips.across(a, b);
  const Triangle& u = mesh.triangles[g];
  int d = -1;
  for (int k : u)
    if (k != a && k != b) d = k;
  if (d < 0 || d == apex || flips.has_edge(apex, d)) return false;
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
  for (int pass = 0; pass < options.max_passes; ++pass) {
    std::size_t flipped = 0;
    for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
      const bool f_folded = folded(mesh, flips, f);
      if (!f_folded && flips.aspect(mesh.triangles[f]) >= options.worse_than) continue;
      Flip best;
      for (int c = 0; c < 3; ++c) {
        Flip candidate;
        if (flip_of_edge(mesh, flips, f, c, f_folded, options, candidate) && candidate.worst > best.worst)
          best = candidate;
      }
      if (best.worst < 0.0) continue;
      flips.replace_pair(f, best.first, best.other, best.second);
      ++flipped;
    }
    total += flipped;
    if (flipped == 0) break;
  }
  return total;
}

}  // namespace molmesh
