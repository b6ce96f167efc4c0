#include "mesher/volume/characteristic_function.hpp"

#include <algorithm>
#include <cmath>

#include "mesher/core/error.hpp"
#include "mesher/core/parallel.hpp"

namespace molmesh {

namespace {
constexpr std::size_t planes_per_chunk = 2;
}

CharacteristicFunction::CharacteristicFunction(const Molecule& molecule, double probe_radius)
    : probe_radius_(probe_radius) {
  if (!(probe_radius >= 0.0) || !std::isfinite(probe_radius))
    throw InputError("the probe radius sigma must be a non-negative number of Å, got " +
                     std::to_string(probe_radius));
  const std::vector<std::size_t> source = atoms_with_volume(molecule);
  std::vector<Eigen::Vector3d> centers;
  std::vector<double> radii;
  for (const std::size_t n : source) {
    centers.push_back(molecule.atoms[n].position);
    radii.push_back(molecule.atoms[n].radius + probe_radius);
    max_inflated_radius_ = std::max(max_inflated_radius_, radii.back());
  }

  index_ = AtomCellIndex(centers, max_inflated_radius_);
  const auto& order = index_.order();
  for (auto original : order) {
    center_.push_back(centers[original]);
    inflated_radius_.push_back(radii[original]);
    molecule_index_.push_back(source[original]);
  }
}

double CharacteristicFunction::value(const Eigen::Vector3d& x) const {
  bool inside = false;
  index_.for_each_candidate(x, max_inflated_radius_, [&](std::uint32_t s) {
    if (!inside && (x - center_[s]).squaredNorm() < inflated_radius_[s] * inflated_radius_[s])
      inside = true;
  });
  return inside ? 1.0 : 0.0;
}

double CharacteristicFunction::value_and_gradient(const Eigen::Vector3d& x,
                                                  Eigen::Vector3d& gradient) const {
  gradient.setZero();
  return value(x);
}

double CharacteristicFunction::signed_distance(const Eigen::Vector3d& x,
                                               Eigen::Vector3d* gradient) const {
  // Widen the search until some ball is found; any ball whose centre lies beyond
  // best + max radius cannot be nearer, so the last widening settles the minimum.
  double best = INFINITY;
  std::uint32_t best_slot = 0;
  for (double reach = 2.0 * max_inflated_radius_;; reach *= 2.0) {
    index_.for_each_candidate(x, reach, [&](std::uint32_t s) {
      const double d = (x - center_[s]).norm() - inflated_radius_[s];
      if (d < best || (d == best && s < best_slot)) {
        best = d;
        best_slot = s;
      }
    });
    if (best + max_inflated_radius_ <= reach) break;
  }
  if (gradient) {
    const Eigen::Vector3d offset = x - center_[best_slot];
    const double norm = offset.norm();
    *gradient = norm > 0.0 ? Eigen::Vector3d(offset / norm) : Eigen::Vector3d::UnitX();
  }
  return best;
}

Box CharacteristicFunction::bounding_box() const {
  Box box{center_.front(), center_.front()};
  for (std::size_t s = 0; s < center_.size(); ++s) {
    const Eigen::Vector3d reach = Eigen::Vector3d::Constant(inflated_radius_[s]);
    box.lower = box.lower.cwiseMin(center_[s] - reach);
    box.upper = box.upper.cwiseMax(center_[s] + reach);
  }
  return box;
}

void CharacteristicFunction::sample_planes(const GridSpec& grid, std::size_t i_begin, std::size_t i_end,
                                           std::vector<double>& planes, int threads) const {
  planes.assign((i_end - i_begin) * grid.counts[1] * grid.counts[2], 0.0);
  const double h = grid.spacing;
  const auto& o = grid.origin;
  const long ny = long(grid.counts[1]), nz = long(grid.counts[2]);
  parallel_for_chunks(i_end - i_begin, planes_per_chunk, threads, [&](std::size_t b, std::size_t e) {
    // Each chunk sets the samples inside any ball to 1: idempotent, so order does not matter.
    for (std::size_t i = i_begin + b; i < i_begin + e; ++i) {
      const double x = o.x() + h * double(i);
      for (std::size_t s = 0; s < center_.size(); ++s) {
        const Eigen::Vector3d& p = center_[s];
        const double R = inflated_radius_[s];
        const double dx = x - p.x();
        if (dx * dx >= R * R) continue;
        // Index ranges from rounded arithmetic, widened by one; the exact test of value() decides.
        const double disk2 = R * R - dx * dx;
        const double disk = std::sqrt(disk2);
        const long jlo = std::max(0L, long(std::ceil((p.y() - disk - o.y()) / h)) - 1);
        const long jhi = std::min(ny - 1, long(std::floor((p.y() + disk - o.y()) / h)) + 1);
        for (long j = jlo; j <= jhi; ++j) {
          const double dy = o.y() + h * double(j) - p.y();
          const double chord = std::sqrt(std::max(0.0, disk2 - dy * dy));
          const long klo = std::max(0L, long(std::ceil((p.z() - chord - o.z()) / h)) - 1);
          const long khi = std::min(nz - 1, long(std::floor((p.z() + chord - o.z()) / h)) + 1);
          double* row = planes.data() + grid.index(i - i_begin, std::size_t(j), 0);
          for (long k = klo; k <= khi; ++k) {
            const double dz = o.z() + h * double(k) - p.z();
            if (dx * dx + dy * dy + dz * dz < R * R) row[k] = 1.0;  // strict, as in eq. 1
          }
        }
      }
    }
  });
}

}  // namespace molmesh
