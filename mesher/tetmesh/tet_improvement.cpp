#include "mesher/tetmesh/tet_improvement.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <optional>
#include <set>
#include <string>

#include "mesher/core/error.hpp"
#include "mesher/core/mesh_ids.hpp"
#include "mesher/core/parallel.hpp"
#include "mesher/core/sort_unique.hpp"
#include "mesher/tetmesh/mesh_parts.hpp"
#include "mesher/tetmesh/pattern_search.hpp"

namespace molmesh {

namespace {

using Vec3 = Eigen::Vector3d;
using Tet = std::array<int, 4>;

// The two worst values of a set of tetrahedra. The dihedral angle is kept as the largest cosine
// (the smallest angle), and the Joe-Liu parameter as its cube, 432 (6V)^2 / (sum of squared
// edges)^3: each orders the same way as the value it stands for, without an arccosine or a
// fractional power per element (the power alone took a tenth of the improvement's time).
struct Worst {
  double joe_liu_cubed = std::numeric_limits<double>::infinity();
  double max_cosine = -std::numeric_limits<double>::infinity();
  bool positive = true;  // every tetrahedron has a positive volume

  bool not_worse_than(const Worst& old) const {
    return positive && joe_liu_cubed >= old.joe_liu_cubed && max_cosine <= old.max_cosine;
  }
  bool better_than(const Worst& old) const {
    return not_worse_than(old) && (joe_liu_cubed > old.joe_liu_cubed || max_cosine < old.max_cosine);
  }
};

double cubed(double x) { return x * x * x; }

// The largest cosine of tetrahedron abcd's dihedral angles (its smallest angle). The arithmetic
// is that of tet_quality (same operations in the same order), so an angle compared here is the
// angle the mesh's quality summary reports.
double max_dihedral_cosine(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
  const Vec3* p[4] = {&a, &b, &c, &d};
  static constexpr int face_corners[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
  Vec3 normal[4];
  for (int k = 0; k < 4; ++k) {
    const Vec3& u = *p[face_corners[k][0]];
    const Vec3 n = (*p[face_corners[k][1]] - u).cross(*p[face_corners[k][2]] - u);
    const double face_area = 0.5 * n.norm();
    normal[k] = n;
    if (face_area > 0.0) normal[k] /= (2.0 * face_area);
  }
  double max_cosine = -std::numeric_limits<double>::infinity();
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j) max_cosine = std::max(max_cosine, std::clamp(-normal[i].dot(normal[j]), -1.0, 1.0));
  return max_cosine;
}

// The cube of tetrahedron abcd's Joe-Liu parameter, given six times its volume.
double joe_liu_cubed(double volume6, const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
  const Vec3* p[4] = {&a, &b, &c, &d};
  double sum_l2 = 0.0;
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j) sum_l2 += (*p[i] - *p[j]).squaredNorm();
  return 432.0 * volume6 * volume6 / (sum_l2 * sum_l2 * sum_l2);
}

// Adds tetrahedron abcd to `worst`.
void accumulate(Worst& worst, const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
  const double volume6 = tet_volume6(a, b, c, d);
  if (!(volume6 > 0.0)) {
    worst.positive = false;
    return;
  }
  worst.max_cosine = std::max(worst.max_cosine, max_dihedral_cosine(a, b, c, d));
  worst.joe_liu_cubed = std::min(worst.joe_liu_cubed, joe_liu_cubed(volume6, a, b, c, d));
}

// accumulate for callers that only ask whether `worst` stays not_worse_than(bound) as
// tetrahedra are added: false as soon as abcd is worse than `bound`, and then `worst` is left
// incomplete. Most tetrahedra judged are refused, and a refusal on the Joe-Liu value, the cheap
// one, spares the angles' square roots. The answers are accumulate's followed by the test.
bool accumulate_unless_worse(Worst& worst, const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d,
                             const Worst& bound) {
  const double volume6 = tet_volume6(a, b, c, d);
  if (!(volume6 > 0.0)) {
    worst.positive = false;
    return false;
  }
  // A NaN refuses nothing, as accumulate's std::min and std::max pass over it.
  const double joe_liu = joe_liu_cubed(volume6, a, b, c, d);
  if (joe_liu < bound.joe_liu_cubed) return false;
  const double cosine = max_dihedral_cosine(a, b, c, d);
  if (cosine > bound.max_cosine) return false;
  worst.max_cosine = std::max(worst.max_cosine, cosine);
  worst.joe_liu_cubed = std::min(worst.joe_liu_cubed, joe_liu);
  return worst.not_worse_than(bound);
}

// The mesh being improved: tetrahedra can be removed (alive = 0) and every vertex knows the live
// tetrahedra around it.
struct WorkMesh {
  std::vector<Vec3>& points;
  std::vector<Tet>& tets;
  std::vector<int>& regions;  // per tetrahedron; flips append tetrahedra
  std::vector<char> alive;
  std::vector<std::vector<int>> vertex_tets;
  std::vector<bool> fixed;
  std::vector<bool> on_hull;     // on a face of a single tetrahedron
  // Vertices whose star changed since their last relocation attempt. A refused vertex whose
  // star has not changed would be refused again, so sweeps skip it: the same result, less work.
  std::vector<char> dirty;
  bool contract_to_fixed = true;

  // Each live tetrahedron's own worst values, kept current as vertices move.
  std::vector<Worst> quality;

  Worst evaluate(int t) const {
    Worst worst;
    const Tet& c = tets[std::size_t(t)];
    accumulate(worst, points[std::size_t(c[0])], points[std::size_t(c[1])], points[std::size_t(c[2])],
               points[std::size_t(c[3])]);
    return worst;
  }

  // After v moved: its star's qualities, and its neighbours to revisit.
  void star_changed(int v) {
    for (int t : vertex_tets[std::size_t(v)]) quality[std::size_t(t)] = evaluate(t);
    neighbours_to_revisit(v);
  }

  void neighbours_to_revisit(int v) {
    for (int t : vertex_tets[std::size_t(v)])
      for (int c : tets[std::size_t(t)]) dirty[std::size_t(c)] = 1;
  }

  WorkMesh(TetMesh& mesh, std::vector<bool> fixed_vertices, std::vector<bool> hull_vertices)
      : points(mesh.vertices), tets(mesh.tets), regions(mesh.tet_regions), alive(mesh.tets.size(), 1), vertex_tets(mesh.vertices.size()),
        fixed(std::move(fixed_vertices)), on_hull(std::move(hull_vertices)), dirty(mesh.vertices.size(), 1) {
    std::vector<std::size_t> counts(points.size(), 0);
    for (const Tet& t : tets)
      for (int c : t) ++counts[std::size_t(c)];
    for (std::size_t v = 0; v < points.size(); ++v) vertex_tets[v].reserve(counts[v]);
    for (std::size_t t = 0; t < tets.size(); ++t)
      for (int c : tets[t]) vertex_tets[std::size_t(c)].push_back(int(t));
    quality.resize(tets.size());
    for (std::size_t t = 0; t < tets.size(); ++t) quality[t] = evaluate(int(t));
  }

  Worst worst_of(const std::vector<int>& star) const {
    Worst worst;
    for (int t : star) {
      const Worst& q = quality[std::size_t(t)];
      worst.joe_liu_cubed = std::min(worst.joe_liu_cubed, q.joe_liu_cubed);
      worst.max_cosine = std::max(worst.max_cosine, q.max_cosine);
      worst.positive = worst.positive && q.positive;
    }
    return worst;
  }

