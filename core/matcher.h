// meshmatch — the automatic matcher (thesis ch. 7.1): two meshes in, a dense bidirectional map
// out, no user input needed.
//
//   prepare   unit-area copies, heat-method geodesics, landmark bounds (ch. 3)
//   features  extremal-AGD feature points + farthest points (§6.4.2)
//   qap       the isometry QAP of Eq. 6.24 on them, solved exactly with its certificate and
//             the k best solutions (symmetric flips are usually among them) (ch. 6)
//   pmf       the Product Manifold Filter grows the chosen solution to a few hundred matches
//   align     Green's-function alignment from those matches → dense maps (ch. 5)
//
// The user may pick another QAP solution, add or remove correspondences and re-run from the
// stage that depends on them only (Matcher::run_from).
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "geodesic_bounds.h"
#include "green_alignment.h"
#include "mesh.h"
#include "qap_search.h"
#include "spectral_shape.h"

namespace meshmatch {

enum class MatchStage { Prepare = 0, Features = 1, Qap = 2, Pmf = 3, Align = 4 };
const char* match_stage_name(MatchStage s);  // "prepare", "features", "qap", "pmf", "align"

struct MatchOptions {
  int feature_points = 12;   // QAP size n (n² lifted variables)
  int k_best = 3;            // QAP solutions to enumerate
  double qap_time_limit = 20;
  int landmarks = 64;        // landmark fields per shape for the bounds
  bool pmf = true;           // grow the QAP matches with the Product Manifold Filter
  int pmf_samples = 200;
  int eigenpairs = 20;       // k of the Green's embedding
  // Among the k best QAP solutions, take the one whose PMF result has the lowest product-
  // manifold energy (Eq. 6.25) rather than simply the cheapest QAP solution: the PMF energy
  // measures the consistency of a few hundred matches, the QAP only of the feature points.
  bool select_by_pmf = false;  // measured: not better on TOSCA/FAUST pairs (see the issue note)
  AlignmentOptions alignment;
  int threads = 0;
  // Called with the stage and a fraction of it; return false to cancel (Error Cancelled).
  std::function<bool(MatchStage, double)> progress;
};

struct MatchSolution {
  std::vector<int> permutation;  // feature i of the source ↔ feature permutation[i] of the target
  double cost = 0;
};

struct MatchResult {
  std::vector<int> source_features, target_features;  // vertex ids
  std::vector<MatchSolution> solutions;               // ascending cost (k best)
  std::vector<double> pmf_energy;                     // per solution (when select_by_pmf), else empty
  int chosen = 0;                                     // index into solutions
  double qap_lower_bound = 0, qap_upper_bound = 0, qap_gap = 0;
  bool qap_certified = false;
  std::vector<QapProgress> qap_history;               // the QAP solve's bound curve (root relaxation, then search)
  std::vector<std::pair<int, int>> sparse;            // vertex pairs of the chosen solution (+ user edits)
  std::vector<std::pair<int, int>> dense_constraints; // what the alignment used (PMF output or sparse)
  std::vector<int> source_to_target, target_to_source;
  std::vector<double> alignment_energy;
  double seconds[5] = {0, 0, 0, 0, 0};                // per MatchStage
};

class Matcher {
 public:
  Matcher(const Mesh& source, const Mesh& target, MatchOptions options = {});
  ~Matcher();
  // Runs every stage.
  const MatchResult& run();
  // User edits, then re-run from the first stage they affect (QAP choice → pmf; constraint
  // edits → pmf). `chosen` indexes result().solutions; `added` are extra vertex pairs,
  // `removed` source vertices whose correspondences are dropped.
  const MatchResult& rerun(int chosen, const std::vector<std::pair<int, int>>& added,
                           const std::vector<int>& removed = {});
  const MatchResult& result() const { return result_; }

 private:
  void stage_prepare();
  void stage_features();
  void stage_qap();
  void stage_pmf();
  double pmf_for(int solution, std::vector<std::pair<int, int>>& sparse, std::vector<std::pair<int, int>>& dense);
  void stage_align();
  bool report(MatchStage s, double f) const;

  struct Shape;
  const Mesh& source_;
  const Mesh& target_;
  MatchOptions options_;
  std::unique_ptr<Shape> s_, t_;
  std::vector<std::pair<int, int>> added_;
  std::vector<int> removed_;
  bool user_choice_ = false;
  MatchResult result_;
};

}  // namespace meshmatch
