#include "mesher/surface/surface_flow.hpp"

#include <Eigen/Geometry>
#include <Eigen/SparseCore>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <functional>
#include <iterator>
#include <numeric>
#include <set>
#include <stdexcept>
#include <utility>

#include "mesher/core/parallel.hpp"
#include "mesher/core/sort_unique.hpp"
#include "mesher/surface/self_intersection.hpp"

namespace molmesh {

namespace {

using Point = Eigen::Vector3d;
using Pairs = std::vector<std::pair<std::size_t, std::size_t>>;

// Cotangents beyond this (angles under 5.7 degrees or over 174) are clamped: slivers then couple
// their vertices no more than a fair triangle does, which keeps the flow system well conditioned
// (on the characteristic-function surface of mache.pqr, full of slivers, conjugate gradients
// need 100-170 iterations instead of 250-500) and does not hurt accuracy where triangles are fair.
constexpr double cot_limit = 10.0;

// A move may turn a triangle's normal by less than 90 degrees. (A tighter bound also stops the
// moves that mend slivers, whose normals are ill-defined: at 60 degrees the worst triangle of
// mache.pqr at 1 A ends at 0.015 instead of 0.025, from 0.011.)
constexpr double max_turn_cosine = 0.0;

// Projection: passes of Newton moves, and the first-order distance, in units of the local edge
// length, below which a vertex counts as on the level set.
constexpr int projection_passes = 3;
constexpr double projection_tolerance = 1e-7;

// Components enclosing less (specks of contouring, smaller than a water molecule) are left out of
// the largest relative volume drift, which is meaningless for them.
constexpr double min_drift_volume = 10.0;  // A^3

// Vertices (or triangles) per chunk of the loops run on several threads. Each item is worked out
// on its own, and every sum over items is added in a fixed order, so the results do not depend
// on the thread count.
constexpr std::size_t vertex_chunk = 1024;

// Every intersecting pair is wanted, not the first thousand, to tell new pairs from old ones.
constexpr std::size_t all_pairs = std::size_t(1) << 40;

Point triangle_cross(const std::vector<Point>& x, const std::array<int, 3>& t) {
  return (x[t[1]] - x[t[0]]).cross(x[t[2]] - x[t[0]]);
}

double aspect_ratio(const std::vector<Point>& x, const std::array<int, 3>& t) {
  return triangle_aspect_ratio(x[t[0]], x[t[1]], x[t[2]]);
}

// Vertex -> incident triangles, and vertex -> neighbouring vertices, in compressed rows; both in
// increasing index order so that every sum over them is done in a fixed order.
struct Adjacency {
  std::vector<std::size_t> triangle_start, triangles;
  std::vector<std::size_t> neighbour_start;
  std::vector<int> neighbours;
};

Adjacency mesh_adjacency(const TriangleMesh& mesh) {
  const std::size_t n = mesh.vertices.size();
  Adjacency adjacency;
  adjacency.triangle_start.assign(n + 1, 0);
  for (const auto& t : mesh.triangles)
    for (int v : t) ++adjacency.triangle_start[v + 1];
  std::partial_sum(adjacency.triangle_start.begin(), adjacency.triangle_start.end(), adjacency.triangle_start.begin());
  adjacency.triangles.resize(adjacency.triangle_start[n]);
  std::vector<std::size_t> fill(adjacency.triangle_start.begin(), adjacency.triangle_start.end() - 1);
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f)
    for (int v : mesh.triangles[f]) adjacency.triangles[fill[v]++] = f;

