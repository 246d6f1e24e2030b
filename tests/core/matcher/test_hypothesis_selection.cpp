// The matcher's selection rules on made-up score tables (core/include/meshmatch/matcher/
// hypothesis_selection.h): one case per rule, each with a table where the rule decides
// differently from the naive choice.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>

#include <meshmatch/matcher/hypothesis_selection.h>
#include <meshmatch/matcher/matcher.h>

using namespace meshmatch;

namespace {
const double kNaN = std::numeric_limits<double>::quiet_NaN();

HypothesisScores table(std::vector<double> cost, std::vector<double> d, std::vector<double> o, std::vector<double> h = {},
                       std::vector<int> flipped = {}) {
  HypothesisScores s;
  s.cost = std::move(cost);
  s.distortion = std::move(d);
  s.orientation = std::move(o);
  s.curvature = std::move(h);
  s.flipped_from = flipped.empty() ? std::vector<int>(s.cost.size(), -1) : std::move(flipped);
  return s;
}

SelectionPolicy distortion_rule() {
  SelectionPolicy p;
  p.select_by_curvature = false;
  return p;
}
}  // namespace

TEST_CASE("selection: a hypothesis competes within the cost ratio; a flip with the one it came from", "[selection]") {
  // costs 1, 1.9, 2.5; flips of #0 and of #2 (their own cost entries are ignored)
  const HypothesisScores s = table({1, 1.9, 2.5, 9, 9}, {1, 1, 1, 1, 1}, {1, 1, 1, 1, 1}, {}, {-1, -1, -1, 0, 2});
  const SelectionPolicy p;  // ratio 2
  CHECK(hypothesis_competes(s, 0, p));
  CHECK(hypothesis_competes(s, 1, p));
  CHECK_FALSE(hypothesis_competes(s, 2, p));
  CHECK(hypothesis_competes(s, 3, p));
  CHECK_FALSE(hypothesis_competes(s, 4, p));
  SelectionPolicy wide;
  wide.verify_cost_ratio = 3;
  CHECK(hypothesis_competes(s, 2, wide));
  CHECK(hypothesis_competes(s, 4, wide));
}

TEST_CASE("selection: the curvature score is h − w·ln(d / d_lowest), ties in input order", "[selection]") {
  const std::vector<double> d = {0.02, 0.04, 0.02, 0.01};
  const std::vector<double> h = {0.80, 0.90, 0.73, 0.70};
  const auto r = rank_by_curvature({0, 1, 2}, d, h, 0.1);  // d_lowest = 0.02 (3 not in the set)
  REQUIRE(r.size() == 3);
  CHECK(r[0].first == 1);
  CHECK(r[0].second == Approx(0.90 - 0.1 * std::log(2.0)));
  CHECK(r[1].first == 0);
  CHECK(r[1].second == Approx(0.80));
  CHECK(r[2].first == 2);
  // equal scores keep the set's order
  const auto t = rank_by_curvature({2, 0}, {0.1, 0, 0.1}, {0.5, 0, 0.5}, 0.1);
  CHECK(t[0].first == 2);
  CHECK(t[1].first == 0);
}

TEST_CASE("selection: ranking drops the clear mirror images and the non-competing ones", "[selection]") {
  // #1 is the best by curvature but a mirror image (−0.9); #2 is better still but costs 3×
  const HypothesisScores s = table({1, 1.2, 3}, {0.03, 0.03, 0.03}, {0.8, -0.9, 0.9}, {0.6, 0.9, 1.0});
  const auto r = rank_hypotheses(s, SelectionPolicy{});
  REQUIRE(r.size() == 1);
  CHECK(r[0].first == 0);
  SelectionPolicy any;
  any.prefer_orientation = false;
  CHECK(rank_hypotheses(s, any).front().first == 1);
  // all mirror images: all of them stay
  const HypothesisScores m = table({1, 1.2}, {0.03, 0.03}, {-0.8, -0.9}, {0.6, 0.9});
  CHECK(rank_hypotheses(m, SelectionPolicy{}).size() == 2);
  CHECK(select_hypothesis(s, SelectionPolicy{}) == 0);  // the curvature rule = the top of the ranking
}

