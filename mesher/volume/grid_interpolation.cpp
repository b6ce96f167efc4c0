#include "mesher/volume/grid_interpolation.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace molmesh {

namespace {

struct AxisStencil {
  std::array<std::size_t, 4> index;
  std::array<double, 4> weight;
  std::array<double, 4> slope;  // d weight / d x, per Å
};

// Catmull-Rom weights for samples i-1 .. i+2 around coordinate x along one axis.
AxisStencil axis_stencil(double x, double origin, double h, std::size_t count) {
  const double s = (x - origin) / h;
  const double cell = std::floor(s);
  const double u = s - cell;
  const long base = static_cast<long>(cell);
  AxisStencil stencil;
  for (int m = 0; m < 4; ++m)
    stencil.index[m] = std::size_t(std::clamp(base - 1 + m, 0L, long(count) - 1));
  const double u2 = u * u, u3 = u2 * u;
  stencil.weight = {0.5 * (-u3 + 2 * u2 - u), 0.5 * (3 * u3 - 5 * u2 + 2),
                    0.5 * (-3 * u3 + 4 * u2 + u), 0.5 * (u3 - u2)};
  stencil.slope = {0.5 * (-3 * u2 + 4 * u - 1) / h, 0.5 * (9 * u2 - 10 * u) / h,
                   0.5 * (-9 * u2 + 8 * u + 1) / h, 0.5 * (3 * u2 - 2 * u) / h};
  return stencil;
}

}  // namespace

double TricubicInterpolant::value_and_gradient(const Eigen::Vector3d& x,
                                               Eigen::Vector3d& gradient) const {
  const GridSpec& g = grid_.spec;
  const AxisStencil sx = axis_stencil(x.x(), g.origin.x(), g.spacing, g.counts[0]);
  const AxisStencil sy = axis_stencil(x.y(), g.origin.y(), g.spacing, g.counts[1]);
  const AxisStencil sz = axis_stencil(x.z(), g.origin.z(), g.spacing, g.counts[2]);
  double value = 0.0;
  gradient.setZero();
  for (int a = 0; a < 4; ++a)
    for (int b = 0; b < 4; ++b) {
      const double* row = grid_.values.data() + g.index(sx.index[a], sy.index[b], 0);
      double along_z = 0.0, along_z_slope = 0.0;
      for (int c = 0; c < 4; ++c) {
        const double v = row[sz.index[c]];
        along_z += sz.weight[c] * v;
        along_z_slope += sz.slope[c] * v;
      }
      value += sx.weight[a] * sy.weight[b] * along_z;
      gradient.x() += sx.slope[a] * sy.weight[b] * along_z;
      gradient.y() += sx.weight[a] * sy.slope[b] * along_z;
      gradient.z() += sx.weight[a] * sy.weight[b] * along_z_slope;
    }
  return value;
}

double TricubicInterpolant::value(const Eigen::Vector3d& x) const {
  Eigen::Vector3d unused;
  return value_and_gradient(x, unused);
}

}  // namespace molmesh