  adjacency.neighbour_start.assign(n + 1, 0);
  std::vector<int> ring;
  for (std::size_t v = 0; v < n; ++v) {
    ring.clear();
    for (std::size_t k = adjacency.triangle_start[v]; k < adjacency.triangle_start[v + 1]; ++k)
      for (int w : mesh.triangles[adjacency.triangles[k]])
        if (w != int(v)) ring.push_back(w);
    sort_unique(ring);
    adjacency.neighbours.insert(adjacency.neighbours.end(), ring.begin(), ring.end());
    adjacency.neighbour_start[v + 1] = adjacency.neighbours.size();
  }
  return adjacency;
}

// Mean length of the edges at each vertex (l_i of the header).
std::vector<double> local_edge_lengths(const TriangleMesh& mesh, const Adjacency& adjacency, int threads) {
  std::vector<double> length(mesh.vertices.size(), 0.0);
  parallel_for_chunks(mesh.vertices.size(), vertex_chunk, threads, [&](std::size_t first, std::size_t last) {
    for (std::size_t v = first; v < last; ++v) {
      const std::size_t begin = adjacency.neighbour_start[v], end = adjacency.neighbour_start[v + 1];
      for (std::size_t k = begin; k < end; ++k) length[v] += (mesh.vertices[adjacency.neighbours[k]] - mesh.vertices[v]).norm();
      if (end > begin) length[v] /= double(end - begin);
    }
  });
  return length;
}

// Area-weighted vertex normals, unit length (zero where the triangles around cancel out).
std::vector<Point> vertex_normals(const TriangleMesh& mesh, const Adjacency& adjacency, int threads) {
  std::vector<Point> normals(mesh.vertices.size(), Point::Zero());
  parallel_for_chunks(mesh.vertices.size(), vertex_chunk, threads, [&](std::size_t begin, std::size_t end) {
    for (std::size_t v = begin; v < end; ++v) {
      Point sum = Point::Zero();
      for (std::size_t k = adjacency.triangle_start[v]; k < adjacency.triangle_start[v + 1]; ++k)
        sum += triangle_cross(mesh.vertices, mesh.triangles[adjacency.triangles[k]]);
      const double norm = sum.norm();
      if (norm > 0.0) normals[v] = sum / norm;
    }
  });
  return normals;
}

// The cotangent stiffness matrix L (L_ij = (cot a_ij + cot b_ij) / 2, rows summing to zero) with
// its sparsity pattern fixed once, since the flow keeps the connectivity: `slots` holds, for each
// triangle corner k, where the entries (i,j), (j,i), (i,i), (j,j) of its opposite edge ij live.
struct CotangentOperator {
  Eigen::SparseMatrix<double> stiffness;
  std::vector<std::array<Eigen::Index, 4>> slots;  // 3 per triangle
};

// The pattern is each vertex with its neighbours, in increasing order: a column per vertex,
// written straight into the compressed storage (the triplets of every triangle's edges would
// give the same, sorted and merged on one thread).
CotangentOperator cotangent_operator(const TriangleMesh& mesh, const Adjacency& adjacency, int threads) {
  const std::size_t n = mesh.vertices.size();
  CotangentOperator op;
  op.stiffness.resize(Eigen::Index(n), Eigen::Index(n));
  auto has_triangles = [&](std::size_t v) {
    return adjacency.triangle_start[v + 1] > adjacency.triangle_start[v];
  };
  auto* outer = op.stiffness.outerIndexPtr();
  outer[0] = 0;
  for (std::size_t v = 0; v < n; ++v)
    outer[v + 1] = outer[v] + int(adjacency.neighbour_start[v + 1] - adjacency.neighbour_start[v]) + int(has_triangles(v));
  op.stiffness.resizeNonZeros(outer[n]);
  auto* inner = op.stiffness.innerIndexPtr();
  std::fill(op.stiffness.valuePtr(), op.stiffness.valuePtr() + outer[n], 0.0);
  parallel_for_chunks(n, vertex_chunk, threads, [&](std::size_t begin, std::size_t end) {
    for (std::size_t v = begin; v < end; ++v) {
      int* out = inner + outer[v];
      bool self_written = !has_triangles(v);
      for (std::size_t k = adjacency.neighbour_start[v]; k < adjacency.neighbour_start[v + 1]; ++k) {
        if (!self_written && adjacency.neighbours[k] > int(v)) {
          *out++ = int(v);
          self_written = true;
        }
        *out++ = adjacency.neighbours[k];
      }
      if (!self_written) *out++ = int(v);
    }
  });
  auto slot = [&](int row, int column) {
    const auto* begin = op.stiffness.innerIndexPtr() + op.stiffness.outerIndexPtr()[column];
    const auto* end = op.stiffness.innerIndexPtr() + op.stiffness.outerIndexPtr()[column + 1];
    return Eigen::Index(std::lower_bound(begin, end, row) - op.stiffness.innerIndexPtr());
  };
  op.slots.resize(3 * mesh.triangles.size());
  parallel_for_chunks(mesh.triangles.size(), vertex_chunk, threads, [&](std::size_t begin, std::size_t end) {
    for (std::size_t f = begin; f < end; ++f)
      for (int k = 0; k < 3; ++k) {
        const int i = mesh.triangles[f][(k + 1) % 3], j = mesh.triangles[f][(k + 2) % 3];
        op.slots[3 * f + std::size_t(k)] = {slot(i, j), slot(j, i), slot(i, i), slot(j, j)};
      }
  });
  return op;
}

// The cotangents at a triangle's corners (k opposite its edge from corner k+1 to k+2) and the
// shares of its area that Meyer et al.'s mixed area gives its corners: the Voronoi part where the
// triangle is not obtuse, else half the triangle to its obtuse corner and a quarter to the
// others, so areas stay positive.
struct TriangleWeights {
  std::array<double, 3> cot{}, area_share{};
};

TriangleWeights triangle_weights(const std::array<Point, 3>& p) {
  TriangleWeights weights;
  const double area = 0.5 * (p[1] - p[0]).cross(p[2] - p[0]).norm();
  std::array<bool, 3> obtuse{};
  for (int k = 0; k < 3; ++k) {
    const Point e1 = p[(k + 1) % 3] - p[k], e2 = p[(k + 2) % 3] - p[k];
    const double dot = e1.dot(e2), cross = e1.cross(e2).norm();
    weights.cot[k] = cross > 0.0 ? std::clamp(dot / cross, -cot_limit, cot_limit) : 0.0;
    obtuse[k] = dot < 0.0;
  }
  const bool any_obtuse = obtuse[0] || obtuse[1] || obtuse[2];
  for (int k = 0; k < 3; ++k) {
    if (!any_obtuse) {
      weights.area_share[k] = ((p[(k + 1) % 3] - p[k]).squaredNorm() * weights.cot[(k + 2) % 3] +
                               (p[(k + 2) % 3] - p[k]).squaredNorm() * weights.cot[(k + 1) % 3]) / 8.0;
    } else {
      weights.area_share[k] = obtuse[k] ? area / 2.0 : area / 4.0;
    }
  }
  return weights;
}

// Fills the cotangent weights of the current positions into op.stiffness and returns the
// mixed-Voronoi vertex areas M. The triangles' weights are worked out on `threads`, then added
// in triangle order, so every entry is the same sum for any thread count.
Eigen::VectorXd update_cotangent_operator(const TriangleMesh& mesh, CotangentOperator& op, int threads) {
  std::vector<TriangleWeights> weights(mesh.triangles.size());
  parallel_for_chunks(mesh.triangles.size(), vertex_chunk, threads, [&](std::size_t begin, std::size_t end) {
    for (std::size_t f = begin; f < end; ++f) {
      const auto& t = mesh.triangles[f];
      weights[f] = triangle_weights({mesh.vertices[t[0]], mesh.vertices[t[1]], mesh.vertices[t[2]]});
    }
  });
  Eigen::VectorXd areas = Eigen::VectorXd::Zero(Eigen::Index(mesh.vertices.size()));
  double* values = op.stiffness.valuePtr();
  std::fill(values, values + op.stiffness.nonZeros(), 0.0);
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const double w = 0.5 * weights[f].cot[k];
      const auto& slot = op.slots[3 * f + std::size_t(k)];
      values[slot[0]] += w;
      values[slot[1]] += w;
      values[slot[2]] -= w;
      values[slot[3]] -= w;
    }
    for (int k = 0; k < 3; ++k) areas[mesh.triangles[f][k]] += weights[f].area_share[k];
  }
  return areas;
}

