#include "mesher/octree/vertex_placement.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <limits>
#include <memory>

#include <Eigen/Geometry>

#include "mesher/core/parallel.hpp"
#include "mesher/core/sort_unique.hpp"
#include "mesher/tetmesh/mesh_parts.hpp"
#include "mesher/tetmesh/pattern_search.hpp"
#include "mesher/tetmesh/tet_improvement.hpp"
#include "mesher/tetmesh/tet_quality.hpp"

namespace molmesh {

double volume_length_quality(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                             const Eigen::Vector3d& d) {
  const double l2 = (b - a).squaredNorm() + (c - a).squaredNorm() + (d - a).squaredNorm() + (c - b).squaredNorm() +
                    (d - b).squaredNorm() + (d - c).squaredNorm();
  const double rms = std::sqrt(l2 / 6.0);
  return std::sqrt(2.0) * tet_volume6(a, b, c, d) / (rms * rms * rms);
}

namespace {

using Vec3 = Eigen::Vector3d;

// untangle_onto_targets: rounds of giving up targets, and sweeps of the free vertices per round.
// A round's sweeps also end once this many in a row have not brought the number of tetrahedra
// below their floors under its fewest so far: on 4jsv at 1 Å it settles within six sweeps of
// twenty, and the rest only nudge vertices.
constexpr int max_untangling_attempts = 3;
constexpr int max_untangling_sweeps = 20;
constexpr int max_untangling_sweeps_without_progress = 4;

double quality_of(const std::vector<Vec3>& points, const std::array<int, 4>& tet) {
  return volume_length_quality(points[std::size_t(tet[0])], points[std::size_t(tet[1])], points[std::size_t(tet[2])],
                               points[std::size_t(tet[3])]);
}

// Star of every vertex of `mesh`, with the worst quality over it.
struct VertexStars : VertexTets {
  explicit VertexStars(const TetMesh& mesh, int threads = 1) : VertexTets(tets_around_vertices(mesh, threads)) {}
  // The worst volume-length quality over v's star, or some value at most `bound` as soon as one
  // tetrahedron is no better than that.
  double worst_quality(const TetMesh& mesh, std::size_t v,
                       double bound = -std::numeric_limits<double>::infinity()) const {
    double worst = 1.0;
    for (std::size_t k = offsets[v]; k < offsets[v + 1]; ++k) {
      worst = std::min(worst, quality_of(mesh.vertices, mesh.tets[std::size_t(tets[k])]));
      if (worst <= bound) break;
    }
    return worst;
  }
};

// The floor of each tetrahedron: floor_without_free_corner where none of its corners is free
// (every one fixed or among the vertices placed), since nothing after the placement can mend
// it, else quality_floor. Worked out per tetrahedron when first asked, by any thread; the
// tetrahedra do not change during a placement.
class TetFloors {
 public:
  TetFloors(const TetMesh& mesh, std::size_t first, std::size_t end, const FixedVertexTest& is_fixed,
            double quality_floor, double floor_without_free_corner)
      : mesh_(mesh), first_(first), end_(end), is_fixed_(is_fixed), floor_(quality_floor),
        unmendable_floor_(std::max(quality_floor, floor_without_free_corner)) {
    if (unmendable_floor_ > floor_) {
      state_.reset(new std::atomic<char>[mesh.tets.size()]);
      for (std::size_t t = 0; t < mesh.tets.size(); ++t) state_[t].store(unknown, std::memory_order_relaxed);
    }
  }
  double operator()(int t) const {
    if (!state_) return floor_;
    char state = state_[std::size_t(t)].load(std::memory_order_relaxed);
    if (state == unknown) {
      state = unmendable;
      for (const int c : mesh_.tets[std::size_t(t)])
        if ((std::size_t(c) < first_ || std::size_t(c) >= end_) && !is_fixed_(std::size_t(c))) state = mendable;
      state_[std::size_t(t)].store(state, std::memory_order_relaxed);
    }
    return state == mendable ? floor_ : unmendable_floor_;
  }

 private:
  static constexpr char unknown = 0, mendable = 1, unmendable = 2;
  const TetMesh& mesh_;
  std::size_t first_, end_;
  const FixedVertexTest& is_fixed_;
  double floor_, unmendable_floor_;
  std::unique_ptr<std::atomic<char>[]> state_;
};

// The order in which a sweep over some vertices (in increasing order) must take them for a
// result independent of the thread count: each after every earlier one that shares a
// tetrahedron with it, since moving a vertex reads the positions of its star's corners. One per
// placement, for all its sweeps.
class StarConflicts {
 public:
  StarConflicts(const TetMesh& mesh, const VertexStars& stars, int threads)
      : mesh_(mesh), stars_(stars), threads_(threads), item_of_(mesh.vertices.size(), -1) {}

