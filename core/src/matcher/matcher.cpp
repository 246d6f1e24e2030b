#include <meshmatch/matcher/matcher.h>
#include <meshmatch/maps/map_evaluation.h>

#include "matcher_internal.h"

#include <algorithm>
#include <array>
#include <map>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <numeric>
#include <system_error>
#include <thread>

#include <meshmatch/util/error.h>
#include <meshmatch/maps/map_orientation.h>
#include <meshmatch/operators/mean_curvature.h>
#include <meshmatch/mesh/face_orientation.h>
#include <meshmatch/mesh/mesh_components.h>
#include <meshmatch/mesh/mesh_simplify.h>
#include <meshmatch/mesh/weld.h>
#include <meshmatch/mesh/mesh_report.h>
#include <meshmatch/maps/orientation_functions.h>
#include <meshmatch/util/parallel.h>
#include <meshmatch/mesh/point_cloud_mesh.h>
#include <meshmatch/matcher/shape_qap.h>

namespace meshmatch {

using detail::run_both_shapes;
using detail::since;

const char* match_stage_name(MatchStage s) {
  switch (s) {
    case MatchStage::Prepare: return "prepare";
    case MatchStage::Features: return "features";
    case MatchStage::Qap: return "qap";
    case MatchStage::Pmf: return "pmf";
    case MatchStage::Align: return "align";
    case MatchStage::Refine: return "refine";
  }
  return "?";
}

SelectionPolicy selection_policy(const MatchOptions& o) {
  SelectionPolicy p;
  p.verify_cost_ratio = o.verify_cost_ratio;
  p.prefer_orientation = o.prefer_orientation;
  p.orientation_threshold = o.orientation_threshold;
  p.mirror_distortion_ratio = o.mirror_distortion_ratio;
  p.verify_tie = o.verify_tie;
  p.select_by_curvature = o.select_by_curvature;
  p.curvature_distortion_weight = o.curvature_distortion_weight;
  p.finalists = o.finalists;
  p.finalist_margin = o.finalist_margin;
  return p;
}

FinalistPolicy finalist_policy(const MatchOptions& o) {
  FinalistPolicy p;
  p.rule = o.finalist_score;
  p.orientation_threshold = o.orientation_threshold;
  p.curvature_distortion_weight = o.curvature_distortion_weight;
  p.cycle_ratio = o.finalist_cycle_ratio;
  p.distortion_ratio = o.finalist_distortion_ratio;
  p.oriented_distortion_ratio = o.finalist_oriented_distortion_ratio;
  p.oriented_margin = o.finalist_oriented_margin;
  p.orientation_drop = o.finalist_orientation_drop;
  p.prune_ratio = o.finalist_prune_ratio;
  p.flip_prune_ratio = o.finalist_flip_prune_ratio;
  return p;
}

Matcher::Matcher(const Mesh& source, const Mesh& target, MatchOptions options)
    : source_(source), target_(target), options_(std::move(options)) {
  validate_match_options(options_);
}

Matcher::Matcher(const Mesh& source, const Mesh& target, MatchOptions options, std::shared_ptr<const PreparedShape> source_prepared)
    : Matcher(source, target, std::move(options), std::move(source_prepared), nullptr) {}

Matcher::Matcher(const Mesh& source, const Mesh& target, MatchOptions options, std::shared_ptr<const PreparedShape> source_prepared,
                 std::shared_ptr<const PreparedShape> target_prepared)
    : source_(source), target_(target), options_(std::move(options)), source_prepared_(std::move(source_prepared)),
      target_prepared_(std::move(target_prepared)) {
  validate_match_options(options_);
  if (source_prepared_ && !source_prepared_->compatible(source_, options_))
    throw Error(ErrorKind::Usage, "the prepared shape was made from another source mesh or with other prepare options");
  if (target_prepared_ && !target_prepared_->compatible(target_, options_))
    throw Error(ErrorKind::Usage, "the prepared target shape was made from another target mesh or with other prepare options");
}

void validate_match_options(const MatchOptions& o) {
  // The ranges of docs/match_options.json (the front ends' table), by core field name; the
  // front ends check their own names first, so these messages reach only C++ callers.
  auto in = [](const char* name, double v, double lo, double hi) {
    if (!(v >= lo && v <= hi))
      throw Error(ErrorKind::Usage, std::string(name) + " must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " + std::to_string(v));
  };
  in("feature_points", o.feature_points, 3, 30);
  in("k_best", o.k_best, 1, 100);
  in("landmarks", o.landmarks, 1, 10000);
  in("finalists", o.finalists, 1, 100);
  in("max_vertices", o.max_vertices, 0, 100000000);
  in("orientation_weight", o.orientation_weight, 0, 100);
  in("pmf_samples", o.pmf_samples, 1, 100000);
  in("eigenpairs", o.eigenpairs, 3, 500);
  in("alignment.iterations", o.alignment.iterations, 0, 1000);
  in("qap_time_limit", o.qap_time_limit, 0, 86400);
  in("target_candidates", o.target_candidates, 1, 1000);
  in("qam_pairs", o.qam_pairs, 1, 1000);
  in("verify_cost_ratio", o.verify_cost_ratio, 0, 1e300);
  in("orientation_threshold", o.orientation_threshold, 0, 1);
  in("finalist_margin", o.finalist_margin, 0, 1e300);
}

// The refine stage's spectra computed ahead (start_background_spectra): each shape's is
// claimed once, by the background thread or, if it has not begun it when the refine stage
// starts, by the calling thread (so that stage never waits longer than computing both itself).
struct Matcher::BackgroundSpectra {
  std::thread worker;
  std::atomic<bool> cancel{false};
  std::atomic<bool> claimed[2] = {{false}, {false}};
  std::atomic<bool> done{false};
  std::atomic<double> progress[2] = {{0.0}, {0.0}};
  SpectralShape spectra[2];
  std::exception_ptr error;
  ~BackgroundSpectra() {
    cancel.store(true);
    if (worker.joinable()) worker.join();
  }
};

namespace detail {
// One shape's spectrum for the refine stage (k_end eigenpairs, at most a third of its vertices).
SpectralShape refine_spectrum(const Mesh& unit, const MatchOptions& o, const std::function<bool(double)>& progress) {
  SpectrumOptions so;
  so.tolerance = o.refine_spectrum_tolerance;
  so.basis_factor = o.refine_basis_factor;
  so.progress = progress;
  LaplacianOptions lo;
  lo.kind = o.laplacian;
  const int k = std::max(1, std::min(o.refinement.k_end, static_cast<int>(unit.V.rows()) / 3));
  return spectral_shape(unit, k, so, lo);
}
}  // namespace detail
using detail::refine_spectrum;

void Matcher::start_background_spectra() {
  background_.reset();
  if (!options_.refine || !options_.background_refine_spectra) return;
  const int threads = detail::allowed_threads(options_.threads);
  const int limit = options_.parallel_prepare_max_vertices;
  if (threads < 2 || s_->unit.V.rows() > limit || t_->unit.V.rows() > limit) return;
  auto b = std::make_unique<BackgroundSpectra>();
  BackgroundSpectra* p = b.get();
  if (source_prepared_ && source_prepared_->refine_spectrum_for(options_)) p->claimed[0].store(true);  // (stage_refine copies it)
  if (target_prepared_ && target_prepared_->refine_spectrum_for(options_)) p->claimed[1].store(true);
  const Mesh* units[2] = {&s_->unit, &t_->unit};
  const MatchOptions* o = &options_;
  try {
    // One thread that starts no others (the WASM build's pthreads are a fixed pool; the runs'
    // parallel loops use the rest).
    p->worker = std::thread([p, units, o]() {
      try {
        for (int which = 0; which < 2; ++which) {
          if (p->claimed[which].exchange(true)) continue;
          p->spectra[which] = refine_spectrum(*units[which], *o, [p, which](double x) {
            p->progress[which].store(x);
            return !p->cancel.load();
          });
          p->progress[which].store(1.0);
        }
      } catch (...) {
        p->error = std::current_exception();
      }
      p->done.store(true);
    });
  } catch (const std::system_error&) {
    return;  // no thread to be had: the refine stage computes them
  }
  background_ = std::move(b);
}

Matcher::~Matcher() = default;

bool Matcher::report(MatchStage s, double f) const {
  if (s == MatchStage::Align) f = align_from_ + (align_to_ - align_from_) * f;
  if (run_of_two_ > 0 && s != MatchStage::Prepare) f = 0.5 * (static_cast<double>(run_of_two_ - 1) + f);
  if (options_.progress && !options_.progress(s, f)) throw Error(ErrorKind::Cancelled, std::string("matching cancelled during ") + match_stage_name(s));
  return true;
}

namespace {

// The selection rules' inputs (hypothesis_selection.h): the verification scores and the
// options' constants.
HypothesisScores hypothesis_scores(const MatchResult& r) {
  HypothesisScores s;
  for (const MatchSolution& x : r.solutions) s.cost.push_back(x.cost), s.flipped_from.push_back(x.flipped_from);
  s.distortion = r.distortion;
  s.orientation = r.orientation;
  s.curvature = r.curvature;
  return s;
}

}  // namespace

void Matcher::stage_features() {
  const auto t0 = std::chrono::steady_clock::now();
  ProfileTimer timer(&profile_, run_prefix() + "features");
  report(MatchStage::Features, 0);
  // Source: the `feature_points` most extreme points (farthest points if the shape has fewer
  // extrema); target: `target_candidates` of them, so that every repeatable source extremum
  // finds its partner even when the extrema's order differs between the shapes.
  FeaturePointOptions fo = options_.features;
  if (neighbourhood_ >= 0) fo.neighbourhood = neighbourhood_;  // (the second run, second_neighbourhood)
  fo.count = std::min(options_.feature_points, static_cast<int>(s_->unit.V.rows()));
  result_.source_features = shape_feature_points(*s_->bounds, fo);
  fo.count = std::min(std::max(options_.target_candidates, options_.feature_points), static_cast<int>(t_->unit.V.rows()));
  result_.target_features = shape_feature_points(*t_->bounds, fo);
  if (result_.source_features.size() < 3 || result_.target_features.size() < 3)
    throw Error(ErrorKind::InvalidMesh, "fewer than 3 feature points found on a shape");
  // Samples (PMF, distortion): the features, then farthest points by d_min.
  auto samples = [&](Shape& sh, const std::vector<int>& features) {
    const GeodesicBounds& B = *sh.bounds;
    const int n = B.num_vertices();
    const int want = std::min(std::max(std::max(options_.pmf_samples, options_.verify_samples), static_cast<int>(features.size())), n);
    std::vector<int> S = features;
    std::vector<float> nearest(static_cast<std::size_t>(n), std::numeric_limits<float>::infinity());
    for (int v : S)
      for (int u = 0; u < n; ++u) nearest[static_cast<std::size_t>(u)] = std::min(nearest[static_cast<std::size_t>(u)], B.lower(v, u));
    while (static_cast<int>(S.size()) < want) {
      const int v = static_cast<int>(std::max_element(nearest.begin(), nearest.end()) - nearest.begin());
      S.push_back(v);
      for (int u = 0; u < n; ++u) nearest[static_cast<std::size_t>(u)] = std::min(nearest[static_cast<std::size_t>(u)], B.lower(v, u));
    }
    sh.samples = S;
    sh.sample_distances = point_distances(B, S);
  };
  samples(*s_, result_.source_features);
  report(MatchStage::Features, 0.5);
  samples(*t_, result_.target_features);
  result_.seconds[1] = since(t0);
}

void Matcher::stage_qap() {
  const auto t0 = std::chrono::steady_clock::now();
  report(MatchStage::Qap, 0);
  // Distances between the feature points from their fields (both directions averaged, as
  // point_distances does); the fields are kept for the distortion check below.
  auto distances = [&](Shape& sh, const std::vector<int>& pts) {
    if (options_.feature_geodesics == sh.method) {
      sh.feature_fields = sh.geodesics->fields(pts);
    } else {
      GeodesicFieldOptions go;
      go.method = options_.feature_geodesics;
      go.threads = options_.threads;
      go.heat.laplacian.kind = options_.laplacian;
      sh.feature_fields = GeodesicFieldSolver(sh.unit, go).fields(pts);
    }
    const Eigen::Index m = static_cast<Eigen::Index>(pts.size());
    Eigen::MatrixXd D(m, m);
    for (Eigen::Index i = 0; i < m; ++i)
      for (Eigen::Index j = 0; j < m; ++j)
        D(i, j) = i == j ? 0.0 : 0.5 * (sh.feature_fields(pts[static_cast<std::size_t>(j)], i) + sh.feature_fields(pts[static_cast<std::size_t>(i)], j));
    return D;
  };
  ProfileTimer fields(&profile_, run_prefix() + "qap.feature_fields");
  s_->feature_distances = distances(*s_, result_.source_features);
  t_->feature_distances = distances(*t_, result_.target_features);
  fields.stop();
  const Eigen::MatrixXd& Ds = s_->feature_distances;
  const Eigen::MatrixXd& Dt = t_->feature_distances;
  const int ns = static_cast<int>(Ds.rows());
  // The partial isometric QAM (Eq. 6.21 with the kernel of Eq. 6.24): the `qam_pairs` most
  // consistent feature pairs, solved exactly; many near-identical matchings (one point
  // swapped for a neighbour) are enumerated, so the k best *distinct* hypotheses are taken:
  // a matching is dropped if it agrees with a cheaper kept one on more than half its pairs.
  IsometryQamOptions qo;
  qo.pairs = std::min({options_.qam_pairs, ns, static_cast<int>(Dt.rows())});
  qo.k_best = std::max(options_.k_best * 60, 200);
  qo.sigma = options_.qap_sigma_scale * 0.5 * (nearest_neighbour_scale(Ds) + nearest_neighbour_scale(Dt));
  qam_sigma_ = qo.sigma;
  qam_pairs_ = qo.pairs;
  result_.qap_history.clear();
  qo.on_improve = [&](long long nodes, double cost) {
    QapProgress ev;
    ev.phase = QapProgress::Phase::Search;
    ev.nodes = nodes;
    ev.lower_bound = 0;  // every term of the cost is ≥ 0
    ev.upper_bound = cost;
    ev.seconds = since(t0);
    result_.qap_history.push_back(ev);
    return report(MatchStage::Qap, 0.1);
  };
  result_.qam_source_distances = Ds;
  result_.qam_target_distances = Dt;
  result_.qam_sigma = qo.sigma;
  result_.qam_pairs = qo.pairs;
  result_.qam_k_best = qo.k_best;
  const auto ts = std::chrono::steady_clock::now();
  const IsometryQamResult r = isometry_qam(Ds, Dt, qo);
  result_.qap_search_seconds = since(ts);
  profile_.add(run_prefix() + "qap.search", result_.qap_search_seconds);
  result_.solutions.clear();
  std::vector<std::vector<int>> kept;
  for (const IsometryQamMatching& mt : r.best) {
    std::vector<int> perm(static_cast<std::size_t>(ns), -1);
    for (const auto& [p, q] : mt.pairs) perm[static_cast<std::size_t>(p)] = q;
    bool distinct = true;
    for (const std::vector<int>& k : kept) {
      int agree = 0;
      for (int i = 0; i < ns; ++i) agree += perm[static_cast<std::size_t>(i)] >= 0 && perm[static_cast<std::size_t>(i)] == k[static_cast<std::size_t>(i)];
      if (2 * agree > qo.pairs) distinct = false;
    }
    if (!distinct) continue;
    kept.push_back(perm);
    result_.solutions.push_back({perm, mt.cost});
    if (static_cast<int>(result_.solutions.size()) >= options_.k_best) break;
  }
  if (result_.solutions.empty()) throw Error(ErrorKind::Numerical, "the feature QAM found no matching");
  result_.qap_lower_bound = r.lower_bound;
  result_.qap_upper_bound = r.best.front().cost;
  result_.qap_certified = r.complete;
  result_.qap_gap = r.best.front().cost > 0 ? std::max(0.0, (r.best.front().cost - r.lower_bound) / r.best.front().cost) : 0.0;
  result_.qap_nodes = r.nodes;
  QapProgress ev;
  ev.phase = QapProgress::Phase::Search;
  ev.nodes = r.nodes;
  ev.lower_bound = r.lower_bound;
  ev.upper_bound = r.best.front().cost;
  ev.seconds = since(t0);
  result_.qap_history.push_back(ev);
  result_.chosen = 0;
  result_.distortion.clear();
  result_.seconds[2] = since(t0);
}

double Matcher::pmf_for(int solution, std::vector<std::pair<int, int>>& sparse, std::vector<std::pair<int, int>>& dense) const {
  const std::vector<int>& perm = result_.solutions[static_cast<std::size_t>(solution)].permutation;
  sparse.clear();
  for (std::size_t i = 0; i < perm.size(); ++i)
    if (perm[i] >= 0) sparse.emplace_back(result_.source_features[i], result_.target_features[static_cast<std::size_t>(perm[i])]);
  // User edits: drop removed source vertices, add the given pairs.
  sparse.erase(std::remove_if(sparse.begin(), sparse.end(),
                              [&](const std::pair<int, int>& c) { return std::find(removed_.begin(), removed_.end(), c.first) != removed_.end(); }),
               sparse.end());
  for (const auto& c : added_) {
    sparse.erase(std::remove_if(sparse.begin(), sparse.end(), [&](const std::pair<int, int>& x) { return x.first == c.first; }), sparse.end());
    sparse.push_back(c);
  }
  dense = sparse;
  if (!options_.pmf || sparse.empty()) return 0.0;
  // Seeds are sample indices: the sparse pairs' vertices are put at the front of the sample
  // lists (features are there already; user-added vertices are prepended).
  std::vector<int> S = s_->samples, T = t_->samples;
  for (const auto& [a, b] : sparse) {
    if (std::find(S.begin(), S.end(), a) == S.end()) S.insert(S.begin(), a);
    if (std::find(T.begin(), T.end(), b) == T.end()) T.insert(T.begin(), b);
  }
  const std::size_t m = std::min(S.size(), T.size());
  std::vector<std::pair<int, int>> seeds;
  for (const auto& [a, b] : sparse) {
    const std::size_t si = static_cast<std::size_t>(std::find(S.begin(), S.end(), a) - S.begin());
    const std::size_t ti = static_cast<std::size_t>(std::find(T.begin(), T.end(), b) - T.begin());
    if (si < m && ti < m) seeds.emplace_back(static_cast<int>(si), static_cast<int>(ti));
  }
  S.resize(m);
  T.resize(m);
  if (seeds.empty()) return 0.0;
  const PmfResult r = product_manifold_filter(point_distances(*s_->bounds, S), point_distances(*t_->bounds, T), seeds);
  dense.clear();
  for (std::size_t i = 0; i < m; ++i) dense.emplace_back(S[i], T[static_cast<std::size_t>(r.match[i])]);
  return r.energy.empty() ? 0.0 : r.energy.back();
}

std::vector<FunctionalConstraint> Matcher::orientation_constraints(const std::vector<std::pair<int, int>>& sparse) const {
  // The matched feature pairs of `sparse` (user-added pairs that are not feature points
  // have no distance fields here and are left out), then every pair (a, b) of them gives the
  // signed area functions ⟨n, ∇d_a × ∇d_b⟩ on both shapes (core/include/meshmatch/maps/orientation_functions.h).
  std::vector<FunctionalConstraint> out;
  if (!(options_.orientation_weight > 0) || s_->feature_fields.cols() == 0 || t_->feature_fields.cols() == 0) return out;
  std::vector<int> fs, ft;
  for (const auto& [a, b] : sparse) {
    const auto i = std::find(result_.source_features.begin(), result_.source_features.end(), a);
    const auto j = std::find(result_.target_features.begin(), result_.target_features.end(), b);
    if (i == result_.source_features.end() || j == result_.target_features.end()) continue;
    fs.push_back(static_cast<int>(i - result_.source_features.begin()));
    ft.push_back(static_cast<int>(j - result_.target_features.begin()));
  }
  std::vector<std::pair<int, int>> ps, pt;
  for (std::size_t a = 0; a < fs.size(); ++a)
    for (std::size_t b = a + 1; b < fs.size(); ++b) ps.emplace_back(fs[a], fs[b]), pt.emplace_back(ft[a], ft[b]);
  if (ps.empty()) return out;
  const Eigen::MatrixXd Ws = orientation_functions(s_->unit, s_->feature_fields, ps, s_->winding);
  const Eigen::MatrixXd Wt = orientation_functions(t_->unit, t_->feature_fields, pt, t_->winding);
  const double scale = std::sqrt(options_.orientation_weight);
  for (std::size_t p = 0; p < ps.size(); ++p)
    out.push_back({scale * Ws.col(static_cast<Eigen::Index>(p)), scale * Wt.col(static_cast<Eigen::Index>(p))});
  return out;
}

bool Matcher::second_run_applies() const {
  const double a = options_.features.neighbourhood, b = options_.second_neighbourhood;
  return b > 0 && b != a && options_.select_by_distortion && s_->unit.V.rows() <= options_.finalists_max_vertices &&
         t_->unit.V.rows() <= options_.finalists_max_vertices;
}

FeatureSetRun Matcher::score_run(const std::vector<int>& ss, const Eigen::MatrixXd& sd, const std::vector<int>& ts,
                                 const Eigen::MatrixXd& td) const {
  // The scores of the final maps that decide between the runs, on fixed sample sets so that
  // both runs are measured alike: the same two-way distortion and curvature agreement as the
  // finalists' (choose_among_finalists) and the orientation score.
  ProfileTimer timer(&profile_, run_prefix() + "score");
  FeatureSetRun r;
  r.neighbourhood = neighbourhood_ >= 0 ? neighbourhood_ : options_.features.neighbourhood;
  r.chosen = result_.chosen;
  r.distortion = map_distortion(ss, sd, *t_, result_.source_to_target) + map_distortion(ts, td, *s_, result_.target_to_source);
  r.curvature = map_correlation(s_->curvature.H, s_->curvature.mass, t_->curvature.H, result_.source_to_target) +
                map_correlation(t_->curvature.H, t_->curvature.mass, s_->curvature.H, result_.target_to_source);
  r.orientation = orientation_score(result_.source_to_target);
  for (int k = 1; k < 5; ++k) r.seconds += result_.seconds[k];
  return r;
}

const MatchResult& Matcher::run() {
  profile_.clear();
  background_.reset();  // (a previous run()'s, before its shapes are replaced)
  stage_prepare();
  start_background_spectra();
  // An error or cancellation from here on stops the background thread before it leaves run().
  struct StopBackground {
    Matcher* m;
    bool armed = true;
    ~StopBackground() {
      if (armed) m->background_.reset();
    }
  } stop_background{this};
  result_.feature_sets.clear();
  result_.feature_set = 0;
  neighbourhood_ = -1;
  if (!second_run_applies()) {
    run_of_two_ = 0;
    match_from_features();
  } else {
    // MatchOptions::second_neighbourhood: the run from the features on at the default
    // neighbourhood (A), then again at the smaller one (B); B's map is kept only if it
    // dominates A's (higher curvature agreement, no higher distortion, orientation at most
    // finalist_orientation_drop lower), else A's state is restored.
    struct Reset {
      Matcher* m;
      ~Reset() { m->run_of_two_ = 0, m->neighbourhood_ = -1; }
    } reset{this};
    // What a run from the features on leaves besides result_: the shapes' samples and feature
    // fields, the QAM's kernel width and pair count. The first run's is kept to be restored.
    struct RunState {
      MatchResult result;
      std::vector<int> ss, ts;
      Eigen::MatrixXd sd, td, sff, tff, sfd, tfd;
      double sigma;
      int pairs;
    };
    run_of_two_ = 1;
    // The second run asks for many of the first run's feature and trilateration fields again
    // (MatchOptions::field_memo_bytes): the first run's are kept, the second's are not.
    s_->geodesics->set_memo_recording(true);
    t_->geodesics->set_memo_recording(true);
    match_from_features();
    s_->geodesics->set_memo_recording(false);
    t_->geodesics->set_memo_recording(false);
    RunState first{result_, s_->samples, t_->samples, s_->sample_distances, t_->sample_distances, s_->feature_fields,
                   t_->feature_fields, s_->feature_distances, t_->feature_distances, qam_sigma_, qam_pairs_};
    const FeatureSetRun a = score_run(first.ss, first.sd, first.ts, first.td);
    run_of_two_ = 2;
    neighbourhood_ = options_.second_neighbourhood;
    // A failure of the second run (other than a cancellation) leaves the first run's result.
    bool failed = false;
    FeatureSetRun b;
    try {
      match_from_features();
      b = score_run(first.ss, first.sd, first.ts, first.td);
    } catch (const Error& e) {
      if (e.kind() == ErrorKind::Cancelled) throw;
      failed = true;
    }
    const bool take_b = !failed && second_run_wins(a, b, finalist_policy(options_));
    double seconds[5];
    for (int k = 0; k < 5; ++k) seconds[k] = (failed ? 0.0 : result_.seconds[k]) + (k > 0 || failed ? first.result.seconds[k] : 0.0);
    if (!take_b) {
      result_ = std::move(first.result);
      s_->samples = std::move(first.ss), t_->samples = std::move(first.ts);
      s_->sample_distances = std::move(first.sd), t_->sample_distances = std::move(first.td);
      s_->feature_fields = std::move(first.sff), t_->feature_fields = std::move(first.tff);
      s_->feature_distances = std::move(first.sfd), t_->feature_distances = std::move(first.tfd);
      qam_sigma_ = first.sigma, qam_pairs_ = first.pairs;
    }
    for (int k = 0; k < 5; ++k) result_.seconds[k] = seconds[k];
    result_.feature_sets = {a};
    if (!failed) result_.feature_sets.push_back(b);
    result_.feature_set = take_b ? 1 : 0;
  }
  // The runs are over: their shared fields go (the refine stage needs the memory).
  result_.fields_memoized = s_->geodesics->memo_hits() + t_->geodesics->memo_hits();
  s_->geodesics->clear_memo();
  t_->geodesics->clear_memo();
  orientation_.reset();  // (and the orientation scorer: a rerun() scores by map_orientation itself)
  report(MatchStage::Align, 1.0);
  stage_refine();
  {
    ProfileTimer timer(&profile_, "publish");
    publish();
  }
  (partial_ ? published_ : result_).profile = profile_.entries();
  stop_background.armed = false;  // (consumed by stage_refine, or not started)
  report(MatchStage::Refine, 1.0);
  return result();
}

void Matcher::stage_refine() {
  const auto t0 = std::chrono::steady_clock::now();
  result_.refinement = MatchRefinement{};
  unit_points_[0].clear();
  unit_points_[1].clear();
  result_.seconds[static_cast<int>(MatchStage::Refine)] = 0;
  std::vector<int>& f = result_.source_to_target;
  std::vector<int>& g = result_.target_to_source;
  if (!options_.refine || f.empty() || g.empty()) {
    background_.reset();
    return;
  }
  report(MatchStage::Refine, 0);
  MatchRefinement& rep = result_.refinement;
  ProfileTimer proxy_before(&profile_, "refine.proxy");
  rep.error_proxy_before = cycle_error(f, g);
  proxy_before.stop();
  ProfileTimer spectra_timer(&profile_, "refine.spectra");
  // The spectra of the unit-area shapes (k_end eigenpairs): 0 … 0.4 of the stage; the two
  // concurrently where the prepare stage runs the shapes concurrently (the target's on a second
  // thread that starts no others; progress and cancellation from this thread only).
  std::atomic<double> progress[2] = {{0.0}, {0.0}};
  std::atomic<bool> cancel{false};
  const std::thread::id caller = std::this_thread::get_id();
  std::function<void()> report_both;
  auto spectrum_of = [&](const Shape& sh, int which) {
    return refine_spectrum(sh.unit, options_, [&, which](double x) {
      progress[which].store(x);
      if (std::this_thread::get_id() == caller) report_both();  // (may throw Cancelled)
      return !cancel.load();
    });
  };
  report_both = [&]() { report(MatchStage::Refine, 0.2 * (progress[0].load() + progress[1].load())); };
  SpectralShape ss, ts;
  // (Not kept between rerun()s: k_end × n doubles per shape would raise the peak memory; a
  // rerun computes them again.)
  const int threads = detail::allowed_threads(options_.threads);
  const int limit = options_.parallel_prepare_max_vertices;
  // A prepared shape's (PreparedShape) is copied: only the other's is computed.
  const bool source_ready = source_prepared_ && source_prepared_->refine_spectrum_for(options_);
  const bool target_ready = target_prepared_ && target_prepared_->refine_spectrum_for(options_);
  if (source_ready) {
    ss = source_prepared_->refine_spectrum_;
    progress[0].store(1.0);
  }
  if (target_ready) {
    ts = target_prepared_->refine_spectrum_;
    progress[1].store(1.0);
  }
  if (background_) {
    // Computed during the runs (start_background_spectra): the target's here if the background
    // thread has not begun it, then wait for the rest, reporting and polling for cancellation.
    BackgroundSpectra& b = *background_;
    report_both = [&]() {
      report(MatchStage::Refine, 0.2 * (std::max(progress[0].load(), b.progress[0].load()) + std::max(progress[1].load(), b.progress[1].load())));
    };
    for (int which : {1, 0})
      if (!b.claimed[which].exchange(true)) b.spectra[which] = spectrum_of(which ? *t_ : *s_, which), progress[which].store(1.0);
    while (!b.done.load()) {
      report_both();
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    b.worker.join();
    if (b.error) std::rethrow_exception(b.error);
    if (!source_ready) ss = std::move(b.spectra[0]);
    if (!target_ready) ts = std::move(b.spectra[1]);
    background_.reset();
  } else if (source_ready || target_ready) {
    if (!source_ready) ss = spectrum_of(*s_, 0);
    if (!target_ready) ts = spectrum_of(*t_, 1);
  } else if (threads >= 2 && s_->unit.V.rows() <= limit && t_->unit.V.rows() <= limit) {
    run_both_shapes([&]() { ss = spectrum_of(*s_, 0); }, [&]() { ts = spectrum_of(*t_, 1); }, report_both, cancel);
  } else {
    ss = spectrum_of(*s_, 0);
    report_both();
    ts = spectrum_of(*t_, 1);
  }
  progress[0].store(1.0), progress[1].store(1.0);
  report_both();
  spectra_timer.stop();
  ProfileTimer levels(&profile_, "refine.levels");
  MapRefinementOptions ro = options_.refinement;
  ro.threads = options_.threads;
  ro.progress = [&](double x) { return report(MatchStage::Refine, 0.4 + 0.6 * x); };
  MapRefinementResult rr = refine_maps(s_->unit, std::move(ss), t_->unit, std::move(ts), f, g, ro);
  // User-added pairs are kept as given (the constraints the user set win over the refinement).
  for (const auto& [a, b] : added_) {
    rr.source_to_target[static_cast<std::size_t>(a)] = b;
    rr.target_to_source[static_cast<std::size_t>(b)] = a;
    if (!rr.source_to_target_points.empty()) rr.source_to_target_points[static_cast<std::size_t>(a)] = vertex_points(t_->unit, {b}).front();
    if (!rr.target_to_source_points.empty()) rr.target_to_source_points[static_cast<std::size_t>(b)] = vertex_points(s_->unit, {a}).front();
  }
  f = std::move(rr.source_to_target);
  g = std::move(rr.target_to_source);
  unit_points_[0] = std::move(rr.source_to_target_points);
  unit_points_[1] = std::move(rr.target_to_source_points);
  rep.method = "spectral-upsampling";
  rep.iterations = rr.levels;
  rep.k = rr.k_final;
  rep.moved = rr.moved;
  levels.stop();
  ProfileTimer proxy_after(&profile_, "refine.proxy");
  rep.error_proxy_after = cycle_error(f, g);
  proxy_after.stop();
  rep.seconds = since(t0);
  result_.seconds[static_cast<int>(MatchStage::Refine)] = rep.seconds;
}

void Matcher::match_from_features() {
  stage_features();
  stage_qap();
  if (options_.select_by_distortion && result_.solutions.size() > 1) {
    // Each hypothesis is aligned with few iterations and scored by the isometric distortion
    // of its dense map; the best one is then aligned in full.
    const auto tv = std::chrono::steady_clock::now();
    result_.distortion.clear();
    result_.orientation.clear();
    result_.curvature.clear();
    result_.verification_maps.clear();
    // Only the competing hypotheses (QAM cost ≤ verify_cost_ratio × the cheapest) can be
    // chosen, so the others are not verified (NaN scores) unless verify_all.
    std::vector<int> qs;
    for (int q = 0; q < static_cast<int>(result_.solutions.size()); ++q)
      if (options_.verify_all || competes(static_cast<std::size_t>(q))) qs.push_back(q);
    ProfileTimer verify(&profile_, run_prefix() + "qap.verify");
    verify_batch(qs, 0.5, 0.85);
    verify.stop();
    ProfileTimer flips(&profile_, run_prefix() + "qap.flips");
    if (options_.prefer_orientation && options_.symmetric_flips) add_flipped_hypotheses();
    flips.stop();
    result_.chosen = select_hypothesis();
    result_.seconds[2] += since(tv);
  }
  result_.final_distortion.clear();
  result_.final_curvature.clear();
  result_.final_distortion_back.clear();
  result_.final_curvature_back.clear();
  result_.final_cycle.clear();
  result_.final_orientation.clear();
  result_.early_cycle.clear();
  result_.early_orientation.clear();
  result_.finalist_source_to_target.clear();
  result_.finalist_target_to_source.clear();
  result_.finalists.clear();
  result_.finalist_fields = result_.finalist_fields_shared = 0;
  if (options_.finalists > 1 && s_->unit.V.rows() <= options_.finalists_max_vertices && t_->unit.V.rows() <= options_.finalists_max_vertices &&
      options_.select_by_distortion && options_.select_by_curvature && result_.curvature.size() == result_.solutions.size() &&
      result_.solutions.size() > 1) {
    choose_among_finalists();
  } else {
    apply(final_stage(result_.chosen));
  }
}

Matcher::Verification Matcher::verify(int q, const std::function<bool(double)>& progress) const {
  std::vector<std::pair<int, int>> sparse, dense;
  pmf_for(q, sparse, dense);
  const AlignmentResult r = align(sparse, dense, std::min(options_.alignment.iterations, options_.verify_iterations), 0, progress, false);
  Verification v{map_distortion(r.source_to_target), orientation_score(r.source_to_target),
                 map_correlation(s_->curvature.H, s_->curvature.mass, t_->curvature.H, r.source_to_target), {}};
  if (options_.keep_verification_maps) v.map = r.source_to_target;
  return v;
}

void Matcher::verify_batch(const std::vector<int>& qs, double from, double to) {
  // The verifications are independent (const reads of the shapes): parallel_for over them.
  // Progress goes from `from` to `to` of the qap stage and, as cancellation, is reported from
  // the calling thread only (the WASM build's callback is JavaScript); the other threads stop
  // at their next alignment iteration once a verification failed or was cancelled.
  const std::size_t n = result_.solutions.size();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  result_.distortion.resize(n, nan);
  result_.orientation.resize(n, nan);
  result_.curvature.resize(n, nan);
  if (options_.keep_verification_maps) result_.verification_maps.resize(n);
  if (qs.empty()) return;
  std::vector<Verification> out(qs.size());
  std::atomic<bool> stop{false};
  std::atomic<int> finished{0};
  const std::thread::id caller = std::this_thread::get_id();
  double reported = from;
  parallel_for(static_cast<int>(qs.size()), options_.threads, [&](int i) {
    auto progress = [&](double f) {
      if (std::this_thread::get_id() == caller) {
        reported = std::max(reported, from + (to - from) * std::min(1.0, (finished.load() + f) / static_cast<double>(qs.size())));
        report(MatchStage::Qap, reported);
      }
      return !stop.load();
    };
    try {
      out[static_cast<std::size_t>(i)] = verify(qs[static_cast<std::size_t>(i)], progress);
    } catch (...) {
      stop.store(true);
      throw;
    }
    finished.fetch_add(1);
  });
  for (std::size_t i = 0; i < qs.size(); ++i) {
    const std::size_t q = static_cast<std::size_t>(qs[i]);
    result_.distortion[q] = out[i].distortion;
    result_.orientation[q] = out[i].orientation;
    result_.curvature[q] = out[i].curvature;
    if (options_.keep_verification_maps) result_.verification_maps[q] = std::move(out[i].map);
  }
  report(MatchStage::Qap, to);
}

bool Matcher::competes(std::size_t q) const {
  return hypothesis_competes(hypothesis_scores(result_), q, selection_policy(options_));
}

void Matcher::add_flipped_hypotheses() {
  const std::size_t n = result_.solutions.size();
  const std::vector<double>& d = result_.distortion;
  const std::vector<double>& o = result_.orientation;
  std::vector<std::size_t> order;
  for (std::size_t q = 0; q < n; ++q)
    if (competes(q)) order.push_back(q);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return d[a] < d[b]; });
  const bool always = options_.symmetric_flips_always;
  if (order.empty() || (!always && o[order.front()] > -options_.orientation_threshold)) return;  // no mirror problem
  // The source's symmetries: cheapest self-matchings of its features that agree with the
  // identity on at most half of the pairs (every subset of the identity costs 0).
  const Eigen::MatrixXd& Ds = s_->feature_distances;
  const int m = static_cast<int>(Ds.rows());
  IsometryQamOptions qo;
  qo.pairs = std::min(qam_pairs_, m);
  qo.k_best = std::max(options_.k_best * 60, 200);
  qo.sigma = qam_sigma_;
  qo.on_improve = [&](long long, double) { return report(MatchStage::Qap, 0.5); };
  const IsometryQamResult self = isometry_qam(Ds, Ds, qo);
  std::vector<std::vector<int>> symmetries;
  for (const IsometryQamMatching& mt : self.best) {
    std::vector<int> sigma(static_cast<std::size_t>(m), -1);
    int fixed = 0;
    for (const auto& [p, q] : mt.pairs) sigma[static_cast<std::size_t>(p)] = q, fixed += p == q;
    if (2 * fixed > qo.pairs) continue;
    bool distinct = true;
    for (const std::vector<int>& k : symmetries) {
      int agree = 0;
      for (int i = 0; i < m; ++i) agree += sigma[static_cast<std::size_t>(i)] >= 0 && sigma[static_cast<std::size_t>(i)] == k[static_cast<std::size_t>(i)];
      if (2 * agree > qo.pairs) distinct = false;
    }
    if (!distinct) continue;
    symmetries.push_back(sigma);
    if (static_cast<int>(symmetries.size()) >= options_.flip_symmetries) break;
  }
  const Eigen::MatrixXd& Dt = t_->feature_distances;
  int made = 0;
  std::vector<int> added;  // the new solutions, verified together at the end
  for (std::size_t q : order) {
    if (made >= options_.flip_hypotheses * static_cast<int>(symmetries.size())) break;
    if ((!always && o[q] > -options_.orientation_threshold) || result_.solutions[q].flipped_from >= 0) continue;
    for (const std::vector<int>& sigma : symmetries) {
      // (π∘σ)(i) = π(σ(i)): source feature i goes where its mirror partner went.
      const std::vector<int>& pi = result_.solutions[q].permutation;
      std::vector<int> flipped(pi.size(), -1);
      std::vector<std::pair<int, int>> pairs;
      for (std::size_t i = 0; i < pi.size(); ++i) {
        const int si = sigma[i];
        if (si >= 0 && pi[static_cast<std::size_t>(si)] >= 0) {
          flipped[i] = pi[static_cast<std::size_t>(si)];
          pairs.emplace_back(static_cast<int>(i), flipped[i]);
        }
      }
      ++made;
      if (pairs.size() < 3) continue;
      bool known = false;
      for (const MatchSolution& x : result_.solutions) known = known || x.permutation == flipped;
      if (known) continue;
      double cost = 0;  // Eq. 6.24 over the kept pairs (Σ_{t≠u}, as isometry_qam)
      for (const auto& [a, b] : pairs)
        for (const auto& [c, e] : pairs)
          if (a != c) {
            const double diff = Ds(a, c) - Dt(b, e);
            cost += 1 - std::exp(-diff * diff / (qam_sigma_ * qam_sigma_));
          }
      result_.solutions.push_back({flipped, cost, static_cast<int>(q)});
      added.push_back(static_cast<int>(result_.solutions.size()) - 1);
    }
  }
  verify_batch(added, 0.85, 0.95);
}

