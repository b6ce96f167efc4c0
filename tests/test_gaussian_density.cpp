// The Gaussian density G(x, C) (paper eqs. 3 and 5) against direct summation, finite differences
// and closed forms.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "mesher/core/error.hpp"
#include "mesher/molecule/read_structure.hpp"
#include "mesher/volume/gaussian_density.hpp"
#include "mesher/volume/narrow_band_grid.hpp"
#include "synthetic_molecules.hpp"
#include "test_data.hpp"

namespace molmesh {
namespace {

using testing::make_atom;
using testing::molecule_of;

std::vector<Eigen::Vector3d> random_points_in(const Box& box, std::size_t count, unsigned seed) {
  std::mt19937 random(seed);
  std::vector<Eigen::Vector3d> points;
  for (std::size_t n = 0; n < count; ++n) {
    Eigen::Vector3d p;
    for (int a = 0; a < 3; ++a)
      p[a] = std::uniform_real_distribution<double>(box.lower[a], box.upper[a])(random);
    points.push_back(p);
  }
  return points;
}

void expect_cutoff_within_bound(const GaussianDensity& density, std::size_t points) {
  ASSERT_LE(density.cutoff_error_bound(), 1e-6);
  double worst = 0.0;
  for (const auto& x : random_points_in(density.bounding_box(), points, 11)) {
    const double error = std::abs(density.value(x) - density.value_without_cutoff(x));
    worst = std::max(worst, error);
    ASSERT_LE(error, density.cutoff_error_bound()) << "at " << x.transpose();
  }
  // The cutoff must actually drop something, or this test proves nothing.
  EXPECT_GT(worst, 0.0);
}

TEST(GaussianDensity, SingleAtomIsExactlyOneOnItsSphereForEveryC) {
  const Molecule atom = molecule_of({make_atom(1.0, -2.0, 0.5, 1.7)});
  std::mt19937 random(3);
  std::normal_distribution<double> normal;
  for (double C : {-0.0625, -0.26, -1.0, -4.0}) {
    const GaussianDensity density = GaussianDensity::with_decay(atom, C);
    for (int n = 0; n < 20; ++n) {
      const Eigen::Vector3d direction = Eigen::Vector3d(normal(random), normal(random), normal(random)).normalized();
      EXPECT_NEAR(density.value(atom.atoms[0].position + 1.7 * direction), 1.0, 1e-14) << "C = " << C;
    }
  }
}

TEST(GaussianDensity, BlobbinessFormIsExactlyOneOnTheSphereAndMatchesDecayForm) {
  const Molecule atoms = molecule_of({make_atom(0, 0, 0, 1.5), make_atom(2.5, 0, 0, 1.5)});
  // With equal radii, B = C r^2 gives the same function (eq. 4).
  const GaussianDensity by_b = GaussianDensity::with_blobbiness(atoms, -0.5 * 1.5 * 1.5);
  const GaussianDensity by_c = GaussianDensity::with_decay(atoms, -0.5);
  for (const auto& x : random_points_in(by_c.bounding_box(), 200, 5))
    EXPECT_NEAR(by_b.value(x), by_c.value(x), 1e-12);
  const Molecule single = molecule_of({make_atom(0, 0, 0, 2.2)});
  EXPECT_NEAR(GaussianDensity::with_blobbiness(single, -2.3).value({0, 2.2, 0}), 1.0, 1e-14);
}

TEST(GaussianDensity, TwoAtomsCrossTheMidplaneOnTheClosedFormRing) {
  // Equal atoms at +-d/2: on the midplane G = 2 exp(C (rho^2 + d^2/4 - r^2)), which is 1 on the
  // ring rho^2 = r^2 - d^2/4 - ln(2)/C.
  const double r = 1.8, d = 2.4;
  const Molecule pair = molecule_of({make_atom(-d / 2, 0, 0, r), make_atom(d / 2, 0, 0, r)});
  for (double C : {-0.125, -0.5, -2.0}) {
    const GaussianDensity density = GaussianDensity::with_decay(pair, C);
    const double rho = std::sqrt(r * r - d * d / 4 - std::log(2.0) / C);
    for (double angle : {0.0, 1.0, 2.5}) {
      const Eigen::Vector3d x(0.0, rho * std::cos(angle), rho * std::sin(angle));
      EXPECT_NEAR(density.value(x), 1.0, 1e-12) << "C = " << C;
    }
    // And the closed form of G anywhere.
    const Eigen::Vector3d x(0.3, -0.7, 1.1);
    const double expected = std::exp(C * ((x - Eigen::Vector3d(-d / 2, 0, 0)).squaredNorm() - r * r)) +
                            std::exp(C * ((x - Eigen::Vector3d(d / 2, 0, 0)).squaredNorm() - r * r));
    EXPECT_NEAR(density.value(x), expected, 1e-12);
  }
}

TEST(GaussianDensity, CutoffErrorStaysWithinItsStatedBound) {
  const Molecule globule = testing::random_globule(3000);
  for (double C : {-0.0625, -0.26, -1.0}) {
    SCOPED_TRACE("C = " + std::to_string(C));
    expect_cutoff_within_bound(GaussianDensity::with_decay(globule, C), 400);
  }
  expect_cutoff_within_bound(GaussianDensity::with_blobbiness(globule, -0.8), 400);
}

TEST(GaussianDensity, CutoffErrorStaysWithinItsBoundOnMouseAChE) {
  const std::string path = testing::apbs_example("misc/mache.pqr");
  MOLMESH_REQUIRE_FILE(path, "misc/mache.pqr");
  const Molecule mache = read_structure(path);
  expect_cutoff_within_bound(GaussianDensity::with_decay(mache, -0.262346), 150);
}

TEST(GaussianDensity, GradientMatchesFiniteDifferencesOfTheDirectSum) {
  const Molecule globule = testing::random_globule(200);
  const GaussianDensity density = GaussianDensity::with_decay(globule, -0.3, 1e-10);
  const double h = 1e-5;
  for (const auto& x : random_points_in(density.bounding_box(), 100, 9)) {
    Eigen::Vector3d gradient;
    const double value = density.value_and_gradient(x, gradient);
    EXPECT_NEAR(value, density.value_without_cutoff(x), 1e-10);
    for (int a = 0; a < 3; ++a) {
      Eigen::Vector3d step = Eigen::Vector3d::Zero();
      step[a] = h;
      const double difference =
          (density.value_without_cutoff(x + step) - density.value_without_cutoff(x - step)) / (2 * h);
      EXPECT_NEAR(gradient[a], difference, 1e-6 * (1.0 + std::abs(difference)));
    }
  }
}

TEST(GaussianDensity, GridSamplesEqualPointValuesAndGradients) {
  const Molecule globule = testing::random_globule(400);
  const GaussianDensity density = GaussianDensity::with_decay(globule, -0.4);
  const GridSpec grid = grid_covering(density.bounding_box(), 0.7, 1.0);
  const auto fields = density.sample_with_gradient(grid, 2);
  const ScalarGrid values = density.sample(grid, 2);
  std::mt19937 random(1);
  for (int n = 0; n < 2000; ++n) {
    const std::size_t i = random() % grid.counts[0], j = random() % grid.counts[1], k = random() % grid.counts[2];
    const Eigen::Vector3d x = grid.point(i, j, k);
    Eigen::Vector3d gradient;
    const double value = density.value_and_gradient(x, gradient);
    const std::size_t at = grid.index(i, j, k);
    // The separable product and the direct exponential differ by rounding only.
    ASSERT_NEAR(values.values[at], value, 1e-12 * (1 + value));
    ASSERT_EQ(fields[0].values[at], values.values[at]);
    for (int a = 0; a < 3; ++a) ASSERT_NEAR(fields[1 + a].values[at], gradient[a], 1e-11 * (1 + gradient.norm()));
  }
}

// Slabs of planes, as the narrow band and the sign grid sample them, against the whole grid's
// samples: bitwise the same, whatever the slab's bounds.
TEST(GaussianDensity, PlanesSampledApartAreBitwiseTheWholeGrids) {
  const Molecule globule = testing::random_globule(600);
  const GaussianDensity density = GaussianDensity::with_decay(globule, -0.3);
  const GridSpec grid = grid_covering(density.bounding_box(), 0.75, 1.5);
  const ScalarGrid whole = density.sample(grid, 1);
  const std::size_t plane = grid.counts[1] * grid.counts[2];
  std::vector<double> planes;
  for (const auto& [begin, end] : {std::pair<std::size_t, std::size_t>{0, 1}, {3, 10}, {7, grid.counts[0]}}) {
    density.sample_planes(grid, begin, end, planes, 2);
    ASSERT_EQ(planes.size(), (end - begin) * plane);
    std::size_t differing = 0;
    for (std::size_t p = 0; p < planes.size(); ++p) differing += planes[p] != whole.values[begin * plane + p];
    EXPECT_EQ(differing, 0u) << "planes " << begin << " to " << end;
  }
  std::vector<std::uint8_t> signs(whole.values.size());
  for (std::size_t p = 0; p < signs.size(); ++p) signs[p] = whole.values[p] >= density.isovalue();
  EXPECT_GT(std::count(signs.begin(), signs.end(), 1), 0);
  EXPECT_EQ(sample_signs(density, grid, 2), signs);
}

TEST(GaussianDensity, GridSamplesAreBitwiseIdenticalForAnyThreadCount) {
  const Molecule globule = testing::random_globule(1500);
  const GaussianDensity density = GaussianDensity::with_decay(globule, -0.26);
  const GridSpec grid = grid_covering(density.bounding_box(), 0.8, 0.0);
  const ScalarGrid one = density.sample(grid, 1);
  for (int threads : {2, 3, 5}) EXPECT_EQ(one.values, density.sample(grid, threads).values) << threads;
}

TEST(GaussianDensity, RejectsImpossibleParameters) {
  const Molecule atom = molecule_of({make_atom(0, 0, 0, 1.5)});
  EXPECT_THROW(GaussianDensity::with_decay(atom, 0.0), InputError);
  EXPECT_THROW(GaussianDensity::with_decay(atom, 0.3), InputError);
  EXPECT_THROW(GaussianDensity::with_decay(atom, NAN), InputError);
  EXPECT_THROW(GaussianDensity::with_blobbiness(atom, 1.0), InputError);
  EXPECT_THROW(GaussianDensity::with_decay(atom, -0.5, 0.0), InputError);
  EXPECT_THROW(GaussianDensity::with_decay(atom, -0.5, 1e-300), InputError);
  EXPECT_THROW(GaussianDensity::with_decay(atom, -1000.0), InputError);
  const Molecule no_volume = molecule_of({make_atom(0, 0, 0, 0.0), make_atom(1, 0, 0, 0.0)});
  try {
    GaussianDensity::with_decay(no_volume, -0.5);
    FAIL() << "expected an error";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("positive radius"), std::string::npos);
  }
}

TEST(GaussianDensity, RadiusZeroAtomsCarryNoVolume) {
  Molecule with_hydrogen = molecule_of({make_atom(0, 0, 0, 1.6), make_atom(1.0, 0, 0, 0.0)});
  const GaussianDensity density = GaussianDensity::with_decay(with_hydrogen, -0.5);
  EXPECT_EQ(density.modelled_atom_count(), 1u);
  EXPECT_NEAR(density.value({0, 1.6, 0}), 1.0, 1e-14);
}

}  // namespace
}  // namespace molmesh