  // Whether the star of v with v at `q` instead is no worse than `old`. The star's present worst
  // tetrahedra are looked at first and the test stops at the first failure, since most refused
  // moves fail there; the answer does not depend on the order.
  bool move_acceptable(const std::vector<int>& star, int v, const Vec3& q, const Worst& old) const {
    std::size_t worst_joe_liu = 0, worst_dihedral = 0;
    for (std::size_t k = 1; k < star.size(); ++k) {
      if (quality[std::size_t(star[k])].joe_liu_cubed < quality[std::size_t(star[worst_joe_liu])].joe_liu_cubed) worst_joe_liu = k;
      if (quality[std::size_t(star[k])].max_cosine > quality[std::size_t(star[worst_dihedral])].max_cosine) worst_dihedral = k;
    }
    Worst worst;
    auto passes = [&](int t) {
      const Tet& c = tets[std::size_t(t)];
      auto at = [&](int k) -> const Vec3& { return c[k] == v ? q : points[std::size_t(c[k])]; };
      return accumulate_unless_worse(worst, at(0), at(1), at(2), at(3), old);
    };
    if (star.empty() || !passes(star[worst_joe_liu])) return star.empty();
    if (worst_dihedral != worst_joe_liu && !passes(star[worst_dihedral])) return false;
    for (std::size_t k = 0; k < star.size(); ++k)
      if (k != worst_joe_liu && k != worst_dihedral && !passes(star[k])) return false;
    return true;
  }
};

Vec3 mass_center(const std::vector<Vec3>& points, const std::vector<Tet>& tets, int v, const std::vector<int>& star) {
  // Eq. 23 written as the volume-weighted mean of the star's centroids: a tetrahedron t around
  // edge (v, j) contributes V_t p_j / 4 to the sum over j and V_t p_v / 4 to p_v's own term.
  Vec3 sum = Vec3::Zero();
  double total = 0.0;
  for (int t : star) {
    const Tet& c = tets[std::size_t(t)];
    const Vec3 &a = points[std::size_t(c[0])], &b = points[std::size_t(c[1])], &d = points[std::size_t(c[2])],
               &e = points[std::size_t(c[3])];
    const double volume = tet_volume6(a, b, d, e) / 6.0;
    sum += volume * 0.25 * (a + b + d + e);
    total += volume;
  }
  return total > 0.0 ? Vec3(sum / total) : points[std::size_t(v)];
}

// One Gauss-Seidel sweep of eq. 23 over the free vertices.
void relocation_sweep(WorkMesh& work, double settled_cosine, TetImprovementReport& report) {
  for (std::size_t v = 0; v < work.points.size(); ++v) {
    const std::vector<int>& star = work.vertex_tets[v];
    if (work.fixed[v] || star.empty() || !work.dirty[v]) continue;
    work.dirty[v] = 0;
    const Worst old = work.worst_of(star);
    if (old.max_cosine <= settled_cosine) continue;
    const Vec3 from = work.points[v];
    const Vec3 target = mass_center(work.points, work.tets, int(v), star);
    if (target == from) continue;
    bool moved = false;
    for (double step : {1.0, 0.5, 0.25, 0.125}) {
      const Vec3 q = from + step * (target - from);
      if (work.move_acceptable(star, int(v), q, old)) {
        work.points[v] = q;
        work.star_changed(int(v));
        moved = true;
        break;
      }
    }
    ++(moved ? report.moves : report.refused_moves);
  }
}

std::uint64_t edge_key(int a, int b) {
  if (a > b) std::swap(a, b);
  return (std::uint64_t(std::uint32_t(a)) << 32) | std::uint32_t(b);
}

using TriangleKey = std::array<int, 3>;

TriangleKey triangle_key(int a, int b, int c) {
  TriangleKey key{a, b, c};
  std::sort(key.begin(), key.end());
  return key;
}

template <class T>
std::vector<T> intersection(const std::vector<T>& x, const std::vector<T>& y) {
  std::vector<T> out;
  std::set_intersection(x.begin(), x.end(), y.begin(), y.end(), std::back_inserter(out));
  return out;
}

template <class T>
bool subset(const std::vector<T>& x, const std::vector<T>& of) {
  return std::includes(of.begin(), of.end(), x.begin(), x.end());
}

// The link of vertex v (the faces of its star's tetrahedra opposite v), leaving out the simplices
// that contain `other`.
struct Link {
  std::vector<int> vertices;
  std::vector<std::uint64_t> edges;
  std::vector<TriangleKey> triangles;
};

Link link_without(const WorkMesh& work, int v, int other) {
  Link link;
  for (int t : work.vertex_tets[std::size_t(v)]) {
    int opposite[3], n = 0;
    for (int c : work.tets[std::size_t(t)])
      if (c != v) opposite[n++] = c;
    for (int k = 0; k < 3; ++k) {
      const int x = opposite[k], y = opposite[(k + 1) % 3];
      if (x != other) link.vertices.push_back(x);
      if (x != other && y != other) link.edges.push_back(edge_key(x, y));
    }
    if (opposite[0] != other && opposite[1] != other && opposite[2] != other)
      link.triangles.push_back(triangle_key(opposite[0], opposite[1], opposite[2]));
  }
  sort_unique(link.vertices);
  sort_unique(link.edges);
  sort_unique(link.triangles);
  return link;
}

// Lk(a) n Lk(b) = Lk(ab): the condition under which contracting edge ab keeps a triangulated
// 3-manifold a manifold of the same topology (Dey, Edelsbrunner et al.).
bool link_condition(const WorkMesh& work, int a, int b) {
  Link edge_link;  // Lk(ab): the edges opposite ab in the tetrahedra around it, and their ends
  for (int t : work.vertex_tets[std::size_t(a)]) {
    const Tet& c = work.tets[std::size_t(t)];
    if (!has_corner(c, b)) continue;
    int opposite[2], n = 0;
    for (int x : c)
      if (x != a && x != b) opposite[n++] = x;
    edge_link.vertices.push_back(opposite[0]);
    edge_link.vertices.push_back(opposite[1]);
    edge_link.edges.push_back(edge_key(opposite[0], opposite[1]));
  }
  sort_unique(edge_link.vertices);
  sort_unique(edge_link.edges);
  const Link link_a = link_without(work, a, b), link_b = link_without(work, b, a);
  return subset(intersection(link_a.vertices, link_b.vertices), edge_link.vertices) &&
         subset(intersection(link_a.edges, link_b.edges), edge_link.edges) &&
         intersection(link_a.triangles, link_b.triangles).empty();
}

// The union of the stars of a and b, in increasing order.
std::vector<int> union_star(const WorkMesh& work, int a, int b) {
  std::vector<int> star = work.vertex_tets[std::size_t(a)];
  star.insert(star.end(), work.vertex_tets[std::size_t(b)].begin(), work.vertex_tets[std::size_t(b)].end());
  sort_unique(star);
  return star;
}

// The worst values of `star` after contracting ab to q: tetrahedra with both a and b vanish, b
// becomes a. Nothing once they are worse than `old`, which is all the caller needs to know then.
std::optional<Worst> worst_after_contraction(const WorkMesh& work, const std::vector<int>& star, int a, int b,
                                             const Vec3& q, const Worst& old) {
  Worst worst;
  for (int t : star) {
    const Tet& c = work.tets[std::size_t(t)];
    if (has_corner(c, a) && has_corner(c, b)) continue;
    auto at = [&](int k) -> const Vec3& { return c[k] == a || c[k] == b ? q : work.points[std::size_t(c[k])]; };
    if (!accumulate_unless_worse(worst, at(0), at(1), at(2), at(3), old)) return std::nullopt;
  }
  return worst;
}

void remove_from(std::vector<int>& list, int value) { list.erase(std::remove(list.begin(), list.end(), value), list.end()); }

void contract(WorkMesh& work, int a, int b, const Vec3& q, TetImprovementReport& report) {
  const std::vector<int> star_b = work.vertex_tets[std::size_t(b)];
  for (int t : star_b) {
    Tet& c = work.tets[std::size_t(t)];
    if (has_corner(c, a)) {
      work.alive[std::size_t(t)] = 0;
      ++report.removed_tetrahedra;
      for (int x : c)
        if (x != b) remove_from(work.vertex_tets[std::size_t(x)], t);
    } else {
      for (int& x : c)
        if (x == b) x = a;
      work.vertex_tets[std::size_t(a)].push_back(t);
    }
  }
  work.vertex_tets[std::size_t(b)].clear();
  std::sort(work.vertex_tets[std::size_t(a)].begin(), work.vertex_tets[std::size_t(a)].end());
  work.points[std::size_t(a)] = q;
  work.star_changed(a);
  ++report.contractions;
}

// The best contraction found so far.
struct ContractionChoice {
  bool found = false;
  int a = -1, b = -1;  // b vanishes into a
  Vec3 q = Vec3::Zero();
  Worst worst;
};

// Tries contracting b into a at the midpoint, at a and at b (only at a where a is fixed), keeping
// the best in `choice`. The link condition, the dearer test, is checked only for a contraction
// that would be kept.
void try_contraction(const WorkMesh& work, int a, int b, bool onto_fixed, ContractionChoice& choice) {
  // Judged on the tetrahedra that change: b's star always, a's too unless a stays where it is
  // (the others around a keep their shape, and a bad one among them must not veto).
  const std::vector<int> star = union_star(work, a, b);
  const Worst old_b = work.worst_of(work.vertex_tets[std::size_t(b)]), old_all = work.worst_of(star);
  const Vec3 pa = work.points[std::size_t(a)], pb = work.points[std::size_t(b)];
  const std::vector<Vec3> positions = onto_fixed ? std::vector<Vec3>{pa} : std::vector<Vec3>{Vec3(0.5 * (pa + pb)), pa, pb};
  ContractionChoice trial = choice;
  bool kept = false;
  for (const Vec3& q : positions) {
    const bool a_stays = q == pa;
    const Worst& old = a_stays ? old_b : old_all;
    const std::optional<Worst> after =
        worst_after_contraction(work, a_stays ? work.vertex_tets[std::size_t(b)] : star, a, b, q, old);
    if (!after || !after->better_than(old)) continue;
    if (!trial.found || after->joe_liu_cubed > trial.worst.joe_liu_cubed ||
        (after->joe_liu_cubed == trial.worst.joe_liu_cubed && after->max_cosine < trial.worst.max_cosine)) {
      trial = {true, a, b, q, *after};
      kept = true;
    }
  }
  if (kept && link_condition(work, a, b)) choice = trial;
}

// Tries the edges of tetrahedron t; applies the best accepted contraction. True if one was.
// Where t has a single free corner and contractions onto fixed vertices are off (a pyramid over
// the molecular surface, say), no edge of t may contract; the edges from that corner to its free
// neighbours are tried instead, so that the corner vanishes and a vertex farther from t's fixed
// face takes its place.
bool contract_tet(WorkMesh& work, int t, TetImprovementReport& report) {
  static constexpr int edges[6][2] = {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}};
  ContractionChoice choice;
  const Tet corners = work.tets[std::size_t(t)];
  for (const auto& e : edges) {
    int a = corners[e[0]], b = corners[e[1]];
    const bool fixed_a = work.fixed[std::size_t(a)], fixed_b = work.fixed[std::size_t(b)];
    if (fixed_a && fixed_b) continue;
    // One fixed endpoint: the free one goes to it, which must be inside the mesh (its star a
    // closed ball, so the plain link condition applies), such as a molecular-surface vertex
    // between the two regions.
    const bool onto_fixed = fixed_a || fixed_b;
    if (onto_fixed) {
      if (!work.contract_to_fixed) continue;
      if (fixed_b) std::swap(a, b);
      if (work.on_hull[std::size_t(a)]) continue;
    }
    try_contraction(work, a, b, onto_fixed, choice);
  }
  const int free_corners = int(std::count_if(corners.begin(), corners.end(), [&](int c) { return !work.fixed[std::size_t(c)]; }));
  if (!choice.found && free_corners == 1 && !work.contract_to_fixed) {
    const int b = *std::find_if(corners.begin(), corners.end(), [&](int c) { return !work.fixed[std::size_t(c)]; });
    std::vector<int> neighbours;
    for (const int s : work.vertex_tets[std::size_t(b)])
      for (const int c : work.tets[std::size_t(s)])
        if (c != b && !work.fixed[std::size_t(c)]) neighbours.push_back(c);
    sort_unique(neighbours);
    for (const int a : neighbours) try_contraction(work, a, b, false, choice);
  }
  if (choice.found) {
    report.contractions_onto_fixed += work.fixed[std::size_t(choice.a)];
    contract(work, choice.a, choice.b, choice.q, report);
  }
  return choice.found;
}