// Blocks of the flow solver's vector operations. Fixed, so every partial sum, and the order in
// which the partial sums are added, is the same on any number of threads.
constexpr std::size_t solver_block = 16384;

// Sums over the blocks of [0, n) of block_sums(begin, end), K at a time, the blocks run on
// `threads` and their sums added in block order.
template <std::size_t K>
std::array<double, K> sums_over_blocks(std::size_t n, int threads,
                                       const std::function<std::array<double, K>(std::size_t, std::size_t)>& block_sums) {
  std::vector<std::array<double, K>> partial((n + solver_block - 1) / solver_block);
  parallel_for_chunks(n, solver_block, threads,
                      [&](std::size_t begin, std::size_t end) { partial[begin / solver_block] = block_sums(begin, end); });
  std::array<double, K> total{};
  for (const auto& sums : partial)
    for (std::size_t k = 0; k < K; ++k) total[k] += sums[k];
  return total;
}

// Row i of the symmetric matrix `a` times x, as the sum down column i of its column storage (so
// rows are independent of each other). The terms are added in the order Eigen's a * x adds them.
double symmetric_row_product(const Eigen::SparseMatrix<double>& a, Eigen::Index i, const Eigen::VectorXd& x) {
  double sum = 0.0;
  for (Eigen::SparseMatrix<double>::InnerIterator it(a, i); it; ++it) sum += it.value() * x[it.row()];
  return sum;
}

// The same for a column of points.
Point symmetric_row_product(const Eigen::SparseMatrix<double>& a, Eigen::Index i, const std::vector<Point>& x) {
  Point sum = Point::Zero();
  for (Eigen::SparseMatrix<double>::InnerIterator it(a, i); it; ++it) sum += it.value() * x[std::size_t(it.row())];
  return sum;
}

// Solves (D + L M^-1 L / 2) u = b by conjugate gradients preconditioned with the diagonal, the
// operator applied as two products with L rather than formed (it would couple two rings),
// starting from `u` (the previous step's moves, which the next ones resemble). The products and
// vector updates run on `threads` in fixed blocks, one pass each.
void solve_flow_system(const Eigen::SparseMatrix<double>& stiffness, const Eigen::VectorXd& inverse_areas,
                       const Eigen::VectorXd& diagonal, const Eigen::VectorXd& b, Eigen::VectorXd& u, int threads) {
  const Eigen::Index n = b.size();
  const std::size_t size = std::size_t(n);
  Eigen::VectorXd scaled_lx(n), ap(n);
  // ap = (D + L M^-1 L / 2) x, returning x . ap.
  auto apply = [&](const Eigen::VectorXd& x) {
    parallel_for_chunks(size, solver_block, threads, [&](std::size_t begin, std::size_t end) {
      for (Eigen::Index i = Eigen::Index(begin); i < Eigen::Index(end); ++i)
        scaled_lx[i] = inverse_areas[i] * symmetric_row_product(stiffness, i, x);
    });
    return sums_over_blocks<1>(size, threads, [&](std::size_t begin, std::size_t end) {
      std::array<double, 1> dot{};
      for (Eigen::Index i = Eigen::Index(begin); i < Eigen::Index(end); ++i) {
        ap[i] = diagonal[i] * x[i] + 0.5 * symmetric_row_product(stiffness, i, scaled_lx);
        dot[0] += x[i] * ap[i];
      }
      return dot;
    })[0];
  };
  Eigen::VectorXd preconditioner = diagonal;
  for (Eigen::Index column = 0; column < stiffness.outerSize(); ++column)
    for (Eigen::SparseMatrix<double>::InnerIterator it(stiffness, column); it; ++it)
      preconditioner[column] += 0.5 * it.value() * it.value() * inverse_areas[it.row()];
  preconditioner = preconditioner.cwiseInverse();

  if (u.size() != n) u = Eigen::VectorXd::Zero(n);
  apply(u);
  Eigen::VectorXd r = b - ap;
  // A relative residual of 1e-5 leaves errors far below a picometre in the moves, which are a
  // fraction of an edge and bounded and checked afterwards anyway.
  const double stop = 1e-10 * b.squaredNorm();
  Eigen::VectorXd z = preconditioner.cwiseProduct(r), p = z;
  double rz = r.dot(z), rr = r.squaredNorm();
  for (int iteration = 0; iteration < 300 && rr > stop; ++iteration) {
    const double alpha = rz / apply(p);
    const auto [rr_next, rz_next] = sums_over_blocks<2>(size, threads, [&](std::size_t begin, std::size_t end) {
      std::array<double, 2> sums{};  // r . r, r . z
      for (Eigen::Index i = Eigen::Index(begin); i < Eigen::Index(end); ++i) {
        u[i] += alpha * p[i];
        r[i] -= alpha * ap[i];
        z[i] = preconditioner[i] * r[i];
        sums[0] += r[i] * r[i];
        sums[1] += r[i] * z[i];
      }
      return sums;
    });
    rr = rr_next;
    const double beta = rz_next / rz;
    parallel_for_chunks(size, solver_block, threads, [&](std::size_t begin, std::size_t end) {
      for (Eigen::Index i = Eigen::Index(begin); i < Eigen::Index(end); ++i) p[i] = z[i] + beta * p[i];
    });
    rz = rz_next;
  }
}

