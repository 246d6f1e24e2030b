// Several matches side by side (core/include/meshmatch/matcher/match_batch.h): each job on one
// thread with nothing it calls starting threads of its own, progress and cancellation from the
// calling thread only, the error a run one after the other would have met first, and the same
// maps as one after the other (the ensemble's initial matches).
#include <catch2/catch.hpp>

#include <atomic>
#include <chrono>
#include <mutex>
#include <set>
#include <thread>
#include <utility>

#include <meshmatch/ensemble/ensemble.h>
#include <meshmatch/matcher/match_batch.h>
#include <meshmatch/util/error.h>
#include <meshmatch/util/parallel.h>
#include "../shapes.h"

using namespace meshmatch;

namespace {

MatchBatchOptions at_once(int k) {
  MatchBatchOptions b;
  b.concurrent = k;
  return b;
}

// How many entries of two vertex-to-point maps are the same, bit for bit.
std::size_t same_points(const std::vector<SurfacePoint>& a, const std::vector<SurfacePoint>& b) {
  std::size_t same = 0;
  for (std::size_t v = 0; v < a.size() && v < b.size(); ++v)
    same += a[v].face == b[v].face && a[v].b[0] == b[v].b[0] && a[v].b[1] == b[v].b[1];
  return same;
}

}  // namespace

