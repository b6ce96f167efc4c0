#include "mesher/tetmesh/radial_extension.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <string>

#include "mesher/core/error.hpp"
#include "mesher/core/mesh_ids.hpp"

namespace molmesh {

namespace {

void check_layers(int layers) {
  if (layers < 1 || layers > 100000)
    throw InputError("the radial extension needs between 1 and 100000 layers (got " + std::to_string(layers) + ")");
}

void check_radii(double r0, double r1) {
  if (!(r0 > 0.0) || !(r1 > r0))
    throw InputError("the extension radius r1 = " + std::to_string(r1) + " Å must exceed the outer sphere's radius r0 = " +
                     std::to_string(r0) + " Å; use a larger --extension-radius or --extension-factor");
}

}  // namespace

std::vector<double> extension_step_lengths(double r0, double r1, int layers) {
  check_radii(r0, r1);
  check_layers(layers);
  const double n = double(layers), h = 2.0 * (r1 - r0) / (n * (n + 1.0));
  std::vector<double> steps(static_cast<std::size_t>(layers));
  for (int k = 1; k <= layers; ++k) steps[std::size_t(k - 1)] = double(k) * h;
  return steps;
}

std::vector<double> extension_layer_radii(double r0, double r1, int layers) {
  check_radii(r0, r1);
  check_layers(layers);
  const double n = double(layers), h = 2.0 * (r1 - r0) / (n * (n + 1.0));
  std::vector<double> radii(static_cast<std::size_t>(layers));
  // The closed form r0 + h k (k + 1) / 2 rather than a running sum, so no rounding accumulates;
  // the last layer is set to r1 itself so S1 has exactly the requested radius.
  for (int k = 1; k <= layers; ++k) radii[std::size_t(k - 1)] = r0 + h * double(k) * double(k + 1) / 2.0;
  radii.back() = r1;
  return radii;
}

double worst_prism_aspect_misfit(double r0, double r1, double edge, int layers) {
  const std::vector<double> steps = extension_step_lengths(r0, r1, layers);
  double inner_radius = r0, worst = 0.0;
  for (const double step : steps) {
    // S0's triangles widen in proportion to the radius of the layer they are projected onto.
    const double width = edge * inner_radius / r0;
    worst = std::max(worst, std::abs(std::log(step / width)));
    inner_radius += step;
  }
  return worst;
}

int default_extension_layers(double r0, double r1, double edge) {
  check_radii(r0, r1);
  if (!(edge > 0.0)) throw InputError("the default layer count needs a positive edge length");
  // Eq. 17's steps grow linearly while the triangles widen with the radius, so the aspect of the
  // prisms drifts across the layers whatever n is: the minimax n balances the flattest prisms
  // (near S0 or S1) against the tallest (in between). The misfit first falls, then rises with n;
  // the search stops once the first step is a tenth of the edge, far past the minimum.
  int best = 1;
  double best_misfit = INFINITY;
  for (int n = 1; n <= 10000; ++n) {
    const double misfit = worst_prism_aspect_misfit(r0, r1, edge, n);
    if (misfit < best_misfit) {
      best = n;
      best_misfit = misfit;
    }
    if (extension_step_lengths(r0, r1, n)[0] < 0.1 * edge) break;
  }
  return best;
}

FittedSphere fit_sphere(const std::vector<Eigen::Vector3d>& points) {
  if (points.size() < 4) throw InputError("a sphere needs at least 4 points to be fitted");
  // |p|^2 = 2 c . p + (r^2 - |c|^2) is linear in (c, r^2 - |c|^2); points are taken relative to
  // their mean for conditioning.
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : points) mean += p;
  mean /= double(points.size());
  Eigen::MatrixXd a(points.size(), 4);
  Eigen::VectorXd b(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3d q = points[i] - mean;
    a.row(Eigen::Index(i)) << 2.0 * q.x(), 2.0 * q.y(), 2.0 * q.z(), 1.0;
    b[Eigen::Index(i)] = q.squaredNorm();
  }
  const Eigen::Vector4d x = a.colPivHouseholderQr().solve(b);
  FittedSphere sphere;
  sphere.center = mean + x.head<3>();
  double sum = 0.0;
  for (const auto& p : points) sum += (p - sphere.center).norm();
  sphere.radius = sum / double(points.size());
  for (const auto& p : points)
    sphere.max_deviation = std::max(sphere.max_deviation, std::abs((p - sphere.center).norm() - sphere.radius));
  if (!std::isfinite(sphere.radius) || !(sphere.radius > 0.0))
    throw InputError("the points do not determine a sphere (coplanar or repeated)");
  return sphere;
}