// Area-weighted mass centre of the triangles around each vertex (eq. 22).
std::vector<Point> mass_centres(const TriangleMesh& mesh, const Adjacency& adjacency, int threads) {
  std::vector<Point> centres(mesh.vertices.size());
  parallel_for_chunks(mesh.vertices.size(), vertex_chunk, threads, [&](std::size_t begin, std::size_t end) {
    for (std::size_t v = begin; v < end; ++v) {
      Point sum = Point::Zero();
      double total = 0.0;
      for (std::size_t k = adjacency.triangle_start[v]; k < adjacency.triangle_start[v + 1]; ++k) {
        const auto& t = mesh.triangles[adjacency.triangles[k]];
        const double area = 0.5 * triangle_cross(mesh.vertices, t).norm();
        sum += area * (mesh.vertices[t[0]] + mesh.vertices[t[1]] + mesh.vertices[t[2]]) / 3.0;
        total += area;
      }
      centres[v] = total > 0.0 ? Point(sum / total) : mesh.vertices[v];
    }
  });
  return centres;
}

Point clamp_length(const Point& d, double bound) {
  const double norm = d.norm();
  return norm > bound ? Point(d * (bound / norm)) : d;
}

// For each triangle, the direction of the sum of its vertices' area-weighted normals: the side
// the surface faces there, smoother than the triangle's own normal. Each vertex sums the cross
// products of its triangles (`adjacency`) in triangle order, so the threads change no bit.
std::vector<Point> facing_directions(const std::vector<Point>& x, const std::vector<std::array<int, 3>>& triangles,
                                     const Adjacency& adjacency, int threads) {
  std::vector<Point> cross(triangles.size());
  parallel_for_chunks(triangles.size(), vertex_chunk, threads, [&](std::size_t begin, std::size_t end) {
    for (std::size_t f = begin; f < end; ++f) cross[f] = triangle_cross(x, triangles[f]);
  });
  std::vector<Point> vertex_direction(x.size());
  parallel_for_chunks(x.size(), vertex_chunk, threads, [&](std::size_t begin, std::size_t end) {
    for (std::size_t v = begin; v < end; ++v) {
      Point sum = Point::Zero();
      for (std::size_t k = adjacency.triangle_start[v]; k < adjacency.triangle_start[v + 1]; ++k)
        sum += cross[adjacency.triangles[k]];
      vertex_direction[v] = sum.normalized();
    }
  });
  std::vector<Point> facing(triangles.size());
  parallel_for_chunks(triangles.size(), vertex_chunk, threads, [&](std::size_t begin, std::size_t end) {
    for (std::size_t f = begin; f < end; ++f) {
      const auto& t = triangles[f];
      facing[f] = (vertex_direction[t[0]] + vertex_direction[t[1]] + vertex_direction[t[2]]).normalized();
    }
  });
  return facing;
}

// Whether triangle t moved from `before` to `after` folds or degenerates: its normal turns by 90
// degrees or more, or it collapses; it comes to face away from the surface around it (`facing`)
// more than it did; or its aspect ratio falls below both its old value and the floor. The second
// test catches a fold built up over several steps, each turning the triangle less than 90.
bool move_spoils_triangle(const std::vector<Point>& before, const std::vector<Point>& after,
                          const std::array<int, 3>& t, const Point& facing, double floor) {
  const Point old_cross = triangle_cross(before, t), new_cross = triangle_cross(after, t);
  if (new_cross.squaredNorm() == 0.0) return true;
  const double new_facing = new_cross.dot(facing) / new_cross.norm();
  // A triangle degenerate before has no normal to turn from; it may open up facing outward.
  if (old_cross.squaredNorm() == 0.0) return new_facing <= 0.0;
  if (new_cross.dot(old_cross) <= max_turn_cosine * new_cross.norm() * old_cross.norm()) return true;
  if (new_facing <= 0.0 && new_facing < old_cross.dot(facing) / old_cross.norm()) return true;
  const double new_aspect = aspect_ratio(after, t);
  return new_aspect < floor && new_aspect < aspect_ratio(before, t);
}

