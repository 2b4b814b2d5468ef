// A minimal parallel loop over index chunks on std::thread (no global pool, no global state).
// Header-only (target texsal::util): any module may use it without linking Embree.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <exception>
#include <thread>
#include <vector>

namespace texsal {

/// Number of threads to use: `requested` if > 0, else the hardware concurrency (at least 1).
inline int resolve_threads(int requested) {
  if (requested > 0) return requested;
  const unsigned hw = std::thread::hardware_concurrency();
  return hw == 0 ? 1 : static_cast<int>(hw);
}

/// Calls fn(begin, end, thread_index) on contiguous chunks of [0, n) on `threads` threads
/// (thread_index < threads). Chunks are handed out dynamically in pieces of `grain` items. The
/// first exception thrown by fn is rethrown on the calling thread after all threads finish.
template <typename Fn>
void parallel_chunks(int64_t n, int threads, int64_t grain, Fn&& fn) {
  threads = std::max(1, threads);
  grain = std::max<int64_t>(1, grain);
  if (threads == 1 || n <= grain) {
    if (n > 0) fn(int64_t{0}, n, 0);
    return;
  }
  std::atomic<int64_t> next{0};
  std::vector<std::exception_ptr> errors(threads);
  auto worker = [&](int t) {
    try {
      for (;;) {
        const int64_t b = next.fetch_add(grain);
        if (b >= n) break;
        fn(b, std::min(n, b + grain), t);
      }
    } catch (...) {
      errors[t] = std::current_exception();
      next = n;
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker, t);
  worker(0);
  for (auto& th : pool) th.join();
  for (auto& e : errors)
    if (e) std::rethrow_exception(e);
}

/// Runs a() and b(), independent tasks, on two threads when `threads` > 1 (else a, then b),
/// through parallel_chunks: the first exception is rethrown after both threads finish.
template <typename A, typename B>
void parallel_invoke(int threads, A&& a, B&& b) {
  parallel_chunks(2, std::min(threads, 2), 1, [&](int64_t begin, int64_t end, int) {
    for (int64_t i = begin; i < end; ++i) {
      if (i == 0) {
        a();
      } else {
        b();
      }
    }
  });
}

}  // namespace texsal