RadialExtensionReport extend_radially(TetMesh& mesh, const RadialExtensionOptions& options) {
  // S0: the outer boundary's vertices, in increasing index (the order of every layer's copy).
  std::vector<int> layer_index(mesh.vertices.size(), -1);
  std::vector<int> sphere_vertices;
  std::size_t sphere_triangles = 0;
  for (std::size_t f = 0; f < mesh.boundary_faces.size(); ++f) {
    if (mesh.boundary_ids[f] != mesh_ids::outer_boundary) continue;
    ++sphere_triangles;
    for (int v : mesh.boundary_faces[f]) {
      if (v < 0 || std::size_t(v) >= mesh.vertices.size())
        throw InputError("the mesh's outer boundary refers to vertex " + std::to_string(v) + ", which does not exist");
      layer_index[std::size_t(v)] = 0;
    }
  }
  if (sphere_triangles == 0)
    throw InputError("the mesh has no outer boundary (id 2) to extend radially");
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v)
    if (layer_index[v] == 0) {
      layer_index[v] = int(sphere_vertices.size());
      sphere_vertices.push_back(int(v));
    }

  RadialExtensionReport report;
  std::vector<Eigen::Vector3d> points;
  points.reserve(sphere_vertices.size());
  for (int v : sphere_vertices) points.push_back(mesh.vertices[std::size_t(v)]);
  report.center = options.center ? *options.center : fit_sphere(points).center;
  double sum = 0.0, deviation = 0.0;
  for (const auto& p : points) sum += (p - report.center).norm();
  report.inner_radius = sum / double(points.size());
  for (const auto& p : points) deviation = std::max(deviation, std::abs((p - report.center).norm() - report.inner_radius));
  if (deviation > options.sphere_tolerance * report.inner_radius)
    throw InputError("the outer boundary is not a sphere about the extension centre (its vertices are up to " +
                     std::to_string(deviation) + " Å off the radius " + std::to_string(report.inner_radius) +
                     " Å); the radial extension needs a spherical S0");
  report.outer_radius = options.outer_radius;
  check_radii(report.inner_radius, report.outer_radius);
  double edge_sum = 0.0;
  for (std::size_t f = 0; f < mesh.boundary_faces.size(); ++f) {
    if (mesh.boundary_ids[f] != mesh_ids::outer_boundary) continue;
    const auto& t = mesh.boundary_faces[f];
    for (int k = 0; k < 3; ++k) edge_sum += (mesh.vertices[std::size_t(t[k])] - mesh.vertices[std::size_t(t[(k + 1) % 3])]).norm();
  }
  report.layers = options.layers > 0 ? options.layers
                                     : default_extension_layers(report.inner_radius, report.outer_radius,
                                                                edge_sum / double(3 * sphere_triangles));
  report.step_lengths = extension_step_lengths(report.inner_radius, report.outer_radius, report.layers);
  const std::vector<double> radii = extension_layer_radii(report.inner_radius, report.outer_radius, report.layers);
  report.sphere_vertices = sphere_vertices.size();
  report.sphere_triangles = sphere_triangles;

  // Layer k's copy of S0's vertex number s (in sphere_vertices) has index
  // first + (k - 1) m + s for m sphere vertices; layer 0 is S0 itself.
  const std::size_t first = mesh.vertices.size(), m = sphere_vertices.size();
  std::vector<Eigen::Vector3d> directions(m);
  for (std::size_t s = 0; s < m; ++s) directions[s] = (points[s] - report.center).normalized();
  mesh.vertices.reserve(first + std::size_t(report.layers) * m);
  for (double radius : radii)
    for (std::size_t s = 0; s < m; ++s) mesh.vertices.push_back(report.center + radius * directions[s]);
  auto copy_of = [&](int vertex, int layer) {
    if (layer == 0) return vertex;
    return int(first + std::size_t(layer - 1) * m + std::size_t(layer_index[std::size_t(vertex)]));
  };

  mesh.tets.reserve(mesh.tets.size() + 3 * sphere_triangles * std::size_t(report.layers));
  for (std::size_t f = 0; f < mesh.boundary_faces.size(); ++f) {
    if (mesh.boundary_ids[f] != mesh_ids::outer_boundary) continue;
    std::array<int, 3> sorted = mesh.boundary_faces[f];
    std::sort(sorted.begin(), sorted.end());
    for (int layer = 1; layer <= report.layers; ++layer) {
      const int ua = copy_of(sorted[0], layer - 1), ub = copy_of(sorted[1], layer - 1), uc = copy_of(sorted[2], layer - 1);
      const int va = copy_of(sorted[0], layer), vb = copy_of(sorted[1], layer), vc = copy_of(sorted[2], layer);
      for (std::array<int, 4> tet : {std::array<int, 4>{ua, ub, uc, vc}, std::array<int, 4>{ua, ub, vb, vc},
                                     std::array<int, 4>{ua, va, vb, vc}}) {
        const auto& p = mesh.vertices;
        const double volume6 = tet_volume6(p[std::size_t(tet[0])], p[std::size_t(tet[1])], p[std::size_t(tet[2])],
                                           p[std::size_t(tet[3])]);
        if (volume6 < 0.0) std::swap(tet[2], tet[3]);
        report.added_volume += std::abs(volume6) / 6.0;
        mesh.tets.push_back(tet);
        mesh.tet_regions.push_back(mesh_ids::solvent);
      }
    }
    // The face moves to S1, keeping its orientation (outward): radial scaling preserves it.
    for (int& v : mesh.boundary_faces[f]) v = copy_of(v, report.layers);
  }
  report.added_vertices = mesh.vertices.size() - first;
  report.added_tetrahedra = 3 * sphere_triangles * std::size_t(report.layers);
  return report;
}

}  // namespace molmesh
