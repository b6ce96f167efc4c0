// The SSSE solver against closed forms on spherical shells meshed by the Gmsh SDK: no potential,
// Coulomb attraction and repulsion (analytic and as OpenDX maps), Collins–Kimball partial
// reactivity and the finite-outer-sphere correction. Each case prints its errors and observed
// orders of convergence under uniform refinement.

#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <vector>

#include "mesher/core/error.hpp"
#include "mesher/core/mesh_ids.hpp"
#include "mesher/tetmesh/outer_sphere.hpp"
#include "mesher/tetmesh/tet_mesh_io.hpp"
#include "mesher/tetmesh/tetgen_mesher.hpp"
#include "mesher/volume/grid_io.hpp"
#include "shell_meshes.hpp"
#include "solver/smoluchowski.hpp"
#include "test_data.hpp"

namespace molmesh {
namespace {

class MpiTestEnvironment : public ::testing::Environment {
 public:
  void SetUp() override { mpi_ = std::make_unique<MpiEnvironment>(); }
  void TearDown() override { mpi_.reset(); }

 private:
  std::unique_ptr<MpiEnvironment> mpi_;
};
[[maybe_unused]] ::testing::Environment* const mpi_environment =
    ::testing::AddGlobalTestEnvironment(new MpiTestEnvironment);

constexpr double diffusion = 7.8e4;  // Å²/µs
constexpr double target_radius = 2.0, outer_radius = 8.0;

std::string shell_path(const std::string& name, double b = outer_radius, int inner_id = mesh_ids::first_active_site) {
  testing::ShellMesh shell;
  shell.inner_radius = target_radius;
  shell.outer_radius = b;
  shell.inner_size = 0.7;
  shell.outer_size = 0.25 * b;
  shell.inner_id = inner_id;
  return testing::write_shell_mesh(testing::scratch_directory("smoluchowski_" + name) + "/shell.msh", shell);
}

// One mesh for every case on the standard shell: meshing is not what is tested here.
const std::string& standard_shell() {
  static const std::string path = shell_path("standard");
  return path;
}

// φ of a point charge at the centre such that a ligand of charge +1 has βW = a / r.
std::shared_ptr<ScreenedCoulombPotential> coulomb_with_strength(double a) {
  const Solvent water;
  const double charge = a / water.bjerrum_length_A();
  return std::make_shared<ScreenedCoulombPotential>(std::vector<PointCharge>{{Eigen::Vector3d::Zero(), charge}}, water);
}

double no_potential_rate(double R, double b) { return 4.0 * M_PI * diffusion / (1.0 / R - 1.0 / b); }

double coulomb_rate(double a, double R, double b) {
  return 4.0 * M_PI * diffusion * a * std::exp(a / b) / (std::exp(a / R) - std::exp(a / b));
}

// Relative errors at each level against `exact`, printed with the observed orders.
std::vector<double> report_convergence(const std::string& label, const SmoluchowskiResult& result, double exact) {
  std::vector<double> errors;
  std::printf("%s (exact %.6g A^3/us)\n", label.c_str(), exact);
  for (const RateLevel& level : result.levels) {
    errors.push_back(std::abs(level.total_A3_per_us / exact - 1.0));
    std::printf("  level %u: %8zu cells %8zu dofs %3u its  k = %.6g  rel. error %.3e", level.level, level.cells,
                level.dofs, level.iterations, level.total_A3_per_us, errors.back());
    if (errors.size() > 1) std::printf("  order %.2f", std::log2(errors[errors.size() - 2] / errors.back()));
    std::printf("  area %.6g [", level.sites.empty() ? 0.0 : level.sites[0].area_A2);
    for (const auto& [stage, seconds] : level.timings_s) std::printf(" %s %.2fs", stage.c_str(), seconds);
    std::printf(" ]\n");
  }
  return errors;
}

SmoluchowskiParameters parameters_with(unsigned degree, unsigned refinements, double charge = 0.0) {
  SmoluchowskiParameters parameters;
  parameters.diffusion_A2_per_us = diffusion;
  parameters.degree = degree;
  parameters.refinements = refinements;
  parameters.ligand_charge = charge;
  return parameters;
}

TEST(Smoluchowski, NoPotentialConvergesToTheSphereRate) {
  const double exact = no_potential_rate(target_radius, outer_radius);
  for (unsigned degree : {1u, 2u}) {
    const auto result = solve_smoluchowski(standard_shell(), ZeroPotential(), parameters_with(degree, degree == 1 ? 2 : 1));
    const auto errors = report_convergence("no potential, P" + std::to_string(degree), result, exact);
    EXPECT_LT(errors.back(), degree == 1 ? 0.01 : 0.005);
    EXPECT_LT(errors.back(), errors.front());  // refinement helps
    ASSERT_EQ(result.levels.back().sites.size(), 1u);
    EXPECT_EQ(result.levels.back().sites[0].name, "active_site_0");
    // Inscribed facets lose area as h²; isoparametric P2 faces follow the sphere to O(h³).
    const double sphere_area = 4 * M_PI * target_radius * target_radius;
    EXPECT_NEAR(result.levels.back().sites[0].area_A2 / sphere_area, 1.0, degree == 1 ? 5e-3 : 1e-4);
    EXPECT_TRUE(result.outer_boundary_is_sphere);
    EXPECT_NEAR(result.outer_radius_A, outer_radius, 1e-6);
  }
}

TEST(Smoluchowski, TwoHemispherePatchesShareTheSphereRateEqually) {
  // By symmetry each hemisphere takes half the flux of the whole reactive sphere; the rim nodes
  // they share must not favour either.
  testing::ShellMesh shell;
  shell.inner_radius = target_radius;
  shell.outer_radius = outer_radius;
  shell.inner_size = 0.7;
  shell.outer_size = 0.25 * outer_radius;
  shell.upper_hemisphere_id = mesh_ids::first_active_site + 1;
  const std::string path =
      testing::write_shell_mesh(testing::scratch_directory("smoluchowski_hemispheres") + "/shell.msh", shell);
  const auto result = solve_smoluchowski(path, ZeroPotential(), parameters_with(2, 0));
  const auto& sites = result.levels.back().sites;
  ASSERT_EQ(sites.size(), 2u);
  const double exact = no_potential_rate(target_radius, outer_radius);
  std::printf("hemispheres: k = %.6g and %.6g, sum %.6g, exact total %.6g\n", sites[0].rate_A3_per_us,
              sites[1].rate_A3_per_us, result.levels.back().total_A3_per_us, exact);
  EXPECT_NEAR(result.levels.back().total_A3_per_us / exact, 1.0, 0.005);
  EXPECT_NEAR(sites[0].rate_A3_per_us / sites[1].rate_A3_per_us, 1.0, 0.01);
  EXPECT_NEAR(sites[0].area_A2 / sites[1].area_A2, 1.0, 0.01);
}

// The rate into an absorbing cap μ = cos θ > μ0 of a reflecting sphere of radius R, with the
// bulk at r = b and no potential: a near-exact value by a method of its own, to test the finite
// elements against. The unknown is the flux density σ on the cap, written as f(μ)/√(μ − μ0) with
// f a Legendre series of degree < K in x = 2(μ − μ0)/(1 − μ0) − 1, which carries the edge
// singularity exactly. A density's Legendre mode σ_n raises the deficit u = 1 − c/c_bulk on the
// sphere by σ_n R (1 − q^{2n+1}) / ((n + 1) + n q^{2n+1}), q = R/b (Laplace's equation with
// u(b) = 0); u = 1 on the cap is imposed in the Galerkin sense, with the modes truncated at N.
// The truncation error falls as 1/N, so two N are combined (Richardson). Checked outside the
// test: K = 8 and 16 agree to 1e-6; the whole sphere gives 1 − 2e-5; small caps approach the
// flat disk's 4Dρ, ρ = R sin θ0.
double cap_rate_series(double R, double b, double mu0, int modes, int basis = 8) {
  // Gauss-Legendre on [0, 1] in s, μ = μ0 + (1 − μ0) s², which absorbs the 1/√(μ − μ0).
  const int points = modes + 64;
  std::vector<double> s(points), w(points);
  for (int i = 0; i < points; ++i) {
    double z = std::cos(M_PI * (i + 0.75) / (points + 0.5)), derivative = 0.0;
    for (int iteration = 0; iteration < 100; ++iteration) {
      double p0 = 1.0, p1 = z;
      for (int k = 2; k <= points; ++k) {
        const double p2 = ((2 * k - 1) * z * p1 - (k - 1) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      derivative = points * (z * p1 - p0) / (z * z - 1.0);
      const double step = p1 / derivative;
      z -= step;
      if (std::abs(step) < 1e-15) break;
    }
    s[std::size_t(i)] = 0.5 * (1.0 - z);
    w[std::size_t(i)] = 1.0 / ((1.0 - z * z) * derivative * derivative);
  }
  // moment(n, k) = ∫ P_k(x(μ)) P_n(μ) / √(μ − μ0) dμ over the cap.
  Eigen::MatrixXd moment = Eigen::MatrixXd::Zero(modes, basis);
  std::vector<double> pn(static_cast<std::size_t>(modes)), pk(static_cast<std::size_t>(basis));
  for (int i = 0; i < points; ++i) {
    const double si = s[std::size_t(i)], mu = mu0 + (1.0 - mu0) * si * si, x = 2.0 * si * si - 1.0;
    pn[0] = 1.0;
    pn[1] = mu;
    for (int n = 2; n < modes; ++n) pn[std::size_t(n)] = ((2 * n - 1) * mu * pn[std::size_t(n - 1)] - (n - 1) * pn[std::size_t(n - 2)]) / n;
    pk[0] = 1.0;
    pk[1] = x;
    for (int k = 2; k < basis; ++k) pk[std::size_t(k)] = ((2 * k - 1) * x * pk[std::size_t(k - 1)] - (k - 1) * pk[std::size_t(k - 2)]) / k;
    const double weight = 2.0 * std::sqrt(1.0 - mu0) * w[std::size_t(i)];
    for (int n = 0; n < modes; ++n)
      for (int k = 0; k < basis; ++k) moment(n, k) += weight * pk[std::size_t(k)] * pn[std::size_t(n)];
  }
  const double q = R / b;
  Eigen::MatrixXd system = Eigen::MatrixXd::Zero(basis, basis);
  for (int n = 0; n < modes; ++n) {
    const double qn = std::pow(q, 2 * n + 1);
    const double response = R * (1.0 - qn) / ((n + 1) + n * qn) * (2 * n + 1) / 2.0;
    system += response * moment.row(n).transpose() * moment.row(n);
  }
  const Eigen::VectorXd load = moment.row(0).transpose();
  const Eigen::VectorXd coefficients = system.ldlt().solve(load);
  return 2.0 * M_PI * R * R * diffusion * load.dot(coefficients);  // ∫ D σ dS
}

double cap_rate_reference(double R, double b, double mu0) {
  return 2.0 * cap_rate_series(R, b, mu0, 2000) - cap_rate_series(R, b, mu0, 1000);
}

TEST(Smoluchowski, ReactiveCapMatchesTheNearExactSeriesValue) {
  // The reference itself: the hemisphere on an unbounded domain is 0.73937 of 4πDR, and the
  // Richardson step moves it by less than 2e-4 (its own error is far smaller).
  const double hemisphere_unbounded = cap_rate_reference(target_radius, 1e300, 0.0) / (4 * M_PI * diffusion * target_radius);
  EXPECT_NEAR(hemisphere_unbounded, 0.73937, 2e-5);
  // The finite elements: caps of half-angle 90° and 60° (planes z = 0 and z = R/2), P2 on a
  // mesh and its uniform refinement. The flux density is singular at the cap's rim (as
  // 1/√distance), so the error falls only about as h (observed orders 1.2-1.5), from above.
  // Hence: at most 2% at the finer level, falling, and the reference inside the bracket that an
  // order of at least 1 implies, [2 k_1 − k_0, k_1]. A wrong rate, unit or rim treatment lands
  // outside it.
  for (const double mu0 : {0.0, 0.5}) {
    testing::ShellMesh shell;
    shell.inner_radius = target_radius;
    shell.outer_radius = outer_radius;
    shell.inner_size = 0.7;
    shell.outer_size = 0.25 * outer_radius;
    shell.inner_id = mesh_ids::molecular_surface;
    shell.upper_hemisphere_id = mesh_ids::first_active_site;
    shell.cut_height = mu0 * target_radius;
    const std::string path = testing::write_shell_mesh(
        testing::scratch_directory("smoluchowski_cap") + "/cap" + std::to_string(int(mu0 * 10)) + ".msh", shell);
    const auto result = solve_smoluchowski(path, ZeroPotential(), parameters_with(2, 1));
    const double exact = cap_rate_reference(target_radius, outer_radius, mu0);
    const auto errors = report_convergence("cap mu0 = " + std::to_string(mu0) + " (series reference), P2", result, exact);
    const double coarse = result.levels.front().total_A3_per_us, fine = result.levels.back().total_A3_per_us;
    std::printf("  bracket [%.6g, %.6g] for the reference %.6g\n", 2 * fine - coarse, fine, exact);
    EXPECT_LT(errors.back(), 0.02) << "mu0 = " << mu0;
    EXPECT_LT(errors.back(), 0.6 * errors.front()) << "mu0 = " << mu0;
    EXPECT_GT(exact, 2 * fine - coarse) << "mu0 = " << mu0;
    EXPECT_LT(exact, fine) << "mu0 = " << mu0;
    // The hemisphere's rim is a great circle, which the curved cells follow; a smaller cap's rim
    // is a small circle that they approximate by great-circle arcs, 1% short in area at 60°.
    const double area = 2 * M_PI * target_radius * target_radius * (1 - mu0);
    EXPECT_NEAR(result.levels.back().sites[0].area_A2 / area, 1.0, mu0 == 0.0 ? 1e-3 : 0.015);
  }
}

TEST(Smoluchowski, CoulombAttractionAndRepulsionMatchTheClosedForm) {
  for (double a : {-5.0, -2.0, 2.0, 5.0}) {
    const auto potential = coulomb_with_strength(a);
    const double exact = coulomb_rate(a, target_radius, outer_radius);
    const auto result = solve_smoluchowski(standard_shell(), *potential, parameters_with(2, 1, 1.0));
    const auto errors = report_convergence("Coulomb a = " + std::to_string(a) + " A, P2", result, exact);
    EXPECT_LT(errors.back(), 0.005) << "a = " << a;
  }
  // Attraction speeds the reaction up, repulsion slows it down, against the uncharged rate.
  EXPECT_GT(coulomb_rate(-2, target_radius, outer_radius), no_potential_rate(target_radius, outer_radius));
}

// The Coulomb potential of strength a sampled on nested grids (fine near the target, coarse
// around it but short of the outer sphere) and written as OpenDX, as APBS would.
std::vector<std::string> write_coulomb_maps(const std::string& directory, double a) {
  const Solvent water;
  const auto sample = [&](double half_width, double spacing, const std::string& name) {
    ScalarGrid grid;
    const std::size_t n = std::size_t(std::llround(2 * half_width / spacing)) + 1;
    grid.spec.origin = Eigen::Vector3d::Constant(-half_width);
    grid.spec.spacing = spacing;
    grid.spec.counts = {n, n, n};
    grid.values.resize(grid.spec.size());
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = 0; j < n; ++j)
        for (std::size_t k = 0; k < n; ++k) {
          const double r = std::max(grid.spec.point(i, j, k).norm(), 0.5);
          grid.values[grid.spec.index(i, j, k)] = a / r;  // kT/e for a unit charge
        }
    write_dx(directory + "/" + name, grid, "Coulomb test potential");
    return directory + "/" + name;
  };
  (void)water;
  return {sample(3.2, 0.05, "fine.dx"), sample(6.0, 0.25, "coarse.dx")};
}

TEST(Smoluchowski, CoulombAsNestedOpenDxMapsWithAFarFieldTail) {
  const double a = -2.0;
  const std::string directory = testing::scratch_directory("smoluchowski_dx");
  const auto maps = write_coulomb_maps(directory, a);
  // Beyond the coarse map (|x| > 6 Å) the charges' Coulomb field takes over.
  const GridPotential potential = GridPotential::read(maps, coulomb_with_strength(a));
  const double exact = coulomb_rate(a, target_radius, outer_radius);
  const auto result = solve_smoluchowski(standard_shell(), potential, parameters_with(2, 1, 1.0));
  const auto errors = report_convergence("Coulomb a = -2 A from nested OpenDX maps, P2", result, exact);
  // Trilinear interpolation at 0.05 Å costs about h² |φ''| / 8 ≈ 2e-4 kT at the target.
  EXPECT_LT(errors.back(), 0.005);

  // Without the tail, points beyond the maps are an error, not a silent zero.
  const GridPotential no_tail = GridPotential::read(maps, nullptr);
  EXPECT_THROW(solve_smoluchowski(standard_shell(), no_tail, parameters_with(1, 0, 1.0)), InputError);
}

TEST(Smoluchowski, PotentialMapsMustCoverTheReactivePatchAndBeFinite) {
  ScalarGrid small;
  small.spec.origin = Eigen::Vector3d::Constant(-1.0);
  small.spec.spacing = 0.5;
  small.spec.counts = {5, 5, 5};
  small.values.assign(small.spec.size(), 0.1);
  const GridPotential inside_target(std::vector<ScalarGrid>{small}, {"small.dx"}, coulomb_with_strength(1.0));
  try {
    solve_smoluchowski(standard_shell(), inside_target, parameters_with(1, 0, 1.0));
    FAIL() << "expected an error";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("reactive patch"), std::string::npos) << error.what();
  }
  small.values[7] = std::nan("");
  EXPECT_THROW(GridPotential(std::vector<ScalarGrid>{small}, {"nan.dx"}, nullptr), InputError);
}

TEST(Smoluchowski, CollinsKimballPartialReactivity) {
  // Series resistances: 1/k = (1/R − 1/b)/(4πD) + 1/(4πR²κ), exact for the shell.
  for (double kappa : {1e3, 1e4}) {
    SmoluchowskiParameters parameters = parameters_with(2, 1);
    parameters.reactivity_A_per_us[mesh_ids::first_active_site] = kappa;
    const double exact = 1.0 / (1.0 / no_potential_rate(target_radius, outer_radius) +
                                1.0 / (4 * M_PI * target_radius * target_radius * kappa));
    const auto result = solve_smoluchowski(standard_shell(), ZeroPotential(), parameters);
    const auto errors = report_convergence("Collins-Kimball kappa = " + std::to_string(kappa) + " A/us, P2", result, exact);
    EXPECT_LT(errors.back(), 0.005);
    EXPECT_FALSE(result.levels.back().sites[0].absorbing);
  }
}

TEST(Smoluchowski, FiniteOuterSphereCorrectionAgreesWithALargerSphereAndWithInfinity) {
  const double infinite = 4 * M_PI * diffusion * target_radius;
  const auto near = solve_smoluchowski(standard_shell(), ZeroPotential(), parameters_with(2, 0));
  const auto far = solve_smoluchowski(shell_path("far", 2 * outer_radius), ZeroPotential(), parameters_with(2, 0));
  const double raw_near = near.levels.back().total_A3_per_us, raw_far = far.levels.back().total_A3_per_us;
  const double corrected_near = near.levels.back().infinite_outer_A3_per_us;
  const double corrected_far = far.levels.back().infinite_outer_A3_per_us;
  std::printf("raw k: b = 8 A %.6g, b = 16 A %.6g; corrected %.6g, %.6g; 4 pi D R = %.6g\n", raw_near, raw_far,
              corrected_near, corrected_far, infinite);
  EXPECT_GT(raw_near / raw_far - 1.0, 0.1);  // the raw rates differ by (1/R − 1/16)/(1/R − 1/8) − 1 = 14%
  EXPECT_NEAR(corrected_near / corrected_far, 1.0, 0.005);
  EXPECT_NEAR(corrected_near / infinite, 1.0, 0.005);

  // The asymptotic Robin condition u' = (1 − u)/r has u = 1 − R/r as its exact solution.
  SmoluchowskiParameters robin = parameters_with(2, 0);
  robin.outer_condition = OuterBoundaryCondition::asymptotic_robin;
  const auto open = solve_smoluchowski(standard_shell(), ZeroPotential(), robin);
  std::printf("asymptotic Robin outer condition at b = 8 A: k = %.6g (rel. error %.2e)\n",
              open.levels.back().total_A3_per_us, std::abs(open.levels.back().total_A3_per_us / infinite - 1.0));
  EXPECT_NEAR(open.levels.back().total_A3_per_us / infinite, 1.0, 0.005);
}

// A patch inside a pocket sealed off from the bulk (here the cavity r < 1 inside a molecule
// shell 1 < r < 2) is reached by no ligand: its rate is exactly 0 (u = 1 everywhere the ligand
// can be), with its faces reported as sealed rather than an error.
TEST(Smoluchowski, APatchSealedOffFromTheBulkHasRateZero) {
  const std::string sealed = testing::write_sealed_cavity_mesh(
      testing::scratch_directory("smoluchowski_sealed") + "/sealed.msh", mesh_ids::first_active_site,
      mesh_ids::molecular_surface);
  const SmoluchowskiResult result = solve_smoluchowski(sealed, ZeroPotential(), parameters_with(1, 0));
  const RateLevel& level = result.levels.back();
  ASSERT_EQ(level.sites.size(), 1u);
  EXPECT_EQ(level.sites[0].boundary_id, mesh_ids::first_active_site);
  EXPECT_GT(level.sites[0].sealed_faces, 0u);
  EXPECT_EQ(level.sites[0].area_A2, 0.0);
  EXPECT_EQ(level.sites[0].rate_A3_per_us, 0.0);
  EXPECT_EQ(level.total_A3_per_us, 0.0);
  EXPECT_EQ(level.infinite_outer_A3_per_us, 0.0);
  EXPECT_GT(result.dropped_cavity_tetrahedra, 0u);
}

TEST(Smoluchowski, MeshWithoutReactivePatchOrWithBadParametersIsAClearError) {
  const std::string reflective_only = shell_path("reflective", outer_radius, mesh_ids::molecular_surface);
  try {
    solve_smoluchowski(reflective_only, ZeroPotential(), parameters_with(1, 0));
    FAIL() << "expected an error";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("no reactive patch"), std::string::npos) << error.what();
  }
  SmoluchowskiParameters bad = parameters_with(3, 0);
  EXPECT_THROW(solve_smoluchowski(standard_shell(), ZeroPotential(), bad), InputError);
  bad = parameters_with(1, 0);
  bad.diffusion_A2_per_us = -1;
  EXPECT_THROW(solve_smoluchowski(standard_shell(), ZeroPotential(), bad), InputError);
  bad = parameters_with(1, 0);
  bad.reactivity_A_per_us[mesh_ids::outer_boundary] = 1.0;
  EXPECT_THROW(solve_smoluchowski(standard_shell(), ZeroPotential(), bad), InputError);
}

TEST(Smoluchowski, MesherOutputInMemoryAndThroughGmshGiveTheSphereRate) {
  // A reactive sphere and the outer sphere as the mesher's own geodesic spheres, meshed by TetGen
  // with the molecule region inside: the solver drops it and curves both spheres.
  const TriangleMesh target = geodesic_sphere(Eigen::Vector3d::Zero(), target_radius, 0.5);
  const TriangleMesh outer = geodesic_sphere(Eigen::Vector3d::Zero(), outer_radius, 1.6);
  const TetMesh mesh = tetgen_volume_mesh(target, std::vector<int>(target.triangles.size(), mesh_ids::first_active_site),
                                          outer, TetgenOptions());
  const std::string path = testing::scratch_directory("smoluchowski_tetgen") + "/spheres.msh";
  write_tet_msh(path, mesh);
  const auto in_memory = solve_smoluchowski(tagged_tetrahedra(mesh), "in-memory mesh", ZeroPotential(), parameters_with(2, 0));
  const auto from_file = solve_smoluchowski(path, ZeroPotential(), parameters_with(2, 0));
  const double exact = no_potential_rate(target_radius, outer_radius);
  report_convergence("TetGen spheres in memory, P2", in_memory, exact);
  EXPECT_EQ(in_memory.curved_boundaries.size(), 2u);
  EXPECT_NEAR(in_memory.levels.back().total_A3_per_us / exact, 1.0, 0.005);
  EXPECT_NEAR(from_file.levels.back().total_A3_per_us / in_memory.levels.back().total_A3_per_us, 1.0, 1e-9);
}

// Run under `mpirun -np 2`: the distributed solve gives each rank's own serial answer.
TEST(SmoluchowskiMpi, DistributedRateEqualsTheSerialRate) {
  // One rank writes the mesh; the others wait for the whole file. The ranks are processes of
  // their own, so the folder is named here rather than per process.
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  const std::string path =
      (std::filesystem::temp_directory_path() / "molmesh-test-smoluchowski_mpi" / "shell.msh").string();
  if (rank == 0) {
    std::filesystem::create_directories(std::filesystem::path(path).parent_path());
    const std::string partial = testing::write_shell_mesh(path + ".partial.msh", testing::ShellMesh{
        target_radius, outer_radius, 0.7, 0.25 * outer_radius, mesh_ids::first_active_site, false, true});
    std::filesystem::rename(partial, path);
  }
  MPI_Barrier(MPI_COMM_WORLD);
  const auto potential = coulomb_with_strength(-2.0);
  const auto parameters = parameters_with(2, 0, 1.0);
  const auto distributed = solve_smoluchowski(path, *potential, parameters, MPI_COMM_WORLD);
  const auto serial = solve_smoluchowski(path, *potential, parameters, MPI_COMM_SELF);
  std::printf("%zu ranks: k = %.10g, serial k = %.10g (%u and %u iterations)\n", distributed.mpi_ranks,
              distributed.levels.back().total_A3_per_us, serial.levels.back().total_A3_per_us,
              distributed.levels.back().iterations, serial.levels.back().iterations);
  EXPECT_NEAR(distributed.levels.back().total_A3_per_us / serial.levels.back().total_A3_per_us, 1.0, 1e-7);
}

}  // namespace
}  // namespace molmesh
