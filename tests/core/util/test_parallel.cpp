// parallel_for and ThreadTeam (core/include/meshmatch/util/parallel.h): every index once, the
// first error rethrown, loops nested in the threads they start run serially, caps honoured.
#include <catch2/catch.hpp>

#include <atomic>
#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>
#include <vector>

#include <meshmatch/util/parallel.h>

using namespace meshmatch;

TEST_CASE("parallel_for and ThreadTeam: each index once, errors rethrown, nested loops serial off the caller", "[util]") {
  const std::thread::id caller = std::this_thread::get_id();
  for (int threads : {1, 2, 3}) {
    INFO("threads " << threads);
    ThreadTeam team(threads);
    CHECK(team.size() == threads);
    for (int round = 0; round < 20; ++round) {  // many short loops on the same threads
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
      team.parallel_for(97, body);
      for (const auto& h : hits) CHECK(h.load() == 1);
      CHECK(ids.size() <= static_cast<std::size_t>(threads));
      CHECK(nested_wide.load() == 0);
      for (auto& h : hits) h.store(0);
      parallel_for(97, threads, body);
      for (const auto& h : hits) CHECK(h.load() == 1);
      CHECK(nested_wide.load() == 0);
    }
    auto boom = [](int i) {
      if (i == 13) throw std::runtime_error("thirteen");
    };
    CHECK_THROWS_WITH(team.parallel_for(50, boom), "thirteen");
    CHECK_THROWS_WITH(parallel_for(50, threads, boom), "thirteen");
    // the team still works after an error
    std::atomic<int> sum{0};
    team.parallel_for(10, [&](int i) { sum.fetch_add(i); });
    CHECK(sum.load() == 45);
  }
  // The calling thread's cap limits both.
  {
    const ScopedCallingThreadCap one(1);
    CHECK(default_threads() == 1);
    ThreadTeam team(4);
    CHECK(team.size() == 1);
  }
  CHECK(calling_thread_cap() == 0);
}
