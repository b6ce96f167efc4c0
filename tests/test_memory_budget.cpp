// Work that would not fit in memory is refused up front, naming the estimate and the fix.

#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "mesher/core/error.hpp"
#include "mesher/core/memory_budget.hpp"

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

}  // namespace
}  // namespace molmesh