TEST_CASE("selection: distortion rule — a mirror image gives way to a preserving one within the mirror ratio", "[selection]") {
  // lowest distortion #0 is a mirror; #2 preserves orientation at 1.4× its distortion
  const HypothesisScores s = table({1, 1.1, 1.2}, {0.020, 0.025, 0.028}, {-0.8, 0.2, 0.9});
  CHECK(select_hypothesis(s, distortion_rule()) == 2);
  // at 1.6× (beyond 1.5) nobody replaces it: the mirror stays in and has the lowest distortion
  const HypothesisScores far = table({1, 1.1, 1.2}, {0.020, 0.025, 0.032}, {-0.8, 0.2, 0.9});
  CHECK(select_hypothesis(far, distortion_rule()) == 0);
}

TEST_CASE("selection: distortion rule — clear reversers dropped, then the cheapest within the tie", "[selection]") {
  // #0 is the cheapest and within the tie, but a clear reverser; the lowest distortion is #3's
  const HypothesisScores s = table({1, 1.1, 1.2, 1.3}, {0.0305, 0.033, 0.0312, 0.030}, {-0.7, 0.9, 0.9, 0.9});
  std::vector<std::size_t> ties;
  CHECK(select_hypothesis(s, distortion_rule(), &ties) == 2);  // the cheapest within 5 % of 0.030
  CHECK(ties == std::vector<std::size_t>{2, 3});
  SelectionPolicy any = distortion_rule();
  any.prefer_orientation = false;
  CHECK(select_hypothesis(s, any) == 0);
  SelectionPolicy tight = distortion_rule();
  tight.verify_tie = 0.01;
  CHECK(select_hypothesis(s, tight) == 3);
}

TEST_CASE("selection: finalists are the best few within the margin", "[selection]") {
  const std::vector<std::pair<int, double>> ranked = {{4, 1.0}, {1, 0.95}, {0, 0.9}, {2, 0.84}, {3, 0.8}};
  SelectionPolicy p;  // 6 within 0.15
  CHECK(select_finalists(ranked, p) == std::vector<int>{4, 1, 0});
  p.finalists = 2;
  CHECK(select_finalists(ranked, p) == std::vector<int>{4, 1});
  p.finalists = 6, p.finalist_margin = 0.2;
  CHECK(select_finalists(ranked, p) == std::vector<int>{4, 1, 0, 2, 3});
}

TEST_CASE("selection: a challenger stops after its alignment when it clearly cannot win", "[selection]") {
  const FinalistPolicy p;  // prune 1.5, flips 2.0, threshold 0.5
  CHECK(finalist_continues(0, false, 10.0, -1.0, 1.0, p));  // the best-ranked always goes on
  CHECK(finalist_continues(1, false, 1.4, 0.9, 1.0, p));
  CHECK_FALSE(finalist_continues(1, false, 1.6, 0.9, 1.0, p));
  CHECK(finalist_continues(1, true, 1.6, 0.9, 1.0, p));  // a symmetric flip: up to 2×
  CHECK_FALSE(finalist_continues(1, true, 2.1, 0.9, 1.0, p));
  CHECK_FALSE(finalist_continues(2, false, 1.0, -0.5, 1.0, p));  // a clear mirror image
}

TEST_CASE("selection: cycle rule — the best-ranked stays unless another is clearly closer to a bijection", "[selection]") {
  FinalistPolicy p;
  p.rule = FinalistRule::Cycle;
  FinalistScores s;
  s.orientation = {0.9, 0.9, 0.9, 0.9};
  s.cycle = {0.030, 0.027, kNaN, 0.024};  // #2 stopped early
  s.distortion = s.distortion_back = s.curvature = s.curvature_back = {1, 1, 1, 1};
  CHECK(choose_finalist({0, 1, 2, 3}, s, p) == 3);  // 0.024 < 0.85 × 0.030
  s.cycle[3] = 0.026;
  CHECK(choose_finalist({0, 1, 2, 3}, s, p) == 0);  // 0.026 > 0.0255: no clear gain
  // a clearly reversing map with the lowest cycle error is not in the pool
  s.cycle = {0.030, 0.010, kNaN, 0.024};
  s.orientation[1] = -0.9;
  CHECK(choose_finalist({0, 1, 2, 3}, s, p) == 3);
}

