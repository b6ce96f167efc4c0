// The characteristic function f of paper eq. 1 and its signed distance, against closed forms.

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "mesher/core/error.hpp"
#include "mesher/volume/characteristic_function.hpp"
#include "mesher/volume/narrow_band_grid.hpp"
#include "synthetic_molecules.hpp"

namespace molmesh {
namespace {

using testing::make_atom;
using testing::molecule_of;

// Volume of the union of two balls of radii a, b with centres d apart (sphere-sphere lens).
double union_volume(double a, double b, double d) {
  const double ball = 4.0 / 3.0 * M_PI;
  if (d >= a + b) return ball * (a * a * a + b * b * b);
  if (d <= std::abs(a - b)) return ball * std::pow(std::max(a, b), 3);
  const double lens = M_PI * std::pow(a + b - d, 2) *
                      (d * d + 2 * d * b - 3 * b * b + 2 * d * a + 6 * a * b - 3 * a * a) / (12 * d);
  return ball * (a * a * a + b * b * b) - lens;
}

TEST(CharacteristicFunction, InsideExactlyWithinInflatedRadius) {
  const Molecule atom = molecule_of({make_atom(1, 2, 3, 1.5)});
  const CharacteristicFunction f(atom, 1.4);
  EXPECT_EQ(f.isovalue(), 0.5);
  EXPECT_EQ(f.value({1, 2, 3}), 1.0);
  EXPECT_EQ(f.value({1 + 2.89, 2, 3}), 1.0);
  EXPECT_EQ(f.value({1 + 2.91, 2, 3}), 0.0);
  Eigen::Vector3d gradient;
  EXPECT_NEAR(f.signed_distance({1, 2, 3 + 5.0}, &gradient), 5.0 - 2.9, 1e-14);
  EXPECT_NEAR((gradient - Eigen::Vector3d::UnitZ()).norm(), 0.0, 1e-14);
}

TEST(CharacteristicFunction, SignedDistanceIsTheNearestInflatedBall) {
  const Molecule globule = testing::random_globule(300);
  const CharacteristicFunction f(globule, 1.0);
  std::mt19937 random(2);
  std::uniform_real_distribution<double> coordinate(-40, 40);
  for (int n = 0; n < 300; ++n) {
    const Eigen::Vector3d x(coordinate(random), coordinate(random), coordinate(random));
    double expected = INFINITY;
    for (const Atom& atom : globule.atoms) expected = std::min(expected, (x - atom.position).norm() - atom.radius - 1.0);
    ASSERT_NEAR(f.signed_distance(x), expected, 1e-12);
    ASSERT_EQ(f.value(x), expected < 0 ? 1.0 : 0.0);
  }
}

TEST(CharacteristicFunction, GridVolumeConvergesToTheUnionOfTwoBalls) {
  const double r1 = 1.2, r2 = 1.8, d = 2.5, sigma = 0.6;
  const Molecule pair = molecule_of({make_atom(0, 0, 0, r1), make_atom(d, 0.1, -0.2, r2)});
  const CharacteristicFunction f(pair, sigma);
  const double exact = union_volume(r1 + sigma, r2 + sigma, std::hypot(d, 0.1, 0.2));
  double previous_error = INFINITY;
  for (double h : {0.4, 0.2, 0.1}) {
    const ScalarGrid grid = f.sample(grid_covering(f.bounding_box(), h, h), 2);
    double inside = 0;
    for (double v : grid.values) inside += v;
    const double error = std::abs(inside * h * h * h - exact) / exact;
    EXPECT_LT(error, 0.02) << "h = " << h;
    EXPECT_LT(error, previous_error + 2e-3) << "h = " << h;
    previous_error = error;
  }
  EXPECT_LT(previous_error, 5e-3);
}

TEST(CharacteristicFunction, GridSamplesAgreeWithPointValuesAndThreadCounts) {
  const Molecule globule = testing::random_globule(500);
  const CharacteristicFunction f(globule, 1.4);
  const GridSpec spec = grid_covering(f.bounding_box(), 0.9, 0.5);
  const ScalarGrid one = f.sample(spec, 1);
  EXPECT_EQ(one.values, f.sample(spec, 2).values);
  std::vector<std::uint8_t> signs(one.values.size());
  for (std::size_t p = 0; p < signs.size(); ++p) signs[p] = one.values[p] >= f.isovalue();
  EXPECT_EQ(sample_signs(f, spec, 2), signs);  // sampled a slab at a time
  std::mt19937 random(4);
  for (int n = 0; n < 3000; ++n) {
    const std::size_t i = random() % spec.counts[0], j = random() % spec.counts[1], k = random() % spec.counts[2];
    ASSERT_EQ(one.values[spec.index(i, j, k)], f.value(spec.point(i, j, k)));
  }
}

TEST(CharacteristicFunction, RejectsNegativeProbe) {
  const Molecule atom = molecule_of({make_atom(0, 0, 0, 1.5)});
  EXPECT_THROW(CharacteristicFunction(atom, -1.0), InputError);
}

}  // namespace
}  // namespace molmesh