int Matcher::select_hypothesis(std::vector<std::size_t>* ties) const {
  return meshmatch::select_hypothesis(hypothesis_scores(result_), selection_policy(options_), ties);
}

std::vector<std::pair<int, double>> Matcher::rank_candidates() const {
  return rank_hypotheses(hypothesis_scores(result_), selection_policy(options_));
}

double Matcher::orientation_score(const std::vector<int>& map) const {
  // Local Jacobian signs of the dense map on small geodesic disks (core/include/meshmatch/maps/map_orientation.h),
  // relative to each mesh's winding. Intrinsic measures cannot tell the mirror image of a
  // bilaterally symmetric shape from the truth; this can.
  return orientation_ ? orientation_->score(map).score : map_orientation(s_->unit, t_->unit, map, options_.orientation).score;
}

double Matcher::cycle_error(const std::vector<int>& s2t, const std::vector<int>& t2s) const {
  // Mean d(x, T⁻¹(T(x))) over the samples of both shapes (landmark lower bounds, Eq. 3.3).
  double sum = 0;
  std::size_t cnt = 0;
  for (int x : s_->samples) sum += s_->bounds->lower(x, t2s[static_cast<std::size_t>(s2t[static_cast<std::size_t>(x)])]), ++cnt;
  for (int y : t_->samples) sum += t_->bounds->lower(y, s2t[static_cast<std::size_t>(t2s[static_cast<std::size_t>(y)])]), ++cnt;
  return cnt ? sum / static_cast<double>(cnt) : 0.0;
}

