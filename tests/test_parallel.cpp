#include <gtest/gtest.h>

#include <stdexcept>
#include <vector>

#include "mesher/core/parallel.hpp"

namespace molmesh {
namespace {

TEST(ParallelForChunks, VisitsEveryIndexExactlyOnceForAnyThreadCount) {
  for (int threads : {1, 2, 3, 8})
    for (std::size_t n : {0u, 1u, 7u, 1000u}) {
      std::vector<int> visits(n, 0);
      parallel_for_chunks(n, 3, threads, [&](std::size_t b, std::size_t e) {
        for (std::size_t i = b; i < e; ++i) ++visits[i];
      });
      for (int v : visits) ASSERT_EQ(v, 1);
    }
}

TEST(ParallelForChunks, RethrowsTheFirstFailingChunksException) {
  EXPECT_THROW(parallel_for_chunks(100, 10, 2,
                                   [](std::size_t b, std::size_t) {
                                     if (b >= 50) throw std::runtime_error("chunk failed");
                                   }),
               std::runtime_error);
}

}  // namespace
}  // namespace molmesh
