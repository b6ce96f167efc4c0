#pragma once
// Deterministic thread parallelism. Work is cut into fixed chunks whose boundaries do not depend
// on the thread count, and every chunk writes only its own outputs, so results are bitwise
// identical whatever the number of threads.

#include <cstddef>
#include <functional>

namespace molmesh {

// Number of worker threads to use for a request of `requested` (0 = all hardware threads).
int resolve_thread_count(int requested);

// Calls body(begin, end) for consecutive chunks [begin, end) of [0, n) of at most `chunk` items,
// on up to `threads` threads. Exceptions thrown by body are rethrown on the calling thread
// (the first one by chunk order).
void parallel_for_chunks(std::size_t n, std::size_t chunk, int threads,
                         const std::function<void(std::size_t, std::size_t)>& body);

}  // namespace molmesh