// Ranks the live tetrahedra by Joe-Liu value and by smallest dihedral angle and tries to
// contract an edge of each of the worst.
void contraction_pass(WorkMesh& work, const TetImprovementOptions& options, TetImprovementReport& report) {
  const std::size_t n = work.tets.size();
  const std::vector<Worst> quality = work.quality;  // the ranking at the start of the pass
  auto by_joe_liu = [&](int x, int y) {
    return quality[std::size_t(x)].joe_liu_cubed < quality[std::size_t(y)].joe_liu_cubed ||
           (quality[std::size_t(x)].joe_liu_cubed == quality[std::size_t(y)].joe_liu_cubed && x < y);
  };
  auto by_dihedral = [&](int x, int y) {
    return quality[std::size_t(x)].max_cosine > quality[std::size_t(y)].max_cosine ||
           (quality[std::size_t(x)].max_cosine == quality[std::size_t(y)].max_cosine && x < y);
  };
  const double cosine_bound = std::cos(options.contract_below_dihedral_deg * M_PI / 180.0);
  std::vector<int> alive;
  std::size_t below_joe_liu = 0, below_dihedral = 0;
  for (std::size_t t = 0; t < n; ++t) {
    if (!work.alive[t]) continue;
    alive.push_back(int(t));
    below_joe_liu += quality[t].joe_liu_cubed < cubed(options.contract_below_joe_liu);
    below_dihedral += options.contract_below_dihedral_deg > 0.0 && quality[t].max_cosine > cosine_bound;
  }
  const std::size_t worst_count =
      std::min(alive.size(), std::size_t(std::ceil(options.contract_fraction * double(alive.size()))));
  // The worst `count` by `less`: a prefix of the sorted order, which also holds every element
  // below the absolute bound, found without sorting the rest.
  auto worst = [&](std::size_t count, auto less) {
    std::vector<int> order = alive;
    if (count < order.size()) {
      std::nth_element(order.begin(), order.begin() + std::ptrdiff_t(count), order.end(), less);
      order.resize(count);
    }
    return order;
  };
  std::vector<int> candidates = worst(std::max(worst_count, below_joe_liu), by_joe_liu);
  const std::vector<int> by_angle = worst(std::max(worst_count, below_dihedral), by_dihedral);
  candidates.insert(candidates.end(), by_angle.begin(), by_angle.end());
  sort_unique(candidates);
  std::sort(candidates.begin(), candidates.end(), by_joe_liu);
  for (int t : candidates) {
    if (!work.alive[std::size_t(t)]) continue;
    ++report.contraction_candidates;
    contract_tet(work, t, report);
  }
}

// Live tetrahedra through all of `corners` (2 for an edge, 3 for a face), in increasing order.
std::vector<int> tets_through(const WorkMesh& work, std::initializer_list<int> corners) {
  // The stars are sorted, so filtering the smallest keeps the index order.
  const std::vector<int>* smallest = nullptr;
  for (int c : corners)
    if (!smallest || work.vertex_tets[std::size_t(c)].size() < smallest->size()) smallest = &work.vertex_tets[std::size_t(c)];
  std::vector<int> common;
  for (int t : *smallest) {
    const Tet& tet = work.tets[std::size_t(t)];
    if (std::all_of(corners.begin(), corners.end(), [&](int c) { return has_corner(tet, c); })) common.push_back(t);
  }
  return common;
}

// A local change: the tetrahedra it removes and the ones it puts in their place (positively
// oriented). An edge split also adds a vertex at new_point, written -1 in `added`.
struct Flip {
  std::vector<int> removed;
  std::vector<Tet> added;
  Worst worst;  // of `added`
  bool adds_vertex = false;
  Vec3 new_point = Vec3::Zero();
};

constexpr int new_vertex = -1;

double signed_volume6(const WorkMesh& work, int a, int b, int c, int d) {
  return tet_volume6(work.points[std::size_t(a)], work.points[std::size_t(b)], work.points[std::size_t(c)],
                     work.points[std::size_t(d)]);
}

// +1, -1, or 0 for a flat tetrahedron.
int orientation(const WorkMesh& work, const Tet& t) {
  const double volume6 = signed_volume6(work, t[0], t[1], t[2], t[3]);
  return volume6 > 0.0 ? 1 : volume6 < 0.0 ? -1 : 0;
}

// Scores `flip.added`; true when the flip makes the worst of the tetrahedra it removes, `old`,
// strictly better. Stops at the first added tetrahedron worse than `old`, since the worst only
// falls as tetrahedra are added; flip.worst is complete only when the answer is true.
bool score(const WorkMesh& work, const Worst& old, Flip& flip) {
  auto at = [&](int v) -> const Vec3& { return v == new_vertex ? flip.new_point : work.points[std::size_t(v)]; };
  for (const Tet& t : flip.added) {
    if (!accumulate_unless_worse(flip.worst, at(t[0]), at(t[1]), at(t[2]), at(t[3]), old)) return false;
  }
  return flip.worst.better_than(old);
}

