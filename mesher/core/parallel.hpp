#pragma once
// Deterministic thread parallelism. Work is cut into fixed chunks whose boundaries do not depend
// on the thread count, and every chunk writes only its own outputs, so results are bitwise
// identical whatever the number of threads.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

namespace molmesh {

// Number of worker threads to use for a request of `requested` (0 = all hardware threads).
int resolve_thread_count(int requested);

// Calls body(begin, end) for consecutive chunks [begin, end) of [0, n) of at most `chunk` items,
// on up to `threads` threads. Exceptions thrown by body are rethrown on the calling thread
// (the first one by chunk order).
void parallel_for_chunks(std::size_t n, std::size_t chunk, int threads,
                         const std::function<void(std::size_t, std::size_t)>& body);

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