TEST_CASE("selection: guarded curvature — the curvature decides within the distortion and orientation guards", "[selection]") {
  const FinalistPolicy p;  // GuardedCurvature: guard 1.1 (1.5 if better oriented), drop 0.15
  FinalistScores s;
  //                 w0    a      b      c      d
  s.cycle =       {0.030, 0.029, 0.029, 0.029, 0.029};
  s.orientation = {0.90,  0.90,  0.80,  0.70,  0.95};
  s.distortion =  {0.020, 0.0215, 0.021, 0.020, 0.028};
  s.distortion_back = s.distortion;
  s.curvature =   {0.50,  0.55,  0.60,  0.70,  0.65};
  s.curvature_back = s.curvature;
  const std::vector<int> fin = {0, 1, 2, 3, 4};
  // c (#3) has the best curvature but its orientation is 0.2 below w0's; d (#4) is 1.4× as
  // distorted but better oriented (the wider guard); b (#2) beats a (#1) on curvature.
  CHECK(choose_finalist(fin, s, p) == 4);
  FinalistPolicy narrow = p;
  narrow.oriented_distortion_ratio = 1.1;  // no wider guard: d is out
  CHECK(choose_finalist(fin, s, narrow) == 2);
  FinalistPolicy loose = narrow;
  loose.orientation_drop = 0.25;  // c's orientation drop allowed now
  CHECK(choose_finalist(fin, s, loose) == 3);
  FinalistPolicy strict = narrow;
  strict.distortion_ratio = strict.oriented_distortion_ratio = 1.04;  // b (1.05×) and a (1.075×) out: w0 stays
  CHECK(choose_finalist(fin, s, strict) == 0);
}

TEST_CASE("selection: curvature rule on the final maps", "[selection]") {
  FinalistPolicy p;
  p.rule = FinalistRule::Curvature;
  FinalistScores s;
  s.cycle = {0.03, 0.03, kNaN};
  s.orientation = {0.9, 0.9, 0.9};
  s.distortion = {0.02, 0.04, 0.01};
  s.curvature = {0.80, 0.88, 2.0};  // #2 stopped early: not a candidate
  s.distortion_back = s.curvature_back = {0, 0, 0};
  CHECK(choose_finalist({0, 1, 2}, s, p) == 1);  // 0.88 − 0.1·ln 2 = 0.811 > 0.80
  p.curvature_distortion_weight = 0.2;             // 0.88 − 0.2·ln 2 = 0.741 < 0.80
  CHECK(choose_finalist({0, 1, 2}, s, p) == 0);
}

TEST_CASE("selection: the second feature set wins only if it dominates the first", "[selection]") {
  const FinalistPolicy p;
  FeatureSetRun a, b;
  a.curvature = 1.0, a.distortion = 0.05, a.orientation = 0.95;
  b = a;
  b.curvature = 1.1;
  CHECK(second_run_wins(a, b, p));
  FeatureSetRun c = b;
  c.distortion = 0.051;  // more distorted
  CHECK_FALSE(second_run_wins(a, c, p));
  c = b, c.curvature = 1.0;  // not higher
  CHECK_FALSE(second_run_wins(a, c, p));
  c = b, c.orientation = 0.79;  // 0.16 lower
  CHECK_FALSE(second_run_wins(a, c, p));
  c = b, a.orientation = -0.4, c.orientation = -0.5;  // within the drop, but a clear mirror image
  CHECK_FALSE(second_run_wins(a, c, p));
}

TEST_CASE("selection: the policies' defaults are MatchOptions' (no second set of constants)", "[selection]") {
  const SelectionPolicy a = selection_policy(MatchOptions{}), b;
  CHECK(a.verify_cost_ratio == b.verify_cost_ratio);
  CHECK(a.prefer_orientation == b.prefer_orientation);
  CHECK(a.orientation_threshold == b.orientation_threshold);
  CHECK(a.mirror_distortion_ratio == b.mirror_distortion_ratio);
  CHECK(a.verify_tie == b.verify_tie);
  CHECK(a.select_by_curvature == b.select_by_curvature);
  CHECK(a.curvature_distortion_weight == b.curvature_distortion_weight);
  CHECK(a.finalists == b.finalists);
  CHECK(a.finalist_margin == b.finalist_margin);
  const FinalistPolicy c = finalist_policy(MatchOptions{}), d;
  CHECK(c.rule == d.rule);
  CHECK(c.orientation_threshold == d.orientation_threshold);
  CHECK(c.curvature_distortion_weight == d.curvature_distortion_weight);
  CHECK(c.cycle_ratio == d.cycle_ratio);
  CHECK(c.distortion_ratio == d.distortion_ratio);
  CHECK(c.oriented_distortion_ratio == d.oriented_distortion_ratio);
  CHECK(c.oriented_margin == d.oriented_margin);
  CHECK(c.orientation_drop == d.orientation_drop);
  CHECK(c.prune_ratio == d.prune_ratio);
  CHECK(c.flip_prune_ratio == d.flip_prune_ratio);
}