// Moves vertex i from start[i] by lambda_i displacement[i], halving lambda_i for the vertices of
// every triangle the move spoils (at most `halvings` times, then zero) until none is spoiled.
// Returns the number of vertices whose move was cut; `frozen` counts those cut to zero.
std::size_t safeguarded_move(TriangleMesh& mesh, const Adjacency& adjacency, const std::vector<Point>& start,
                             const std::vector<Point>& displacement, double floor, int halvings, std::size_t& frozen,
                             int threads) {
  const std::size_t n = mesh.vertices.size();
  std::vector<double> lambda(n, 1.0);
  std::vector<int> cuts(n, 0);
  for (std::size_t v = 0; v < n; ++v) {
    mesh.vertices[v] = start[v] + displacement[v];
    if (displacement[v].squaredNorm() == 0.0) lambda[v] = 0.0;
  }
  const std::vector<Point> facing = facing_directions(start, mesh.triangles, adjacency, threads);
  // A triangle's verdict depends on its own vertices only, so after the first pass only the
  // triangles around vertices just cut need a second look; the verdicts of a pass are apart.
  std::vector<std::size_t> suspects(mesh.triangles.size());
  std::iota(suspects.begin(), suspects.end(), std::size_t(0));
  std::vector<std::size_t> cut_now;
  while (!suspects.empty()) {
    std::vector<std::vector<std::size_t>> cut_in_chunk((suspects.size() + vertex_chunk - 1) / vertex_chunk);
    parallel_for_chunks(suspects.size(), vertex_chunk, threads, [&](std::size_t begin, std::size_t end) {
      std::vector<std::size_t>& out = cut_in_chunk[begin / vertex_chunk];
      for (std::size_t i = begin; i < end; ++i) {
        const std::size_t f = suspects[i];
        const auto& t = mesh.triangles[f];
        if (lambda[t[0]] == 0.0 && lambda[t[1]] == 0.0 && lambda[t[2]] == 0.0) continue;
        if (!move_spoils_triangle(start, mesh.vertices, t, facing[f], floor)) continue;
        for (int v : t)
          if (lambda[v] > 0.0) out.push_back(std::size_t(v));
      }
    });
    cut_now.clear();
    for (const auto& part : cut_in_chunk) cut_now.insert(cut_now.end(), part.begin(), part.end());
    sort_unique(cut_now);
    suspects.clear();
    for (std::size_t v : cut_now) {
      lambda[v] = ++cuts[v] > halvings ? 0.0 : 0.5 * lambda[v];
      mesh.vertices[v] = start[v] + lambda[v] * displacement[v];
      for (std::size_t k = adjacency.triangle_start[v]; k < adjacency.triangle_start[v + 1]; ++k)
        suspects.push_back(adjacency.triangles[k]);
    }
    sort_unique(suspects);
  }
  std::size_t cut = 0;
  for (std::size_t v = 0; v < n; ++v) {
    cut += cuts[v] > 0;
    frozen += cuts[v] > halvings;
  }
  return cut;
}

// Returns vertices to `start` until the mesh has no intersecting pair outside `allowed` (pairs
// present before the move): the vertices of every new pair and their neighbours go back, and so
// do the vertices of every partly returned triangle that then folds. Returns how many went back.
// `remaining` holds the mesh's intersecting pairs on entry (a caller that knows which triangles
// moved finds them without searching the whole mesh) and receives those left.
std::size_t revert_new_intersections_from(TriangleMesh& mesh, const std::vector<Point>& start,
                                          const Adjacency& adjacency, const Pairs& allowed, double floor,
                                          Pairs& remaining, int threads) {
  const std::set<std::pair<std::size_t, std::size_t>> old_pairs(allowed.begin(), allowed.end());
  std::vector<char> reverted(mesh.vertices.size(), 0);
  const std::vector<Point> facing = facing_directions(start, mesh.triangles, adjacency, threads);
  std::size_t count = 0;
  std::vector<std::size_t> reverted_now;
  auto revert = [&](std::size_t v) {
    if (reverted[v]) return false;
    reverted[v] = 1;
    mesh.vertices[v] = start[v];
    reverted_now.push_back(v);
    ++count;
    return true;
  };
  for (;;) {
    std::vector<std::size_t> seeds;
    for (const auto& pair : remaining)
      if (!old_pairs.count(pair))
        for (std::size_t f : {pair.first, pair.second})
          for (int v : mesh.triangles[f]) seeds.push_back(std::size_t(v));
    if (seeds.empty()) break;
    reverted_now.clear();
    for (std::size_t v : seeds) {
      revert(v);
      for (std::size_t k = adjacency.neighbour_start[v]; k < adjacency.neighbour_start[v + 1]; ++k)
        revert(std::size_t(adjacency.neighbours[k]));
    }
    // Partly returned triangles are new shapes: they must not fold relative to where they started.
    for (bool folds = true; folds;) {
      folds = false;
      for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
        const auto& t = mesh.triangles[f];
        const int back = reverted[t[0]] + reverted[t[1]] + reverted[t[2]];
        if (back == 0 || back == 3 || !move_spoils_triangle(start, mesh.vertices, t, facing[f], floor)) continue;
        for (int v : t) folds |= revert(std::size_t(v));
      }
    }
    if (reverted_now.empty()) break;  // everything involved is back where it was
    // Only pairs with a triangle at a vertex just returned can have changed.
    std::vector<char> moved(mesh.triangles.size(), 0);
    for (std::size_t v : reverted_now)
      for (std::size_t k = adjacency.triangle_start[v]; k < adjacency.triangle_start[v + 1]; ++k)
        moved[adjacency.triangles[k]] = 1;
    Pairs kept;
    for (const auto& pair : remaining)
      if (!moved[pair.first] && !moved[pair.second]) kept.push_back(pair);
    const Pairs changed = self_intersections_involving(mesh, moved, threads);
    remaining.clear();
    std::merge(kept.begin(), kept.end(), changed.begin(), changed.end(), std::back_inserter(remaining));
  }
  return count;
}

// The same, the mesh's intersecting pairs searched for first.
std::size_t revert_new_intersections(TriangleMesh& mesh, const std::vector<Point>& start, const Adjacency& adjacency,
                                     const Pairs& allowed, double floor, Pairs& remaining, int threads) {
  remaining = self_intersections(mesh, all_pairs, threads);
  return revert_new_intersections_from(mesh, start, adjacency, allowed, floor, remaining, threads);
}

double max_level_distance(const TriangleMesh& mesh, const ImplicitModel& model, int threads) {
  std::vector<double> distance(mesh.vertices.size());
  parallel_for_chunks(mesh.vertices.size(), vertex_chunk, threads, [&](std::size_t begin, std::size_t end) {
    Point gradient;
    for (std::size_t v = begin; v < end; ++v) {
      const double f = model.level(mesh.vertices[v], gradient);
      const double g = gradient.norm();
      distance[v] = g > 0.0 ? std::abs(f) / g : INFINITY;
    }
  });
  return distance.empty() ? 0.0 : *std::max_element(distance.begin(), distance.end());
}

