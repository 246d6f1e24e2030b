// meshmatch — the matcher's selection rules as pure functions of score tables.
//
// The matcher (matcher.h) scores each of the k best QAM hypotheses (thesis §6.4, Eq. 6.24) by a
// short verification alignment, lets the best few (the finalists) run the whole final stage, and
// decides among their final maps; with a second feature set it then decides between the two
// runs. Every one of those decisions is a function here: its inputs are plain tables of scores
// (one entry per hypothesis), its rule's constants a policy struct, so each rule is unit-tested
// on made-up tables (tests/core/matcher/test_hypothesis_selection.cpp) and the matcher only
// computes the scores and follows the decisions. The constants' defaults and how they were
// measured: MatchOptions (matcher.h) and docs/tuning_log.md.
//
// Scores (all per hypothesis q; NaN where it was not scored):
//   cost         QAM cost of its feature matching (Eq. 6.24 kernel); QAM solutions ascending,
//                symmetric flips after them (so "cheapest" = lowest index)
//   flipped_from ≥ 0: a QAM solution composed with a source symmetry, −1 otherwise
//   distortion   isometric distortion of its verification map (landmark bounds, Eq. 3.3)
//   orientation  orientation score of that map, +1 preserving … −1 mirror (map_orientation.h)
//   curvature    mean-curvature agreement of that map (mean_curvature.h)
#pragma once

#include <cstddef>
#include <utility>
#include <vector>

