// QAP progress callbacks (qap_relaxation.h QapProgress, QapRelaxationOptions::progress,
// QapSearchOptions::progress): every reported lower bound is valid (≤ the known optimum),
// upper bounds never increase and stay ≥ the optimum, the last event carries the result's
// bounds, and returning false cancels with ErrorKind::Cancelled. Tagged [qap][progress].
#include <catch2/catch.hpp>

#include "skip.h"

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <meshmatch/util/error.h>
#include <meshmatch/qap/qap_problem.h>
#include <meshmatch/qap/qap_relaxation.h>
#include <meshmatch/qap/qap_search.h>
#include <meshmatch/io/qaplib_io.h>

using namespace meshmatch;

namespace {

std::string qaplib_dir() { return std::string(MESHMATCH_SHARED_DATA) + "/qaplib"; }

// The optimum column (OPT) of optimal_values.tsv; < 0 when the instance is missing.
double known_optimum(const std::string& name) {
  if (!std::ifstream(qaplib_dir() + "/optimal_values.tsv").good()) return -1;
  for (const std::vector<std::string>& c : read_tsv_rows(qaplib_dir() + "/optimal_values.tsv"))
    if (c.size() >= 4 && c[0] == "QAPLIB" && c[1] == name) return std::stod(c[3]);
  return -1;
}

#define REQUIRE_INSTANCE(name, opt)       \
  const double opt = known_optimum(name); \
  MESHMATCH_SKIP_IF(opt < 0, "shared QAPLIB instance " << (name) << " not found under " << qaplib_dir())

void check_events(const std::vector<QapProgress>& ev, double opt, double last_lower, double last_upper) {
  REQUIRE(!ev.empty());
  double prev_upper = std::numeric_limits<double>::infinity();
  double prev_seconds = 0;
  int prev_iteration = 0;
  long long prev_nodes = 0;
  bool searching = false;
  for (std::size_t k = 0; k < ev.size(); ++k) {
    const QapProgress& e = ev[k];
    INFO("event " << k << ": phase " << int(e.phase) << " lower " << e.lower_bound << " upper " << e.upper_bound);
    CHECK(e.lower_bound <= opt);        // valid bound, never an unconverged primal value
    CHECK(e.upper_bound >= opt);        // the cost of some permutation
    CHECK(e.upper_bound <= prev_upper); // the best so far
    CHECK(e.lower_bound <= e.upper_bound);
    CHECK(e.seconds >= prev_seconds);
    CHECK(e.iteration >= prev_iteration);
    CHECK(e.nodes >= prev_nodes);
    if (e.phase == QapProgress::Phase::Search) searching = true;
    else CHECK(!searching);             // relaxation events all come before the search
    prev_upper = e.upper_bound;
    prev_seconds = e.seconds;
    prev_iteration = e.iteration;
    prev_nodes = e.nodes;
  }
  CHECK(ev.back().lower_bound == last_lower);
  CHECK(ev.back().upper_bound == last_upper);
}

}  // namespace

TEST_CASE("QAP relaxation progress: valid bounds, monotone upper bound, last event = result", "[qap][progress][shared]") {
  for (const char* name : {"nug12", "chr12a"}) {
    REQUIRE_INSTANCE(name, opt);
    INFO(name);
    const QapProblem P = read_qaplib(qaplib_dir() + "/" + name + ".dat");
    for (QapRelaxation kind : {QapRelaxation::Glb, QapRelaxation::Lin, QapRelaxation::SdpR3}) {
      INFO(relaxation_name(kind));
      std::vector<QapProgress> ev;
      QapRelaxationOptions o;
      o.kind = kind;
      o.time_limit = kind == QapRelaxation::SdpR3 ? 4 : 5;
      o.roundings = 100;
      o.check_every = kind == QapRelaxation::Lin ? 20 : 0;  // more checks → more events to test
      o.progress = [&](const QapProgress& e) {
        ev.push_back(e);
        return true;
      };
      const QapRelaxationResult r = solve_qap_relaxation(P, o);
      check_events(ev, opt, r.lower_bound, r.upper_bound);
      CHECK(ev.back().iteration == r.iterations);
      for (const QapProgress& e : ev) CHECK(e.phase == QapProgress::Phase::Relaxation);
      if (kind != QapRelaxation::Glb) CHECK(ev.size() >= 2);  // at least one certificate check + the end
    }
  }
}