// Distance to the level set to first order, |level| / |grad level|.
double level_distance(double level, const Point& gradient) {
  const double g = gradient.norm();
  return g > 0.0 ? std::abs(level) / g : INFINITY;
}

// Newton steps onto level = 0 along the gradient, the total move bounded; stops once the
// first-order distance is below `tolerance`, which it then returns in `distance` (the distance at
// the returned point whenever that point was evaluated, else NaN).
Point projection_move(const ImplicitModel& model, const Point& start, double bound, int steps, double tolerance,
                      double& distance) {
  Point x = start, gradient;
  distance = std::numeric_limits<double>::quiet_NaN();
  for (int s = 0; s <= steps; ++s) {
    const double f = model.level(x, gradient);
    distance = level_distance(f, gradient);
    if (distance <= tolerance || s == steps || gradient.squaredNorm() == 0.0) break;
    x = start + clamp_length(x - (f / gradient.squaredNorm()) * gradient - start, bound);
    distance = std::numeric_limits<double>::quiet_NaN();
  }
  return x - start;
}

}  // namespace

AspectRatioStatistics aspect_ratio_statistics(const TriangleMesh& mesh, int bins) {
  AspectRatioStatistics statistics;
  statistics.histogram.assign(std::size_t(std::max(1, bins)), 0);
  if (mesh.triangles.empty()) return statistics;
  double sum = 0.0, lowest = 1.0;
  for (const auto& t : mesh.triangles) {
    const double r = aspect_ratio(mesh.vertices, t);
    ++statistics.histogram[std::size_t(std::clamp(int(r * bins), 0, bins - 1))];
    sum += r;
    lowest = std::min(lowest, r);
  }
  statistics.min = lowest;
  statistics.mean = sum / double(mesh.triangles.size());
  return statistics;
}

std::vector<int> vertex_components(const TriangleMesh& mesh, int* count) {
  std::vector<int> component(mesh.vertices.size(), -1);
  const Adjacency adjacency = mesh_adjacency(mesh);
  int next = 0;
  std::vector<std::size_t> stack;
  for (std::size_t seed = 0; seed < mesh.vertices.size(); ++seed) {
    if (component[seed] >= 0 || adjacency.neighbour_start[seed] == adjacency.neighbour_start[seed + 1]) continue;
    component[seed] = next;
    stack.assign(1, seed);
    while (!stack.empty()) {
      const std::size_t v = stack.back();
      stack.pop_back();
      for (std::size_t k = adjacency.neighbour_start[v]; k < adjacency.neighbour_start[v + 1]; ++k) {
        const int w = adjacency.neighbours[k];
        if (component[w] < 0) component[w] = next, stack.push_back(std::size_t(w));
      }
    }
    ++next;
  }
  if (count) *count = next;
  return component;
}

std::vector<double> component_volumes(const TriangleMesh& mesh, const std::vector<int>& component_of_vertex,
                                      int count) {
  std::vector<double> six_volume(std::size_t(std::max(0, count)), 0.0);
  for (const auto& t : mesh.triangles)
    six_volume[component_of_vertex[t[0]]] +=
        mesh.vertices[t[0]].dot(mesh.vertices[t[1]].cross(mesh.vertices[t[2]]));
  for (double& v : six_volume) v /= 6.0;
  return six_volume;
}

