// meshmatch — a minimal parallel loop over std::thread (pthreads in the WASM build).
#pragma once

#include <algorithm>
#include <atomic>
#include <exception>
#include <thread>
#include <vector>

namespace meshmatch {

// A process-wide cap on the threads of parallel_for (0 = none). Embedders whose threads come
// from a fixed pool (the WASM build: pthreads are pre-started Web Workers, and a thread
// beyond the pool would only start after the caller yields, i.e. never while it joins) set
// it to the pool size once at start-up.
inline std::atomic<int>& max_threads_cap() {
  static std::atomic<int> cap{0};
  return cap;
}
inline void set_max_threads(int n) { max_threads_cap().store(n); }

// Threads to use when the caller says 0: the hardware concurrency (at least 1), capped.
inline int default_threads() {
  int n = std::max(1u, std::thread::hardware_concurrency());
  const int cap = max_threads_cap().load();
  return cap > 0 ? std::min(n, cap) : n;
}

// Calls body(i) for i in [0, count) on up to `threads` threads (0 = default_threads()),
// handing out indices dynamically. The first exception thrown by a body is rethrown.
template <class Body>
void parallel_for(int count, int threads, Body body) {
  if (threads <= 0) threads = default_threads();
  if (max_threads_cap().load() > 0) threads = std::min(threads, max_threads_cap().load());
  threads = std::min(threads, count);
  if (threads <= 1) {
    for (int i = 0; i < count; ++i) body(i);
    return;
  }
  std::atomic<int> next{0};
  std::exception_ptr error;
  std::atomic<bool> failed{false};
  auto worker = [&]() {
    for (;;) {
      const int i = next.fetch_add(1);
      if (i >= count || failed.load()) return;
      try {
        body(i);
      } catch (...) {
        if (!failed.exchange(true)) error = std::current_exception();
        return;
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (auto& th : pool) th.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace meshmatch