TEST_CASE("QAP search progress: relaxation then search events, global bound valid, last event = result", "[qap][progress][shared]") {
  for (const char* name : {"nug12", "chr12a"}) {
    REQUIRE_INSTANCE(name, opt);
    INFO(name);
    const QapProblem P = read_qaplib(qaplib_dir() + "/" + name + ".dat");
    std::vector<QapProgress> ev;
    QapSearchOptions so;
    so.root.kind = QapRelaxation::Lin;
    so.root.time_limit = 5;
    so.root.roundings = 100;
    so.k_best = 2;
    so.time_limit = 60;
    so.progress = [&](const QapProgress& e) {
      ev.push_back(e);
      return true;
    };
    const QapSearchResult r = solve_qap_exact(P, so);
    CHECK(r.certified_optimal);
    CHECK(r.upper_bound == opt);
    check_events(ev, opt, r.lower_bound, r.upper_bound);
    CHECK(ev.front().phase == QapProgress::Phase::Relaxation);
    CHECK(ev.back().phase == QapProgress::Phase::Search);
    CHECK(ev.back().nodes == r.nodes);
    CHECK(ev.back().iteration == r.iterations);
    // Throttling: at most ~20 events per second (plus the fixed ones at the ends).
    int search_events = 0;
    for (const QapProgress& e : ev) search_events += e.phase == QapProgress::Phase::Search;
    CHECK(search_events <= 2 + static_cast<int>(25 * r.seconds));
  }
}

TEST_CASE("QAP search progress on a time-limited search: the global lower bound stays valid", "[qap][progress][shared]") {
  // nug15 is not solved within 1.5 s with the GLB root: the search events must still carry
  // valid global bounds (min over the open subtrees and the incumbent).
  REQUIRE_INSTANCE("nug15", opt);
  const QapProblem P = read_qaplib(qaplib_dir() + "/nug15.dat");
  std::vector<QapProgress> ev;
  QapSearchOptions so;
  so.root.kind = QapRelaxation::Glb;
  so.time_limit = 1.5;
  so.progress = [&](const QapProgress& e) {
    ev.push_back(e);
    return true;
  };
  const QapSearchResult r = solve_qap_exact(P, so);
  check_events(ev, opt, r.lower_bound, r.upper_bound);
  int search_events = 0;
  for (const QapProgress& e : ev) search_events += e.phase == QapProgress::Phase::Search;
  // (measured: incomplete, 26 search events, lower 1001.9 ≤ 1150 ≤ upper 1166)
  if (!r.complete) CHECK(search_events >= 5);  // ~20/s over more than a second
  CHECK(search_events <= 2 + static_cast<int>(25 * r.seconds));
}

TEST_CASE("QAP progress: returning false cancels with ErrorKind::Cancelled", "[qap][progress][shared]") {
  REQUIRE_INSTANCE("nug12", opt);
  (void)opt;
  const QapProblem P = read_qaplib(qaplib_dir() + "/nug12.dat");
  auto kind_of = [](const std::function<void()>& f) {
    try {
      f();
    } catch (const Error& e) {
      return static_cast<int>(e.kind());
    }
    return -1;
  };
  // Relaxation: cancel at the first event.
  {
    int calls = 0;
    QapRelaxationOptions o;
    o.kind = QapRelaxation::Lin;
    o.progress = [&](const QapProgress&) { return ++calls < 1; };
    CHECK(kind_of([&] { solve_qap_relaxation(P, o); }) == static_cast<int>(ErrorKind::Cancelled));
    CHECK(calls == 1);
  }
  // Search: cancel at the first search event (the relaxation events pass).
  {
    int relax = 0, search = 0;
    QapSearchOptions so;
    so.root.kind = QapRelaxation::Lin;
    so.root.time_limit = 5;
    so.progress = [&](const QapProgress& e) {
      if (e.phase == QapProgress::Phase::Relaxation) return ++relax > 0;
      ++search;
      return false;
    };
    CHECK(kind_of([&] { solve_qap_exact(P, so); }) == static_cast<int>(ErrorKind::Cancelled));
    CHECK(relax >= 1);
    CHECK(search == 1);
  }
  // Search: cancel during the root relaxation.
  {
    int calls = 0;
    QapSearchOptions so;
    so.root.kind = QapRelaxation::SdpR3;
    so.progress = [&](const QapProgress& e) {
      ++calls;
      return e.phase != QapProgress::Phase::Relaxation;
    };
    CHECK(kind_of([&] { solve_qap_exact(P, so); }) == static_cast<int>(ErrorKind::Cancelled));
    CHECK(calls == 1);
  }
}
