// parallel_for (core/include/meshmatch/util/parallel.h): every index once, the first error
// rethrown, loops nested in the threads it starts run serially, caps honoured.
#include <catch2/catch.hpp>

#include <atomic>
#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>
#include <vector>

#include <meshmatch/util/parallel.h>

using namespace meshmatch;

TEST_CASE("parallel_for: each index once, errors rethrown, nested loops serial off the caller", "[util]") {
  const std::thread::id caller = std::this_thread::get_id();
  for (int threads : {1, 2, 3}) {
    INFO("threads " << threads);
    for (int round = 0; round < 20; ++round) {
      std::vector<std::atomic<int>> hits(97);
      for (auto& h : hits) h.store(0);
      std::mutex mu;
      std::set<std::thread::id> ids;
      std::atomic<int> nested_wide{0};
      auto body = [&](int i) {
        hits[static_cast<std::size_t>(i)].fetch_add(1);
        {
          std::lock_guard<std::mutex> l(mu);
          ids.insert(std::this_thread::get_id());
        }
        if (std::this_thread::get_id() != caller) {
          std::set<std::thread::id> inner;
          std::mutex m;
          parallel_for(4, 0, [&](int) {
            std::lock_guard<std::mutex> l(m);
            inner.insert(std::this_thread::get_id());
          });
          if (inner.size() != 1) nested_wide.fetch_add(1);
        }
      };
      parallel_for(97, threads, body);
      for (const auto& h : hits) CHECK(h.load() == 1);
      CHECK(ids.size() <= static_cast<std::size_t>(threads));
      CHECK(nested_wide.load() == 0);
    }
    auto boom = [](int i) {
      if (i == 13) throw std::runtime_error("thirteen");
    };
    CHECK_THROWS_WITH(parallel_for(50, threads, boom), "thirteen");
  }
  // The calling thread's cap limits both.
  {
    const ScopedCallingThreadCap one(1);
    CHECK(default_threads() == 1);
    std::set<std::thread::id> ids;
    std::mutex m;
    parallel_for(8, 4, [&](int) {
      std::lock_guard<std::mutex> l(m);
      ids.insert(std::this_thread::get_id());
    });
    CHECK(ids.size() == 1);
  }
  CHECK(calling_thread_cap() == 0);
}