  EarlierConflicts operator()(const std::vector<std::size_t>& items) {
    for (std::size_t i = 0; i < items.size(); ++i) item_of_[items[i]] = int(i);
    constexpr std::size_t chunk = 4096;
    const std::size_t chunks = (items.size() + chunk - 1) / chunk;
    std::vector<std::vector<std::uint32_t>> earlier(chunks), counts(chunks);
    parallel_for_chunks(items.size(), chunk, threads_, [&](std::size_t begin, std::size_t end) {
      std::vector<std::uint32_t>& out = earlier[begin / chunk];
      std::vector<std::uint32_t>& count = counts[begin / chunk];
      for (std::size_t i = begin; i < end; ++i) {
        const std::size_t v = items[i], start = out.size();
        for (std::size_t k = stars_.offsets[v]; k < stars_.offsets[v + 1]; ++k)
          for (const int c : mesh_.tets[std::size_t(stars_.tets[k])]) {
            const int j = item_of_[std::size_t(c)];
            if (j >= 0 && std::size_t(j) < i) out.push_back(std::uint32_t(j));
          }
        std::sort(out.begin() + std::ptrdiff_t(start), out.end());
        out.erase(std::unique(out.begin() + std::ptrdiff_t(start), out.end()), out.end());
        count.push_back(std::uint32_t(out.size() - start));
      }
    });
    for (const std::size_t v : items) item_of_[v] = -1;
    EarlierConflicts conflicts;
    conflicts.offsets.reserve(items.size() + 1);
    for (std::size_t c = 0; c < chunks; ++c) {
      for (const std::uint32_t count : counts[c]) conflicts.offsets.push_back(conflicts.offsets.back() + count);
      conflicts.earlier.insert(conflicts.earlier.end(), earlier[c].begin(), earlier[c].end());
    }
    return conflicts;
  }