namespace meshmatch {

struct HypothesisScores {
  std::vector<double> cost;
  std::vector<int> flipped_from;
  std::vector<double> distortion, orientation;
  std::vector<double> curvature;  // empty: not computed (then the distortion rule decides)
  std::size_t size() const { return cost.size(); }
};

// The verification-stage rules (defaults = MatchOptions').
struct SelectionPolicy {
  double verify_cost_ratio = 2.0;       // competing: QAM cost ≤ this × the cheapest
  bool prefer_orientation = true;       // drop the clear mirror images
  double orientation_threshold = 0.5;   // "clear": orientation score beyond ±this
  double mirror_distortion_ratio = 1.5; // (distortion rule) preserving ones this close to the lowest replace a mirror
  double verify_tie = 0.05;             // (distortion rule) distortions within 1 + this tie: the cheapest wins
  bool select_by_curvature = true;      // the curvature score h − w·ln(d / d_lowest) decides
  double curvature_distortion_weight = 0.1;  // w
  int finalists = 6;                    // at most this many finalists …
  double finalist_margin = 0.15;        // … within this curvature score of the best
};

// Whether hypothesis q competes: the cheapest always; others if their QAM cost is at most
// verify_cost_ratio × the cheapest; a symmetric flip if the hypothesis it came from competes.
bool hypothesis_competes(const HypothesisScores& s, std::size_t q, const SelectionPolicy& p);

// (index, h − w·ln(d / d_lowest)) for the hypotheses of `set`, d_lowest the lowest distortion
// among them; best first, equal scores in the order of `set`.
std::vector<std::pair<int, double>> rank_by_curvature(const std::vector<std::size_t>& set, const std::vector<double>& distortion,
                                                      const std::vector<double>& curvature, double weight);

// The competing hypotheses without the clear mirror images (orientation ≤ −threshold, with
// prefer_orientation; all of them if every one is), ranked by rank_by_curvature. Needs curvature.
std::vector<std::pair<int, double>> rank_hypotheses(const HypothesisScores& s, const SelectionPolicy& p);

// The hypothesis the verification picks. With select_by_curvature and curvature scores: the top
// of rank_hypotheses. Otherwise the distortion rule: among the competing ones (with
// prefer_orientation: if the lowest-distortion one is a clear mirror image and some clearly
// preserving one has distortion ≤ mirror_distortion_ratio × its, only those; else without the
// clear mirror images, unless that leaves none), the cheapest whose distortion is within
// (1 + verify_tie) × the lowest. `ties` (if given) receives every hypothesis within that tie.
int select_hypothesis(const HypothesisScores& s, const SelectionPolicy& p, std::vector<std::size_t>* ties = nullptr);

// The finalists: the first `finalists` of `ranked` whose score is within finalist_margin of the
// top one. Fewer than two: no finalist stage.
std::vector<int> select_finalists(const std::vector<std::pair<int, double>>& ranked, const SelectionPolicy& p);

// The finalist stage's rules (defaults = MatchOptions').
enum class FinalistRule { Cycle, Curvature, GuardedCurvature };
struct FinalistPolicy {
  FinalistRule rule = FinalistRule::GuardedCurvature;
  double orientation_threshold = 0.5;
  double curvature_distortion_weight = 0.1;     // (Curvature)
  double cycle_ratio = 0.85;                    // (Cycle) a challenger wins below this × the best-ranked's cycle error
  double distortion_ratio = 1.1;                // (Guarded) two-way distortion guard
  double oriented_distortion_ratio = 1.5;       // (Guarded) the wider guard for a better-oriented challenger …
  double oriented_margin = 0;                   // … whose orientation is ≥ the winner's + this
  double orientation_drop = 0.15;               // (Guarded) at most this below the winner's orientation
  double prune_ratio = 1.5;                     // a challenger stops after its alignment above this × the best-ranked's cycle error
  double flip_prune_ratio = 2.0;                // … a symmetric flip above this
};

// The checkpoint after a finalist's alignment: whether the finalist ranked `rank` (0 = the
// best-ranked, which always goes on) runs to the end, given its cycle error and orientation
// score there and the best-ranked's cycle error there.
bool finalist_continues(int rank, bool symmetric_flip, double early_cycle, double early_orientation, double best_early_cycle,
                        const FinalistPolicy& p);

// Scores of the finalists' final maps, per hypothesis (NaN: not a finalist, or stopped early).
struct FinalistScores {
  std::vector<double> cycle;          // two-way cycle error d(x, T⁻¹(T(x)))
  std::vector<double> orientation;    // orientation score of source → target
  std::vector<double> distortion, distortion_back;  // source samples under T, target samples under T⁻¹
  std::vector<double> curvature, curvature_back;    // mean-curvature agreement, both directions
};

// The winner among `finalists` (best-ranked first; those with a finite cycle error ran to the
// end). Cycle: among the clearly orientation-preserving finalists (else the not clearly
// reversing ones, else all) the lowest cycle error, if below cycle_ratio × the best-ranked's;
// else the best-ranked. GuardedCurvature: from that winner w, the finalist with the highest
// two-way curvature agreement among those not clearly reversing orientation, at most
// orientation_drop below w's, whose two-way distortion is ≤ distortion_ratio × w's (or ≤
// oriented_distortion_ratio × w's with orientation ≥ w's + oriented_margin). Curvature:
// rank_by_curvature of the final maps (one direction).
int choose_finalist(const std::vector<int>& finalists, const FinalistScores& s, const FinalistPolicy& p);

// One run of the pipeline from the features on (MatchOptions::second_neighbourhood): its
// feature neighbourhood, the solution it chose and the scores of its final maps that decide.
struct FeatureSetRun {
  double neighbourhood = 0;
  int chosen = 0;              // its solution (index into that run's solutions)
  double distortion = 0;       // two-way isometric distortion (first run's samples)
  double curvature = 0;        // two-way mean-curvature agreement (map_correlation summed)
  double orientation = 0;      // orientation score of its source → target map
  double seconds = 0;          // features + qap + pmf + align of this run
};

// Whether the second feature set's run b replaces the first run a: it must dominate it —
// higher curvature agreement, no higher distortion, orientation at most orientation_drop lower
// and not a clear mirror image.
bool second_run_wins(const FeatureSetRun& a, const FeatureSetRun& b, const FinalistPolicy& p);

}  // namespace meshmatch