// The other corners of the tetrahedra around edge xy when they all lie in t's region and close
// a ring around it (each in exactly two of them): then xy is an interior edge of the region,
// on no tagged face. Empty otherwise.
std::vector<int> interior_edge_ring(const WorkMesh& work, int t, int x, int y, const std::vector<int>& around) {
  std::vector<int> others;
  for (int r : around) {
    if (work.regions[std::size_t(r)] != work.regions[std::size_t(t)]) return {};
    for (int c : work.tets[std::size_t(r)])
      if (c != x && c != y) others.push_back(c);
  }
  std::sort(others.begin(), others.end());
  for (std::size_t i = 0; i < others.size(); i += 2)
    if (i + 1 >= others.size() || others[i] != others[i + 1] || (i + 2 < others.size() && others[i + 2] == others[i]))
      return {};
  others.erase(std::unique(others.begin(), others.end()), others.end());
  return others;
}

// Edge split of interior edge xy of t: each tetrahedron around it becomes two, joined at a new
// vertex m, which then moves to the mass centre of its star (eq. 23, a few fixed-point steps
// from the midpoint). A flat element between fixed vertices, which no move or flip mends, so
// becomes two that m's move lifts off the flat.
bool split_edge(const WorkMesh& work, int t, int x, int y, Flip& flip) {
  const std::vector<int> around = tets_through(work, {x, y});
  if (interior_edge_ring(work, t, x, y, around).empty()) return false;
  flip.removed = around;
  for (int r : around) {
    Tet near_y = work.tets[std::size_t(r)], near_x = near_y;
    for (int k = 0; k < 4; ++k) {
      if (near_y[k] == x) near_y[k] = new_vertex;
      if (near_x[k] == y) near_x[k] = new_vertex;
    }
    flip.added.push_back(near_y);
    flip.added.push_back(near_x);
  }
  flip.adds_vertex = true;
  const Vec3 midpoint = 0.5 * (work.points[std::size_t(x)] + work.points[std::size_t(y)]);
  flip.new_point = midpoint;
  auto at = [&](int v) -> const Vec3& { return v == new_vertex ? flip.new_point : work.points[std::size_t(v)]; };
  for (int step = 0; step < 4; ++step) {
    Vec3 sum = Vec3::Zero();
    double total = 0.0;
    for (const Tet& c : flip.added) {
      const double volume = tet_volume6(at(c[0]), at(c[1]), at(c[2]), at(c[3])) / 6.0;
      sum += volume * 0.25 * (at(c[0]) + at(c[1]) + at(c[2]) + at(c[3]));
      total += volume;
    }
    if (!(total > 0.0)) return false;
    flip.new_point = sum / total;
  }
  // At the midpoint every new tetrahedron is half of an old one, so positive but as flat as
  // before; at the mass centre one may invert. The best point between them, on a line search in
  // tenths, is taken.
  const Vec3 target = flip.new_point;
  const Worst old = work.worst_of(flip.removed);
  Worst best;
  Vec3 best_point = midpoint;
  bool found = false;
  for (int tenths = 10; tenths >= 1; --tenths) {
    flip.new_point = midpoint + 0.1 * tenths * (target - midpoint);
    flip.worst = Worst();
    if (score(work, old, flip) && (!found || flip.worst.joe_liu_cubed > best.joe_liu_cubed)) {
      best = flip.worst;
      best_point = flip.new_point;
      found = true;
    }
  }
  flip.worst = best;
  flip.new_point = best_point;
  return found;
}

// 2-3 flip across face `face` of t: t = face + s and its neighbour u = face + a become the
// three tetrahedra around the new edge sa. Needs u in t's region (so the face is no interface
// or boundary, hence untagged), no edge sa yet, and sa through the face's interior (all three
// new tetrahedra positive).
bool two_three_flip(const WorkMesh& work, int t, const std::array<int, 3>& face, int s, Flip& flip) {
  std::vector<int> pair = tets_through(work, {face[0], face[1], face[2]});
  if (pair.size() != 2) return false;
  const int u = pair[0] == t ? pair[1] : pair[0];
  if (work.regions[std::size_t(u)] != work.regions[std::size_t(t)]) return false;
  int a = -1;
  for (int c : work.tets[std::size_t(u)])
    if (c != face[0] && c != face[1] && c != face[2]) a = c;
  if (!tets_through(work, {s, a}).empty()) return false;
  flip.removed = {t, u};
  flip.added = {{face[0], face[1], s, a}, {face[1], face[2], s, a}, {face[2], face[0], s, a}};
  // Rotations of one face orientation: sa crosses the face's interior exactly when all three
  // have the same orientation.
  const int sign = orientation(work, flip.added[0]);
  if (sign == 0 || orientation(work, flip.added[1]) != sign || orientation(work, flip.added[2]) != sign) return false;
  if (sign < 0)
    for (Tet& n : flip.added) std::swap(n[2], n[3]);
  return score(work, work.worst_of(flip.removed), flip);
}

// 3-2 flip of edge xy of t: when exactly three tetrahedra of one region surround it (a closed
// ring a, b, c, so none of its faces is tagged), they become abcx and abcy. Needs no face abc yet.
bool three_two_flip(const WorkMesh& work, int t, int x, int y, Flip& flip) {
  const std::vector<int> ring = tets_through(work, {x, y});
  if (ring.size() != 3) return false;
  const std::vector<int> others = interior_edge_ring(work, t, x, y, ring);  // three, when closed
  if (others.empty()) return false;
  if (!tets_through(work, {others[0], others[1], others[2]}).empty()) return false;
  // Valid when edge xy crosses triangle abc's interior: x, y on either side of it and the
  // three tetrahedra xy + ring edge alike oriented.
  const int a = others[0], b = others[1], c = others[2];
  const int sign = orientation(work, {x, y, a, b});
  if (sign == 0 || orientation(work, {x, y, b, c}) != sign || orientation(work, {x, y, c, a}) != sign) return false;
  flip.removed = ring;
  flip.added = {{a, b, c, x}, {a, b, c, y}};
  const int side_x = orientation(work, flip.added[0]), side_y = orientation(work, flip.added[1]);
  if (side_x == 0 || side_y != -side_x) return false;
  for (Tet& n : flip.added)
    if (orientation(work, n) < 0) std::swap(n[2], n[3]);
  return score(work, work.worst_of(flip.removed), flip);
}

void apply(WorkMesh& work, Flip flip) {
  const int region = work.regions[std::size_t(flip.removed.front())];
  if (flip.adds_vertex) {
    const int index = int(work.points.size());
    work.points.push_back(flip.new_point);
    work.vertex_tets.emplace_back();
    work.fixed.push_back(false);
    work.on_hull.push_back(false);
    work.dirty.push_back(1);
    for (Tet& t : flip.added)
      for (int& c : t)
        if (c == new_vertex) c = index;
  }
  for (int t : flip.removed) {
    work.alive[std::size_t(t)] = 0;
    for (int c : work.tets[std::size_t(t)]) remove_from(work.vertex_tets[std::size_t(c)], t);
  }
  for (const Tet& t : flip.added) {
    const int index = int(work.tets.size());
    work.tets.push_back(t);
    work.regions.push_back(region);
    work.alive.push_back(1);
    work.quality.push_back(work.evaluate(index));
    for (int c : t) work.vertex_tets[std::size_t(c)].push_back(index);  // the largest index: stays sorted
  }
  // No vertex moved, so only the added tetrahedra have new qualities.
  for (const Tet& t : flip.added)
    for (int c : t) work.neighbours_to_revisit(c);
}

// Tries every 2-3 flip of t's faces and 3-2 flip of its edges; applies the best one that makes
// the worst of the tetrahedra it changes strictly better. True if one was applied.
bool flip_tet(WorkMesh& work, int t, TetImprovementReport& report, std::vector<int>& removed) {
  const Tet c = work.tets[std::size_t(t)];
  Flip best;
  bool found = false;
  auto consider = [&](Flip& flip) {  // a flip that better_than its removed tetrahedra
    if (!found || flip.worst.joe_liu_cubed > best.worst.joe_liu_cubed) {
      best = std::move(flip);
      found = true;
    }
  };
  for (int k = 0; k < 4; ++k) {
    Flip flip;
    if (two_three_flip(work, t, {c[(k + 1) % 4], c[(k + 2) % 4], c[(k + 3) % 4]}, c[k], flip)) consider(flip);
  }
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j) {
      Flip flip;
      if (three_two_flip(work, t, c[i], c[j], flip)) consider(flip);
    }
  // Splits only where no flip helps: they add a vertex.
  if (!found)
    for (int i = 0; i < 4; ++i)
      for (int j = i + 1; j < 4; ++j) {
        Flip flip;
        if (split_edge(work, t, c[i], c[j], flip)) consider(flip);
      }
  if (!found) return false;
  ++(best.adds_vertex ? report.edge_splits : best.added.size() == 3 ? report.flips_23 : report.flips_32);
  report.replaced_tetrahedra += best.removed.size();
  report.replacing_tetrahedra += best.added.size();
  removed = best.removed;
  apply(work, std::move(best));
  return true;
}

