#include "mesher/surface/dual_contouring.hpp"

#include <Eigen/SVD>
#include <array>
#include <cmath>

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

// Newton steps along the gradient onto level = 0; the start is kept if they wander off.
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

}  // namespace

TriangleMesh dual_contour(const ImplicitModel& model, const GridSpec& grid,
                          const DualContouringOptions& options) {
  const auto [nx, ny, nz] = grid.counts;
  if (nx < 3 || ny < 3 || nz < 3) throw InputError("dual contouring needs a grid of at least 3 samples per axis");
  const ScalarGrid samples = model.sample(grid, options.threads);
  const double iso = model.isovalue();
  auto inside = [&](std::size_t i, std::size_t j, std::size_t k) {
    return samples.values[grid.index(i, j, k)] >= iso;
  };
  for (std::size_t i = 0; i < nx; ++i)
    for (std::size_t j = 0; j < ny; ++j)
      for (std::size_t k = 0; k < nz; ++k)
        if ((i == 0 || j == 0 || k == 0 || i == nx - 1 || j == ny - 1 || k == nz - 1) && inside(i, j, k))
          throw InputError("the contouring grid does not enclose the surface: enlarge its margin");

  // One vertex per cell with mixed corner signs; cells are indexed like their lower corner.
  const double h = grid.spacing;
  std::vector<int> vertex_of(grid.size(), -1);
  std::vector<Eigen::Vector3d> cell_vertex(grid.size());
  std::vector<char> has_vertex(grid.size(), 0);
  parallel_for_chunks(nx - 1, planes_per_chunk, options.threads, [&](std::size_t begin, std::size_t end) {
    std::vector<Crossing> crossings;
    for (std::size_t i = begin; i < end; ++i)
      for (std::size_t j = 0; j + 1 < ny; ++j)
        for (std::size_t k = 0; k + 1 < nz; ++k) {
          crossings.clear();
          // The 12 edges of the cell: for each axis, the 4 edges parallel to it.
          for (int axis = 0; axis < 3; ++axis)
            for (int u = 0; u < 2; ++u)
              for (int v = 0; v < 2; ++v) {
                std::array<std::size_t, 3> a{i, j, k};
                a[(axis + 1) % 3] += std::size_t(u);
                a[(axis + 2) % 3] += std::size_t(v);
                std::array<std::size_t, 3> b = a;
                b[axis] += 1;
                const bool in_a = inside(a[0], a[1], a[2]), in_b = inside(b[0], b[1], b[2]);
                if (in_a == in_b) continue;
                const Eigen::Vector3d pa = grid.point(a[0], a[1], a[2]), pb = grid.point(b[0], b[1], b[2]);
                crossings.push_back(in_a ? edge_crossing(model, pa, pb) : edge_crossing(model, pb, pa));
              }
          if (crossings.empty()) continue;
          const std::size_t cell = grid.index(i, j, k);
          Eigen::Vector3d x = qef_minimiser(crossings, grid.point(i, j, k), h, options.singular_value_cutoff);
          if (options.project_onto_level_set) x = project_onto_level_set(model, x, h);
          cell_vertex[cell] = x;
          has_vertex[cell] = 1;
        }
  });

  TriangleMesh mesh;
  for (std::size_t cell = 0; cell < grid.size(); ++cell)
    if (has_vertex[cell]) {
      vertex_of[cell] = int(mesh.vertices.size());
      mesh.vertices.push_back(cell_vertex[cell]);
    }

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
  for (std::size_t i = 1; i + 1 < nx; ++i)
    for (std::size_t j = 1; j + 1 < ny; ++j)
      for (std::size_t k = 1; k + 1 < nz; ++k) {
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
            quad[c] = vertex_of[grid.index(cell[0], cell[1], cell[2])];
          }
          add_quad(quad, !here);
        }
      }
  return mesh;
}

}  // namespace molmesh
