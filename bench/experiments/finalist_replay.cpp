// Replays the matcher's finalist rule (choose_finalist, core/include/meshmatch/matcher/
// hypothesis_selection.h: the very function the matcher calls) under other policies, on a table
// of every finalist's final scores and ground-truth accuracy written by
//   meshmatch_bench_match --finalist-table FILE
// (bench/experiments/finalist_rules.sh runs both). This is how the finalist defaults were set
// (docs/tuning_log.md: "Replayed offline on every finalist's final map"), now a committed,
// rerunnable experiment instead of scratch scripts.
//
//   meshmatch_experiment_finalist_replay TABLE [--flip]
//
// For each policy: the mean fraction of ground-truth points under 0.25 of the chosen finalist's
// map, on the pairs of groups 0–2 (the ones the rules were designed on: "tuned") and of groups
// 3–4 (added later: "held out"), and per dataset; --flip scores with the symmetric flip allowed.
// First line: the default policy replayed against the matcher's own choices (they must agree on
// every pair, else the table and the code disagree). Limits: a finalist the matcher stopped after
// its alignment (finalist_prune_ratio) has no final scores, so the prune ratios cannot be
// replayed upward; pairs without a finalist stage are not in the table.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <meshmatch/matcher/hypothesis_selection.h>
#include <meshmatch/matcher/matcher.h>

using namespace meshmatch;

