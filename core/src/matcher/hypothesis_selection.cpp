// meshmatch — the matcher's selection rules (hypothesis_selection.h). Pure functions: no
// state, no shapes; the matcher passes the scores it measured.
#include <meshmatch/matcher/hypothesis_selection.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace meshmatch {

bool hypothesis_competes(const HypothesisScores& s, std::size_t q, const SelectionPolicy& p) {
  const std::size_t base = s.flipped_from[q] >= 0 ? static_cast<std::size_t>(s.flipped_from[q]) : q;
  return base == 0 || s.cost[base] <= p.verify_cost_ratio * s.cost.front() + 1e-12;
}

std::vector<std::pair<int, double>> rank_by_curvature(const std::vector<std::size_t>& set, const std::vector<double>& d,
                                                      const std::vector<double>& h, double weight) {
  double lowest = std::numeric_limits<double>::infinity();
  for (std::size_t q : set) lowest = std::min(lowest, d[q]);
  lowest = std::max(lowest, 1e-300);
  std::vector<std::pair<int, double>> out;
  for (std::size_t q : set) out.emplace_back(static_cast<int>(q), h[q] - weight * std::log(std::max(d[q], lowest) / lowest));
  std::stable_sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.second > b.second; });
  return out;
}

namespace {
std::vector<std::size_t> competing(const HypothesisScores& s, const SelectionPolicy& p) {
  std::vector<std::size_t> out;
  for (std::size_t q = 0; q < s.size(); ++q)
    if (hypothesis_competes(s, q, p)) out.push_back(q);
  return out;
}
}  // namespace

std::vector<std::pair<int, double>> rank_hypotheses(const HypothesisScores& s, const SelectionPolicy& p) {
  std::vector<std::size_t> candidates = competing(s, p), keep;
  for (std::size_t q : candidates)
    if (!p.prefer_orientation || s.orientation[q] > -p.orientation_threshold) keep.push_back(q);
  if (!keep.empty()) candidates = keep;
  return rank_by_curvature(candidates, s.distortion, s.curvature, p.curvature_distortion_weight);
}

int select_hypothesis(const HypothesisScores& s, const SelectionPolicy& p, std::vector<std::size_t>* ties) {
  const std::vector<double>& d = s.distortion;
  const std::vector<double>& o = s.orientation;
  std::vector<std::size_t> candidates = competing(s, p);
  auto lowest_of = [&](const std::vector<std::size_t>& set) {
    std::size_t best = set.front();
    for (std::size_t q : set)
      if (d[q] < d[best]) best = q;
    return best;
  };
  if (p.select_by_curvature && s.curvature.size() == s.size()) return rank_hypotheses(s, p).front().first;
  const double threshold = p.orientation_threshold;
  if (p.prefer_orientation) {
    const std::size_t low = lowest_of(candidates);
    std::vector<std::size_t> keep;
    if (o[low] <= -threshold) {
      for (std::size_t q : candidates)
        if (o[q] >= threshold && d[q] <= p.mirror_distortion_ratio * d[low]) keep.push_back(q);
    } else {
      for (std::size_t q : candidates)
        if (o[q] > -threshold) keep.push_back(q);
    }
    if (!keep.empty()) candidates = keep;
  }
  const double lowest = d[lowest_of(candidates)];
  int pick = -1;
  for (std::size_t q : candidates)
    if (d[q] <= (1 + p.verify_tie) * lowest) {
      if (pick < 0) pick = static_cast<int>(q);
      if (ties) ties->push_back(q);
    }
  return pick >= 0 ? pick : static_cast<int>(candidates.front());
}

std::vector<int> select_finalists(const std::vector<std::pair<int, double>>& ranked, const SelectionPolicy& p) {
  std::vector<int> fin;
  for (const auto& [q, score] : ranked)
    if (static_cast<int>(fin.size()) < p.finalists && ranked.front().second - score <= p.finalist_margin) fin.push_back(q);
  return fin;
}

bool finalist_continues(int rank, bool symmetric_flip, double early_cycle, double early_orientation, double best_early_cycle,
                        const FinalistPolicy& p) {
  const double ratio = symmetric_flip ? p.flip_prune_ratio : p.prune_ratio;
  return rank == 0 || !(early_cycle > ratio * best_early_cycle || early_orientation <= -p.orientation_threshold);
}

int choose_finalist(const std::vector<int>& fin, const FinalistScores& s, const FinalistPolicy& p) {
  auto at = [](const std::vector<double>& v, int q) { return v[static_cast<std::size_t>(q)]; };
  std::vector<int> done;  // the finalists not stopped at the checkpoint (the best-ranked first)
  for (int q : fin)
    if (std::isfinite(at(s.cycle, q))) done.push_back(q);
  int win = fin.front();
  if (done.empty()) return win;
  if (p.rule == FinalistRule::Curvature) {
    const std::vector<std::size_t> set(done.begin(), done.end());
    return rank_by_curvature(set, s.distortion, s.curvature, p.curvature_distortion_weight).front().first;
  }
  // The clearly orientation-preserving finalists, else the not clearly reversing ones, else
  // all; among them the lowest cycle error (ties: the better verification rank).
  const double th = p.orientation_threshold;
  std::vector<int> pool;
  for (int q : done)
    if (at(s.orientation, q) >= th) pool.push_back(q);
  if (pool.empty())
    for (int q : done)
      if (at(s.orientation, q) > -th) pool.push_back(q);
  if (pool.empty()) pool = done;
  int low = pool.front();
  for (int q : pool)
    if (at(s.cycle, q) < at(s.cycle, low)) low = q;
  // The best-ranked finalist stays unless another is clearly closer to a bijection.
  if (at(s.cycle, low) < p.cycle_ratio * at(s.cycle, fin.front())) win = low;
  if (p.rule == FinalistRule::GuardedCurvature) {
    auto d2 = [&](int u) { return at(s.distortion, u) + at(s.distortion_back, u); };
    auto h2 = [&](int u) { return at(s.curvature, u) + at(s.curvature_back, u); };
    const int w0 = win;
    const double o0 = at(s.orientation, w0);
    double best = h2(w0);
    for (int q : done) {
      const double o = at(s.orientation, q);
      const bool guard = d2(q) <= p.distortion_ratio * d2(w0) ||
                         (o >= o0 + p.oriented_margin && d2(q) <= p.oriented_distortion_ratio * d2(w0));
      if (o > -th && o >= o0 - p.orientation_drop && guard && h2(q) > best) best = h2(q), win = q;
    }
  }
  return win;
}

bool second_run_wins(const FeatureSetRun& a, const FeatureSetRun& b, const FinalistPolicy& p) {
  return b.curvature > a.curvature && b.distortion <= a.distortion && b.orientation >= a.orientation - p.orientation_drop &&
         b.orientation > -p.orientation_threshold;
}

}  // namespace meshmatch
