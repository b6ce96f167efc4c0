#include "mesher/surface/level_set_points.hpp"

#include <Eigen/SVD>
#include <cmath>

namespace molmesh {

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

Eigen::Vector3d mass_point(const std::vector<Crossing>& crossings) {
  Eigen::Vector3d mass = Eigen::Vector3d::Zero();
  for (const auto& c : crossings) mass += c.point;
  return mass / double(crossings.size());
}

// Minimiser of sum (n_i . (x - p_i))^2 (eq. 15) through a rank-truncated SVD, relative to the
// mass point of the crossings; the mass point itself where the minimiser leaves the cell (clamped
// to the cell instead, the vertices of neighbouring cells met at their shared corners).
Eigen::Vector3d qef_minimiser(const std::vector<Crossing>& crossings, const Eigen::Vector3d& lower,
                              double h, double cutoff) {
  const Eigen::Vector3d mass = mass_point(crossings);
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
  const Eigen::Vector3d x = mass + svd.matrixV() * inverse.asDiagonal() * svd.matrixU().transpose() * atb;
  for (int a = 0; a < 3; ++a)
    if (!(x[a] >= lower[a] && x[a] <= lower[a] + h)) return mass;
  return x;
}

// Newton steps along the gradient onto level = 0. Where they wander more than a cell away (a
// flat stretch of a Gaussian level function far inside or outside), the level set is bracketed
// along the start's gradient line instead, up to a cell away on the side the sign says, and found
// by bisection; the start is kept if neither finds it.
Eigen::Vector3d project_onto_level_set(const ImplicitModel& model, const Eigen::Vector3d& start, double h) {
  Eigen::Vector3d x = start, gradient;
  bool converged = false;
  for (int iteration = 0; iteration < 8; ++iteration) {
    const double f = model.level(x, gradient);
    const double g2 = gradient.squaredNorm();
    if (g2 == 0.0) break;
    const Eigen::Vector3d step = -(f / g2) * gradient;
    x += step;
    if ((x - start).norm() > h) break;
    converged = step.norm() < 1e-10 * h;
    if (converged) break;
  }
  if (converged || ((x - start).norm() <= h && x.allFinite())) return x;

  const double f0 = model.level(start, gradient);
  if (f0 == 0.0 || gradient.squaredNorm() == 0.0) return start;
  // The level grows inward: inside (f0 > 0) the surface lies down the gradient.
  const Eigen::Vector3d direction = (f0 > 0.0 ? -1.0 : 1.0) * gradient.normalized();
  constexpr int samples = 8;
  double near = 0.0, far = 0.0;
  for (int k = 1; k <= samples && far == 0.0; ++k) {
    const double t = h * double(k) / samples;
    if ((model.level(start + t * direction, gradient) > 0.0) != (f0 > 0.0)) far = t;
    else near = t;
  }
  if (far == 0.0) return start;
  for (int iteration = 0; iteration < 40 && far - near > 1e-10 * h; ++iteration) {
    const double t = 0.5 * (near + far);
    if ((model.level(start + t * direction, gradient) > 0.0) == (f0 > 0.0)) near = t;
    else far = t;
  }
  return start + 0.5 * (near + far) * direction;
}

}  // namespace molmesh
