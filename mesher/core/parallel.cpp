#include "mesher/core/parallel.hpp"

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <exception>
#include <memory>
#include <mutex>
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

namespace {

// Below this many items a second thread costs more than it saves; the order is the same anyway.
constexpr std::size_t min_items_for_threads = 256;

}  // namespace

void parallel_in_conflict_order(const EarlierConflicts& conflicts, int threads,
                                const std::function<void(std::size_t)>& body) {
  const std::size_t n = conflicts.size();
  const auto worker_count = std::min<std::size_t>(std::size_t(resolve_thread_count(threads)), n);
  if (worker_count <= 1 || n < min_items_for_threads) {
    for (std::size_t i = 0; i < n; ++i) body(i);
    return;
  }
  // The later conflicts of each item, and how many earlier ones each still waits for.
  std::vector<std::size_t> later_offsets(n + 1, 0);
  for (const std::uint32_t j : conflicts.earlier) ++later_offsets[j + 1];
  for (std::size_t i = 0; i < n; ++i) later_offsets[i + 1] += later_offsets[i];
  std::vector<std::uint32_t> later(conflicts.earlier.size());
  {
    std::vector<std::size_t> cursor(later_offsets.begin(), later_offsets.end() - 1);
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t k = conflicts.offsets[i]; k < conflicts.offsets[i + 1]; ++k)
        later[cursor[conflicts.earlier[k]]++] = std::uint32_t(i);
  }
  std::unique_ptr<std::atomic<std::uint32_t>[]> waiting(new std::atomic<std::uint32_t>[n]);
  // Ready items, lowest last so that it is taken first: the sweep's front advances in order.
  std::vector<std::uint32_t> ready;
  for (std::size_t i = n; i-- > 0;) {
    const auto count = std::uint32_t(conflicts.offsets[i + 1] - conflicts.offsets[i]);
    waiting[i].store(count, std::memory_order_relaxed);
    if (count == 0) ready.push_back(std::uint32_t(i));
  }

  std::mutex mutex;
  std::condition_variable wake;
  std::atomic<std::size_t> finished{0};
  std::atomic<bool> failed{false};
  std::exception_ptr error;
  std::size_t error_item = n;

  auto work = [&] {
    std::vector<std::uint32_t> released;
    bool have_next = false;
    std::uint32_t item = 0;
    for (;;) {
      if (failed.load()) return;
      if (!have_next) {
        std::unique_lock<std::mutex> lock(mutex);
        wake.wait(lock, [&] { return failed || !ready.empty() || finished.load() == n; });
        if (failed || ready.empty()) return;
        item = ready.back();
        ready.pop_back();
      }
      try {
        body(item);
      } catch (...) {
        {
          std::lock_guard<std::mutex> lock(mutex);
          failed.store(true);
          if (item < error_item) {
            error_item = item;
            error = std::current_exception();
          }
        }
        wake.notify_all();
        return;
      }
      // The item's later conflicts that waited only for it are ready: one goes on here, the
      // others to whichever thread is free.
      have_next = false;
      released.clear();
      const std::uint32_t done = item;
      for (std::size_t k = later_offsets[done]; k < later_offsets[done + 1]; ++k)
        if (waiting[later[k]].fetch_sub(1, std::memory_order_acq_rel) == 1) {
          if (!have_next) {
            item = later[k];
            have_next = true;
          } else {
            released.push_back(later[k]);
          }
        }
      if (!released.empty()) {
        {
          std::lock_guard<std::mutex> lock(mutex);
          ready.insert(ready.end(), released.rbegin(), released.rend());
        }
        wake.notify_one();
      }
      if (finished.fetch_add(1) + 1 == n) {
        { std::lock_guard<std::mutex> lock(mutex); }
        wake.notify_all();
      }
    }
  };

  std::vector<std::thread> pool;
  try {
    for (std::size_t t = 1; t < worker_count; ++t) pool.emplace_back(work);
  } catch (const std::system_error&) {
    // Fewer threads than asked for: the ones started, and this one, do it all.
  }
  work();
  for (auto& thread : pool) thread.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace molmesh
