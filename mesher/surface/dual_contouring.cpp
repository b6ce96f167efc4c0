#include "mesher/surface/dual_contouring.hpp"

#include <Eigen/SVD>
#include <array>
#include <cmath>
#include <unordered_map>
#include <utility>
#include <vector>

#include "mesher/core/error.hpp"
#include "mesher/core/parallel.hpp"

namespace molmesh {

namespace {

constexpr std::size_t planes_per_chunk = 2;

// The crossing of the level set on a sign-change edge from `inside` to `outside` (level > 0 at
// `inside`), by bisection safeguarding Newton steps along the edge, and the unit outward normal.
struct Crossing {
  Eigen::Vector3d point;
  Eigen::Vector3d normal;
};

Crossing edge_crossing(const ImplicitModel& model, const Eigen::Vector3d& inside,
                       const Eigen::Vector3d& outside) {
  double a = 0.0, b = 1.0;  // level(a) > 0 >= level(b) along inside + s (outside - inside)
  const Eigen::Vector3d direction = outside - inside;
  Eigen::Vector3d gradient;
  double s = 0.5;
  for (int iteration = 0; iteration < 60; ++iteration) {
    const double f = model.level(inside + s * direction, gradient);
    if (f > 0.0) a = s; else b = s;
    const double slope = gradient.dot(direction);
    double next = slope != 0.0 ? s - f / slope : 0.5 * (a + b);
    if (!(next > a && next < b)) next = 0.5 * (a + b);
    if (std::abs(next - s) < 1e-12 || b - a < 1e-12) {
      s = next;
      break;
    }
    s = next;
  }
  Crossing crossing;
  crossing.point = inside + s * direction;
  model.level(crossing.point, gradient);
  const double norm = gradient.norm();
  // The level function grows inward, so the outward normal is minus its gradient.
  crossing.normal = norm > 0.0 ? Eigen::Vector3d(-gradient / norm) : Eigen::Vector3d(direction.normalized());
  return crossing;
}

// Minimiser of sum (n_i . (x - p_i))^2 (eq. 15) through a rank-truncated SVD, relative to the
// mass point of the crossings, clamped to the cell.
Eigen::Vector3d qef_minimiser(const std::vector<Crossing>& crossings, const Eigen::Vector3d& lower,
                              double h, double cutoff) {
  Eigen::Vector3d mass = Eigen::Vector3d::Zero();
  for (const auto& c : crossings) mass += c.point;
  mass /= double(crossings.size());
  Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
  Eigen::Vector3d atb = Eigen::Vector3d::Zero();
  for (const auto& c : crossings) {
    ata += c.normal * c.normal.transpose();
    atb += c.normal * c.normal.dot(c.point - mass);
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(ata, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Vector3d sigma = svd.singularValues();
  Eigen::Vector3d inverse = Eigen::Vector3d::Zero();
  for (int k = 0; k < 3; ++k)
    if (sigma[k] > cutoff * sigma[0]) inverse[k] = 1.0 / sigma[k];
  Eigen::Vector3d x = mass + svd.matrixV() * inverse.asDiagonal() * svd.matrixU().transpose() * atb;
  for (int a = 0; a < 3; ++a) x[a] = std::clamp(x[a], lower[a], lower[a] + h);
  return x;
}

// Newton steps along the gradient onto level = 0; the start is kept if they wander more than a
// cell away. (Keeping vertices strictly inside their cells instead leaves fewer self-intersections
// at coarse spacing, 2 instead of 10 on mache.pqr at 1 Å, but takes vertices off the level set;
// the octree and the surface flow are where self-intersections are to be removed.)
Eigen::Vector3d project_onto_level_set(const ImplicitModel& model, const Eigen::Vector3d& start, double h) {
  Eigen::Vector3d x = start, gradient;
  for (int iteration = 0; iteration < 8; ++iteration) {
    const double f = model.level(x, gradient);
    const double g2 = gradient.squaredNorm();
    if (g2 == 0.0) return start;
    const Eigen::Vector3d step = -(f / g2) * gradient;
    x += step;
    if ((x - start).norm() > h) return start;
    if (step.norm() < 1e-10 * h) break;
  }
  return x;
}

// Crossings by grid edge: key 3 * (index of the edge's lower sample) + axis.
using EdgeCrossings = std::unordered_map<std::size_t, Crossing>;
inline std::size_t edge_key(std::size_t start, int axis) { return 3 * start + std::size_t(axis); }

// The crossing on every sign-change edge of the grid, each computed once although it borders
// four cells. Edges start at every sample; those leaving the grid do not exist.
template <class Inside>
EdgeCrossings all_edge_crossings(const ImplicitModel& model, const GridSpec& grid, const Inside& inside,
                                 int threads) {
  const auto [nx, ny, nz] = grid.counts;
  const std::size_t chunk_count = (nx + planes_per_chunk - 1) / planes_per_chunk;
  std::vector<std::vector<std::pair<std::size_t, Crossing>>> found(chunk_count);
  parallel_for_chunks(nx, planes_per_chunk, threads, [&](std::size_t begin, std::size_t end) {
    auto& list = found[begin / planes_per_chunk];
    for (std::size_t i = begin; i < end; ++i)
      for (std::size_t j = 0; j < ny; ++j)
        for (std::size_t k = 0; k < nz; ++k) {
          const std::array<std::size_t, 3> a{i, j, k};
          for (int axis = 0; axis < 3; ++axis) {
            std::array<std::size_t, 3> b = a;
            if (++b[axis] >= grid.counts[axis]) continue;
            const bool in_a = inside(a[0], a[1], a[2]);
            if (in_a == inside(b[0], b[1], b[2])) continue;
            const Eigen::Vector3d pa = grid.point(a[0], a[1], a[2]), pb = grid.point(b[0], b[1], b[2]);
            list.emplace_back(edge_key(grid.index(i, j, k), axis),
                              in_a ? edge_crossing(model, pa, pb) : edge_crossing(model, pb, pa));
          }
        }
  });
  EdgeCrossings crossings;
  std::size_t total = 0;
  for (const auto& list : found) total += list.size();
  crossings.reserve(total);
  for (auto& list : found) crossings.insert(list.begin(), list.end());
  return crossings;
}

// The surface inside one cell, as sheets: the cell's sign-change edges grouped into cycles. On
// each face, sign-change edges pair up; a face with four (diagonal corners alike) is resolved by
// the asymptotic decider on its bilinear interpolant, which both cells sharing the face apply to
// the same four values, so neighbouring cells agree. Edge e is
// parallel to axis e / 4, offset by (e / 2) % 2 along axis + 1 and e % 2 along axis + 2.
struct CellSheets {
  std::size_t index = 0;
  std::vector<Eigen::Vector3d> vertices;      // one per sheet
  std::array<signed char, 12> sheet_of_edge{};  // -1 for edges without a crossing
};

template <class Sample>
CellSheets cell_sheets(const ImplicitModel& model, const GridSpec& grid, const Sample& sample,
                       const EdgeCrossings& crossings,
                       const std::array<std::size_t, 3>& corner, const DualContouringOptions& options) {
  CellSheets cell;
  cell.index = grid.index(corner[0], corner[1], corner[2]);
  cell.sheet_of_edge.fill(-1);
  auto value_at = [&](const std::array<int, 3>& offset) {
    return sample(corner[0] + std::size_t(offset[0]), corner[1] + std::size_t(offset[1]),
                  corner[2] + std::size_t(offset[2]));
  };
  auto edge_ends = [](int e) {
    const int axis = e / 4, u = (e / 2) % 2, v = e % 2;
    std::array<int, 3> a{0, 0, 0};
    a[(axis + 1) % 3] = u;
    a[(axis + 2) % 3] = v;
    std::array<int, 3> b = a;
    b[axis] = 1;
    return std::make_pair(a, b);
  };
  std::array<bool, 12> crossed{};
  bool any = false;
  for (int e = 0; e < 12; ++e) {
    const auto [a, b] = edge_ends(e);
    crossed[e] = (value_at(a) >= 0.0) != (value_at(b) >= 0.0);
    any = any || crossed[e];
  }
  if (!any) return cell;

  // Pair the crossed edges face by face.
  std::array<int, 12> parent{};
  for (int e = 0; e < 12; ++e) parent[e] = e;
  auto find = [&](int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  auto link = [&](int a, int b) { parent[find(a)] = find(b); };
  for (int n = 0; n < 3; ++n)
    for (int t = 0; t < 2; ++t) {
      const int p = (n + 1) % 3, q = (n + 2) % 3;
      // Face corners in cyclic order, and the edge leaving each corner towards the next.
      std::array<std::array<int, 3>, 4> corners{};
      const int pq[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
      for (int c = 0; c < 4; ++c) {
        corners[c][n] = t;
        corners[c][p] = pq[c][0];
        corners[c][q] = pq[c][1];
      }
      const std::array<int, 4> edges{p * 4 + 0 * 2 + t, q * 4 + t * 2 + 1, p * 4 + 1 * 2 + t, q * 4 + t * 2 + 0};
      std::array<int, 4> crossing_edges{};
      int count = 0;
      for (int c = 0; c < 4; ++c)
        if (crossed[edges[c]]) crossing_edges[count++] = c;
      if (count == 2) {
        link(edges[crossing_edges[0]], edges[crossing_edges[1]]);
      } else if (count == 4) {
        // The decider needs magnitudes; samples of the characteristic function are all +-0.5,
        // so use the level function at the corners, with the samples' signs. Both cells sharing
        // the face evaluate the same corners, so they still agree.
        std::array<double, 4> v{};
        for (int c = 0; c < 4; ++c) {
          const std::array<int, 3>& o = corners[c];
          Eigen::Vector3d unused;
          const double magnitude = std::abs(model.level(
              grid.point(corner[0] + std::size_t(o[0]), corner[1] + std::size_t(o[1]), corner[2] + std::size_t(o[2])), unused));
          v[c] = value_at(o) >= 0.0 ? magnitude : -std::max(magnitude, 1e-300);
        }
        // Saddle of the bilinear interpolant: inside there means the inside corners connect,
        // so the curves cut off the two outside corners.
        const double saddle = (v[0] * v[2] - v[1] * v[3]) / (v[0] + v[2] - v[1] - v[3]);
        const bool inside_connected = saddle >= 0.0;
        // Edge c joins corner c to corner c + 1; cutting off corner c pairs edges c - 1 and c.
        const int first_cut = (v[0] >= 0.0) == inside_connected ? 1 : 0;
        for (int c = first_cut; c < 4; c += 2) link(edges[(c + 3) % 4], edges[c]);
      }
    }

  // One vertex per sheet: the QEF minimiser of its crossings, projected onto the level set.
  std::array<int, 12> sheet_of_root;
  sheet_of_root.fill(-1);
  std::vector<std::vector<Crossing>> sheets;
  for (int e = 0; e < 12; ++e) {
    if (!crossed[e]) continue;
    const int root = find(e);
    if (sheet_of_root[root] < 0) {
      sheet_of_root[root] = int(sheets.size());
      sheets.emplace_back();
    }
    cell.sheet_of_edge[e] = static_cast<signed char>(sheet_of_root[root]);
    const std::array<int, 3> a = edge_ends(e).first;
    const std::size_t start = grid.index(corner[0] + std::size_t(a[0]), corner[1] + std::size_t(a[1]),
                                         corner[2] + std::size_t(a[2]));
    sheets[sheet_of_root[root]].push_back(crossings.at(edge_key(start, e / 4)));
  }
  const Eigen::Vector3d lower = grid.point(corner[0], corner[1], corner[2]);
  for (const auto& sheet : sheets) {
    Eigen::Vector3d x = qef_minimiser(sheet, lower, grid.spacing, options.singular_value_cutoff);
    if (options.project_onto_level_set) x = project_onto_level_set(model, x, grid.spacing);
    cell.vertices.push_back(x);
  }
  return cell;
}

}  // namespace

TriangleMesh dual_contour(const ImplicitModel& model, const GridSpec& grid,
                          const DualContouringOptions& options) {
  const auto [nx, ny, nz] = grid.counts;
  if (nx < 3 || ny < 3 || nz < 3) throw InputError("dual contouring needs a grid of at least 3 samples per axis");
  const ScalarGrid samples = model.sample(grid, options.threads);
  const double iso = model.isovalue();
  // A sample is inside when level >= 0, i.e. value >= isovalue.
  auto inside = [&](std::size_t i, std::size_t j, std::size_t k) {
    return samples.values[grid.index(i, j, k)] - iso >= 0.0;
  };
  for (std::size_t i = 0; i < nx; ++i)
    for (std::size_t j = 0; j < ny; ++j)
      for (std::size_t k = 0; k < nz; ++k)
        if ((i == 0 || j == 0 || k == 0 || i == nx - 1 || j == ny - 1 || k == nz - 1) && inside(i, j, k))
          throw InputError("the contouring grid does not enclose the surface: enlarge its margin");

  // Each cell the surface crosses gets one vertex per sheet of surface inside it (see
  // cell_sheets), so the mesh stays manifold; cells are indexed like their lower corner.
  const auto sample = [&](std::size_t i, std::size_t j, std::size_t k) {
    return samples.values[grid.index(i, j, k)] - iso;
  };
  const EdgeCrossings crossings = all_edge_crossings(model, grid, inside, options.threads);
  const std::size_t chunk_count = (nx - 1 + planes_per_chunk - 1) / planes_per_chunk;
  std::vector<std::vector<CellSheets>> chunk_cells(chunk_count);
  parallel_for_chunks(nx - 1, planes_per_chunk, options.threads, [&](std::size_t begin, std::size_t end) {
    auto& cells = chunk_cells[begin / planes_per_chunk];
    for (std::size_t i = begin; i < end; ++i)
      for (std::size_t j = 0; j + 1 < ny; ++j)
        for (std::size_t k = 0; k + 1 < nz; ++k) {
          CellSheets cell = cell_sheets(model, grid, sample, crossings, {i, j, k}, options);
          if (!cell.vertices.empty()) cells.push_back(std::move(cell));
        }
  });

  // Vertices numbered cell by cell in grid order, whatever the thread count.
  TriangleMesh mesh;
  std::unordered_map<std::size_t, std::pair<int, std::array<signed char, 12>>> sheets_of;
  for (auto& cells : chunk_cells)
    for (auto& cell : cells) {
      sheets_of.emplace(cell.index, std::make_pair(int(mesh.vertices.size()), cell.sheet_of_edge));
      mesh.vertices.insert(mesh.vertices.end(), cell.vertices.begin(), cell.vertices.end());
    }
  auto vertex_on = [&](std::size_t cell, int local_edge) {
    const auto& [first, sheet_of_edge] = sheets_of.at(cell);
    return first + sheet_of_edge[local_edge];
  };

  // One quad per sign-change edge, from the four cells around it, in the cyclic order whose
  // right-hand normal is +axis; reversed when the outside lies at the edge's lower end.
  auto add_quad = [&](std::array<int, 4> q, bool flip) {
    if (flip) std::swap(q[1], q[3]);
    const auto& p = mesh.vertices;
    // Split along the shorter diagonal.
    if ((p[q[0]] - p[q[2]]).squaredNorm() <= (p[q[1]] - p[q[3]]).squaredNorm()) {
      mesh.triangles.push_back({q[0], q[1], q[2]});
      mesh.triangles.push_back({q[0], q[2], q[3]});
    } else {
      mesh.triangles.push_back({q[0], q[1], q[3]});
      mesh.triangles.push_back({q[1], q[2], q[3]});
    }
  };
  // Edges start at every sample but the last along each axis. Boundary samples are outside, so
  // an edge crossing the surface has its other two indices inside the grid and four cells around.
  for (std::size_t i = 0; i + 1 < nx; ++i)
    for (std::size_t j = 0; j + 1 < ny; ++j)
      for (std::size_t k = 0; k + 1 < nz; ++k) {
        const bool here = inside(i, j, k);
        const std::array<std::array<std::size_t, 3>, 3> ahead{{{i + 1, j, k}, {i, j + 1, k}, {i, j, k + 1}}};
        for (int axis = 0; axis < 3; ++axis) {
          const auto& n = ahead[axis];
          if (inside(n[0], n[1], n[2]) == here) continue;
          // Cells around the edge: offsets (-1 or 0) along the two other axes, in cyclic order.
          const int u = (axis + 1) % 3, w = (axis + 2) % 3;
          std::array<int, 4> quad{};
          const int offsets[4][2] = {{-1, -1}, {0, -1}, {0, 0}, {-1, 0}};
          for (int c = 0; c < 4; ++c) {
            std::array<std::size_t, 3> cell{i, j, k};
            cell[u] = std::size_t(long(cell[u]) + offsets[c][0]);
            cell[w] = std::size_t(long(cell[w]) + offsets[c][1]);
            // The edge seen from that cell: parallel to `axis`, at offsets -offsets along u, w.
            const int local_edge = axis * 4 + (-offsets[c][0]) * 2 + (-offsets[c][1]);
            quad[c] = vertex_on(grid.index(cell[0], cell[1], cell[2]), local_edge);
          }
          add_quad(quad, !here);
        }
      }
  return mesh;
}

}  // namespace molmesh
