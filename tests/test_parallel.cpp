#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdint>
#include <utility>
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

TEST(ParallelSort, GivesStdSortsOrderAcrossRunsAndRounds) {
  // Sizes around the run length (65,536) and its multiples, so that some merges have a short
  // or missing right half.
  for (const std::size_t n : {std::size_t(0), std::size_t(1000), std::size_t(65536), std::size_t(65537),
                              std::size_t(200000), std::size_t(300001)}) {
    std::vector<std::pair<std::uint64_t, std::uint32_t>> values(n);
    std::uint64_t state = 12345;
    for (std::size_t i = 0; i < n; ++i) {
      state = state * 6364136223846793005ull + 1442695040888963407ull;
      values[i] = {state >> 50, std::uint32_t(i)};  // many equal keys, told apart by the index
    }
    std::vector<std::pair<std::uint64_t, std::uint32_t>> expected = values;
    std::sort(expected.begin(), expected.end());
    for (int threads : {1, 2, 3}) {
      std::vector<std::pair<std::uint64_t, std::uint32_t>> sorted = values;
      parallel_sort(sorted, threads);
      ASSERT_EQ(sorted, expected) << n << " values, " << threads << " threads";
    }
  }
}

// Items 0 .. rows*cols-1 of a grid in a scrambled order, each conflicting with its grid
// neighbours (and diagonals) that come before it in that order.
struct GridSweep {
  int rows, cols;
  std::vector<int> cell_of_item, item_of_cell;
  EarlierConflicts conflicts;
  GridSweep(int rows_, int cols_) : rows(rows_), cols(cols_) {
    const int n = rows * cols;
    for (int k = 0; k < n; ++k) cell_of_item.push_back(int((std::int64_t(k) * 7919) % n));  // 7919 prime
    item_of_cell.assign(std::size_t(n), 0);
    for (int i = 0; i < n; ++i) item_of_cell[std::size_t(cell_of_item[std::size_t(i)])] = i;
    for (int i = 0; i < n; ++i) {
      for (const int j : neighbours(cell_of_item[std::size_t(i)]))
        if (item_of_cell[std::size_t(j)] < i) conflicts.earlier.push_back(std::uint32_t(item_of_cell[std::size_t(j)]));
      conflicts.offsets.push_back(conflicts.earlier.size());
    }
  }
  std::vector<int> neighbours(int cell) const {
    std::vector<int> out;
    const int r = cell / cols, c = cell % cols;
    for (int dr = -1; dr <= 1; ++dr)
      for (int dc = -1; dc <= 1; ++dc)
        if ((dr || dc) && r + dr >= 0 && r + dr < rows && c + dc >= 0 && c + dc < cols)
          out.push_back((r + dr) * cols + c + dc);
    return out;
  }
  // One Gauss-Seidel step of item i: its cell becomes a nonlinear mix of its neighbours.
  void relax(std::vector<double>& value, std::size_t i) const {
    const int cell = cell_of_item[i];
    double sum = 0.0;
    for (const int j : neighbours(cell)) sum += std::sin(value[std::size_t(j)]) + 0.1 * double(j % 7);
    value[std::size_t(cell)] = 0.5 * value[std::size_t(cell)] + sum / 3.0;
  }
};

TEST(ParallelInConflictOrder, GivesTheSerialSweepsResultBitForBitForAnyThreadCount) {
  const GridSweep grid(60, 70);
  std::vector<double> serial(std::size_t(grid.rows * grid.cols));
  for (std::size_t c = 0; c < serial.size(); ++c) serial[c] = std::cos(double(c));
  const std::vector<double> start = serial;
  for (int sweep = 0; sweep < 3; ++sweep)
    for (std::size_t i = 0; i < serial.size(); ++i) grid.relax(serial, i);
  for (int threads : {1, 2, 3, 8}) {
    std::vector<double> value = start;
    for (int sweep = 0; sweep < 3; ++sweep)
      parallel_in_conflict_order(grid.conflicts, threads, [&](std::size_t i) { grid.relax(value, i); });
    ASSERT_EQ(value, serial) << threads << " threads";
  }
}

TEST(ParallelInConflictOrder, NeverRunsTwoConflictingItemsAtOnceAndRunsEachOnce) {
  const GridSweep grid(40, 40);
  std::vector<std::atomic<int>> busy(std::size_t(grid.rows * grid.cols)), runs(busy.size());
  std::atomic<int> overlaps{0};
  parallel_in_conflict_order(grid.conflicts, 4, [&](std::size_t i) {
    const int cell = grid.cell_of_item[i];
    busy[std::size_t(cell)] = 1;
    for (volatile int spin = 0; spin < 200; spin = spin + 1) {
    }
    for (const int j : grid.neighbours(cell)) overlaps += busy[std::size_t(j)].load();
    busy[std::size_t(cell)] = 0;
    ++runs[i];
  });
  EXPECT_EQ(overlaps.load(), 0);
  for (const auto& r : runs) ASSERT_EQ(r.load(), 1);
}

TEST(ParallelInConflictOrder, RethrowsAFailingItemsException) {
  const GridSweep grid(30, 30);
  for (int threads : {1, 2})
    EXPECT_THROW(parallel_in_conflict_order(grid.conflicts, threads,
                                            [](std::size_t i) {
                                              if (i == 500) throw std::runtime_error("item failed");
                                            }),
                 std::runtime_error);
}

}  // namespace
}  // namespace molmesh
