#pragma once
// Deterministic thread parallelism. Work is cut into fixed chunks whose boundaries do not depend
// on the thread count, and every chunk writes only its own outputs, so results are bitwise
// identical whatever the number of threads.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <utility>
#include <vector>

namespace molmesh {

// Number of worker threads to use for a request of `requested` (0 = all hardware threads).
int resolve_thread_count(int requested);

// Calls body(begin, end) for consecutive chunks [begin, end) of [0, n) of at most `chunk` items,
// on up to `threads` threads. Exceptions thrown by body are rethrown on the calling thread
// (the first one by chunk order).
void parallel_for_chunks(std::size_t n, std::size_t chunk, int threads,
                         const std::function<void(std::size_t, std::size_t)>& body);

// Sorts `values` by operator< on up to `threads` threads: runs of a fixed length are sorted
// apart, then merged pairwise, round by round. The result depends only on the input; where no
// two values are equivalent (a strict total order) it is std::sort's.
template <class T>
void parallel_sort(std::vector<T>& values, int threads) {
  constexpr std::size_t run = std::size_t(1) << 16;
  const std::size_t n = values.size();
  if (n <= run) {
    std::sort(values.begin(), values.end());
    return;
  }
  parallel_for_chunks(n, run, threads, [&](std::size_t begin, std::size_t end) {
    std::sort(values.begin() + std::ptrdiff_t(begin), values.begin() + std::ptrdiff_t(end));
  });
  std::vector<T> merged(n);
  for (std::size_t width = run; width < n; width *= 2) {
    const std::size_t pairs = (n + 2 * width - 1) / (2 * width);
    parallel_for_chunks(pairs, 1, threads, [&](std::size_t first_pair, std::size_t end_pair) {
      for (std::size_t p = first_pair; p < end_pair; ++p) {
        const std::size_t lo = p * 2 * width, mid = std::min(n, lo + width), hi = std::min(n, lo + 2 * width);
        std::merge(values.begin() + std::ptrdiff_t(lo), values.begin() + std::ptrdiff_t(mid),
                   values.begin() + std::ptrdiff_t(mid), values.begin() + std::ptrdiff_t(hi),
                   merged.begin() + std::ptrdiff_t(lo));
      }
    });
    values.swap(merged);
  }
}

// Which earlier items each item of a sequence conflicts with: earlier[offsets[i] .. offsets[i+1])
// are the items j < i that item i conflicts with, for example two vertices of a mesh whose
// moves read each other's positions.
struct EarlierConflicts {
  std::vector<std::size_t> offsets{0};
  std::vector<std::uint32_t> earlier;
  std::size_t size() const { return offsets.size() - 1; }
};

// Calls body(i) for every item i of the sequence that `conflicts` describes, each after every
// earlier item it conflicts with and never at the same time as one; items that do not conflict
// may run at once on up to `threads` threads. So a body that shares state only with the items it
// conflicts with (a Gauss-Seidel sweep whose item i reads and writes the neighbours it names)
// gives the result of the loop for i = 0, 1, ... in that order, whatever the thread count.
// Exceptions thrown by body stop the run and the one of the lowest item is rethrown on the
// calling thread.
void parallel_in_conflict_order(const EarlierConflicts& conflicts, int threads,
                                const std::function<void(std::size_t)>& body);

}  // namespace molmesh
