#include "mesher/volume/gaussian_density.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>

#include "mesher/core/error.hpp"
#include "mesher/core/parallel.hpp"

namespace molmesh {

namespace {

// Beyond this |c| r^2 the prefactor exp(|c| r^2) would lose the product's range.
constexpr double max_exponent_at_center = 600.0;
// Shell width D of the cutoff error bound, Å.
constexpr double bound_shell_width = 0.5;
// x-planes per parallel work item: fixed, so results do not depend on the thread count.
constexpr std::size_t planes_per_chunk = 2;

std::string format_number(double value) {
  std::ostringstream text;
  text << value;
  return text.str();
}

struct SourceAtoms {
  std::vector<Eigen::Vector3d> centers;
  std::vector<double> radii;
  std::vector<std::size_t> molecule_index;
};

SourceAtoms atoms_of(const Molecule& molecule) {
  SourceAtoms atoms;
  atoms.molecule_index = atoms_with_volume(molecule);
  for (const std::size_t n : atoms.molecule_index) {
    atoms.centers.push_back(molecule.atoms[n].position);
    atoms.radii.push_back(molecule.atoms[n].radius);
  }
  return atoms;
}

// Most atoms within distance R of any point, from the index's per-cell maximum: a segment of
// length 2R meets at most floor(2R/s) + 2 cells per axis. Dropping the floor keeps the bound
// smooth in R, which the tail estimate of the shell sum relies on.
double atoms_within_bound(double R, double cell_size, std::size_t max_per_cell) {
  const double cells_per_axis = 2.0 * R / cell_size + 2.0;
  return double(max_per_cell) * cells_per_axis * cells_per_axis * cells_per_axis;
}

}  // namespace

GaussianDensity GaussianDensity::with_decay(const Molecule& molecule, double decay,
                                            double tolerance) {
  return GaussianDensity(molecule, false, decay, tolerance);
}

GaussianDensity GaussianDensity::with_blobbiness(const Molecule& molecule, double blobbiness,
                                                 double tolerance) {
  return GaussianDensity(molecule, true, blobbiness, tolerance);
}

GaussianDensity::GaussianDensity(const Molecule& molecule, bool uniform_blobbiness,
                                 double parameter, double tolerance) {
  const char* name = uniform_blobbiness ? "blobbiness B" : "decay constant C";
  if (!(parameter < 0.0) || !std::isfinite(parameter))
    throw InputError(std::string("the Gaussian ") + name + " must be negative (the density must "
                     "vanish far from the atoms), got " + format_number(parameter));
  if (!(tolerance >= 1e-15 && tolerance <= 0.1))
    throw InputError("the Gaussian cutoff tolerance must lie in [1e-15, 0.1], got " +
                     format_number(tolerance));

  SourceAtoms atoms = atoms_of(molecule);
  std::vector<double> decay(atoms.centers.size());
  for (std::size_t n = 0; n < decay.size(); ++n) {
    const double r2 = atoms.radii[n] * atoms.radii[n];
    decay[n] = uniform_blobbiness ? parameter / r2 : parameter;
    if (-decay[n] * r2 > max_exponent_at_center) {
      std::ostringstream message;
      message << "the Gaussian " << name << " = " << parameter << " is too steep for "
              << describe_atom(molecule.atoms[atoms.molecule_index[n]]) << " (radius " << atoms.radii[n]
              << " Å): |c| r^2 must stay below " << max_exponent_at_center
              << "; use a smaller |" << (uniform_blobbiness ? "B" : "C") << "|";
      throw InputError(message.str());
    }
  }

  // The index cell size depends on the cutoff radius, which depends on eps; fix the index first
  // with a provisional cutoff, then choose eps for the actual cell statistics.
  radius2_.resize(decay.size());
  decay_ = std::move(decay);
  for (std::size_t n = 0; n < radius2_.size(); ++n) radius2_[n] = atoms.radii[n] * atoms.radii[n];
  center_ = atoms.centers;
  molecule_index_ = atoms.molecule_index;
  choose_cutoff(tolerance);

  // Reorder every per-atom array into the index's slot order.
  const auto& order = index_.order();
  auto permute = [&order](auto& values) {
    auto copy = values;
    for (std::size_t slot = 0; slot < order.size(); ++slot) values[slot] = copy[order[slot]];
  };
  permute(center_);
  permute(radius2_);
  permute(decay_);
  permute(cutoff2_);
  permute(molecule_index_);
  prefactor_.resize(center_.size());
  for (std::size_t s = 0; s < center_.size(); ++s) prefactor_[s] = std::exp(-decay_[s] * radius2_[s]);

  by_x_.resize(center_.size());
  std::iota(by_x_.begin(), by_x_.end(), 0u);
  std::stable_sort(by_x_.begin(), by_x_.end(),
                   [this](std::uint32_t a, std::uint32_t b) { return center_[a].x() < center_[b].x(); });
  sorted_x_.resize(by_x_.size());
  for (std::size_t n = 0; n < by_x_.size(); ++n) sorted_x_[n] = center_[by_x_[n]].x();
}

void GaussianDensity::choose_cutoff(double tolerance) {
  double min_decay = -decay_.front();
  for (double c : decay_) min_decay = std::min(min_decay, -c);

  auto cutoffs_for = [&](double eps) {
    cutoff2_.resize(decay_.size());
    double min_cut = INFINITY, max_cut = 0.0;
    for (std::size_t n = 0; n < decay_.size(); ++n) {
      cutoff2_[n] = radius2_[n] + std::log(eps) / decay_[n];
      min_cut = std::min(min_cut, std::sqrt(cutoff2_[n]));
      max_cut = std::max(max_cut, std::sqrt(cutoff2_[n]));
    }
    return std::pair{min_cut, max_cut};
  };
  // Sum over shells k of (most atoms in the shell's outer ball) * (largest possible term / eps).
  auto bound_factor = [&](double min_cut, double max_cut) {
    double total = 0.0, previous = 0.0;
    for (int k = 0;; ++k) {
      const double inner = k * bound_shell_width;
      const double term =
          atoms_within_bound(max_cut + (k + 1) * bound_shell_width, index_.cell_size(),
                             index_.max_atoms_per_cell()) *
          std::exp(-min_decay * (2.0 * min_cut * inner + inner * inner));
      total += term;
      // The ratio of successive terms only falls (a Gaussian factor times a polynomial one that
      // flattens), so once it is below 1/2 the rest sum to at most term * ratio / (1 - ratio).
      const double ratio = k > 0 ? term / previous : 1.0;
      if (ratio < 0.5 && term < 1e-12 * total) {
        total += term * ratio / (1.0 - ratio);
        break;
      }
      previous = term;
    }
    return total;
  };

  // Fixed point: a smaller eps widens the cutoff, which raises the atom count in the bound.
  eps_ = tolerance;
  for (int iteration = 0; iteration < 50; ++iteration) {
    const auto [min_cut, max_cut] = cutoffs_for(eps_);
    index_ = AtomCellIndex(center_, std::max(0.5 * max_cut, 1.0));
    const double factor = bound_factor(min_cut, max_cut);
    error_bound_ = eps_ * factor;
    max_cutoff_ = max_cut;
    if (error_bound_ <= tolerance) return;
    eps_ = 0.9 * tolerance / factor;
  }
  throw InputError("could not choose a Gaussian cutoff meeting the tolerance " + format_number(tolerance) +
                   " (bound " + format_number(error_bound_) + "); use a larger --cutoff-tolerance");
}

Box GaussianDensity::bounding_box() const {
  // Outside every atom's cutoff, G <= error bound < 1.
  Box box{center_.front(), center_.front()};
  for (std::size_t s = 0; s < center_.size(); ++s) {
    const double reach = std::sqrt(cutoff2_[s]);
    box.lower = box.lower.cwiseMin(center_[s] - Eigen::Vector3d::Constant(reach));
    box.upper = box.upper.cwiseMax(center_[s] + Eigen::Vector3d::Constant(reach));
  }
  return box;
}

double GaussianDensity::value(const Eigen::Vector3d& x) const {
  double sum = 0.0;
  index_.for_each_candidate(x, max_cutoff_, [&](std::uint32_t s) {
    const double d2 = (x - center_[s]).squaredNorm();
    if (d2 <= cutoff2_[s]) sum += std::exp(decay_[s] * (d2 - radius2_[s]));
  });
  return sum;
}

double GaussianDensity::value_and_gradient(const Eigen::Vector3d& x,
                                           Eigen::Vector3d& gradient) const {
  double sum = 0.0;
  gradient.setZero();
  index_.for_each_candidate(x, max_cutoff_, [&](std::uint32_t s) {
    const Eigen::Vector3d offset = x - center_[s];
    const double d2 = offset.squaredNorm();
    if (d2 > cutoff2_[s]) return;
    const double term = std::exp(decay_[s] * (d2 - radius2_[s]));
    sum += term;
    gradient += (2.0 * decay_[s] * term) * offset;
  });
  return sum;
}

double GaussianDensity::value_without_cutoff(const Eigen::Vector3d& x) const {
  double sum = 0.0;
  for (std::size_t s = 0; s < center_.size(); ++s)
    sum += std::exp(decay_[s] * ((x - center_[s]).squaredNorm() - radius2_[s]));
  return sum;
}

// Adds every atom's term to the samples of x-planes [i_begin, i_end), which `out` holds from plane
// out_first_plane on. The Gaussian factorises, exp(c d^2) = exp(c dx^2) exp(c dy^2) exp(c dz^2),
// so each atom needs only one exponential per grid line and axis, and the innermost loop over z
// is a scaled vector add.
template <bool with_gradient>
void GaussianDensity::accumulate_planes(const GridSpec& grid, std::size_t i_begin, std::size_t i_end,
                                        std::size_t out_first_plane, std::array<double*, 4> out) const {
  const double h = grid.spacing;
  const auto& o = grid.origin;
  const long nx = long(grid.counts[0]), ny = long(grid.counts[1]), nz = long(grid.counts[2]);
  std::vector<double> ex, ey, ez;

  // The atoms that may reach these planes, widened by a spacing so that rounding never drops one
  // the exact test below would keep: then a sample gets the same terms, in the same order,
  // whatever planes are sampled with it.
  const double x_low = o.x() + h * double(i_begin) - max_cutoff_ - h;
  const double x_high = o.x() + h * double(i_end - 1) + max_cutoff_ + h;
  const auto first = std::lower_bound(sorted_x_.begin(), sorted_x_.end(), x_low) - sorted_x_.begin();
  const auto last = std::upper_bound(sorted_x_.begin(), sorted_x_.end(), x_high) - sorted_x_.begin();

  for (auto n = first; n < last; ++n) {
    const std::uint32_t s = by_x_[n];
    const Eigen::Vector3d& p = center_[s];
    const double c = decay_[s], rc2 = cutoff2_[s], rc = std::sqrt(rc2);
    // Index ranges from rounded arithmetic, widened by one; the exact test below decides.
    auto range = [&](int axis, long count, long& lo, long& hi) {
      lo = std::max(0L, long(std::ceil((p[axis] - rc - o[axis]) / h)) - 1);
      hi = std::min(count - 1, long(std::floor((p[axis] + rc - o[axis]) / h)) + 1);
    };
    long ilo, ihi, jlo, jhi, klo, khi;
    range(0, nx, ilo, ihi);
    range(1, ny, jlo, jhi);
    range(2, nz, klo, khi);
    ilo = std::max(ilo, long(i_begin));
    ihi = std::min(ihi, long(i_end) - 1);
    if (ilo > ihi || jlo > jhi || klo > khi) continue;

    auto factors = [&](int axis, long lo, long hi, std::vector<double>& f) {
      f.resize(std::size_t(hi - lo + 1));
      for (long m = lo; m <= hi; ++m) {
        const double d = o[axis] + h * double(m) - p[axis];
        f[std::size_t(m - lo)] = std::exp(c * d * d);
      }
    };
    factors(0, ilo, ihi, ex);
    factors(1, jlo, jhi, ey);
    factors(2, klo, khi, ez);

    for (long i = ilo; i <= ihi; ++i) {
      const double dx = o.x() + h * double(i) - p.x();
      const double wx = prefactor_[s] * ex[std::size_t(i - ilo)];
      for (long j = jlo; j <= jhi; ++j) {
        const double dy = o.y() + h * double(j) - p.y();
        const double rest = rc2 - dx * dx - dy * dy;
        if (rest < 0.0) continue;
        // The samples of this line inside the cutoff, by the same test as value(): d^2 <= r_c^2.
        auto inside = [&](long k) {
          const double dz = o.z() + h * double(k) - p.z();
          return dx * dx + dy * dy + dz * dz <= rc2;
        };
        const double half_chord = std::sqrt(rest);
        long k0 = std::max(klo, long(std::ceil((p.z() - half_chord - o.z()) / h)) - 1);
        long k1 = std::min(khi, long(std::floor((p.z() + half_chord - o.z()) / h)) + 1);
        while (k0 <= k1 && !inside(k0)) ++k0;
        while (k1 >= k0 && !inside(k1)) --k1;
        const double wxy = wx * ey[std::size_t(j - jlo)];
        const std::size_t row = grid.index(std::size_t(i) - out_first_plane, std::size_t(j), 0);
        double* value = out[0] + row;
        const double* z_factor = ez.data();
        for (long k = k0; k <= k1; ++k) value[k] += wxy * z_factor[k - klo];
        if constexpr (with_gradient) {
          double* gx = out[1] + row;
          double* gy = out[2] + row;
          double* gz = out[3] + row;
          const double two_c = 2.0 * c;
          for (long k = k0; k <= k1; ++k) {
            const double term = wxy * z_factor[k - klo];
            const double dz = o.z() + h * double(k) - p.z();
            gx[k] += two_c * dx * term;
            gy[k] += two_c * dy * term;
            gz[k] += two_c * dz * term;
          }
        }
      }
    }
  }
}

void GaussianDensity::sample_planes(const GridSpec& grid, std::size_t i_begin, std::size_t i_end,
                                    std::vector<double>& planes, int threads) const {
  planes.assign((i_end - i_begin) * grid.counts[1] * grid.counts[2], 0.0);
  parallel_for_chunks(i_end - i_begin, planes_per_chunk, threads, [&](std::size_t b, std::size_t e) {
    accumulate_planes<false>(grid, i_begin + b, i_begin + e, i_begin, {planes.data(), nullptr, nullptr, nullptr});
  });
}

std::array<ScalarGrid, 4> GaussianDensity::sample_with_gradient(const GridSpec& grid,
                                                                int threads) const {
  std::array<ScalarGrid, 4> result;
  for (auto& field : result) field = ScalarGrid{grid, std::vector<double>(grid.size(), 0.0)};
  parallel_for_chunks(grid.counts[0], planes_per_chunk, threads, [&](std::size_t b, std::size_t e) {
    accumulate_planes<true>(grid, b, e, 0,
                            {result[0].values.data(), result[1].values.data(),
                             result[2].values.data(), result[3].values.data()});
  });
  return result;
}

}  // namespace molmesh