double Matcher::map_distortion(const std::vector<int>& map) const { return map_distortion(*s_, *t_, map); }

double Matcher::map_distortion(const Shape& from, const Shape& to, const std::vector<int>& map) {
  return map_distortion(from.samples, from.sample_distances, to, map);
}

double Matcher::map_distortion(const std::vector<int>& S, const Eigen::MatrixXd& sample_distances, const Shape& to,
                               const std::vector<int>& map) {
  // Mean |d(x, y) − d'(T x, T y)| over pairs of the samples S of the map's domain (landmark
  // bounds d_min; sample_distances: d_min between them on that shape).
  const int ns = static_cast<int>(S.size());
  double sum = 0;
  long long cnt = 0;
  for (int a = 0; a < ns; ++a)
    for (int b = a + 1; b < ns; ++b) {
      sum += std::abs(sample_distances(a, b) - to.bounds->lower(map[static_cast<std::size_t>(S[static_cast<std::size_t>(a)])], map[static_cast<std::size_t>(S[static_cast<std::size_t>(b)])]));
      ++cnt;
    }
  return cnt ? sum / static_cast<double>(cnt) : 0.0;
}

const MatchResult& Matcher::rerun(int chosen, const std::vector<std::pair<int, int>>& added, const std::vector<int>& removed) {
  if (!s_) throw Error(ErrorKind::Usage, "run() the matcher before re-running a stage");
  if (chosen < 0 || chosen >= static_cast<int>(result_.solutions.size()))
    throw Error(ErrorKind::Usage, "QAP solution " + std::to_string(chosen) + " does not exist (" +
                                      std::to_string(result_.solutions.size()) + " solutions)");
  for (const auto& [a, b] : added)
    if (a < 0 || a >= source_.V.rows() || b < 0 || b >= target_.V.rows())
      throw Error(ErrorKind::Usage, "correspondence (" + std::to_string(a) + ", " + std::to_string(b) + ") is out of range");
  result_.chosen = chosen;
  user_choice_ = true;
  align_from_ = 0;
  align_to_ = 1;
  // (Input vertex indices → the matched components': a vertex off the component acts as its
  // nearest component vertex, MatchOptions::largest_component.)
  added_.clear();
  for (const auto& [a, b] : added)
    added_.emplace_back(s_->part.from_input[static_cast<std::size_t>(a)], t_->part.from_input[static_cast<std::size_t>(b)]);
  removed_.clear();
  for (int v : removed)
    if (v >= 0 && v < source_.V.rows()) removed_.push_back(s_->part.from_input[static_cast<std::size_t>(v)]);
  profile_.clear();
  apply(final_stage(result_.chosen));
  report(MatchStage::Align, 1.0);
  stage_refine();
  {
    ProfileTimer timer(&profile_, "publish");
    publish();
  }
  (partial_ ? published_ : result_).profile = profile_.entries();
  report(MatchStage::Refine, 1.0);
  return result();
}

}  // namespace meshmatch