// The live tetrahedra whose worst values `bad` picks, smallest dihedral angle first (ties by
// index, so the order does not depend on anything but the mesh).
template <class Bad>
std::vector<int> worst_first(const WorkMesh& work, Bad bad) {
  std::vector<int> picked;
  for (std::size_t t = 0; t < work.tets.size(); ++t)
    if (work.alive[t] && bad(work.quality[t])) picked.push_back(int(t));
  std::sort(picked.begin(), picked.end(), [&](int x, int y) {
    const Worst &a = work.quality[std::size_t(x)], &b = work.quality[std::size_t(y)];
    return a.max_cosine != b.max_cosine ? a.max_cosine > b.max_cosine : x < y;
  });
  return picked;
}

// Flips away bad tetrahedra: those below the options' dihedral or Joe-Liu bound, worst first,
// in passes until one changes nothing. Works where contraction cannot: between fixed vertices,
// e.g. on two triangles of the molecular surface that are almost coplanar.
void flip_pass(WorkMesh& work, const TetImprovementOptions& options, TetImprovementReport& report) {
  const double max_cosine = std::cos(options.flip_below_dihedral_deg * M_PI / 180.0);
  // Whether a flip or split mends a tetrahedron depends only on the tetrahedra around its
  // corners, and none moves here; so one that failed is tried again only once a tetrahedron at
  // one of its corners has been replaced since. The result is the same, without the retries.
  std::vector<int> failed_in_pass;   // per tetrahedron: the last pass it failed in, or -1
  std::vector<int> changed_in_pass;  // per vertex: the last pass a tetrahedron at it was replaced, or -1
  std::vector<int> removed;
  for (int pass = 0; pass < 8; ++pass) {
    const std::vector<int> bad = worst_first(work, [&](const Worst& q) {
      return q.max_cosine > max_cosine || q.joe_liu_cubed < cubed(options.flip_below_joe_liu);
    });
    failed_in_pass.resize(work.tets.size(), -1);
    std::size_t flips = 0;
    for (int t : bad) {
      if (!work.alive[std::size_t(t)]) continue;
      const int failed = failed_in_pass[std::size_t(t)];
      changed_in_pass.resize(work.points.size(), -1);
      const Tet& corners = work.tets[std::size_t(t)];
      if (failed >= 0 && std::all_of(corners.begin(), corners.end(),
                                     [&](int c) { return changed_in_pass[std::size_t(c)] < failed; }))
        continue;
      if (!flip_tet(work, t, report, removed)) {
        failed_in_pass[std::size_t(t)] = pass;
        continue;
      }
      ++flips;
      changed_in_pass.resize(work.points.size(), -1);
      for (int r : removed)
        for (int c : work.tets[std::size_t(r)]) changed_in_pass[std::size_t(c)] = pass;
    }
    if (flips == 0) break;
  }
}

// The star's worst values with v at q, or nothing once they are worse than `bound`. The star's
// tetrahedra are judged in `order` (positions in the star); where the answer is something, the
// two that give its worst values move to the front of `order`, since a search's next point is
// likeliest refused by them. The answer does not depend on the order.
std::optional<Worst> star_worst_unless_worse(const WorkMesh& work, const std::vector<int>& star, int v, const Vec3& q,
                                             const Worst& bound, std::vector<std::size_t>& order) {
  Worst worst;
  std::size_t worst_joe_liu = 0, worst_dihedral = 0;  // in order
  for (std::size_t k = 0; k < order.size(); ++k) {
    const Tet& c = work.tets[std::size_t(star[order[k]])];
    auto at = [&](int i) -> const Vec3& { return c[i] == v ? q : work.points[std::size_t(c[i])]; };
    const Worst before = worst;
    if (!accumulate_unless_worse(worst, at(0), at(1), at(2), at(3), bound)) return std::nullopt;
    if (worst.joe_liu_cubed < before.joe_liu_cubed) worst_joe_liu = k;
    if (worst.max_cosine > before.max_cosine) worst_dihedral = k;
  }
  if (!order.empty()) {
    const std::size_t dihedral_position = order[worst_dihedral];
    std::swap(order[0], order[worst_joe_liu]);
    const std::size_t at_dihedral = std::size_t(std::find(order.begin(), order.end(), dihedral_position) - order.begin());
    if (at_dihedral != 0) std::swap(order[1], order[at_dihedral]);
  }
  return worst;
}

// Pattern search for one free vertex (pattern_search.hpp): towards the regular apex of the
// star's worst tetrahedron too, from a quarter of the mean edge to a sixty-fourth, taking any
// step the acceptance rule calls better. True if v moved.
bool optimize_vertex(WorkMesh& work, int v) {
  const std::vector<int>& star = work.vertex_tets[std::size_t(v)];
  double edges = 0.0;
  for (int t : star)
    for (int c : work.tets[std::size_t(t)])
      if (c != v) edges += (work.points[std::size_t(c)] - work.points[std::size_t(v)]).norm();
  const double scale = edges / (3.0 * double(star.size()));
  const Vec3 start = work.points[std::size_t(v)];
  auto apex_of_worst = [&](const Vec3& at) {
    int worst_tet = star.front();
    double worst_cosine = -std::numeric_limits<double>::infinity();
    for (int t : star) {
      const Tet& c = work.tets[std::size_t(t)];
      auto corner = [&](int k) -> const Vec3& { return c[k] == v ? at : work.points[std::size_t(c[k])]; };
      if (!(tet_volume6(corner(0), corner(1), corner(2), corner(3)) > 0.0)) continue;
      const double cosine = max_dihedral_cosine(corner(0), corner(1), corner(2), corner(3));
      if (cosine > worst_cosine) {
        worst_cosine = cosine;
        worst_tet = t;
      }
    }
    const Tet& c = work.tets[std::size_t(worst_tet)];
    std::array<Vec3, 4> corners;
    for (int k = 0; k < 4; ++k) corners[std::size_t(k)] = work.points[std::size_t(c[k])];
    return positive_regular_apex(corners, int(std::find(c.begin(), c.end(), v) - c.begin()));
  };
  Worst best_worst = work.worst_of(star);
  std::vector<std::size_t> order(star.size());
  std::iota(order.begin(), order.end(), std::size_t(0));
  std::iter_swap(order.begin(), std::min_element(order.begin(), order.end(), [&](std::size_t x, std::size_t y) {
                   return work.quality[std::size_t(star[x])].joe_liu_cubed < work.quality[std::size_t(star[y])].joe_liu_cubed;
                 }));  // the star's worst tetrahedron now is judged first
  auto better = [&](const Vec3& q) {
    const std::optional<Worst> w = star_worst_unless_worse(work, star, v, q, best_worst, order);
    if (!w || !w->better_than(best_worst)) return false;
    best_worst = *w;
    return true;
  };
  const Vec3 best = pattern_search(start, 0.25 * scale, scale / 64.0, apex_of_worst, better);
  if (best == start) return false;
  work.points[std::size_t(v)] = best;
  work.star_changed(v);
  return true;
}

// Moves the free corners of the tetrahedra below the bound (worst first) to better places than
// eq. 23 found for them: the mass centre balances a star, this raises its worst element.
void optimization_pass(WorkMesh& work, const TetImprovementOptions& options, TetImprovementReport& report) {
  const double max_cosine = std::cos(options.optimize_below_dihedral_deg * M_PI / 180.0);
  for (int pass = 0; pass < 3; ++pass) {
    const std::vector<int> bad = worst_first(work, [&](const Worst& q) { return q.max_cosine > max_cosine; });
    std::size_t moved = 0;
    for (int t : bad) {
      if (!work.alive[std::size_t(t)] || !(work.quality[std::size_t(t)].max_cosine > max_cosine)) continue;
      for (int v : work.tets[std::size_t(t)])
        if (!work.fixed[std::size_t(v)] && optimize_vertex(work, v)) ++moved;
    }
    report.optimized_moves += moved;
    if (moved == 0) break;
  }
}

