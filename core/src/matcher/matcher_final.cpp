// meshmatch — the matcher's final stage (matcher.h MatchOptions::finalists): one hypothesis's
// PMF, Green's alignment, trilateration and re-alignment, and the finalists, run in phases
// (the alignments and re-alignments on all threads, the trilaterations in rank order).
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

#include "matcher_internal.h"

namespace meshmatch {

using detail::since;

Matcher::FinalStage Matcher::final_stage(int solution, const std::function<bool(const std::vector<int>&, const std::vector<int>&)>& checkpoint) const {
  FinalStage f;
  const auto t0 = std::chrono::steady_clock::now();
  report(MatchStage::Pmf, 0);
  pmf_for(solution, f.sparse, f.dense);
  f.pmf_seconds = since(t0);
  profile_.add(run_prefix() + "final.pmf", f.pmf_seconds);
  f.complete = align_final(f, checkpoint);
  return f;
}

void Matcher::apply(FinalStage&& f) {
  result_.sparse = std::move(f.sparse);
  result_.dense_constraints = std::move(f.dense);
  result_.source_to_target = std::move(f.s2t);
  result_.target_to_source = std::move(f.t2s);
  result_.alignment_energy = std::move(f.energy);
  result_.trilateration_anchors = f.anchors;
  result_.trilateration_fields = f.fields;
  result_.trilateration_moved = f.moved;
  result_.seconds[3] = f.pmf_seconds;
  result_.seconds[4] = f.align_seconds;
}

AlignmentResult Matcher::align(const std::vector<std::pair<int, int>>& sparse, const std::vector<std::pair<int, int>>& dense,
                               int iterations, int rounds, const std::function<bool(double)>& progress, bool final_map, int threads) const {
  AlignmentOptions ao = options_.alignment;
  ao.iterations = iterations;
  const int its = std::max(1, iterations);
  int round = 0;  // the progress runs once over all solves (the first and `rounds` refinements)
  ao.progress = [&](int it, double) { return progress((round + static_cast<double>(it) / its) / (rounds + 1)); };
  // The final map needs both directions (the finalists' cycle error), on all threads; a
  // verification (run in parallel with others) only the forward one; a solve followed by a
  // refinement round only the samples' images.
  const AlignmentOptions::Maps maps = final_map ? AlignmentOptions::Maps::Both : AlignmentOptions::Maps::SourceToTarget;
  ao.threads = final_map ? (threads >= 0 ? threads : options_.threads) : 1;
  ao.maps = rounds > 0 ? AlignmentOptions::Maps::None : maps;
  const std::vector<FunctionalConstraint> oriented = orientation_constraints(sparse);
  AlignmentResult r = aligner_->solve(dense, oriented, ao);
  // Refinement: the samples whose image under the current map is geodesically consistent with
  // the other samples' images (per-sample distortion below the median) become constraints
  // too, and the alignment is solved again — a few correct-but-imprecise sparse pairs otherwise
  // leave parts of the shape (tails, fingers) misaligned.
  for (; round < rounds;) {
    ++round;
    const std::vector<int>& S = s_->samples;
    const std::vector<int> img = aligner_->images(r, S);  // T(S[b])
    const int ns = std::min(static_cast<int>(S.size()), std::max(2, options_.refine_samples));
    std::vector<double> dist(static_cast<std::size_t>(ns), 0.0);
    for (int a = 0; a < ns; ++a) {
      const int ta = img[static_cast<std::size_t>(a)];
      double sum = 0;
      for (int b = 0; b < static_cast<int>(S.size()); ++b) sum += std::abs(s_->sample_distances(a, b) - t_->bounds->lower(ta, img[static_cast<std::size_t>(b)]));
      dist[static_cast<std::size_t>(a)] = sum / static_cast<double>(S.size());
    }
    std::vector<double> sorted = dist;
    std::nth_element(sorted.begin(), sorted.begin() + ns / 2, sorted.end());
    const double median = sorted[static_cast<std::size_t>(ns / 2)];
    std::vector<std::pair<int, int>> constraints = dense;
    for (int a = 0; a < ns; ++a)
      if (dist[static_cast<std::size_t>(a)] <= median) constraints.emplace_back(S[static_cast<std::size_t>(a)], img[static_cast<std::size_t>(a)]);
    ao.maps = round < rounds ? AlignmentOptions::Maps::None : maps;
    r = aligner_->solve(constraints, oriented, ao);
  }
  return r;
}

bool Matcher::trilaterates() const {
  return options_.trilaterate && s_->method == FieldMethod::Exact && t_->method == FieldMethod::Exact &&
         t_->unit.V.rows() <= options_.trilateration_max_vertices;
}

void Matcher::final_alignment(FinalStage& f, int threads, const std::function<bool(double)>& progress) const {
  ProfileTimer timer(&profile_, run_prefix() + "final.align");
  const AlignmentResult r = align(f.sparse, f.dense, options_.alignment.iterations, options_.refine_rounds, progress, true, threads);
  f.s2t = r.source_to_target;
  f.t2s = r.target_to_source;
  f.energy = r.energy;
  f.anchors = 0;
  f.moved = 0;
  f.fields = 0;
}

TrilaterationResult Matcher::final_trilateration(FinalStage& f, const std::function<bool(double)>& progress) const {
  // Source fields of the landmarks (the bounds' rows) → trilaterated maps.
  const GeodesicBounds& B = *s_->bounds;
  const int ns = B.num_vertices(), all = B.num_landmarks();
  const int k = options_.trilateration_anchors > 0 ? std::min(options_.trilateration_anchors, all) : all;
  // The bounds' float rows as they are (#V × all, vertex-major), no copy; the first k columns.
  const Eigen::Map<const RowMatrixXf> rows(B.row(0), ns, all);
  const auto Fs = rows.leftCols(k);
  const std::vector<int> anchors(B.landmarks().begin(), B.landmarks().begin() + k);
  TrilaterationOptions to = options_.trilateration;
  to.progress = progress;
  to.cache = field_cache_;
  const auto t0 = std::chrono::steady_clock::now();
  TrilaterationResult tr = trilaterate_map(Fs, anchors, *t_->geodesics, f.s2t, to, f.t2s);
  profile_.add(run_prefix() + "final.trilateration_fields", tr.field_seconds);
  profile_.add(run_prefix() + "final.trilateration_maps", since(t0) - tr.field_seconds);
  f.anchors = static_cast<int>(tr.anchors_used.size());
  f.fields = tr.fields_computed;
  return tr;
}

void Matcher::final_realignment(FinalStage& f, TrilaterationResult&& tr, int threads, const std::function<bool(double)>& progress) const {
  const std::vector<int> aligned = f.s2t;  // the alignment's map (what `moved` compares with)
  if (options_.trilateration_realign) {
    std::vector<std::pair<int, int>> constraints = f.dense;
    const std::vector<int>& S = s_->samples;
    const int m = std::min(static_cast<int>(S.size()), std::max(2, options_.refine_samples));
    for (int a = 0; a < m; ++a) constraints.emplace_back(S[static_cast<std::size_t>(a)], tr.source_to_target[static_cast<std::size_t>(S[static_cast<std::size_t>(a)])]);
    AlignmentOptions ao = options_.alignment;
    const int its = std::max(1, ao.iterations);
    ao.progress = [&](int it, double) { return progress(static_cast<double>(it) / its); };
    ao.threads = threads;
    ProfileTimer realign(&profile_, run_prefix() + "final.realign");
    const AlignmentResult r2 = aligner_->solve(constraints, orientation_constraints(f.sparse), ao);
    realign.stop();
    f.s2t = r2.source_to_target;
    f.t2s = r2.target_to_source;
  } else {
    f.s2t = std::move(tr.source_to_target);
    f.t2s = std::move(tr.target_to_source);
  }
  std::size_t moved = 0;
  for (std::size_t v = 0; v < aligned.size(); ++v) moved += aligned[v] != f.s2t[v];
  f.moved = aligned.empty() ? 0.0 : static_cast<double>(moved) / static_cast<double>(aligned.size());
  for (const auto& [a, b] : added_) {  // the user's pairs stay as given
    f.s2t[static_cast<std::size_t>(a)] = b;
    f.t2s[static_cast<std::size_t>(b)] = a;
  }
}

bool Matcher::align_final(FinalStage& f, const std::function<bool(const std::vector<int>&, const std::vector<int>&)>& checkpoint) const {
  const auto t0 = std::chrono::steady_clock::now();
  report(MatchStage::Align, 0.0);
  const bool trilaterate = trilaterates();
  // The stage's progress: the alignment, then (when trilaterating) the target fields and the
  // re-alignment — each part reports and may cancel (the fields are most of the time at 28k).
  const double a_end = trilaterate ? 0.3 : 1.0, t_end = 0.9;
  final_alignment(f, -1, [&](double x) { return report(MatchStage::Align, a_end * x); });
  if (trilaterate && checkpoint && !checkpoint(f.s2t, f.t2s)) {
    f.align_seconds = since(t0);
    return false;
  }
  if (trilaterate) {
    TrilaterationResult tr = final_trilateration(f, [&](double x) { return report(MatchStage::Align, a_end + (t_end - a_end) * x); });
    final_realignment(f, std::move(tr), options_.threads, [&](double x) { return report(MatchStage::Align, t_end + (1 - t_end) * x); });
  }
  f.align_seconds = since(t0);
  return true;
}


void Matcher::choose_among_finalists() {
  // MatchOptions::finalists: the best few competing hypotheses by their verification maps each
  // get the final stage; their final maps decide (MatchOptions::finalist_score). A challenger
  // whose map after the alignment clearly cannot win stops there (finalist_prune_ratio). The
  // final stage's outputs of each are kept until the winner is known, the winner's are restored.
  const std::vector<int> fin = select_finalists(rank_candidates(), selection_policy(options_));
  const FinalistPolicy policy = finalist_policy(options_);
  if (fin.size() < 2) {
    apply(final_stage(result_.chosen));
    return;
  }
  const std::size_t n = result_.solutions.size();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> fd(n, nan), fh(n, nan), fc(n, nan), fo(n, nan), ec(n, nan), eo(n, nan);
  std::vector<double> fdb(n, nan), fhb(n, nan);  // target → source
  // Anchor images the finalists share (within the trilateration's reuse_radius) share fields.
  TrilaterationFieldCache cache;
  field_cache_ = &cache;
  struct Reset {
    Matcher* m;
    ~Reset() { m->field_cache_ = nullptr, m->align_from_ = 0, m->align_to_ = 1; }
  } reset{this};
  align_from_ = 0;
  align_to_ = 1;
  // The finalists in three phases, each finalist's work the same as align_final's: (A) PMF and
  // alignment, then the checkpoint scores, of all finalists at once on options.threads; (B)
  // the trilaterations in rank order (their target fields are parallel already, and the field
  // cache fills in the same order as one finalist after the other: the same maps); (C) the
  // re-alignments and final scores of those that went on, at once. The checkpoint compares a
  // challenger only with the best-ranked finalist's early cycle error, known after A.
  const auto t_fin = std::chrono::steady_clock::now();
  const int count = static_cast<int>(fin.size());
  std::vector<FinalStage> finals(fin.size());  // per finalist (a stopped one: empty)
  const bool trilaterate = trilaterates();
  const double a_end = trilaterate ? 0.3 : 0.9, t_end = 0.9;
  const std::thread::id caller = std::this_thread::get_id();
  // Runs body(k) for the finalists `ks` on options.threads; progress(k)(x) reports the phase's
  // fraction from..to from the calling thread only (the WASM build's callback is JavaScript) and
  // stops the other threads once one failed or was cancelled.
  auto in_parallel = [&](const std::vector<int>& ks, double from, double to,
                         const std::function<void(int, const std::function<bool(double)>&)>& body) {
    std::atomic<bool> stop{false};
    std::atomic<int> finished{0};
    double reported = from;
    const int m = static_cast<int>(ks.size());
    parallel_for(m, options_.threads, [&](int i) {
      auto progress = [&](double x) {
        if (std::this_thread::get_id() == caller) {
          reported = std::max(reported, from + (to - from) * std::min(1.0, (finished.load() + x) / static_cast<double>(m)));
          report(MatchStage::Align, reported);
        }
        return !stop.load();
      };
      try {
        body(ks[static_cast<std::size_t>(i)], progress);
      } catch (...) {
        stop.store(true);
        throw;
      }
      finished.fetch_add(1);
    });
  };
  report(MatchStage::Pmf, 0);
  report(MatchStage::Align, 0);
  std::vector<int> all(fin.size());
  std::iota(all.begin(), all.end(), 0);
  in_parallel(all, 0.0, a_end, [&](int k, const std::function<bool(double)>& progress) {
    FinalStage& f = finals[static_cast<std::size_t>(k)];
    const auto tp = std::chrono::steady_clock::now();
    pmf_for(fin[static_cast<std::size_t>(k)], f.sparse, f.dense);
    f.pmf_seconds = since(tp);
    profile_.add(run_prefix() + "final.pmf", f.pmf_seconds);
    final_alignment(f, 1, progress);
    f.align_seconds = since(tp) - f.pmf_seconds;
    if (trilaterate) {  // the checkpoint's scores (MatchOptions::finalist_prune_ratio)
      const std::size_t q = static_cast<std::size_t>(fin[static_cast<std::size_t>(k)]);
      ProfileTimer scores(&profile_, run_prefix() + "final.scores");
      ec[q] = cycle_error(f.s2t, f.t2s);
      eo[q] = orientation_score(f.s2t);
    }
  });
  // The checkpoint: the best-ranked (k = 0) always goes on; a challenger stops if its map
  // clearly cannot win (a symmetric flip only by the wider finalist_flip_prune_ratio).
  std::vector<int> going_on;
  for (int k = 0; k < count; ++k) {
    const std::size_t q = static_cast<std::size_t>(fin[static_cast<std::size_t>(k)]);
    if (!trilaterate || finalist_continues(k, result_.solutions[q].flipped_from >= 0, ec[q], eo[q], ec[static_cast<std::size_t>(fin.front())], policy))
      going_on.push_back(k);
    else
      finals[static_cast<std::size_t>(k)] = FinalStage{};
  }
  std::vector<TrilaterationResult> tri(fin.size());
  if (trilaterate)
    for (std::size_t i = 0; i < going_on.size(); ++i) {
      const double from = a_end + (t_end - a_end) * static_cast<double>(i) / static_cast<double>(going_on.size());
      const double to = a_end + (t_end - a_end) * static_cast<double>(i + 1) / static_cast<double>(going_on.size());
      const std::size_t k = static_cast<std::size_t>(going_on[i]);
      tri[k] = final_trilateration(finals[k], [&](double x) { return report(MatchStage::Align, from + (to - from) * x); });
    }
  in_parallel(going_on, t_end, 1.0, [&](int k, const std::function<bool(double)>& progress) {
    FinalStage& f = finals[static_cast<std::size_t>(k)];
    if (trilaterate) final_realignment(f, std::move(tri[static_cast<std::size_t>(k)]), 1, progress);
    const std::size_t q = static_cast<std::size_t>(fin[static_cast<std::size_t>(k)]);
    ProfileTimer scores(&profile_, run_prefix() + "final.scores");
    fd[q] = map_distortion(f.s2t);
    fh[q] = map_correlation(s_->curvature.H, s_->curvature.mass, t_->curvature.H, f.s2t);
    fc[q] = cycle_error(f.s2t, f.t2s);
    fo[q] = orientation_score(f.s2t);
    fdb[q] = map_distortion(*t_, *s_, f.t2s);
    fhb[q] = map_correlation(t_->curvature.H, t_->curvature.mass, s_->curvature.H, f.t2s);
  });
  double pmf_s = 0;
  for (const FinalStage& f : finals) pmf_s += f.pmf_seconds;
  const double align_s = std::max(0.0, since(t_fin) - pmf_s);
  const int win = choose_finalist(fin, FinalistScores{fc, fo, fd, fdb, fh, fhb}, policy);
  const std::size_t w = static_cast<std::size_t>(std::find(fin.begin(), fin.end(), win) - fin.begin());
  result_.finalists = fin;
  if (options_.keep_finalist_maps) {
    result_.finalist_source_to_target.assign(n, {});
    result_.finalist_target_to_source.assign(n, {});
    for (std::size_t k = 0; k < fin.size(); ++k) {
      result_.finalist_source_to_target[static_cast<std::size_t>(fin[k])] = finals[k].s2t;
      result_.finalist_target_to_source[static_cast<std::size_t>(fin[k])] = finals[k].t2s;
    }
  }
  result_.chosen = win;
  apply(std::move(finals[w]));  // the winner's final stage; the seconds are all finalists' (below)
  result_.finalist_fields = 0;
  for (const FinalStage& x : finals) result_.finalist_fields += x.fields;
  result_.finalist_fields_shared = cache.hits;
  result_.final_distortion = std::move(fd);
  result_.final_distortion_back = std::move(fdb);
  result_.final_curvature_back = std::move(fhb);
  result_.final_curvature = std::move(fh);
  result_.final_cycle = std::move(fc);
  result_.final_orientation = std::move(fo);
  result_.early_cycle = std::move(ec);
  result_.early_orientation = std::move(eo);
  result_.seconds[3] = pmf_s;
  result_.seconds[4] = align_s;
}


}  // namespace meshmatch
