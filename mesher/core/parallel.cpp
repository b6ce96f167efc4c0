#include "mesher/core/parallel.hpp"

#include <algorithm>
#include <atomic>
#include <exception>
#include <system_error>
#include <thread>
#include <vector>

namespace molmesh {

int resolve_thread_count(int requested) {
  if (requested > 0) return requested;
  const unsigned hardware = std::thread::hardware_concurrency();
  return hardware == 0 ? 1 : static_cast<int>(hardware);
}

void parallel_for_chunks(std::size_t n, std::size_t chunk, int threads,
                         const std::function<void(std::size_t, std::size_t)>& body) {
  if (n == 0) return;
  chunk = std::max<std::size_t>(chunk, 1);
  const std::size_t chunk_count = (n + chunk - 1) / chunk;
  const auto worker_count =
      static_cast<std::size_t>(std::min<std::size_t>(resolve_thread_count(threads), chunk_count));

  std::vector<std::exception_ptr> errors(chunk_count);
  std::atomic<std::size_t> next{0};
  auto work = [&] {
    for (std::size_t c = next++; c < chunk_count; c = next++) {
      try {
        body(c * chunk, std::min(n, (c + 1) * chunk));
      } catch (...) {
        errors[c] = std::current_exception();
      }
    }
  };

  std::vector<std::thread> pool;
  pool.reserve(worker_count > 0 ? worker_count - 1 : 0);
  try {
    for (std::size_t t = 1; t < worker_count; ++t) pool.emplace_back(work);
  } catch (const std::system_error&) {
    // Fewer threads than asked for (process limits): the ones started, and this one, do it all.
  }
  work();
  for (auto& thread : pool) thread.join();

  for (const auto& error : errors)
    if (error) std::rethrow_exception(error);
}

}  // namespace molmesh