// Drops removed tetrahedra and unused vertices, keeping the order of the rest.
// Returns each vertex's index after, or -1 (drop_unused_vertices).
std::vector<int> compact(TetMesh& mesh, const std::vector<char>& alive, TetImprovementReport& report) {
  std::size_t kept = 0;
  for (std::size_t t = 0; t < mesh.tets.size(); ++t)
    if (alive[t]) {
      mesh.tets[kept] = mesh.tets[t];
      mesh.tet_regions[kept] = mesh.tet_regions[t];
      ++kept;
    }
  mesh.tets.resize(kept);
  mesh.tet_regions.resize(kept);
  const std::size_t before = mesh.vertices.size();
  std::vector<int> index_after = drop_unused_vertices(mesh);
  report.removed_vertices = before - mesh.vertices.size();
  return index_after;
}


void check_input(const TetMesh& mesh, const TetImprovementOptions& options) {
  if (options.smoothing_sweeps < 0 || options.final_sweeps < 0 || !(options.contract_fraction >= 0.0) ||
      !(options.flip_below_dihedral_deg >= 0.0) || !(options.flip_below_joe_liu >= 0.0) ||
      options.contract_fraction > 1.0 || !(options.contract_below_joe_liu >= 0.0) ||
      !(options.contract_below_dihedral_deg >= 0.0) || !(options.optimize_below_dihedral_deg >= 0.0))
    throw InputError("mesh improvement options must be non-negative (and the contracted fraction at most 1)");
  if (mesh.tet_regions.size() != mesh.tets.size() || mesh.boundary_ids.size() != mesh.boundary_faces.size())
    throw InputError("the mesh to improve needs one region id per tetrahedron and one boundary id per face");
  const int n = int(mesh.vertices.size());
  std::size_t bad = 0;
  for (const Tet& t : mesh.tets) {
    for (int c : t)
      if (c < 0 || c >= n) throw InputError("the mesh to improve has a tetrahedron corner outside its vertex list");
    const auto& p = mesh.vertices;
    if (!(tet_volume6(p[std::size_t(t[0])], p[std::size_t(t[1])], p[std::size_t(t[2])], p[std::size_t(t[3])]) > 0.0)) ++bad;
  }
  for (const auto& f : mesh.boundary_faces)
    for (int c : f)
      if (c < 0 || c >= n) throw InputError("the mesh to improve has a boundary face corner outside its vertex list");
  if (bad > 0)
    throw InputError("the mesh to improve has " + std::to_string(bad) +
                     " inverted or degenerate tetrahedra; quality improvement needs a positively oriented mesh");
}

}  // namespace

namespace {

// The vertices of the tagged faces.
std::vector<char> on_tagged_faces(const TetMesh& mesh) {
  std::vector<char> on(mesh.vertices.size(), 0);
  for (const auto& face : mesh.boundary_faces)
    for (int c : face) on[std::size_t(c)] = 1;
  return on;
}

// Calls visit(key) for the edges of v's link, three per tetrahedron of its star (each link
// edge as often as link triangles have it); returns whether the star lies in one region.
template <class Visit>
bool visit_link_edges(const TetMesh& mesh, const VertexTets& around, std::size_t v, Visit&& visit) {
  bool one_region = true;
  const std::size_t begin = around.offsets[v], end = around.offsets[v + 1];
  const int region = begin < end ? mesh.tet_regions[std::size_t(around.tets[begin])] : 0;
  for (std::size_t k = begin; k < end; ++k) {
    const int t = around.tets[k];
    if (mesh.tet_regions[std::size_t(t)] != region) one_region = false;
    int others[3], m = 0;
    for (int c : mesh.tets[std::size_t(t)])
      if (c != int(v)) others[m++] = c;
    for (int i = 0; i < 3; ++i) visit(edge_key(others[i], others[(i + 1) % 3]));
  }
  return one_region;
}

// Whether v's star lies in one region and its link is a closed surface (every link edge in two
// link triangles), as an interior vertex's is. `link_edges` returns the link's edges, sorted,
// each as often as link triangles have it.
bool star_is_closed_and_in_one_region(const TetMesh& mesh, const VertexTets& around, std::size_t v,
                                      std::vector<std::uint64_t>& link_edges) {
  link_edges.clear();
  bool closed =
      visit_link_edges(mesh, around, v, [&](std::uint64_t key) { link_edges.push_back(key); });
  std::sort(link_edges.begin(), link_edges.end());
  for (std::size_t i = 0; i < link_edges.size();) {
    std::size_t j = i + 1;
    while (j < link_edges.size() && link_edges[j] == link_edges[i]) ++j;
    if (j - i != 2) closed = false;
    i = j;
  }
  return closed;
}

// star_is_closed_and_in_one_region without the sorted link: the link's edges are counted in a
// small hash table on the stack, several times faster than sorting them, which matters since
// the improvement asks it of every vertex. Empty where the star is too large for the table.
std::optional<bool> star_is_closed_and_in_one_region_by_counting(const TetMesh& mesh, const VertexTets& around,
                                                                 std::size_t v) {
  // A closed link's edges come in pairs, filling 3/8 of the table at most; any link, 3/4.
  constexpr std::size_t slots = 512, max_edges = 3 * slots / 4;
  const std::size_t begin = around.offsets[v], end = around.offsets[v + 1];
  if (3 * (end - begin) > max_edges) return std::nullopt;
  std::array<std::uint64_t, slots> keys;
  std::array<std::uint8_t, slots> counts{};
  std::size_t distinct = 0;
  bool twice_at_most = true;
  const bool one_region = visit_link_edges(mesh, around, v, [&](std::uint64_t key) {
    std::size_t slot = std::size_t((key * 0x9E3779B97F4A7C15ull) >> 55) & (slots - 1);
    while (counts[slot] != 0 && keys[slot] != key) slot = (slot + 1) & (slots - 1);
    if (counts[slot] == 0) {
      keys[slot] = key;
      ++distinct;
    }
    if (counts[slot] == 2) twice_at_most = false;  // a third use
    if (counts[slot] < 3) ++counts[slot];
  });
  // Every edge twice: as many distinct edges as half the link's edge uses.
  return one_region && twice_at_most && 2 * distinct == 3 * (end - begin);
}

// Vertices on a tagged face, on a face between regions, and (hull) on the domain's hull: a face
// of one tetrahedron other than a molecular-surface face. A region meshed on its own ends at
// the molecular surface, where the other region's mesh joins it (tetgen_region_meshes), so the
// surface counts as inside the domain whether or not the other region is there. Each vertex
// looks at its own star: a star with tetrahedra of two regions has a face between them through
// the vertex (or is not face-connected, and then the vertex is not free either), and every face
// through the vertex is an edge x-y of its link, which two tetrahedra share unless the face is
// on the hull (one) or the mesh is not a manifold there (three or more).
void classify_vertices(const TetMesh& mesh, std::vector<bool>& fixed, std::vector<bool>& hull, int threads) {
  const std::size_t n = mesh.vertices.size();
  // One byte per vertex while the threads write, since a vector<bool> packs neighbours together.
  std::vector<char> is_fixed = on_tagged_faces(mesh), is_hull(n, 0);
  std::set<std::array<int, 3>> molecular_faces;
  for (std::size_t f = 0; f < mesh.boundary_faces.size(); ++f) {
    if (mesh.boundary_ids[f] == mesh_ids::outer_boundary) continue;
    auto face = mesh.boundary_faces[f];
    std::sort(face.begin(), face.end());
    molecular_faces.insert(face);
  }
  const VertexTets around = tets_around_vertices(mesh, threads);
  parallel_for_chunks(n, 8192, threads, [&](std::size_t begin, std::size_t end) {
    std::vector<std::uint64_t> link_edges;
    for (std::size_t v = begin; v < end; ++v) {
      if (star_is_closed_and_in_one_region_by_counting(mesh, around, v).value_or(false) ||
          star_is_closed_and_in_one_region(mesh, around, v, link_edges))
        continue;
      is_fixed[v] = 1;
      // On the hull: a link edge in one link triangle, whose face with v is no molecular face.
      for (std::size_t i = 0; i < link_edges.size() && !is_hull[v];) {
        std::size_t j = i + 1;
        while (j < link_edges.size() && link_edges[j] == link_edges[i]) ++j;
        if (j - i == 1) {
          std::array<int, 3> face = {int(v), int(link_edges[i] >> 32), int(link_edges[i] & 0xffffffffu)};
          std::sort(face.begin(), face.end());
          is_hull[v] = molecular_faces.count(face) == 0;
        }
        i = j;
      }
    }
  });
  fixed.assign(is_fixed.begin(), is_fixed.end());
  hull.assign(is_hull.begin(), is_hull.end());
}

}  // namespace

