#include <meshmatch/matcher/match_batch.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <exception>
#include <limits>
#include <system_error>
#include <thread>
#include <vector>

#include <meshmatch/util/error.h>
#include <meshmatch/util/parallel.h>

namespace meshmatch {

namespace {

// Jobs [from, to) of `count` on the calling thread, each match with options.threads.
void run_one_after_the_other(std::size_t from, std::size_t to, std::size_t count, const MatchOptions& options,
                             const std::function<void(std::size_t, const MatchOptions&)>& job,
                             const std::function<bool(double)>& progress) {
  for (std::size_t k = from; k < to; ++k) {
    MatchOptions mo = options;
    mo.progress = [&, k](MatchStage st, double f) {
      return !progress || progress((static_cast<double>(k) + (static_cast<int>(st) + f) / kMatchStages) / static_cast<double>(count));
    };
    job(k, mo);
  }
}

}  // namespace

int run_match_batch(std::size_t count, const MatchOptions& options, const std::function<void(std::size_t, const MatchOptions&)>& job,
                    const std::function<long long(std::size_t)>& vertices, const std::function<bool(double)>& progress,
                    const MatchBatchOptions& batch) {
  if (count == 0) return 0;
  if (batch.concurrent < 0) throw Error(ErrorKind::Usage, "concurrent matches must be ≥ 0");
  int threads = batch.concurrent > 0 ? batch.concurrent : (options.threads > 0 ? options.threads : default_threads());
  if (threads_cap() > 0) threads = std::min(threads, threads_cap());
  threads = static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(std::max(threads, 1)), count));
  for (std::size_t k = 0; k < count && threads > 1; ++k)
    if (vertices && vertices(k) > batch.concurrent_max_vertices) threads = 1;
  if (threads <= 1) {
    run_one_after_the_other(0, count, count, options, job, progress);
    return 1;
  }
  // count mod threads jobs first, one after the other on every thread: run side by side at the
  // end they would leave threads idle while the last ones finish (9 jobs on 2 threads: the
  // ninth alone on one thread). The rest in rounds of `threads`, one thread each.
  const std::size_t first = count % static_cast<std::size_t>(threads);
  run_one_after_the_other(0, first, count, options, job, progress);

  std::vector<std::atomic<double>> fraction(count);
  for (auto& f : fraction) f.store(0.0);
  std::vector<std::exception_ptr> errors(count);
  std::atomic<std::size_t> next{first};
  std::atomic<long long> failed{std::numeric_limits<long long>::max()};  // the lowest job index that failed
  std::atomic<bool> cancel{false};
  std::atomic<int> running{0};
  auto worker = [&]() {
    const ScopedCallingThreadCap one(1);  // nothing a job calls starts threads of its own
    for (;;) {
      const std::size_t k = next.fetch_add(1);
      if (k >= count || cancel.load() || static_cast<long long>(k) > failed.load()) break;
      MatchOptions mo = options;
      mo.threads = 1;
      mo.progress = [&, k](MatchStage st, double f) {
        fraction[k].store(std::min(1.0, (static_cast<int>(st) + f) / kMatchStages));
        return !cancel.load() && static_cast<long long>(k) < failed.load();
      };
      try {
        job(k, mo);
        fraction[k].store(1.0);
      } catch (...) {
        errors[k] = std::current_exception();
        long long seen = failed.load();
        while (static_cast<long long>(k) < seen && !failed.compare_exchange_weak(seen, static_cast<long long>(k))) {
        }
      }
    }
    running.fetch_sub(1);
  };

  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) {
    running.fetch_add(1);
    try {
      pool.emplace_back(worker);
    } catch (const std::system_error&) {
      running.fetch_sub(1);
      break;
    }
  }
  if (pool.empty()) {
    run_one_after_the_other(first, count, count, options, job, progress);
    return 1;
  }
  auto stop = [&]() {
    cancel.store(true);
    for (auto& th : pool) th.join();
  };
  double reported = 0;
  try {
    while (running.load() > 0) {
      if (progress) {
        double sum = 0;
        for (const auto& f : fraction) sum += f.load();
        reported = std::max(reported, (static_cast<double>(first) + sum) / static_cast<double>(count));
        if (!progress(reported)) {
          stop();
          throw Error(ErrorKind::Cancelled, "matching cancelled");
        }
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  } catch (...) {
    if (!cancel.load()) stop();
    throw;
  }
  for (auto& th : pool) th.join();
  if (failed.load() != std::numeric_limits<long long>::max()) std::rethrow_exception(errors[static_cast<std::size_t>(failed.load())]);
  return static_cast<int>(pool.size());
}

}  // namespace meshmatch
