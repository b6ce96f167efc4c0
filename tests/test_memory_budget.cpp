// Work that would not fit in memory is refused up front, naming the estimate and the fix.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <string>

#include "mesher/core/error.hpp"
#include "mesher/core/memory_budget.hpp"
#include "mesher/volume/regular_grid.hpp"

namespace molmesh {
namespace {

class MemoryLimit {  // sets MOLMESH_MEMORY_LIMIT_GB for one scope
 public:
  explicit MemoryLimit(const char* gb) { setenv("MOLMESH_MEMORY_LIMIT_GB", gb, 1); }
  ~MemoryLimit() { unsetenv("MOLMESH_MEMORY_LIMIT_GB"); }
};

TEST(MemoryBudget, RefusesAnEstimateAboveTheLimitWithTheFiguresAndTheFix) {
  const MemoryLimit limit("2");
  EXPECT_DOUBLE_EQ(available_memory_bytes(), 2e9);
  EXPECT_NO_THROW(check_memory_budget("the grid", 1.9e9, "basis", "fix"));
  try {
    check_memory_budget("the grid", grid_bytes(std::size_t(400) * 1000 * 1000), "4e8 grid points", "use a coarser spacing");
    FAIL() << "expected a refusal";
  } catch (const InputError& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find("the grid needs about 3.6 GB (4e8 grid points)"), std::string::npos) << message;
    EXPECT_NE(message.find("only 2 GB are available; use a coarser spacing"), std::string::npos) << message;
  }
}

TEST(MemoryBudget, WithoutALimitUsesTheMachinesAvailableMemory) {
  unsetenv("MOLMESH_MEMORY_LIMIT_GB");
  const double available = available_memory_bytes();
  EXPECT_GT(available, 1e8);
  EXPECT_LT(available, 1e15);
}

TEST(MemoryBudget, ABadLimitIsAClearError) {
  const MemoryLimit limit("lots");
  EXPECT_THROW(available_memory_bytes(), InputError);
}

TEST(MemoryBudget, VolumeEstimateScalesWithTheSurfaceAndTheRegions) {
  // mache.pqr at 1 Å: 27,621 surface vertices gave 593,234 tetrahedra with both regions meshed.
  EXPECT_NEAR(estimated_tetrahedra(27621, true) / 593234.0, 1.0, 0.05);
  EXPECT_LT(estimated_tetrahedra(27621, false), 0.6 * estimated_tetrahedra(27621, true));
  EXPECT_DOUBLE_EQ(volume_mesh_bytes(1e6), 5e8);
}

// The grid of f(x) = r^2 - |x|^2 at spacing h over [-extent, extent]^3.
ScalarGrid ball_grid(double r, double h, double extent) {
  ScalarGrid grid;
  grid.spec.origin = Eigen::Vector3d::Constant(-extent);
  grid.spec.spacing = h;
  const std::size_t n = std::size_t(std::llround(2.0 * extent / h)) + 1;
  grid.spec.counts = {n, n, n};
  grid.values.resize(grid.spec.size());
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < n; ++j)
      for (std::size_t k = 0; k < n; ++k)
        grid.values[grid.spec.index(i, j, k)] = r * r - grid.spec.point(i, j, k).squaredNorm();
  return grid;
}

TEST(MemoryBudget, AVolumeBoundAddsSeveralTimesTheFewestTetrahedraThatFillTheRegion) {
  // No mesh of 1e6 Å³ in tetrahedra of at most 10 Å³ has fewer than 1e5 of them.
  EXPECT_GE(tetrahedra_for_volume_bound(1e6, 10.0), 1e5);
  EXPECT_LE(tetrahedra_for_volume_bound(1e6, 10.0), 1e6);
}

// The edges of a sampled grid whose ends lie on either side of `isovalue`.
std::size_t crossing_edges(const ScalarGrid& grid, double isovalue) {
  return sign_change_edges(grid.spec, inside_signs(grid, isovalue));
}

TEST(IsovalueCrossingEdges, OneInsideSampleHasSixCrossingsAndTheIsovalueCountsAsInside) {
  const ScalarGrid grid = ball_grid(0.5, 1.0, 1.0);  // 3 x 3 x 3, only the centre at r^2 > 0
  EXPECT_EQ(crossing_edges(grid, 0.0), 6u);
  EXPECT_EQ(crossing_edges(grid, 0.25), 6u);   // the centre's value is the isovalue
  EXPECT_EQ(crossing_edges(grid, 0.2501), 0u);  // nothing inside
  EXPECT_EQ(crossing_edges(grid, -1e9), 0u);   // everything inside
}

TEST(IsovalueCrossingEdges, ASpheresAreSixPiRSquaredOverHSquared) {
  // Each axis-parallel line of samples through the ball crosses its sphere twice, and about
  // pi r^2 / h^2 lines of each of the three directions pass through it.
  const double r = 10.0, h = 0.25;
  const ScalarGrid grid = ball_grid(r, h, 12.0);
  EXPECT_NEAR(double(crossing_edges(grid, 0.0)) / (6.0 * M_PI * r * r / (h * h)), 1.0, 0.005);
}

}  // namespace
}  // namespace molmesh
