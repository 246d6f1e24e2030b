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

// A cap for the calling thread only (0 = none), below the process-wide one: a thread that runs
// one job of a batch while others run theirs (match_batch.h) sets 1, so nothing it calls starts
// threads of its own (in the WASM build they would have to come from the same fixed pool).
inline int& calling_thread_cap() {
  thread_local int cap = 0;
  return cap;
}

// The cap in force on this thread: the smaller of the two (0 = none).
inline int threads_cap() {
  const int p = max_threads_cap().load(), t = calling_thread_cap();
  if (p > 0 && t > 0) return std::min(p, t);
  return p > 0 ? p : t;
}

// Sets calling_thread_cap for a scope.
class ScopedCallingThreadCap {
 public:
  explicit ScopedCallingThreadCap(int cap) : saved_(calling_thread_cap()) { calling_thread_cap() = cap; }
  ~ScopedCallingThreadCap() { calling_thread_cap() = saved_; }
  ScopedCallingThreadCap(const ScopedCallingThreadCap&) = delete;
  ScopedCallingThreadCap& operator=(const ScopedCallingThreadCap&) = delete;

 private:
  int saved_;
};

// Threads to use when the caller says 0: the hardware concurrency (at least 1), capped.
inline int default_threads() {
  int n = std::max(1u, std::thread::hardware_concurrency());
  const int cap = threads_cap();
  return cap > 0 ? std::min(n, cap) : n;
}

namespace detail {
// The indices [0, count) handed out one at a time to every thread that calls run(); after a
// body throws, no new index is handed out and the first error is kept for rethrow().
template <class Body>
struct LoopShare {
  LoopShare(int n, Body& b) : count(n), body(b) {}
  void run() {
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
  }
  void rethrow() const {
    if (error) std::rethrow_exception(error);
  }
  const int count;
  Body& body;
  std::atomic<int> next{0};
  std::exception_ptr error;
  std::atomic<bool> failed{false};
};
}  // namespace detail

// Calls body(i) for i in [0, count) on up to `threads` threads (0 = default_threads()),
// handing out indices dynamically. The first exception thrown by a body is rethrown. The
// threads it starts run their bodies under calling_thread_cap 1: a parallel loop inside one of
// them runs serially (in the WASM build nested threads come from the same fixed pool); the
// caller's own share may still start threads (its nested loops stay parallel, as before; with
// the cap on the caller too, one native FAUST 5k run peaked at 81 MB against 72).
template <class Body>
void parallel_for(int count, int threads, Body body) {
  if (threads <= 0) threads = default_threads();
  if (threads_cap() > 0) threads = std::min(threads, threads_cap());
  threads = std::min(threads, count);
  if (threads <= 1) {
    for (int i = 0; i < count; ++i) body(i);
    return;
  }
  detail::LoopShare<Body> share(count, body);
  // A thread per loop (not long-lived workers: measured, those kept each thread's exact-geodesic
  // scratch, +13–15 MB peak on a 5k pair, for no measurable speed-up, bench/README "Speed").
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t)
    pool.emplace_back([&]() {
      const ScopedCallingThreadCap nested(1);  // a parallel_for inside a body here runs serially
      share.run();
    });
  share.run();
  for (auto& th : pool) th.join();
  share.rethrow();
}

}  // namespace meshmatch
