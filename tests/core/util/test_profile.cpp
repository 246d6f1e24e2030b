// Profile / ProfileTimer (core/include/meshmatch/util/profile.h).
#include <catch2/catch.hpp>

#include <thread>
#include <vector>

#include <meshmatch/util/profile.h>

using namespace meshmatch;

TEST_CASE("profile: entries in order of first appearance, summed with their counts, from any thread", "[util]") {
  Profile p;
  p.add("b", 1.0);
  p.add("a", 0.5);
  p.add("b", 0.25);
  std::vector<std::thread> ts;
  for (int t = 0; t < 4; ++t)
    ts.emplace_back([&]() {
      for (int i = 0; i < 1000; ++i) p.add("c", 0.001);
    });
  for (auto& t : ts) t.join();
  const std::vector<ProfileEntry> e = p.entries();
  REQUIRE(e.size() == 3);
  CHECK(e[0].name == "b");
  CHECK(e[0].seconds == Approx(1.25));
  CHECK(e[0].count == 2);
  CHECK(e[1].name == "a");
  CHECK(e[1].count == 1);
  CHECK(e[2].name == "c");
  CHECK(e[2].count == 4000);
  CHECK(e[2].seconds == Approx(4.0));
  {
    ProfileTimer t(&p, "timed");
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  {
    ProfileTimer t(&p, "timed");
    t.stop();
    t.stop();  // once only
  }
  {
    ProfileTimer none(nullptr, "nowhere");  // records nothing
  }
  const std::vector<ProfileEntry> f = p.entries();
  REQUIRE(f.size() == 4);
  CHECK(f[3].name == "timed");
  CHECK(f[3].count == 2);
  CHECK(f[3].seconds >= 0.019);
  p.clear();
  CHECK(p.entries().empty());
}