namespace {

// What the steps share: the connectivity is fixed, so adjacency, components and the pattern of L
// are computed once.
struct FlowWorkspace {
  Adjacency adjacency;
  CotangentOperator laplace;
  std::vector<int> component;
  int component_count = 0;
  Eigen::VectorXd normal_move;  // of the last step
};

// One flow step (normal surface diffusion move, tangential mass-centre move, then the volume
// offset restoring `target_volumes` when given), each move safeguarded against folds. Returns the
// number of vertices whose move was cut; `frozen` counts those refused.
std::size_t surface_flow_step(TriangleMesh& mesh, const SurfaceFlowOptions& options, FlowWorkspace& work,
                              const std::vector<double>& target_volumes, std::size_t& frozen) {
  const std::size_t n = mesh.vertices.size();
  const int threads = options.threads;
  const std::vector<double> length = local_edge_lengths(mesh, work.adjacency, threads);
  const std::vector<Point> normal = vertex_normals(mesh, work.adjacency, threads);
  Eigen::VectorXd areas = update_cotangent_operator(mesh, work.laplace, threads);
  const Eigen::SparseMatrix<double>& stiffness = work.laplace.stiffness;

  // Scalar mean curvature H = -n . (M^-1 L x) / 2.
  Eigen::VectorXd curvature(static_cast<Eigen::Index>(n)), time_step(static_cast<Eigen::Index>(n));
  parallel_for_chunks(n, vertex_chunk, threads, [&](std::size_t begin, std::size_t end) {
    for (std::size_t v = begin; v < end; ++v) {
      const Eigen::Index i = Eigen::Index(v);
      areas[i] = std::max(areas[i], 1e-6 * length[v] * length[v]);
      const Point laplacian = symmetric_row_product(stiffness, i, mesh.vertices);
      // n . Lx summed as n0 l0 + (n1 l1 + n2 l2), as earlier releases did, whose meshes this
      // keeps bit for bit.
      const double normal_part = normal[v][0] * laplacian[0] + (normal[v][1] * laplacian[1] + normal[v][2] * laplacian[2]);
      curvature[i] = -0.5 * normal_part / areas[i];
      time_step[i] = options.step_scale * std::pow(length[v], 4);
    }
  });
  Eigen::VectorXd curvature_load(static_cast<Eigen::Index>(n));
  parallel_for_chunks(n, vertex_chunk, threads, [&](std::size_t begin, std::size_t end) {
    for (std::size_t v = begin; v < end; ++v)
      curvature_load[Eigen::Index(v)] = symmetric_row_product(stiffness, Eigen::Index(v), curvature);
  });
  // (M T^-1 + L M^-1 L / 2) w = L H: the normal move w = T Delta H at the linearised new curvature.
  solve_flow_system(stiffness, areas.cwiseInverse(), areas.cwiseQuotient(time_step), curvature_load,
                    work.normal_move, threads);
  const Eigen::VectorXd& normal_move = work.normal_move;

  const std::vector<Point> centre = mass_centres(mesh, work.adjacency, threads);
  const std::vector<Point> start = mesh.vertices;
  std::vector<Point> displacement(n);
  parallel_for_chunks(n, vertex_chunk, threads, [&](std::size_t begin, std::size_t end) {
    for (std::size_t v = begin; v < end; ++v) {
      const Eigen::Index i = Eigen::Index(v);
      const Point to_centre = centre[v] - start[v];
      const Point tangential = to_centre - normal[v] * normal[v].dot(to_centre);  // eq. 20
      const Point move = normal_move[i] * normal[v] + options.tangential_rate * tangential;
      displacement[v] = clamp_length(move, options.max_move_fraction * length[v]);
    }
  });
  std::size_t cut = safeguarded_move(mesh, work.adjacency, start, displacement, options.aspect_ratio_floor,
                                     options.halvings, frozen, threads);

  if (!target_volumes.empty()) {
    // Uniform normal offset per component: the volume change of an offset d is d times the area.
    const std::vector<double> volumes = component_volumes(mesh, work.component, work.component_count);
    std::vector<double> component_area(target_volumes.size(), 0.0);
    for (const auto& t : mesh.triangles)
      component_area[work.component[t[0]]] += 0.5 * triangle_cross(mesh.vertices, t).norm();
    const std::vector<Point> moved = mesh.vertices;
    const std::vector<Point> moved_normal = vertex_normals(mesh, work.adjacency, threads);
    std::vector<Point> offset(n, Point::Zero());
    for (std::size_t v = 0; v < n; ++v) {
      const int c = work.component[v];
      if (c < 0 || component_area[c] <= 0.0) continue;
      const double d = (target_volumes[c] - volumes[c]) / component_area[c];
      offset[v] = clamp_length(d * moved_normal[v], options.max_move_fraction * length[v]);
    }
    cut += safeguarded_move(mesh, work.adjacency, moved, offset, options.aspect_ratio_floor, options.halvings, frozen,
                            threads);
  }
  return cut;
}

}  // namespace

SafeguardedMoveReport move_vertices_safeguarded(TriangleMesh& mesh, const std::vector<Eigen::Vector3d>& displacement,
                                                double aspect_ratio_floor, int halvings) {
  SafeguardedMoveReport report;
  const std::vector<Point> start = mesh.vertices;
  const Pairs allowed = self_intersections(mesh, all_pairs);
  const Adjacency adjacency = mesh_adjacency(mesh);
  report.halved = safeguarded_move(mesh, adjacency, start, displacement, aspect_ratio_floor, halvings, report.frozen, 1);
  Pairs remaining;
  report.reverted = revert_new_intersections(mesh, start, adjacency, allowed, aspect_ratio_floor, remaining, 1);
  return report;
}

SurfaceUntanglingReport remove_self_intersections(TriangleMesh& mesh, const std::vector<Eigen::Vector3d>& embedded,
                                                  double aspect_ratio_floor, int advance_steps, int threads) {
  if (embedded.size() != mesh.vertices.size())
    throw std::invalid_argument("remove_self_intersections: one embedded position per vertex expected");
  SurfaceUntanglingReport report;
  const Pairs pairs = self_intersections(mesh, all_pairs, threads);
  report.pairs_before = pairs.size();
  if (pairs.empty()) return report;
  const std::vector<Point> wanted = mesh.vertices;
  const Adjacency adjacency = mesh_adjacency(mesh);
  Pairs remaining = pairs;
  report.returned_vertices =
      revert_new_intersections_from(mesh, embedded, adjacency, {}, aspect_ratio_floor, remaining, threads);
  // Forward only from a mesh without pairs (there are some left only where `embedded` has them).
  for (int step = 0; step < advance_steps && remaining.empty(); ++step) {
    const std::vector<Point> start = mesh.vertices;
    std::vector<Point> forward(mesh.vertices.size(), Point::Zero());
    bool any = false;
    for (std::size_t v = 0; v < forward.size(); ++v)
      if (start[v] != wanted[v]) {
        forward[v] = (step + 1 == advance_steps ? 1.0 : 0.5) * (wanted[v] - start[v]);
        any = true;
      }
    if (!any) break;
    std::size_t frozen = 0;
    safeguarded_move(mesh, adjacency, start, forward, aspect_ratio_floor, 4, frozen, threads);
    // The mesh had no pair before this step, so every pair now has a triangle that moved.
    std::vector<char> moved(mesh.triangles.size(), 0);
    for (std::size_t f = 0; f < mesh.triangles.size(); ++f)
      for (const int v : mesh.triangles[f]) moved[f] |= mesh.vertices[std::size_t(v)] != start[std::size_t(v)];
    remaining = self_intersections_involving(mesh, moved, threads);
    revert_new_intersections_from(mesh, start, adjacency, {}, aspect_ratio_floor, remaining, threads);
  }
  for (std::size_t v = 0; v < wanted.size(); ++v) report.left_off += mesh.vertices[v] != wanted[v];
  report.pairs_after = remaining.size();
  return report;
}

