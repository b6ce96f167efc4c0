// The error metrics between M(C) and the van der Waals surface (paper eqs. 6-14) and the choice
// of C for a probe radius.

#include <gtest/gtest.h>

#include <cmath>

#include "mesher/core/error.hpp"
#include "mesher/molecule/read_structure.hpp"
#include "mesher/scale/select_c.hpp"
#include "mesher/scale/sphere_sampling.hpp"
#include "mesher/scale/surface_error.hpp"
#include "synthetic_molecules.hpp"
#include "test_data.hpp"

namespace molmesh {
namespace {

using testing::make_atom;
using testing::molecule_of;

TEST(SphereSampling, IcosphereHasTheExpectedUnitPoints) {
  for (int level = 0; level <= 3; ++level) {
    const auto points = icosphere_points(level);
    EXPECT_EQ(points.size(), 10u * (1u << (2 * level)) + 2u);
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (const auto& p : points) {
      EXPECT_NEAR(p.norm(), 1.0, 1e-14);
      sum += p;
    }
    EXPECT_NEAR(sum.norm(), 0.0, 1e-10);  // symmetric
  }
  EXPECT_THROW(icosphere_points(7), InputError);
}

TEST(SurfaceError, RayDistanceMatchesTheTwoAtomClosedForm) {
  // Atoms of radius r at 0 and (d, 0, 0). From q = (-r, 0, 0) along -x, G(q + t n) =
  // exp(C((r+t)^2 - r^2)) + exp(C((d+r+t)^2 - r^2)); solve G = 1 here by bisection on that formula.
  const double r = 1.6, d = 2.8, C = -0.3;
  const Molecule pair = molecule_of({make_atom(0, 0, 0, r), make_atom(d, 0, 0, r)});
  const GaussianDensity density = GaussianDensity::with_decay(pair, C, 1e-12);
  auto g = [&](double t) {
    return std::exp(C * ((r + t) * (r + t) - r * r)) + std::exp(C * ((d + r + t) * (d + r + t) - r * r));
  };
  double lo = 0, hi = 10;
  for (int n = 0; n < 200; ++n) (g(0.5 * (lo + hi)) > 1 ? lo : hi) = 0.5 * (lo + hi);
  const double t = distance_to_level_set(density, {-r, 0, 0}, {-1, 0, 0}, 40.0);
  EXPECT_NEAR(t, lo, 1e-9);
  EXPECT_GT(t, 0.0);
}

TEST(SurfaceError, IsolatedAtomsHaveZeroError) {
  const Molecule far = molecule_of({make_atom(0, 0, 0, 1.5), make_atom(100, 0, 0, 1.7)});
  const auto samples = sample_vdw_surface(far, 1, 1);
  EXPECT_EQ(samples.point.size(), 84u);
  const SurfaceErrorMetrics metrics =
      surface_error_metrics(GaussianDensity::with_decay(far, -0.5), samples, 1);
  EXPECT_NEAR(metrics.e_max, 0.0, 1e-9);
  EXPECT_EQ(metrics.counted_samples, 84u);
  EXPECT_NEAR(metrics.counted_area, 4 * M_PI * (1.5 * 1.5 + 1.7 * 1.7), 1e-9);
  // The interpolant is below 1 on parts of the spheres; those rays must still come out exact.
  RaySolveOptions fast;
  fast.grid_spacing = 0.5;
  const auto interpolated = surface_error_metrics(GaussianDensity::with_decay(far, -0.5), samples, 1, fast);
  EXPECT_NEAR(interpolated.e_max, 0.0, 1e-9);
  EXPECT_EQ(interpolated.counted_samples, 84u);
}

TEST(SurfaceError, BuriedSamplesAndImproperProjectionsAreExcluded) {
  // A small atom half inside a big one: its buried points are not on M0, and the big atom's
  // points near the junction project into the small atom's power cell.
  const Molecule pair = molecule_of({make_atom(0, 0, 0, 2.0), make_atom(2.2, 0, 0, 1.0)});
  const auto samples = sample_vdw_surface(pair, 3, 1);
  EXPECT_LT(samples.point.size(), samples.sampled_points);
  const auto metrics = surface_error_metrics(GaussianDensity::with_decay(pair, -0.5), samples, 1);
  EXPECT_LT(metrics.counted_samples, samples.point.size());
  EXPECT_GT(metrics.e_max, metrics.e_min);
}

Molecule crambin_or_globule() {
  const std::string path = testing::shared_structure("1crn.pdb");
  if (!path.empty()) return read_structure(path);
  return testing::random_globule(330);
}

TEST(SurfaceError, ErrorsDecreaseAsCGrowsMoreNegative) {
  const Molecule molecule = crambin_or_globule();
  const auto samples = sample_vdw_surface(molecule, 1, 2);
  SurfaceErrorMetrics previous;
  bool first = true;
  for (double C = -0.0625; C >= -2.0; C *= 2) {
    const auto m = surface_error_metrics(GaussianDensity::with_decay(molecule, C), samples, 2);
    EXPECT_LE(m.e_min, m.e_mean);
    EXPECT_LE(m.e_mean, m.e_max);
    if (!first) {
      EXPECT_LT(m.e_min, previous.e_min) << "C = " << C;
      EXPECT_LT(m.e_mean, previous.e_mean) << "C = " << C;
      EXPECT_LT(m.e_max, previous.e_max) << "C = " << C;
    }
    previous = m;
    first = false;
  }
}

TEST(SurfaceError, InterpolatedRaySolveAgreesWithExactSolve) {
  const Molecule molecule = crambin_or_globule();
  const auto samples = sample_vdw_surface(molecule, 1, 2);
  for (double C : {-0.0625, -0.25, -0.5}) {
    const GaussianDensity density = GaussianDensity::with_decay(molecule, C);
    const auto exact = surface_error_metrics(density, samples, 2);
    RaySolveOptions fast;
    fast.grid_spacing = 0.5;
    const auto interpolated = surface_error_metrics(density, samples, 2, fast);
    EXPECT_EQ(exact.grid_spacing, 0.0);
    EXPECT_EQ(interpolated.grid_spacing, 0.5);
    EXPECT_GT(interpolated.exactly_solved, 0u);
    EXPECT_LT(interpolated.exactly_solved, samples.point.size() / 4);
    // The extremes are solved exactly on both paths; the mean carries the interpolation error.
    EXPECT_NEAR(interpolated.e_min, exact.e_min, 1e-6) << "C = " << C;
    EXPECT_NEAR(interpolated.e_max, exact.e_max, 1e-6) << "C = " << C;
    EXPECT_NEAR(interpolated.e_mean, exact.e_mean, 5e-3) << "C = " << C;
  }
}

TEST(SurfaceError, MetricsAreIdenticalForAnyThreadCount) {
  const Molecule molecule = testing::random_globule(400);
  const auto samples = sample_vdw_surface(molecule, 1, 1);
  const GaussianDensity density = GaussianDensity::with_decay(molecule, -0.25);
  const auto one = surface_error_metrics(density, samples, 1);
  const auto two = surface_error_metrics(density, samples, 2);
  EXPECT_EQ(one.e_min, two.e_min);
  EXPECT_EQ(one.e_mean, two.e_mean);
  EXPECT_EQ(one.e_max, two.e_max);
  EXPECT_EQ(one.counted_samples, two.counted_samples);
}

TEST(SelectC, InverseInterpolationIsExactForErrorsLinearInLogC) {
  // e = 1.7 - 0.9 ln(-C): the inverse ln(-C) = (1.7 - e) / 0.9 is linear, so any polynomial
  // interpolant through the table reproduces it.
  std::vector<SurfaceErrorMetrics> table;
  for (double C = -0.0625; C >= -1.0; C *= 2) {
    SurfaceErrorMetrics row;
    row.decay = C;
    row.e_min = row.e_mean = row.e_max = 1.7 - 0.9 * std::log(-C);
    table.push_back(row);
  }
  for (double sigma : {2.5, 3.0, 3.9})
    for (int metric = 0; metric < 3; ++metric)
      EXPECT_NEAR(interpolate_decay(table, metric, sigma), -std::exp((1.7 - sigma) / 0.9), 1e-12);
  EXPECT_TRUE(std::isnan(interpolate_decay(table, 0, 10.0)));
}

TEST(SelectC, ChosenCReproducesTheProbeRadius) {
  const Molecule molecule = crambin_or_globule();
  SelectCOptions options;
  options.icosphere_level = 1;
  const SelectCResult result = select_decay_for_probe(molecule, 1.4, options);
  // More inflation is needed for the minimum distance to reach sigma than for the maximum.
  EXPECT_GT(result.C_min, result.C_mean);
  EXPECT_GT(result.C_mean, result.C_max);
  EXPECT_LT(result.C_max, 0.0);
  // The interpolated C must give e = sigma back when e is evaluated there. e_max is a maximum
  // over a sample set that changes with C, so it jumps by up to ~0.1 Å between nearby C.
  EXPECT_NEAR(result.achieved_e_min, 1.4, 0.02);
  EXPECT_NEAR(result.achieved_e_mean, 1.4, 0.02);
  EXPECT_NEAR(result.achieved_e_max, 1.4, 0.12);
  EXPECT_THROW(select_decay_for_probe(molecule, -1.0, options), InputError);
}

}  // namespace
}  // namespace molmesh