 private:
  const TetMesh& mesh_;
  const VertexStars& stars_;
  int threads_;
  std::vector<int> item_of_;  // each vertex's place among the items of the call, -1 between calls
};

// How many of `vertices` (of [first, first + targets.size())) are off their targets.
std::size_t count_short_of_targets(const TetMesh& mesh, const std::vector<std::size_t>& vertices, std::size_t first,
                                   const std::vector<Vec3>& targets) {
  return std::size_t(std::count_if(vertices.begin(), vertices.end(), [&](std::size_t v) {
    return mesh.vertices[v] != targets[v - first];
  }));
}

// The free corners (sorted, once each) of the stars of those of `placed` (vertices, in
// increasing order, of [first, first + targets.size())) that are short of their targets.
std::vector<int> free_corners_of_stars_short_of_targets(const TetMesh& mesh, const VertexStars& stars,
                                                        const FixedVertexTest& is_fixed,
                                                        const std::vector<std::size_t>& placed, std::size_t first,
                                                        const std::vector<Vec3>& targets, int threads) {
  constexpr std::size_t chunk = 4096;
  std::vector<std::vector<int>> found((placed.size() + chunk - 1) / chunk);
  parallel_for_chunks(placed.size(), chunk, threads, [&](std::size_t begin, std::size_t end) {
    std::vector<int>& out = found[begin / chunk];
    for (std::size_t i = begin; i < end; ++i) {
      const std::size_t v = placed[i];
      if (mesh.vertices[v] == targets[v - first]) continue;
      for (std::size_t k = stars.offsets[v]; k < stars.offsets[v + 1]; ++k)
        for (const int u : mesh.tets[std::size_t(stars.tets[k])])
          if (!is_fixed(std::size_t(u))) out.push_back(u);
    }
  });
  std::vector<int> corners;
  for (const auto& part : found) corners.insert(corners.end(), part.begin(), part.end());
  sort_unique(corners);
  return corners;
}

// Pattern search for vertex v (pattern_search.hpp): towards the positive regular apex of its
// star's worst tetrahedron too, from a quarter of the star's mean edge to 1/128 of it, taking any
// step that raises the star's worst q. Unlike the improvement's optimisation it starts from
// inverted stars too. True if v moved.
bool raise_star_worst(TetMesh& mesh, const VertexStars& stars, std::size_t v) {
  const std::size_t begin = stars.offsets[v], end = stars.offsets[v + 1];
  if (begin == end) return false;
  Vec3& x = mesh.vertices[v];
  double edges = 0.0;
  for (std::size_t k = begin; k < end; ++k)
    for (const int c : mesh.tets[std::size_t(stars.tets[k])])
      if (std::size_t(c) != v) edges += (mesh.vertices[std::size_t(c)] - x).norm();
  const double scale = edges / (3.0 * double(end - begin));
  const Vec3 start = x;
  // x stays at the best point between the calls below.
  auto apex_of_worst = [&](const Vec3&) {
    int worst = stars.tets[begin];
    double worst_quality = std::numeric_limits<double>::infinity();
    for (std::size_t k = begin; k < end; ++k) {
      const double q = quality_of(mesh.vertices, mesh.tets[std::size_t(stars.tets[k])]);
      if (q < worst_quality) {
        worst_quality = q;
        worst = stars.tets[k];
      }
    }
    const auto& tet = mesh.tets[std::size_t(worst)];
    std::array<Vec3, 4> corners;
    for (int k = 0; k < 4; ++k) corners[std::size_t(k)] = mesh.vertices[std::size_t(tet[std::size_t(k)])];
    return positive_regular_apex(corners, int(std::find(tet.begin(), tet.end(), int(v)) - tet.begin()));
  };
  double best_quality = stars.worst_quality(mesh, v);
  Vec3 best = start;
  auto raises = [&](const Vec3& point) {
    x = point;
    const double q = stars.worst_quality(mesh, v, best_quality);
    if (q > best_quality) {
      best_quality = q;
      best = point;
      return true;
    }
    x = best;
    return false;
  };
  x = pattern_search(start, 0.25 * scale, scale / 128.0, apex_of_worst, raises);
  return x != start;
}

// untangle_onto_targets with the stars, the fixed-vertex test and the sweeps' order of the caller.
void untangle(TetMesh& mesh, std::size_t first, const std::vector<Vec3>& targets, const TetFloors& floor_of,
              const VertexStars& stars, const FixedVertexTest& is_fixed, StarConflicts& sweep_order, int threads,
              VertexPlacementReport& report) {
  const std::size_t end = first + targets.size();
  std::vector<std::size_t> targeted;
  for (std::size_t v = first; v < end; ++v)
    if (mesh.vertices[v] != targets[v - first]) targeted.push_back(v);
  if (targeted.empty()) return;
  const std::vector<Vec3> start = mesh.vertices;
  // changed[v] whenever v is away from its start.
  std::vector<char> changed(mesh.vertices.size(), 0);
  for (const std::size_t v : targeted) {
    mesh.vertices[v] = targets[v - first];
    changed[v] = 1;
  }

  auto below_floor = [&](int t) {
    const auto& tet = mesh.tets[std::size_t(t)];
    return quality_of(mesh.vertices, tet) < std::min(floor_of(t), quality_of(start, tet));
  };
  // The tetrahedra below their floors once `moved` have moved, given those that were, `below`:
  // only a tetrahedron with a corner among them can have changed. (Every tetrahedron below its
  // floor has a corner away from its start.)
  auto below_after_moves = [&](const std::vector<int>& below, const std::vector<std::size_t>& moved) {
    std::vector<int> after;
    for (const int t : below)
      if (below_floor(t)) after.push_back(t);
    for (const std::size_t v : moved)
      for (std::size_t k = stars.offsets[v]; k < stars.offsets[v + 1]; ++k)
        if (below_floor(stars.tets[k])) after.push_back(stars.tets[k]);
    sort_unique(after);
    return after;
  };
  auto is_free = [&](std::size_t u) { return (u < first || u >= end) && !is_fixed(u); };
  std::vector<std::size_t> reset_vertices;
  auto reset = [&](std::size_t u) {
    if (!changed[u]) return;
    mesh.vertices[u] = start[u];
    changed[u] = 0;
    reset_vertices.push_back(u);
  };

  std::vector<int> below = below_after_moves({}, targeted);
  for (int attempt = 0; attempt < max_untangling_attempts && !below.empty(); ++attempt) {
    std::size_t fewest_below = below.size();
    int sweeps_without_progress = 0;
    for (int sweep = 0; sweep < max_untangling_sweeps && !below.empty(); ++sweep) {
      std::vector<std::size_t> corners;
      for (const int t : below)
        for (const int u : mesh.tets[std::size_t(t)])
          if (is_free(std::size_t(u))) corners.push_back(std::size_t(u));
      sort_unique(corners);
      std::vector<char> raised(corners.size(), 0);
      parallel_in_conflict_order(sweep_order(corners), threads,
                                 [&](std::size_t i) { raised[i] = raise_star_worst(mesh, stars, corners[i]); });
      std::vector<std::size_t> moved;
      for (std::size_t i = 0; i < corners.size(); ++i)
        if (raised[i]) {
          moved.push_back(corners[i]);
          ++report.untangling_moves;
          changed[corners[i]] = 1;
        }
      below = below_after_moves(below, moved);
      if (moved.empty()) break;
      if (below.size() < fewest_below) {
        fewest_below = below.size();
        sweeps_without_progress = 0;
      } else if (++sweeps_without_progress == max_untangling_sweeps_without_progress) {
        break;
      }
    }
    // The targeted corners of what stays below its floor give up; the free vertices try again.
    reset_vertices.clear();
    for (const int t : below)
      for (const int u : mesh.tets[std::size_t(t)])
        if (std::size_t(u) >= first && std::size_t(u) < end) reset(std::size_t(u));
    if (reset_vertices.empty()) break;
    below = below_after_moves(below, reset_vertices);
  }
  // What still fails goes back to its start, each corner of a tetrahedron below its floor in
  // turn; at worst that is every changed vertex, where all tetrahedra are at their floors.
  while (!below.empty()) {
    reset_vertices.clear();
    for (const int t : below)
      for (const int u : mesh.tets[std::size_t(t)]) reset(std::size_t(u));
    below = below_after_moves(below, reset_vertices);
  }
  for (const std::size_t v : targeted)
    if (mesh.vertices[v] == targets[v - first]) ++report.untangled;
}

}  // namespace

std::size_t smooth_sphere_vertices(TetMesh& mesh, std::size_t first, std::size_t count, const Eigen::Vector3d& center,
                                   double radius, double quality_floor, int sweeps, int threads) {
  const VertexStars stars(mesh, threads);
  std::vector<std::vector<int>> neighbours(count);
  for (std::size_t f = 0; f < mesh.boundary_faces.size(); ++f) {
    const auto& face = mesh.boundary_faces[f];
    for (int i = 0; i < 3; ++i) {
      const std::size_t v = std::size_t(face[std::size_t(i)]);
      if (v < first || v >= first + count) continue;
      for (int j = 1; j < 3; ++j) neighbours[v - first].push_back(face[std::size_t((i + j) % 3)]);
    }
  }
  for (auto& ring : neighbours) sort_unique(ring);
  std::size_t moves = 0;
  for (int sweep = 0; sweep < sweeps; ++sweep) {
    std::size_t moved = 0;
    for (std::size_t i = 0; i < count; ++i) {
      if (neighbours[i].empty()) continue;
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      for (const int u : neighbours[i]) mean += mesh.vertices[std::size_t(u)];
      mean /= double(neighbours[i].size());
      const std::size_t v = first + i;
      const Eigen::Vector3d start = mesh.vertices[v];
      const double floor = std::min(quality_floor, stars.worst_quality(mesh, v));
      for (double fraction = 1.0; fraction >= 1.0 / 8.0; fraction *= 0.5) {
        const Eigen::Vector3d x = start + fraction * (mean - start);
        mesh.vertices[v] = center + radius * (x - center).normalized();
        if (stars.worst_quality(mesh, v) >= floor) break;
        mesh.vertices[v] = start;
      }
      if ((mesh.vertices[v] - start).norm() > 1e-9 * radius) ++moved;
    }
    moves += moved;
    if (moved == 0) break;
  }
  return moves;
}

VertexPlacementReport place_vertices(TetMesh& mesh, std::size_t first, const std::vector<Eigen::Vector3d>& targets,
                                     const VertexPlacementOptions& options) {
  const double quality_floor = options.quality_floor;
  const int threads = options.threads;
  VertexPlacementReport report;
  report.vertices = targets.size();
  const std::size_t end = first + targets.size();
  const VertexStars stars(mesh, threads);
  const FixedVertexTest is_fixed(mesh, stars);
  const TetFloors floor_of(mesh, first, end, is_fixed, quality_floor, options.floor_without_free_corner);
  // How far v's star is above its floors: the least q - floor over its tetrahedra.
  auto star_margin = [&](std::size_t v) {
    double margin = std::numeric_limits<double>::infinity();
    for (std::size_t k = stars.offsets[v]; k < stars.offsets[v + 1]; ++k) {
      const int t = stars.tets[k];
      margin = std::min(margin, quality_of(mesh.vertices, mesh.tets[std::size_t(t)]) - floor_of(t));
    }
    return margin;
  };
  // Moves v towards `goal` by the largest of 1, 1/2, ..., 1/32 of the way that keeps its star at
  // its floors, or no lower below them than it was.
  auto move_towards = [&](std::size_t v, const Eigen::Vector3d& goal) {
    Eigen::Vector3d& x = mesh.vertices[v];
    const Eigen::Vector3d start = x;
    const double least = std::min(0.0, star_margin(v));
    Eigen::Vector3d step = goal - start;
    for (int halving = 0; halving <= 5; ++halving, step *= 0.5) {
      x = halving == 0 ? goal : Eigen::Vector3d(start + step);
      if (star_margin(v) >= least) return true;
    }
    x = start;
    return false;
  };
  // Whether v may move depends only on where its star's vertices are. So a vertex that could not
  // move is tried again only once one of them has moved since: the same result, less work. The
  // times are the attempts' places in the serial order of the sweeps (pass, sweep, item), which
  // is the order in which any two attempts at vertices of a tetrahedron happen.
  const std::size_t sweep_length = mesh.vertices.size();
  auto attempt_time = [&](int pass, int sweep, std::size_t item) {
    return 1 + (std::size_t(2 * pass + sweep)) * sweep_length + item;
  };
  std::vector<std::size_t> moved_at(mesh.vertices.size(), 0), stuck_at(mesh.vertices.size(), 0);
  auto star_moved_since = [&](std::size_t v, std::size_t since) {
    for (std::size_t k = stars.offsets[v]; k < stars.offsets[v + 1]; ++k)
      for (const int u : mesh.tets[std::size_t(stars.tets[k])])
        if (moved_at[std::size_t(u)] >= since) return true;
    return false;
  };
  // Each sweep moves its vertices in index order; parallel_in_conflict_order keeps that order
  // between any two that share a tetrahedron, which is all a move can see.
  StarConflicts sweep_order(mesh, stars, threads);
  for (int pass = 0; pass < options.max_passes; ++pass) {
    std::vector<std::size_t> placing;
    for (std::size_t v = first; v < end; ++v)
      if (mesh.vertices[v] != targets[v - first]) placing.push_back(v);
    std::atomic<bool> moved{false};
    parallel_in_conflict_order(sweep_order(placing), threads,
                               [&](std::size_t i) {
                                 const std::size_t v = placing[i];
                                 if (stuck_at[v] != 0 && !star_moved_since(v, stuck_at[v])) return;
                                 const std::size_t now = attempt_time(pass, 0, v);
                                 if (move_towards(v, targets[v - first])) {
                                   moved.store(true, std::memory_order_relaxed);
                                   moved_at[v] = now;
                                   stuck_at[v] = 0;
                                 } else {
                                   stuck_at[v] = now;
                                 }
                               });
    std::vector<int> blockers = free_corners_of_stars_short_of_targets(mesh, stars, is_fixed, placing, first,
                                                                        targets, threads);
    report.passes = pass + 1;
    if (blockers.empty()) break;
    const std::size_t placed_now = placing.size() - count_short_of_targets(mesh, placing, first, targets);
    if (pass > 0 && double(placed_now) < options.min_pass_progress * double(placing.size())) break;
    // Free vertices beside a vertex short of its target move towards the mass centre their star
    // (eq. 23) would have with the vertices short of their targets at their targets: away from
    // the surface closing in on them. A move may not take their star's worst tetrahedron below
    // the floor, or lower where it is below already.
    std::vector<Eigen::Vector3d> goals(blockers.size());
    {
      std::vector<std::pair<std::size_t, Eigen::Vector3d>> saved;
      for (std::size_t v = first; v < end; ++v)
        if (mesh.vertices[v] != targets[v - first]) {
          saved.emplace_back(v, mesh.vertices[v]);
          mesh.vertices[v] = targets[v - first];
        }
      // Each goal on its own, so on the threads.
      parallel_for_chunks(blockers.size(), 512, threads, [&](std::size_t begin, std::size_t stop) {
        std::vector<int> star;
        for (std::size_t b = begin; b < stop; ++b) {
          const std::size_t u = std::size_t(blockers[b]);
          star.assign(stars.tets.begin() + std::ptrdiff_t(stars.offsets[u]),
                      stars.tets.begin() + std::ptrdiff_t(stars.offsets[u + 1]));
          goals[b] = star_mass_center(mesh, int(u), star);
        }
      });
      for (const auto& [v, x] : saved) mesh.vertices[v] = x;
    }
    std::vector<std::size_t> relaxing, relaxing_goal;
    for (std::size_t b = 0; b < blockers.size(); ++b)
      if (goals[b] != mesh.vertices[std::size_t(blockers[b])]) {
        relaxing.push_back(std::size_t(blockers[b]));
        relaxing_goal.push_back(b);
      }
    std::atomic<bool> relaxed{false};
    parallel_in_conflict_order(sweep_order(relaxing), threads,
                               [&](std::size_t i) {
                                 const std::size_t b = relaxing_goal[i];
                                 if (move_towards(relaxing[i], goals[b])) {
                                   relaxed.store(true, std::memory_order_relaxed);
                                   moved_at[relaxing[i]] = attempt_time(pass, 1, b);
                                 }
                               });
    if (!moved && !relaxed) break;
  }
  untangle(mesh, first, targets, floor_of, stars, is_fixed, sweep_order, threads, report);
  const VertexPlacementReport left = placement_shortfall(mesh, first, targets);
  report.short_of_target = left.short_of_target;
  report.max_shortfall = left.max_shortfall;
  return report;
}

void untangle_onto_targets(TetMesh& mesh, std::size_t first, const std::vector<Eigen::Vector3d>& targets,
                           double quality_floor, VertexPlacementReport& report) {
  const VertexStars stars(mesh);
  const FixedVertexTest is_fixed(mesh, stars);
  const TetFloors floor_of(mesh, first, first + targets.size(), is_fixed, quality_floor, quality_floor);
  StarConflicts sweep_order(mesh, stars, 1);
  untangle(mesh, first, targets, floor_of, stars, is_fixed, sweep_order, 1, report);
}

std::vector<int> step_along_lines(TetMesh& mesh, const std::vector<int>& vertices,
                                  const std::vector<Eigen::Vector3d>& directions, double reach, int threads) {
  // The stars of `vertices` alone: nothing else moves.
  const VertexTets stars = tets_around_vertices(mesh, tets_in_parts(tets_near(mesh, vertices, 1, threads)));
  auto star_min_dihedral = [&](std::size_t v) {
    double worst = 180.0;
    for (std::size_t k = stars.offsets[v]; k < stars.offsets[v + 1]; ++k) {
      const TetQuality q = tet_quality(mesh, mesh.tets[std::size_t(stars.tets[k])]);
      if (!(q.volume > 0.0)) return -1.0;
      worst = std::min(worst, q.min_dihedral_deg);
    }
    return worst;
  };
  std::vector<int> moved;
  for (std::size_t i = 0; i < vertices.size(); ++i) {
    const std::size_t v = std::size_t(vertices[i]);
    Eigen::Vector3d& x = mesh.vertices[v];
    const Eigen::Vector3d start = x;
    for (int search = 0; search < 4; ++search) {
      const Eigen::Vector3d from = x;
      Eigen::Vector3d best = from;
      double best_angle = star_min_dihedral(v);
      for (double step = reach; step >= reach / 16.0; step *= 0.5)
        for (const double sign : {1.0, -1.0}) {
          x = from + sign * step * directions[i];
          const double angle = star_min_dihedral(v);
          if (angle > best_angle) {
            best_angle = angle;
            best = x;
          }
        }
      x = best;
      if (best == from) break;
    }
    if (x != start) moved.push_back(int(v));
  }
  return moved;
}

VertexPlacementReport placement_shortfall(const TetMesh& mesh, std::size_t first,
                                          const std::vector<Eigen::Vector3d>& targets) {
  VertexPlacementReport report;
  report.vertices = targets.size();
  for (std::size_t i = 0; i < targets.size(); ++i) {
    const double left = (mesh.vertices[first + i] - targets[i]).norm();
    if (left > 0.0) {
      ++report.short_of_target;
      report.max_shortfall = std::max(report.max_shortfall, left);
    }
  }
  return report;
}

}  // namespace molmesh