SurfaceFlowStatistics improve_surface(TriangleMesh& mesh, const SurfaceFlowOptions& options,
                                      const ImplicitModel* model) {
  const auto clock = std::chrono::steady_clock::now();
  SurfaceFlowStatistics statistics;
  statistics.volume_before = enclosed_volume(mesh);
  statistics.area_before = surface_area(mesh);
  statistics.aspect_before = aspect_ratio_statistics(mesh);
  const Pairs initial_pairs = self_intersections(mesh, all_pairs, options.threads);
  statistics.self_intersections_before = initial_pairs.size();
  if (model) statistics.max_level_set_distance_before = max_level_distance(mesh, *model, options.threads);
  const std::vector<Point> initial = mesh.vertices;
  const Adjacency adjacency = mesh_adjacency(mesh);

  FlowWorkspace work;
  work.adjacency = adjacency;
  work.component = vertex_components(mesh, &work.component_count);
  const std::vector<int>& component = work.component;
  const int component_count = work.component_count;
  const std::vector<double> initial_volumes = component_volumes(mesh, component, component_count);
  const std::vector<double> targets = options.preserve_volume ? initial_volumes : std::vector<double>{};
  // The worst triangle never gets worse: the floor is raised to the worst aspect ratio there is.
  const double floor = std::max(options.aspect_ratio_floor, statistics.aspect_before.min);
  SurfaceFlowOptions step_options = options;
  step_options.aspect_ratio_floor = floor;
  if (options.steps > 0) work.laplace = cotangent_operator(mesh, adjacency, options.threads);
  for (int s = 0; s < options.steps; ++s) {
    statistics.halved_moves += surface_flow_step(mesh, step_options, work, targets, statistics.frozen_vertices);
    ++statistics.steps;
  }
  const bool project = model && options.project && options.steps > 0;
  Pairs pairs = initial_pairs;
  // With projection to follow, one intersection check after it (against the starting mesh) does.
  if (options.steps > 0 && !project)
    statistics.reverted_vertices += revert_new_intersections(mesh, initial, adjacency, initial_pairs, floor, pairs, options.threads);
  statistics.volume_after_flow = enclosed_volume(mesh);
  const std::vector<double> flowed_volumes = component_volumes(mesh, component, component_count);
  for (int c = 0; c < component_count; ++c)
    if (std::abs(initial_volumes[c]) >= min_drift_volume)
      statistics.max_component_drift_relative =
          std::max(statistics.max_component_drift_relative,
                   std::abs(flowed_volumes[c] - initial_volumes[c]) / std::abs(initial_volumes[c]));

  if (project) {
    // Passes of bounded, safeguarded Newton moves; a vertex the safeguards stop short, or whose
    // Newton steps ran out, tries again from where it got to, around neighbours that moved.
    const std::vector<double> length = local_edge_lengths(mesh, adjacency, options.threads);
    std::vector<double> distance(mesh.vertices.size(), INFINITY);
    std::vector<Point> move(mesh.vertices.size());
    for (int pass = 0; pass < projection_passes; ++pass) {
      const std::vector<Point> before = mesh.vertices;
      parallel_for_chunks(mesh.vertices.size(), vertex_chunk, options.threads, [&](std::size_t begin, std::size_t end) {
        for (std::size_t v = begin; v < end; ++v) {
          move[v] = Point::Zero();
          if (distance[v] <= projection_tolerance * length[v]) continue;
          move[v] = projection_move(*model, before[v], options.max_projection_fraction * length[v],
                                    options.newton_steps, projection_tolerance * length[v], distance[v]);
        }
      });
      std::vector<std::size_t> pending;
      for (std::size_t v = 0; v < mesh.vertices.size(); ++v)
        if (move[v].squaredNorm() > 0.0) pending.push_back(v);
      if (pending.empty()) break;
      std::size_t frozen = 0;
      statistics.halved_moves +=
          safeguarded_move(mesh, adjacency, before, move, floor, options.halvings, frozen, options.threads);
      statistics.frozen_vertices += frozen;
      // The distance of a vertex stopped short is not known; NaN makes the next pass look again.
      for (std::size_t v : pending)
        if (!(mesh.vertices[v] == before[v] + move[v])) distance[v] = std::numeric_limits<double>::quiet_NaN();
    }
    // Returning to the start of the flow rather than of the projection: those positions were on
    // the level set (where contouring could project them) and free of new intersections.
    std::vector<Point> projected = mesh.vertices;
    statistics.reverted_vertices +=
        revert_new_intersections(mesh, initial, adjacency, initial_pairs, floor, pairs, options.threads);
    statistics.projected = true;
    double largest = 0.0;
    Point gradient;
    for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
      double d = distance[v];
      if (!(d <= projection_tolerance * length[v]) || !(mesh.vertices[v] == projected[v]))
        d = level_distance(model->level(mesh.vertices[v], gradient), gradient);
      largest = std::max(largest, d);
    }
    statistics.max_level_set_distance = largest;
  } else if (model) {
    statistics.max_level_set_distance = max_level_distance(mesh, *model, options.threads);
  }

  statistics.self_intersections_after = pairs.size();
  statistics.volume_after = enclosed_volume(mesh);
  statistics.area_after = surface_area(mesh);
  statistics.aspect_after = aspect_ratio_statistics(mesh);
  if (statistics.volume_before != 0.0) {
    statistics.volume_drift_relative = (statistics.volume_after - statistics.volume_before) / statistics.volume_before;
    statistics.flow_volume_drift_relative =
        (statistics.volume_after_flow - statistics.volume_before) / statistics.volume_before;
  }
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v)
    statistics.max_displacement = std::max(statistics.max_displacement, (mesh.vertices[v] - initial[v]).norm());
  statistics.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - clock).count();
  return statistics;
}

}  // namespace molmesh