FixedVertexTest::FixedVertexTest(const TetMesh& mesh, const VertexTets& around)
    : mesh_(mesh), around_(around), state_(new std::atomic<char>[mesh.vertices.size()]) {
  const std::vector<char> tagged = on_tagged_faces(mesh);
  for (std::size_t v = 0; v < tagged.size(); ++v)
    state_[v].store(tagged[v] ? fixed_state : unknown_state, std::memory_order_relaxed);
}

bool FixedVertexTest::operator()(std::size_t v) const {
  char state = state_[v].load(std::memory_order_relaxed);
  if (state == unknown_state) {
    thread_local std::vector<std::uint64_t> link_edges;
    const std::optional<bool> closed = star_is_closed_and_in_one_region_by_counting(mesh_, around_, v);
    state = (closed ? *closed : star_is_closed_and_in_one_region(mesh_, around_, v, link_edges)) ? free_state
                                                                                                 : fixed_state;
    state_[v].store(state, std::memory_order_relaxed);
  }
  return state == fixed_state;
}

std::vector<bool> fixed_vertices(const TetMesh& mesh, int threads) {
  std::vector<bool> fixed, hull;
  classify_vertices(mesh, fixed, hull, threads);
  return fixed;
}

Eigen::Vector3d star_mass_center(const TetMesh& mesh, int v, const std::vector<int>& star) {
  return mass_center(mesh.vertices, mesh.tets, v, star);
}

namespace {

// improve_tet_mesh, also giving, for each vertex before compaction (the input's, then those the
// splits added, in order), its index after, or -1 where a contraction removed it.
TetImprovementReport improve_and_map_vertices(TetMesh& mesh, const TetImprovementOptions& options,
                                              std::vector<int>& vertex_index_after) {
  check_input(mesh, options);
  TetImprovementReport report;
  auto clock = std::chrono::steady_clock::now();
  auto lap = [&clock] {
    const auto now = std::chrono::steady_clock::now();
    const double seconds = std::chrono::duration<double>(now - clock).count();
    clock = now;
    return seconds;
  };
  if (options.summarize_before) report.before = summarize_mesh_quality(mesh, options.threads);
  report.summary_seconds = lap();
  const double settled_cosine = std::cos(options.settled_min_dihedral_deg * M_PI / 180.0);
  {
    std::vector<bool> fixed, hull;
    classify_vertices(mesh, fixed, hull, options.threads);
    WorkMesh work(mesh, std::move(fixed), std::move(hull));
    work.contract_to_fixed = options.contract_to_fixed;
    for (std::size_t v = 0; v < work.points.size(); ++v)
      report.free_vertices += !work.fixed[v] && !work.vertex_tets[v].empty();
    report.setup_seconds = lap();
    for (int sweep = 0; sweep < options.smoothing_sweeps; ++sweep) relocation_sweep(work, settled_cosine, report);
    report.smoothing_seconds = lap();
    if (options.contract_fraction > 0.0 || options.contract_below_joe_liu > 0.0 || options.contract_below_dihedral_deg > 0.0)
      contraction_pass(work, options, report);
    report.contraction_seconds = lap();
    if (options.flip_below_dihedral_deg > 0.0 || options.flip_below_joe_liu > 0.0) flip_pass(work, options, report);
    report.flip_seconds = lap();
    if (options.optimize_below_dihedral_deg > 0.0) optimization_pass(work, options, report);
    report.smoothing_seconds += lap();
    for (int sweep = 0; sweep < options.final_sweeps; ++sweep) relocation_sweep(work, settled_cosine, report);
    report.smoothing_seconds += lap();
    const std::vector<char> alive = std::move(work.alive);
    vertex_index_after = compact(mesh, alive, report);
    report.setup_seconds += lap();
  }
  if (options.summarize_after) report.after = summarize_mesh_quality(mesh, options.threads);
  report.summary_seconds += lap();
  return report;
}

// The subvolume decomposition's slabs: `blocks` slabs across the longest side of the mesh's box
// (`axis`), cut where the tetrahedra's centroids divide into equal counts (ties by index), so
// the blocks do not depend on the thread count. block_of: each tetrahedron's slab; cut_sums[k]:
// where slab k + 1 begins, as four times the centroid's coordinate (centroid_sum).
struct Slabs {
  int axis = 0;
  std::vector<int> block_of;
  std::vector<double> cut_sums;
};

// Four times the centroid's coordinate along `axis` of tetrahedron t.
double centroid_sum(const TetMesh& mesh, std::size_t t, int axis) {
  double sum = 0.0;
  for (int c : mesh.tets[t]) sum += mesh.vertices[std::size_t(c)][axis];
  return sum;
}

Slabs slab_blocks(const TetMesh& mesh, int blocks) {
  Eigen::Vector3d lower = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), upper = -lower;
  for (const Vec3& p : mesh.vertices) {
    lower = lower.cwiseMin(p);
    upper = upper.cwiseMax(p);
  }
  Slabs slabs;
  (upper - lower).maxCoeff(&slabs.axis);
  std::vector<std::pair<double, int>> order(mesh.tets.size());
  for (std::size_t t = 0; t < mesh.tets.size(); ++t) order[t] = {centroid_sum(mesh, t, slabs.axis), int(t)};
  std::sort(order.begin(), order.end());
  slabs.block_of.assign(mesh.tets.size(), 0);
  for (std::size_t k = 0; k < order.size(); ++k) {
    const int block = int(k * std::size_t(blocks) / order.size());
    slabs.block_of[std::size_t(order[k].second)] = block;
    if (k > 0 && block != slabs.block_of[std::size_t(order[k - 1].second)]) slabs.cut_sums.push_back(order[k].first);
  }
  return slabs;
}

// The vertices with tetrahedra of two or more parts of part_of around them, in order.
std::vector<int> vertices_in_two_parts(const TetMesh& mesh, const std::vector<int>& part_of) {
  std::vector<int> part_at(mesh.vertices.size(), -1);  // -2: more than one
  for (std::size_t t = 0; t < mesh.tets.size(); ++t)
    for (int c : mesh.tets[t]) {
      int& at = part_at[std::size_t(c)];
      if (at == -1) at = part_of[t];
      else if (at != part_of[t]) at = -2;
    }
  std::vector<int> shared;
  for (std::size_t v = 0; v < part_at.size(); ++v)
    if (part_at[v] == -2) shared.push_back(int(v));
  return shared;
}

// The tetrahedra within `rings` vertex rings of the slabs' cuts (cut_vertices, the vertices
// between two slabs), each given to the cut nearest its centroid along the slabs' axis (the lower
// on a tie), and those of each cut split by region: part_of numbers the pieces densely in order
// of cut, then region id; -1 elsewhere. Returns the number of pieces. Around slabs thicker than
// twice the rings, the cuts' neighbourhoods do not touch, and each piece holds one cut's.
int cut_neighbourhoods(const TetMesh& mesh, const Slabs& slabs, const std::vector<int>& cut_vertices, int rings,
                       int threads, std::vector<int>& part_of) {
  part_of = tets_near(mesh, cut_vertices, rings, threads);
  std::vector<int> regions;
  for (std::size_t t = 0; t < part_of.size(); ++t)
    if (part_of[t] >= 0) regions.push_back(mesh.tet_regions[t]);
  sort_unique(regions);
  const std::vector<double>& cuts = slabs.cut_sums;
  std::vector<int> pieces;
  for (std::size_t t = 0; t < part_of.size(); ++t) {
    if (part_of[t] < 0) continue;
    const double sum = centroid_sum(mesh, t, slabs.axis);
    std::size_t above = std::size_t(std::upper_bound(cuts.begin(), cuts.end(), sum) - cuts.begin());
    if (above == cuts.size() || (above > 0 && sum - cuts[above - 1] <= cuts[above] - sum)) --above;
    const int region = int(std::lower_bound(regions.begin(), regions.end(), mesh.tet_regions[t]) - regions.begin());
    part_of[t] = int(above) * int(regions.size()) + region;
    pieces.push_back(part_of[t]);
  }
  sort_unique(pieces);
  for (int& p : part_of)
    if (p >= 0) p = int(std::lower_bound(pieces.begin(), pieces.end(), p) - pieces.begin());
  return int(pieces.size());
}