TEST_CASE("match batch: one thread per job, nothing nested, progress from the caller only", "[matcher][batch]") {
  const std::thread::id caller = std::this_thread::get_id();
  const std::size_t jobs = 4;
  std::vector<int> seen_threads(jobs, -1), inner_threads(jobs, -1), ran(jobs, 0), refused(jobs, 0);
  std::vector<std::thread::id> ran_on(jobs);
  std::mutex mu;
  std::vector<double> reports;
  std::set<std::thread::id> reporters;
  auto job = [&](std::size_t k, const MatchOptions& mo) {
    seen_threads[k] = mo.threads;
    std::set<std::thread::id> inner;
    std::mutex m;
    parallel_for(8, 0, [&](int) {  // threads 0 = default_threads(): must be 1 inside a batch
      std::lock_guard<std::mutex> l(m);
      inner.insert(std::this_thread::get_id());
    });
    inner_threads[k] = static_cast<int>(inner.size());
    for (int s = 0; s <= 10; ++s) {
      refused[k] += !mo.progress(MatchStage::Align, s / 10.0);  // (no Catch2 assertion off the main thread)
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    ran[k] = 1;
    ran_on[k] = std::this_thread::get_id();
  };
  auto progress = [&](double f) {
    std::lock_guard<std::mutex> l(mu);
    reports.push_back(f);
    reporters.insert(std::this_thread::get_id());
    return true;
  };
  const int used = run_match_batch(jobs, MatchOptions{}, job, {}, progress, at_once(2));
  CHECK(used == 2);
  for (std::size_t k = 0; k < jobs; ++k) {
    CHECK(ran[k] == 1);
    CHECK(refused[k] == 0);
    CHECK(seen_threads[k] == 1);
    CHECK(inner_threads[k] == 1);
    CHECK(ran_on[k] != caller);  // the caller only waits and reports
  }
  REQUIRE(!reports.empty());
  CHECK(reporters == std::set<std::thread::id>{caller});
  for (std::size_t i = 1; i < reports.size(); ++i) CHECK(reports[i] >= reports[i - 1]);
  CHECK(reports.back() <= 1.0);
  CHECK(calling_thread_cap() == 0);  // the caller's own cap untouched

  // One at a time: on the calling thread, with the options' threads, progress through the job.
  reports.clear();
  reporters.clear();
  MatchOptions two;
  two.threads = 2;
  CHECK(run_match_batch(jobs, two, job, {}, progress, at_once(1)) == 1);
  for (std::size_t k = 0; k < jobs; ++k) {
    CHECK(seen_threads[k] == 2);
    CHECK(ran_on[k] == caller);
  }
  CHECK(reporters == std::set<std::thread::id>{caller});
  CHECK(reports.back() == Approx((3 + 5.0 / 6) / 4));  // the last job at the end of its align stage
  // Large meshes: one at a time.
  auto big = [](std::size_t) { return 100000LL; };
  CHECK(run_match_batch(jobs, MatchOptions{}, job, big, progress, at_once(2)) == 1);
  // Five jobs on two threads: the fifth would end alone on one thread, so one job comes first,
  // on the calling thread with the options' threads, then two rounds of two.
  std::vector<int> seen5(5, -1);
  std::vector<std::thread::id> on5(5);
  auto job5 = [&](std::size_t k, const MatchOptions& mo) {
    seen5[k] = mo.threads;
    on5[k] = std::this_thread::get_id();
  };
  CHECK(run_match_batch(5, two, job5, {}, progress, at_once(2)) == 2);
  CHECK(seen5[0] == 2);
  CHECK(on5[0] == caller);
  for (std::size_t k = 1; k < 5; ++k) {
    CHECK(seen5[k] == 1);
    CHECK(on5[k] != caller);
  }
  CHECK_THROWS_AS(run_match_batch(jobs, MatchOptions{}, job, {}, progress, at_once(-1)), Error);
}

TEST_CASE("match batch: the first job's error in job order; a cancel stops every job", "[matcher][batch]") {
  // Four at once: job 3 fails at once, job 1 later; job 1's error is the one a run in order
  // meets first. Job 0 (before it) runs to its end, job 2 (after it) is cancelled, jobs 4 and 5
  // never start (8 jobs: a multiple of 4, so none runs first on its own).
  std::vector<std::atomic<int>> finished(8);
  for (auto& f : finished) f.store(0);
  auto job = [&](std::size_t k, const MatchOptions& mo) {
    if (k == 1) {
      std::this_thread::sleep_for(std::chrono::milliseconds(150));
      throw Error(ErrorKind::InvalidMesh, "job one");
    }
    if (k == 3) throw Error(ErrorKind::InvalidMesh, "job three");
    for (int s = 0; s < 40; ++s) {
      if (!mo.progress(MatchStage::Qap, s / 40.0)) throw Error(ErrorKind::Cancelled, "cancelled");
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    finished[k].store(1);
  };
  try {
    run_match_batch(8, MatchOptions{}, job, {}, [](double) { return true; }, at_once(4));
    FAIL("no error");
  } catch (const Error& e) {
    CHECK(std::string(e.what()) == "job one");
  }
  CHECK(finished[0].load() == 1);
  CHECK(finished[2].load() == 0);
  for (std::size_t k = 4; k < 8; ++k) CHECK(finished[k].load() == 0);

  // The caller cancels on its first report: every job stops, Cancelled comes out.
  for (auto& f : finished) f.store(0);
  auto slow = [&](std::size_t k, const MatchOptions& mo) {
    for (int s = 0; s < 2000; ++s) {
      if (!mo.progress(MatchStage::Qap, s / 2000.0)) throw Error(ErrorKind::Cancelled, "cancelled");
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    finished[k].store(1);
  };
  const auto t0 = std::chrono::steady_clock::now();
  try {
    run_match_batch(4, MatchOptions{}, slow, {}, [](double) { return false; }, at_once(2));
    FAIL("not cancelled");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::Cancelled);
  }
  CHECK(std::chrono::steady_clock::now() - t0 < std::chrono::seconds(3));  // not the 4 × 4 s of the jobs
  for (auto& f : finished) CHECK(f.load() == 0);
}

TEST_CASE("matcher: an ensemble's initial maps side by side (match batch) equal those one after the other", "[matcher][batch][ensemble]") {
  // Three ellipsoids (642 vertices; the second turned and scaled, the third with other axes):
  // two hub matches; the default consistent maps (the ring's one pair here, on simplified
  // copies of 300 vertices, then synchronized); all three pairs for the lowest-cycle-error hub.
  const auto [S, T] = test::ellipsoid_pair();
  Mesh U = S;
  U.V.col(0) *= 1.2;
  U.V.col(2) *= 0.9;
  for (const auto& [hub, neighbours] : {std::pair<int, int>{0, 0}, {0, 4}, {-1, 4}}) {
    INFO("hub " << hub << ", sync_neighbours " << neighbours);
    EnsembleBuildOptions o;
    o.hub = hub;
    o.sync_neighbours = neighbours;
    o.ring_max_vertices = 300;
    o.match = test::ellipsoid_match_options();
    o.match.second_neighbourhood = 0;  // one feature-set run (the cost of the test)
    o.optimization.iterations = 2;
    o.matches.concurrent = 1;
    const EnsembleModel a = build_ensemble({S, T, U}, o);
    CHECK(a.concurrent_matches == 1);
    o.matches.concurrent = 2;
    const EnsembleModel b = build_ensemble({S, T, U}, o);
    CHECK(b.concurrent_matches == 2);
    CHECK(b.hub == a.hub);
    CHECK(a.synchronization_changed.size() == (hub == 0 && neighbours == 0 ? 0u : 2u));
    CHECK(b.synchronization_changed == a.synchronization_changed);
    REQUIRE(b.initial_points.size() == a.initial_points.size());
    for (std::size_t i = 0; i < a.initial_points.size(); ++i) {
      REQUIRE(b.initial_points[i].size() == a.initial_points[i].size());
      for (std::size_t v = 0; v < a.initial_points[i].size(); ++v) {
        CHECK(b.initial_points[i][v].face == a.initial_points[i][v].face);
        CHECK(b.initial_points[i][v].b[0] == a.initial_points[i][v].b[0]);
        CHECK(b.initial_points[i][v].b[1] == a.initial_points[i][v].b[1]);
      }
    }
    CHECK(b.maps == a.maps);
    CHECK(b.model.compactness == a.model.compactness);
  }
}

TEST_CASE("matcher: a prepared source (PreparedShape) gives the result of a match that prepares it itself", "[matcher][batch][prepared]") {
  // The ensemble's hub is prepared once for all its matches: each copy must give the same maps,
  // the same vertex-to-point maps and the same selection, bit for bit, with both feature-set
  // runs and the refine stage on.
  const auto [S, T] = test::ellipsoid_pair();
  Mesh U = T;
  U.V.col(1) *= 1.15;
  MatchOptions o = test::ellipsoid_match_options();
  auto prepared = std::make_shared<const PreparedShape>(S, o);
  REQUIRE(!prepared->profile().empty());
  CHECK(prepared->profile().front().name == "prepare.source.surface");
  bool refine_spectrum = false;
  for (const ProfileEntry& e : prepared->profile()) refine_spectrum |= e.name == "refine.spectra.source";
  CHECK(refine_spectrum);
  // Made on two threads (the refine spectrum beside the landmark fields): the same.
  MatchOptions o2t = o;
  o2t.threads = 2;
  auto prepared2 = std::make_shared<const PreparedShape>(S, o2t);
  int round = 0;
  for (const Mesh* target : {&T, static_cast<const Mesh*>(&U), &T}) {
    INFO("match " << round);
    Matcher plain(S, *target, o);
    const MatchResult& a = plain.run();
    Matcher copied(S, *target, o, round++ < 2 ? prepared : prepared2);
    const MatchResult& b = copied.run();
    CHECK(b.fields_memoized == a.fields_memoized);
    CHECK(b.source_to_target == a.source_to_target);
    CHECK(b.target_to_source == a.target_to_source);
    CHECK(b.chosen == a.chosen);
    CHECK(b.source_features == a.source_features);
    REQUIRE(b.source_to_target_points.size() == a.source_to_target_points.size());
    CHECK(same_points(a.source_to_target_points, b.source_to_target_points) == a.source_to_target_points.size());
    bool copy_step = false, source_landmarks = false;
    for (const ProfileEntry& e : b.profile) {
      copy_step |= e.name == "prepare.source.copy";
      source_landmarks |= e.name == "prepare.source.landmark_fields";
    }
    CHECK(copy_step);
    CHECK(!source_landmarks);
  }
  // The second match from `prepared` took the source's feature fields the first one computed.
  CHECK(prepared->shared_field_hits() >= 3);
  CHECK(prepared2->shared_field_hits() == 0);
  // Another mesh, or options that change the prepare stage: a usage error.
  Mesh S2 = S;
  CHECK_THROWS_MATCHES(Matcher(S2, T, o, prepared), Error, Catch::Predicate<Error>([](const Error& e) { return e.kind() == ErrorKind::Usage; }));
  MatchOptions o2 = o;
  o2.landmarks = o.landmarks - 1;
  CHECK_THROWS_MATCHES(Matcher(S, T, o2, prepared), Error, Catch::Predicate<Error>([](const Error& e) { return e.kind() == ErrorKind::Usage; }));
  MatchOptions o3 = o;
  o3.threads = 1;  // (threads do not change the prepare stage)
  CHECK_NOTHROW(Matcher(S, T, o3, prepared));
}

TEST_CASE("matcher: a prepared target, or both shapes prepared, give the result of a match that prepares them itself", "[matcher][batch][prepared]") {
  // An ensemble with more pairs than the hub's (hub −1, sync_neighbours) prepares every input
  // once, and its matches copy them as source or target.
  const auto [S, T] = test::ellipsoid_pair();
  MatchOptions o = test::ellipsoid_match_options();
  o.second_neighbourhood = 0;  // one feature-set run (the cost of the test); the refine stage on
  auto ps = std::make_shared<const PreparedShape>(S, o);
  auto pt = std::make_shared<const PreparedShape>(T, o);
  Matcher plain(S, T, o);
  const MatchResult& a = plain.run();
  for (int which = 0; which < 2; ++which) {
    INFO((which ? "both" : "target") << " prepared");
    Matcher copied(S, T, o, which ? ps : nullptr, pt);
    const MatchResult& b = copied.run();
    CHECK(b.source_to_target == a.source_to_target);
    CHECK(b.target_to_source == a.target_to_source);
    CHECK(b.chosen == a.chosen);
    REQUIRE(b.target_to_source_points.size() == a.target_to_source_points.size());
    CHECK(same_points(a.target_to_source_points, b.target_to_source_points) == a.target_to_source_points.size());
    bool target_copy = false, target_landmarks = false, source_copy = false;
    for (const ProfileEntry& e : b.profile) {
      target_copy |= e.name == "prepare.target.copy";
      source_copy |= e.name == "prepare.source.copy";
      target_landmarks |= e.name == "prepare.target.landmark_fields";
    }
    CHECK(target_copy);
    CHECK(!target_landmarks);
    CHECK(source_copy == (which == 1));
  }
  // The target's PreparedShape made from another mesh: a usage error.
  CHECK_THROWS_MATCHES(Matcher(S, T, o, nullptr, ps), Error, Catch::Predicate<Error>([](const Error& e) { return e.kind() == ErrorKind::Usage; }));
}