namespace {
struct Row {
  int rank = 0, q = 0, flipped = 0, chosen = 0;
  double early_cycle = 0, early_orientation = 0, cycle = 0, orientation = 0, distortion = 0, distortion_back = 0, curvature = 0,
         curvature_back = 0, fraction = 0, fraction_flip = 0;
};
struct PairRows {
  std::string dataset, name;
  int group = 0;
  std::vector<Row> rows;  // by rank
};

double num(const std::string& s) {
  if (s == "nan" || s == "-nan") return std::numeric_limits<double>::quiet_NaN();
  return std::strtod(s.c_str(), nullptr);
}

std::vector<PairRows> read_table(const std::string& path) {
  std::ifstream in(path);
  if (!in) {
    std::fprintf(stderr, "cannot read %s\n", path.c_str());
    std::exit(2);
  }
  std::vector<PairRows> pairs;
  std::map<std::string, std::size_t> index;
  std::string line;
  while (std::getline(in, line)) {
    std::vector<std::string> c;
    std::stringstream ss(line);
    for (std::string f; std::getline(ss, f, '\t');) c.push_back(f);
    if (c.size() != 18) continue;
    const std::string key = c[0] + " " + c[1] + " → " + c[2];
    if (!index.count(key)) index[key] = pairs.size(), pairs.push_back({c[0], c[1] + " → " + c[2], std::atoi(c[3].c_str()), {}});
    Row r;
    r.rank = std::atoi(c[4].c_str()), r.q = std::atoi(c[5].c_str()), r.flipped = std::atoi(c[6].c_str());
    r.early_cycle = num(c[7]), r.early_orientation = num(c[8]), r.cycle = num(c[9]), r.orientation = num(c[10]);
    r.distortion = num(c[11]), r.distortion_back = num(c[12]), r.curvature = num(c[13]), r.curvature_back = num(c[14]);
    r.fraction = num(c[15]), r.fraction_flip = num(c[16]), r.chosen = std::atoi(c[17].c_str());
    pairs[index[key]].rows.push_back(r);
  }
  return pairs;
}

// The finalist choose_finalist picks under p, as a row of the pair.
const Row& replay(const PairRows& pr, const FinalistPolicy& p) {
  int n = 0;
  for (const Row& r : pr.rows) n = std::max(n, r.q + 1);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  FinalistScores s;
  for (auto* v : {&s.cycle, &s.orientation, &s.distortion, &s.distortion_back, &s.curvature, &s.curvature_back}) v->assign(n, nan);
  std::vector<int> fin(pr.rows.size());
  for (const Row& r : pr.rows) {
    fin[static_cast<std::size_t>(r.rank)] = r.q;
    const auto q = static_cast<std::size_t>(r.q);
    s.cycle[q] = r.cycle, s.orientation[q] = r.orientation, s.distortion[q] = r.distortion;
    s.distortion_back[q] = r.distortion_back, s.curvature[q] = r.curvature, s.curvature_back[q] = r.curvature_back;
  }
  const int win = choose_finalist(fin, s, p);
  for (const Row& r : pr.rows)
    if (r.q == win) return r;
  return pr.rows.front();
}
}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: meshmatch_experiment_finalist_replay TABLE [--flip]\n");
    return 2;
  }
  const bool flip = argc > 2 && !std::strcmp(argv[2], "--flip");
  const std::vector<PairRows> pairs = read_table(argv[1]);
  if (pairs.empty()) {
    std::fprintf(stderr, "%s: no rows\n", argv[1]);
    return 2;
  }
  // sanity: the default policy replays the matcher's choice on every pair
  int agree = 0;
  for (const PairRows& pr : pairs) agree += replay(pr, finalist_policy(MatchOptions{})).chosen;
  std::printf("%zu pairs with a finalist stage (%d tuned-on, groups 0–2); the default policy replays the matcher's choice on %d of them\n\n",
              pairs.size(), [&] { int t = 0; for (const auto& p : pairs) t += p.group <= 2; return t; }(), agree);
  struct Variant {
    std::string name;
    std::function<void(FinalistPolicy&)> set;
  };
  std::vector<Variant> variants = {{"default (guarded curvature)", [](FinalistPolicy&) {}},
                                   {"rule cycle", [](FinalistPolicy& p) { p.rule = FinalistRule::Cycle; }},
                                   {"rule curvature", [](FinalistPolicy& p) { p.rule = FinalistRule::Curvature; }},
                                   {"oracle (best finalist)", nullptr},
                                   {"best-ranked finalist", nullptr}};
  for (double x : {1.05, 1.2, 1.3}) variants.push_back({"distortion_ratio " + std::to_string(x).substr(0, 4), [x](FinalistPolicy& p) { p.distortion_ratio = x; }});
  for (double x : {1.1, 2.0}) variants.push_back({"oriented_distortion_ratio " + std::to_string(x).substr(0, 4), [x](FinalistPolicy& p) { p.oriented_distortion_ratio = x; }});
  for (double x : {0.05, 0.3, 2.0}) variants.push_back({"orientation_drop " + std::to_string(x).substr(0, 4), [x](FinalistPolicy& p) { p.orientation_drop = x; }});
  for (double x : {0.75, 0.95}) variants.push_back({"cycle_ratio " + std::to_string(x).substr(0, 4), [x](FinalistPolicy& p) { p.cycle_ratio = x; }});
  std::printf("policy | tuned (groups 0–2) | held out (3–4) | per dataset\n---|---|---|---\n");
  for (const Variant& v : variants) {
    FinalistPolicy p = finalist_policy(MatchOptions{});
    if (v.set) v.set(p);
    double sum[2] = {0, 0};
    int cnt[2] = {0, 0};
    std::map<std::string, std::pair<double, int>> per;
    for (const PairRows& pr : pairs) {
      double f;
      auto frac = [&](const Row& r) { return flip ? r.fraction_flip : r.fraction; };
      if (v.name.rfind("oracle", 0) == 0) {
        f = 0;
        for (const Row& r : pr.rows)
          if (std::isfinite(frac(r))) f = std::max(f, frac(r));
      } else if (v.name.rfind("best-ranked", 0) == 0) {
        f = frac(pr.rows.front());
      } else {
        f = frac(replay(pr, p));
      }
      if (!std::isfinite(f)) f = 0;
      const int h = pr.group <= 2 ? 0 : 1;
      sum[h] += f, ++cnt[h];
      per[pr.dataset].first += f, ++per[pr.dataset].second;
    }
    std::printf("%s | %.3f (%d) | %.3f (%d) |", v.name.c_str(), cnt[0] ? sum[0] / cnt[0] : 0.0, cnt[0], cnt[1] ? sum[1] / cnt[1] : 0.0, cnt[1]);
    for (const auto& [d, x] : per) std::printf(" %s %.3f", d.c_str(), x.first / x.second);
    std::printf("\n");
  }
  return 0;
}