// Improves parts 0 .. parts - 1 of the mesh (part_of, -1: in none) apart, up to options.threads
// of them at once, each with its cut fixed as on a hull, and puts them back (put_back_parts).
// The threads left over go to each part's own passes. Returns the parts' reports, in part order;
// new_index: the vertices' new indices where a contraction dropped some, else empty.
std::vector<TetImprovementReport> improve_parts(TetMesh& mesh, const VertexTets& around, const std::vector<int>& part_of,
                                                int parts, const TetImprovementOptions& options,
                                                std::vector<int>& new_index) {
  std::vector<MeshPart> cut = cut_out_parts(mesh, around, part_of, parts);
  const int threads = resolve_thread_count(options.threads);
  TetImprovementOptions each = options;
  each.threads = std::max(1, threads / std::max(1, parts));
  std::vector<TetImprovementReport> reports(cut.size());
  parallel_for_chunks(cut.size(), 1, threads, [&](std::size_t begin, std::size_t end) {
    for (std::size_t p = begin; p < end; ++p) reports[p] = improve_and_map_vertices(cut[p].mesh, each, cut[p].index_after);
  });
  std::size_t removed = 0;
  for (const TetImprovementReport& r : reports) removed += r.removed_vertices;
  new_index = put_back_parts(mesh, part_of, cut, removed > 0);
  return reports;
}

// Improves parts 0 .. parts - 1 of the mesh (part_of, -1: in none) as improve_parts would all at
// once, but cut out, improved and put back a wave of `wave` parts at a time, so that
// the copies and stars beside the mesh are those of one wave, not of every part. The result is
// the same: a part's copy does not change with what came back before it (the vertices parts
// share are fixed in each, and the others keep their order), and each wave's tetrahedra and new
// vertices are appended after the rest, so the parts end in part order as they would at once.
// Returns the parts' reports in part order; `kept` (vertices, which must be fixed in every part,
// as those that parts share are) is renumbered where contractions dropped vertices.
std::vector<TetImprovementReport> improve_parts_in_waves(TetMesh& mesh, std::vector<int> part_of, int parts, int wave,
                                                         const TetImprovementOptions& options, std::vector<int>& kept) {
  std::vector<TetImprovementReport> reports;
  for (int first = 0; first < parts; first += wave) {
    const int count = std::min(wave, parts - first);
    std::vector<int> in_wave(part_of.size(), -1);
    for (std::size_t t = 0; t < part_of.size(); ++t)
      if (part_of[t] >= first && part_of[t] < first + count) in_wave[t] = part_of[t] - first;
    std::vector<int> new_index;
    const std::vector<TetImprovementReport> done =
        improve_parts(mesh, tets_around_vertices(mesh, tets_in_parts(in_wave)), in_wave, count, options, new_index);
    reports.insert(reports.end(), done.begin(), done.end());
    // put_back_parts kept the tetrahedra outside the wave first and in order, and appended the
    // wave's, which no later wave takes.
    std::size_t next = 0;
    for (std::size_t t = 0; t < in_wave.size(); ++t)
      if (in_wave[t] < 0) part_of[next++] = part_of[t];
    part_of.resize(next);
    part_of.resize(mesh.tets.size(), -1);
    if (!new_index.empty())
      for (int& v : kept) v = new_index[std::size_t(v)];
  }
  return reports;
}

// The reports of parts improved apart, as one: counts and seconds added, summaries combined.
TetImprovementReport combine_reports(const std::vector<TetImprovementReport>& reports) {
  TetImprovementReport total;
  for (const TetImprovementReport& r : reports) {
    total.before = combine_quality_summaries(total.before, r.before);
    total.after = combine_quality_summaries(total.after, r.after);
    total.free_vertices += r.free_vertices;
    total.moves += r.moves;
    total.optimized_moves += r.optimized_moves;
    total.refused_moves += r.refused_moves;
    total.contraction_candidates += r.contraction_candidates;
    total.contractions += r.contractions;
    total.contractions_onto_fixed += r.contractions_onto_fixed;
    total.removed_vertices += r.removed_vertices;
    total.removed_tetrahedra += r.removed_tetrahedra;
    total.flips_23 += r.flips_23;
    total.flips_32 += r.flips_32;
    total.edge_splits += r.edge_splits;
    total.replaced_tetrahedra += r.replaced_tetrahedra;
    total.replacing_tetrahedra += r.replacing_tetrahedra;
    total.setup_seconds += r.setup_seconds;
    total.smoothing_seconds += r.smoothing_seconds;
    total.contraction_seconds += r.contraction_seconds;
    total.flip_seconds += r.flip_seconds;
    total.summary_seconds += r.summary_seconds;
  }
  return total;
}

}  // namespace

TetImprovementReport improve_tet_mesh(TetMesh& mesh, const TetImprovementOptions& options) {
  std::vector<int> index_after;
  return improve_and_map_vertices(mesh, options, index_after);
}

TetImprovementReport improve_tet_mesh_near(TetMesh& mesh, const std::vector<int>& seeds, int rings,
                                           const TetImprovementOptions& options, std::size_t* left_alone) {
  std::vector<int> part_of = tets_near(mesh, seeds, rings, options.threads);
  const std::vector<int> near = tets_in_parts(part_of);
  if (left_alone) *left_alone = mesh.tets.size() - near.size();
  // The improvement never joins tetrahedra of two regions (a vertex with both in its star is
  // fixed, and flips stay in one region), so the regions improve apart as they would together,
  // and at once.
  const int parts = split_parts_by_region(mesh, part_of);
  std::vector<int> new_index;
  return combine_reports(improve_parts(mesh, tets_around_vertices(mesh, near), part_of, parts, options, new_index));
}

TetImprovementReport improve_tet_mesh_in_blocks(TetMesh& mesh, int blocks, int interface_rings,
                                                const TetImprovementOptions& options, int blocks_at_once) {
  if (blocks <= 1) return improve_tet_mesh(mesh, options);
  check_input(mesh, options);
  const int wave = std::max(1, blocks_at_once > 0 ? blocks_at_once : resolve_thread_count(options.threads));
  Slabs slabs = slab_blocks(mesh, blocks);
  std::vector<int> cut_vertices = vertices_in_two_parts(mesh, slabs.block_of);
  TetImprovementOptions each = options;
  each.summarize_after = false;  // the whole mesh is summarised at the end
  std::vector<TetImprovementReport> reports =
      improve_parts_in_waves(mesh, std::move(slabs.block_of), blocks, wave, each, cut_vertices);
  const TetImprovementReport slab_report = combine_reports(reports);
  // The cuts' vertices were fixed in every slab; the improvement around them mends what that
  // held, a cut's neighbourhood and region at a time.
  TetImprovementOptions cuts = options;
  cuts.summarize_before = cuts.summarize_after = false;
  std::vector<int> near_cut;
  const int pieces = cut_neighbourhoods(mesh, slabs, cut_vertices, interface_rings, options.threads, near_cut);
  std::vector<int> none;
  const std::vector<TetImprovementReport> mended = improve_parts_in_waves(mesh, std::move(near_cut), pieces, wave, cuts, none);
  reports.insert(reports.end(), mended.begin(), mended.end());
  TetImprovementReport report = combine_reports(reports);
  report.before = slab_report.before;  // the cuts' part was counted in the slabs already
  if (options.summarize_after) report.after = summarize_mesh_quality(mesh, options.threads);
  return report;
}

TetImprovementReport improve_tet_meshes(std::vector<TetMesh>& meshes, const TetImprovementOptions& options) {
  const int threads = resolve_thread_count(options.threads);
  TetImprovementOptions each = options;
  // The summaries' threads share what the meshes leave; any count gives the same summaries.
  each.threads = std::max(1, threads / std::max(1, int(meshes.size())));
  std::vector<TetImprovementReport> reports(meshes.size());
  parallel_for_chunks(meshes.size(), 1, threads, [&](std::size_t begin, std::size_t end) {
    for (std::size_t m = begin; m < end; ++m) reports[m] = improve_tet_mesh(meshes[m], each);
  });
  return combine_reports(reports);
}

}  // namespace molmesh
