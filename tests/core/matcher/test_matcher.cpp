// The automatic matcher (thesis ch. 7.1) against ground truth on real pairs of every dataset
// family with dense ground truth: the Kim et al. protocol (fraction of points whose mapped
// point lies within 0.25·√area of the true one, geodesically), allowing the symmetric flip
// where the data set provides it. Thresholds sit below the measured values (see the comments;
// `bench/match_bench.cpp` prints the table for all pairs, including the ones that fail).
#include <catch2/catch.hpp>

#include "skip.h"
#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <string>

#include <meshmatch/util/error.h>
#include <meshmatch/maps/map_evaluation.h>
#include <meshmatch/maps/map_orientation.h>
#include <meshmatch/matcher/matcher.h>
#include <meshmatch/io/mesh_io.h>
#include "shapes.h"
#include <meshmatch/mesh/surface_sampling.h>

using namespace meshmatch;

namespace {
bool have(const std::string& path) { return std::ifstream(path).good(); }

// Fraction under 0.25 against the ground truth and (if given) its flipped version: the best.
double kim_fraction(const Mesh& S, const Mesh& T, const MatchResult& r, const std::string& dir, const std::string& a,
                    const std::string& b, bool allow_flip = true) {
  std::vector<Correspondences> gts;
  const int ns = static_cast<int>(S.V.rows()), nt = static_cast<int>(T.V.rows());
  if (a.empty()) {
    gts.push_back(identity_correspondences(ns, nt));
  } else {
    const std::vector<int> s = read_vertex_ids(dir + "corres/" + a + ".vts", ns);
    gts.push_back(correspondences_from_ids(s, read_vertex_ids(dir + "corres/" + b + ".vts", nt)));
    if (allow_flip && have(dir + "corres/" + b + ".sym.vts")) gts.push_back(correspondences_from_ids(s, read_vertex_ids(dir + "corres/" + b + ".sym.vts", nt)));
  }
  MapEvaluationOptions eo;
  eo.method = FieldMethod::Exact;  // the heat method is off by up to 5–10 % on TOSCA 5k remeshes
  eo.max_pairs = 300;
  const std::vector<std::vector<int>> maps(gts.size(), r.source_to_target);
  double best = 0;
  for (const MapEvaluation& e : evaluate_maps(T, maps, gts, eo)) best = std::max(best, e.fraction_below_025);
  return best;
}

// The feature QAM of 8 of 14 points, the default until 17 Dec. The mechanism tests below (a
// mirror image composed with the symmetry, a turned twin told apart by curvature, a partly
// mirrored or misplaced map repaired, the finalist rules) were written against the hypotheses it
// offers on their pairs; the default QAM now (10 of 18) gets most of those pairs right before
// the mechanism is needed (measured 17 Dec: TOSCA cat3 → 2 0.94 under the cycle rule, victoria1
// → 2 0.98 without the orientation check, centaur0 → 2 1.00 without trilateration).
MatchOptions qam_8_of_14(MatchOptions o = {}) {
  o.qam_pairs = 8;
  o.target_candidates = 14;
  o.second_neighbourhood = 0;  // one run: the mechanisms act within it
  return o;
}
// Runs the matcher, expecting a meshmatch::Error: its kind and message (Usage, "" if none came).
std::pair<ErrorKind, std::string> run_error(Matcher& m) {
  try {
    m.run();
  } catch (const Error& e) {
    return {e.kind(), e.what()};
  }
  FAIL("no error");
  return {ErrorKind::Usage, ""};
}
}  // namespace

TEST_CASE("matcher: accuracy on TOSCA, FAUST and SCAPE pairs (Kim protocol, symmetric flip allowed)", "[matcher][shared]") {
  const std::string root = std::string(MESHMATCH_SHARED_DATA) + "/";
  MESHMATCH_SKIP_IF(!have(root + "tosca_5k_bcicp/wolf0.off"), "../shared/data not present: skipped");
  struct Case { std::string dir, a, b; bool identity; double min_fraction; };
  // Measured (default options, exact geodesics, flip allowed; bench/match_bench.cpp prints
  // every pair): see bench/README.md. michael0→2 needs the orientation constraints (0.29
  // without: the alignment comes out partly mirrored front to back) and the selection by
  // curvature. cat0→3 measured 0.92 (its 4th hypothesis; the 7th gives 1.00; k_best = 8),
  // SCAPE 000→004 1.00 through a symmetric flip (0.63 without symmetric_flips_always),
  // victoria needs the cost ratio of the selection.
  const std::vector<Case> cases = {
      {"tosca_5k_bcicp/", "wolf0", "wolf1", false, 0.95},
      {"tosca_5k_bcicp/", "centaur0", "centaur1", false, 0.95},
      {"tosca_5k_bcicp/", "horse0", "horse5", false, 0.95},
      {"tosca_5k_bcicp/", "cat0", "cat1", false, 0.95},
      {"tosca_5k_bcicp/", "cat0", "cat3", false, 0.9},
      {"tosca_5k_bcicp/", "victoria0", "victoria1", false, 0.95},
      {"tosca_5k_bcicp/", "michael0", "michael2", false, 0.95},
      {"faust_5k_bcicp/", "tr_reg_000", "tr_reg_011", false, 0.95},
      {"scape/", "mesh000", "mesh004", true, 0.9},
  };
  for (const Case& c : cases) {
    const std::string dir = root + c.dir;
    const Mesh S = read_mesh_file(dir + c.a + ".off"), T = read_mesh_file(dir + c.b + ".off");
    Matcher m(S, T);
    const MatchResult& r = m.run();
    INFO(c.dir << c.a << " → " << c.b);
    REQUIRE(r.qap_certified);
    REQUIRE(r.qap_lower_bound <= r.qap_upper_bound + 1e-12);
    REQUIRE(r.solutions.size() >= 2);
    // The QAM solutions in ascending cost, then any symmetric flips of them.
    for (std::size_t i = 1; i < r.solutions.size(); ++i) {
      if (r.solutions[i].flipped_from < 0) REQUIRE(r.solutions[i - 1].flipped_from < 0);
      if (r.solutions[i].flipped_from < 0) REQUIRE(r.solutions[i].cost >= r.solutions[i - 1].cost);
      else REQUIRE(r.solutions[i].flipped_from < static_cast<int>(i));
    }
    REQUIRE(r.distortion.size() == r.solutions.size());
    // Only the competing hypotheses (cost ≤ 2× the cheapest; a flip: if its origin competes)
    // are verified; the others have NaN scores and are never chosen.
    for (std::size_t i = 0; i < r.solutions.size(); ++i) {
      const int base = r.solutions[i].flipped_from >= 0 ? r.solutions[i].flipped_from : static_cast<int>(i);
      const bool competes = base == 0 || r.solutions[static_cast<std::size_t>(base)].cost <= 2 * r.solutions[0].cost + 1e-12;
      CHECK(std::isfinite(r.distortion[i]) == competes);
      CHECK(std::isfinite(r.curvature[i]) == competes);
    }
    CHECK(std::isfinite(r.distortion[static_cast<std::size_t>(r.chosen)]));
    REQUIRE(r.source_to_target.size() == static_cast<std::size_t>(S.V.rows()));
    const double f = kim_fraction(S, T, r, dir, c.identity ? "" : c.a, c.identity ? "" : c.b);
    INFO("fraction under 0.25: " << f);
    CHECK(f >= c.min_fraction);
  }
}

TEST_CASE("matcher: user edits re-run from the PMF stage; bad edits are usage errors", "[matcher][shared]") {
  const std::string dir = std::string(MESHMATCH_SHARED_DATA) + "/tosca_5k_bcicp/";
  MESHMATCH_SKIP_IF(!have(dir + "wolf0.off"), "../shared/data not present: skipped");
  const Mesh S = read_mesh_file(dir + "wolf0.off"), T = read_mesh_file(dir + "wolf1.off");
  Matcher m(S, T);
  const MatchResult first = m.run();
  REQUIRE(first.solutions.size() >= 2);
  // Another solution: the sparse pairs are exactly that solution's.
  const MatchResult& r1 = m.rerun(1, {});
  REQUIRE(r1.chosen == 1);
  std::size_t matched = 0;
  for (int q : r1.solutions[1].permutation) matched += q >= 0;
  REQUIRE(r1.sparse.size() == matched);
  // An added pair replaces the feature pair of its source vertex; a removed one disappears.
  const int v = first.sparse[0].first;
  const MatchResult& r2 = m.rerun(first.chosen, {{v, 17}, {5, 6}}, {first.sparse[1].first});
  REQUIRE(std::count(r2.sparse.begin(), r2.sparse.end(), std::make_pair(v, 17)) == 1);
  REQUIRE(std::count(r2.sparse.begin(), r2.sparse.end(), std::make_pair(5, 6)) == 1);
  for (const auto& p : r2.sparse) REQUIRE(p.first != first.sparse[1].first);
  REQUIRE_THROWS_AS(m.rerun(99, {}), Error);
  REQUIRE_THROWS_AS(m.rerun(0, {{0, 1 << 20}}), Error);
}

TEST_CASE("matcher: the mirror-image hypothesis is rejected by orientation, whatever the winding", "[matcher][shared]") {
  // FAUST 020 → 032: the left/right-swapped hypothesis has the lower distortion without the
  // orientation constraints (0.022 against 0.029 for the true map; its map is the mirror image,
  // 0.39 without flip); with them it becomes the 180°-turned twin (0.26). The true map is
  // measured 1.000 without flip. Reversing every face of the target (inward winding) must not
  // change that: the orientation score, the orientation constraints and the mean curvature all
  // compensate for the winding.
  const std::string dir = std::string(MESHMATCH_SHARED_DATA) + "/faust_5k_bcicp/";
  MESHMATCH_SKIP_IF(!have(dir + "tr_reg_020.off"), "../shared/data not present: skipped");
  const Mesh S = read_mesh_file(dir + "tr_reg_020.off");
  Mesh T = read_mesh_file(dir + "tr_reg_032.off");
  Matcher m(S, T);
  const MatchResult r = m.run();
  const double f = kim_fraction(S, T, r, dir, "tr_reg_020", "tr_reg_032", false);
  INFO("fraction under 0.25 without flip: " << f << ", chosen " << r.chosen);
  CHECK(f >= 0.9);
  REQUIRE(r.orientation.size() == r.solutions.size());
  CHECK(r.orientation[static_cast<std::size_t>(r.chosen)] > 0);
  T.F.col(1).swap(T.F.col(2));
  Matcher inward(S, T);
  const MatchResult& ri = inward.run();
  CHECK(ri.chosen == r.chosen);
  CHECK(ri.orientation[static_cast<std::size_t>(ri.chosen)] > 0);
  CHECK(kim_fraction(S, T, ri, dir, "tr_reg_020", "tr_reg_032", false) >= 0.9);
}

TEST_CASE("matcher: a mirror-image pick is composed with the source's symmetry", "[matcher][shared]") {
  // TOSCA centaur0 → centaur1 without the orientation constraints and with the distortion rule
  // (the mechanism on its own; with the defaults QAM hypothesis 1 is right and no flip is
  // needed): the lowest-distortion QAM hypothesis is the mirror image (orientation −1.0, 0.57
  // under 0.25 without flip), and no competing QAM hypothesis is both orientation-preserving and
  // as good. Its composition with the source's symmetry (a flipped hypothesis, appended after
  // the QAM ones) is the true map: measured 1.000 without flip. Without symmetric flips only QAM
  // solutions are offered.
  const std::string dir = std::string(MESHMATCH_SHARED_DATA) + "/tosca_5k_bcicp/";
  MESHMATCH_SKIP_IF(!have(dir + "centaur0.off"), "../shared/data not present: skipped");
  const Mesh S = read_mesh_file(dir + "centaur0.off"), T = read_mesh_file(dir + "centaur1.off");
  MatchOptions mo = qam_8_of_14();
  mo.orientation_weight = 0;
  mo.select_by_curvature = false;
  mo.symmetric_flips_always = false;
  Matcher m(S, T, mo);
  const MatchResult r = m.run();
  const int k = MatchOptions{}.k_best;
  INFO("chosen " << r.chosen << " of " << r.solutions.size());
  REQUIRE(static_cast<int>(r.solutions.size()) > k);
  for (int q = 0; q < static_cast<int>(r.solutions.size()); ++q) CHECK((r.solutions[static_cast<std::size_t>(q)].flipped_from >= 0) == (q >= k));
  CHECK(r.solutions[static_cast<std::size_t>(r.chosen)].flipped_from >= 0);
  CHECK(r.orientation[static_cast<std::size_t>(r.chosen)] >= 0.5);
  CHECK(kim_fraction(S, T, r, dir, "centaur0", "centaur1", false) >= 0.95);
  MatchOptions no = mo;
  no.symmetric_flips = false;
  Matcher plain(S, T, no);
  const MatchResult& rp = plain.run();
  CHECK(static_cast<int>(rp.solutions.size()) <= k);
  for (const MatchSolution& s : rp.solutions) CHECK(s.flipped_from == -1);
}

TEST_CASE("matcher: curvature tells a human's map from its 180-degree-turned twin", "[matcher][shared]") {
  // TOSCA michael0 → michael1. Hypotheses 0 (true) and 1 (left and right swapped) have nearly
  // the same QAM cost. With the orientation constraints both dense maps preserve orientation, so
  // hypothesis 1 becomes the 180°-turned twin (front ↔ back): a near-isometry with the LOWER
  // verification distortion (measured 0.0242 against 0.0263), 0.21 under 0.25. The mean
  // curvature tells them apart (correlation 0.69 against 0.78): the truth is taken, 0.94.
  const std::string dir = std::string(MESHMATCH_SHARED_DATA) + "/tosca_5k_bcicp/";
  MESHMATCH_SKIP_IF(!have(dir + "michael0.off"), "../shared/data not present: skipped");
  const Mesh S = read_mesh_file(dir + "michael0.off"), T = read_mesh_file(dir + "michael1.off");
  Matcher m(S, T, qam_8_of_14());
  const MatchResult& r = m.run();
  REQUIRE(r.curvature.size() == r.solutions.size());
  const double f = kim_fraction(S, T, r, dir, "michael0", "michael1", false);
  INFO("chosen " << r.chosen << ", fraction " << f);
  CHECK(f >= 0.9);
  std::size_t lowest = 0;
  for (std::size_t q = 0; q < r.distortion.size(); ++q)
    if (r.solutions[q].cost <= 2 * r.solutions[0].cost && r.distortion[q] < r.distortion[lowest]) lowest = q;
  CHECK(static_cast<int>(lowest) != r.chosen);  // the curvature overrode the distortion
  CHECK(r.curvature[static_cast<std::size_t>(r.chosen)] > r.curvature[lowest]);
  CHECK(map_orientation(S, T, r.source_to_target).score >= 0.9);
}

TEST_CASE("matcher: orientation constraints straighten a partly mirrored human map", "[matcher][shared]") {
  // TOSCA michael0 → michael3, QAM hypothesis 1 (the true feature matching). Its hands, feet
  // and head lie near one plane, so without the orientation constraints the alignment leaves
  // the front/back-odd directions free and comes out partly mirrored front to back: measured
  // orientation score 0.09, 0.99 under 0.25 but with normals agreeing with the ground truth's
  // only 0.35 on average. With them: orientation 1.00, 1.000 under 0.25.
  const std::string dir = std::string(MESHMATCH_SHARED_DATA) + "/tosca_5k_bcicp/";
  MESHMATCH_SKIP_IF(!have(dir + "michael0.off"), "../shared/data not present: skipped");
  const Mesh S = read_mesh_file(dir + "michael0.off"), T = read_mesh_file(dir + "michael3.off");
  Matcher m(S, T, qam_8_of_14());
  m.run();
  const MatchResult r = m.rerun(1, {});
  const double with = map_orientation(S, T, r.source_to_target).score;
  MatchOptions no = qam_8_of_14();
  no.orientation_weight = 0;
  Matcher plain(S, T, no);
  plain.run();
  const MatchResult& rp = plain.rerun(1, {});
  const double without = map_orientation(S, T, rp.source_to_target).score;
  INFO("orientation with " << with << ", without " << without);
  CHECK(with >= 0.9);
  CHECK(without < 0.5);
  CHECK(kim_fraction(S, T, r, dir, "michael0", "michael3", false) >= 0.95);
}

TEST_CASE("matcher: progress is monotone, cancelling during prepare or trilateration stops it, errors of the concurrent target surface", "[matcher]") {
  // An ellipsoid (semi-axes 1, 0.7, 0.5) and a rotated, scaled copy, 642 vertices each; one
  // thread (shapes one after the other) and two (the target prepared on a second thread).
  const auto [S, T] = test::ellipsoid_pair();
  for (int threads : {1, 2}) {
    INFO("threads " << threads);
    MatchOptions mo;
    mo.threads = threads;
    mo.k_best = 2;
    mo.finalists = 1;  // one align stage: its parts' progress is counted below (finalists: their own test)
    mo.second_neighbourhood = 0;  // one run (two runs: checked after this)
    std::vector<std::pair<int, double>> events;
    mo.progress = [&](MatchStage st, double f) {
      events.emplace_back(static_cast<int>(st), f);
      return true;
    };
    Matcher m(S, T, mo);
    const MatchResult& r = m.run();
    REQUIRE(r.source_to_target.size() == static_cast<std::size_t>(S.V.rows()));
    REQUIRE(!events.empty());
    CHECK(events.front() == std::make_pair(0, 0.0));
    // The refine stage comes last (core/include/meshmatch/maps/map_refinement.h), after the align stage completed.
    const int refine = static_cast<int>(MatchStage::Refine);
    CHECK(events.back() == std::make_pair(refine, 1.0));
    CHECK(std::find(events.begin(), events.end(), std::make_pair(static_cast<int>(MatchStage::Align), 1.0)) != events.end());
    CHECK(r.refinement.method == "spectral-upsampling");
    bool prepare_done = false;
    int trilateration_events = 0;  // the align stage's part between the alignment and the re-alignment
    const int align = static_cast<int>(MatchStage::Align);
    for (std::size_t i = 0; i < events.size(); ++i) {
      CHECK(events[i].second >= 0);
      CHECK(events[i].second <= 1);
      if (i > 0) CHECK(events[i].first >= events[i - 1].first);
      if (i > 0 && (events[i].first == 0 || events[i].first == align || events[i].first == refine) && events[i].first == events[i - 1].first)
        CHECK(events[i].second >= events[i - 1].second);
      prepare_done = prepare_done || (events[i].first == 0 && events[i].second == 1.0);
      trilateration_events += events[i].first == align && events[i].second > 0.3 && events[i].second < 0.9;
    }
    CHECK(prepare_done);
    REQUIRE(r.trilateration_fields > 0);
    // One per batch of 8 fields (the last batch may report the end of the part, 0.9).
    CHECK(r.trilateration_fields >= 48);
    CHECK(trilateration_events >= (r.trilateration_fields - 1) / 8);
    // Two runs (MatchOptions::second_neighbourhood): prepare, then features … align twice; the
    // first run reports into [0, 0.5] of each stage, the second into [0.5, 1]; prepare's and
    // align's fractions never decrease.
    {
      MatchOptions m2 = mo;
      m2.second_neighbourhood = MatchOptions{}.second_neighbourhood;
      std::vector<std::pair<int, double>> ev;
      m2.progress = [&](MatchStage st, double f) {
        ev.emplace_back(static_cast<int>(st), f);
        return true;
      };
      Matcher m2m(S, T, m2);
      const MatchResult& r2 = m2m.run();
      REQUIRE(r2.feature_sets.size() == 2);
      REQUIRE(!ev.empty());
      CHECK(ev.back() == std::make_pair(refine, 1.0));
      int run = 1, back = 0;
      std::vector<double> last(kMatchStages, 0.0);
      for (std::size_t i = 0; i < ev.size(); ++i) {
        const auto [st, f] = ev[i];
        if (i > 0 && st < ev[i - 1].first) {
          ++back, ++run;
          CHECK(ev[i - 1].first == align);
          CHECK(st == static_cast<int>(MatchStage::Features));
        }
        // (the refine stage runs once, after both runs, over [0, 1])
        if (st > 0 && st != refine && run == 1) CHECK(f <= 0.5 + 1e-12);
        if (st > 0 && st != refine && run == 2) CHECK(f >= 0.5 - 1e-12);
        if (st == 0 || st == align || st == refine) CHECK(f >= last[static_cast<std::size_t>(st)] - 1e-12);  // (as above: the qap stage's parts overlap)
        last[static_cast<std::size_t>(st)] = f;
      }
      CHECK(back == 1);
    }
    // Cancelling during the trilateration (its fields): Cancelled.
    MatchOptions ma = mo;
    bool asked_align = false;
    ma.progress = [&](MatchStage st, double f) {
      asked_align = asked_align || (st == MatchStage::Align && f > 0.3);
      return !asked_align;
    };
    Matcher ml(S, T, ma);
    CHECK(run_error(ml).first == ErrorKind::Cancelled);
    CHECK(asked_align);
    // Cancelling during the refine stage (its spectra or levels): Cancelled.
    MatchOptions mf = mo;
    bool asked_refine = false;
    mf.progress = [&](MatchStage st, double f) {
      asked_refine = asked_refine || (st == MatchStage::Refine && f > 0.1);
      return !asked_refine;
    };
    Matcher mr(S, T, mf);
    CHECK(run_error(mr).first == ErrorKind::Cancelled);
    CHECK(asked_refine);
    // Cancel once the prepare stage has made some progress: Cancelled, promptly.
    MatchOptions mc = mo;
    std::chrono::steady_clock::time_point asked;
    bool cancelled = false;
    mc.progress = [&](MatchStage st, double f) {
      if (st == MatchStage::Prepare && f > 0.05 && !cancelled) cancelled = true, asked = std::chrono::steady_clock::now();
      return !cancelled;
    };
    Matcher mm(S, T, mc);
    CHECK(run_error(mm).first == ErrorKind::Cancelled);
    REQUIRE(cancelled);
    CHECK(std::chrono::duration<double>(std::chrono::steady_clock::now() - asked).count() < 1.0);
    // A target without area: InvalidMesh (thrown on the second thread with threads = 2).
    Mesh flat = T;
    flat.V.setZero();
    Matcher bad(S, flat, mo);
    const auto [kind, message] = run_error(bad);
    CHECK(kind == ErrorKind::InvalidMesh);
    CHECK(message.find("target") != std::string::npos);
  }
}

TEST_CASE("matcher: point clouds (a sampled source, a target without faces) against the meshes' ground truth", "[matcher][shared]") {
  const std::string dir = std::string(MESHMATCH_SHARED_DATA) + "/faust_5k_bcicp/";
  MESHMATCH_SKIP_IF(!have(dir + "tr_reg_000.off"), "../shared/data not present: skipped");
  const Mesh S = read_mesh_file(dir + "tr_reg_000.off"), T = read_mesh_file(dir + "tr_reg_011.off");
  const std::vector<int> sv = read_vertex_ids(dir + "corres/tr_reg_000.vts", static_cast<int>(S.V.rows()));
  const std::vector<int> tv = read_vertex_ids(dir + "corres/tr_reg_011.vts", static_cast<int>(T.V.rows()));
  MapEvaluationOptions eo;
  eo.method = FieldMethod::Exact;
  eo.max_pairs = 300;
  {
    // 5000 points sampled on the source surface; ground truth through the nearest sample.
    // Measured (bench/match_bench.cpp --points 5000): 1.000 under 0.25, mean error 0.035.
    const SurfaceSamples samples = sample_surface(S, 5000, 1);
    Mesh cloud;
    cloud.V = samples.points;
    Matcher m(cloud, T);
    const MatchResult& r = m.run();
    CHECK(r.source_point_cloud_faces > 0.95 * (2 * 5000 - 4));
    CHECK(r.target_point_cloud_faces == 0);
    REQUIRE(r.source_to_target.size() == 5000);
    REQUIRE(r.target_to_source.size() == static_cast<std::size_t>(T.V.rows()));
    for (int t : r.target_to_source) REQUIRE((t >= 0 && t < 5000));
    const Correspondences gt = correspondences_from_ids(nearest_samples(samples, S, sv), tv);
    const MapEvaluation e = evaluate_maps(T, {r.source_to_target}, {gt}, eo)[0];
    INFO("fraction under 0.25: " << e.fraction_below_025 << ", mean " << e.mean);
    CHECK(e.fraction_below_025 >= 0.9);
  }
  {
    // The target's vertices without its faces: same vertex ids, so the same ground truth.
    Mesh cloud;
    cloud.V = T.V;
    Matcher m(S, cloud);
    const MatchResult& r = m.run();
    CHECK(r.source_point_cloud_faces == 0);
    CHECK(r.target_point_cloud_faces > 0.95 * (2 * T.V.rows() - 4));
    const MapEvaluation e = evaluate_maps(T, {r.source_to_target}, {correspondences_from_ids(sv, tv)}, eo)[0];
    INFO("fraction under 0.25: " << e.fraction_below_025 << ", mean " << e.mean);
    CHECK(e.fraction_below_025 >= 0.9);
  }
}

TEST_CASE("matcher: a sampled point cloud with normals, where surfaces nearly touch (TOSCA michael1 → 2)", "[matcher][shared]") {
  // michael1's hands come within ~0.01·√area of its thighs, closer than 5000 samples are
  // spaced (~0.014·√area): with estimated normals the mesh over the samples joins them and the
  // match fails (bench --points 5000: 0.51 under 0.25). The samples' normals keep them apart.
  const std::string dir = std::string(MESHMATCH_SHARED_DATA) + "/tosca_5k_bcicp/";
  MESHMATCH_SKIP_IF(!have(dir + "michael1.off"), "../shared/data not present: skipped");
  const Mesh S = read_mesh_file(dir + "michael1.off"), T = read_mesh_file(dir + "michael2.off");
  const std::vector<int> sv = read_vertex_ids(dir + "corres/michael1.vts", static_cast<int>(S.V.rows()));
  const std::vector<int> tv = read_vertex_ids(dir + "corres/michael2.vts", static_cast<int>(T.V.rows()));
  const SurfaceSamples samples = sample_surface(S, 5000, 1);
  Mesh cloud;
  cloud.V = samples.points;
  cloud.N = samples.normals;
  Matcher m(cloud, T);
  const MatchResult& r = m.run();
  CHECK(r.source_point_cloud_faces > 0.95 * (2 * 5000 - 4));
  MapEvaluationOptions eo;
  eo.method = FieldMethod::Exact;
  eo.max_pairs = 200;
  const Correspondences gt = correspondences_from_ids(nearest_samples(samples, S, sv), tv);
  const MapEvaluation e = evaluate_maps(T, {r.source_to_target}, {gt}, eo)[0];
  INFO("fraction under 0.25: " << e.fraction_below_025 << ", mean " << e.mean);
  CHECK(e.fraction_below_025 >= 0.9);
}

TEST_CASE("matcher: trilateration repairs a partly misplaced map and keeps user pairs (TOSCA centaur0 → 2)", "[matcher][shared]") {
  // The chosen hypothesis is right, but its Green's alignment leaves part of the body
  // misplaced: 0.79 under 0.25 (bench/README.md, 13 Dec). Trilateration from the consistent
  // landmark images (core/include/meshmatch/geodesic/geodesic_trilateration.h) measured 1.00 (14 Dec).
  const std::string dir = std::string(MESHMATCH_SHARED_DATA) + "/tosca_5k_bcicp/";
  MESHMATCH_SKIP_IF(!have(dir + "centaur0.off"), "../shared/data not present: skipped");
  const Mesh S = read_mesh_file(dir + "centaur0.off"), T = read_mesh_file(dir + "centaur2.off");
  MatchOptions off = qam_8_of_14(), on = qam_8_of_14();
  off.trilaterate = false;
  off.finalists = on.finalists = 1;  // the same hypothesis either way (finalists compare final maps)
  Matcher plain(S, T, off), tri(S, T, on);
  const MatchResult& a = plain.run();
  const MatchResult& b = tri.run();
  REQUIRE(a.chosen == b.chosen);  // trilateration only touches the final map
  CHECK(a.trilateration_anchors == 0);
  CHECK(b.trilateration_anchors == 34);  // round(0.7 × 48 landmarks)
  CHECK(b.trilateration_moved > 0.05);
  REQUIRE(b.target_to_source.size() == static_cast<std::size_t>(T.V.rows()));
  const double fa = kim_fraction(S, T, a, dir, "centaur0", "centaur2");
  const double fb = kim_fraction(S, T, b, dir, "centaur0", "centaur2");
  INFO("without " << fa << ", with " << fb);
  CHECK(fa < 0.9);
  CHECK(fb >= 0.95);
  // A user-added pair is kept as given, in both directions.
  const MatchResult& c = tri.rerun(b.chosen, {{100, 200}});
  CHECK(c.source_to_target[100] == 200);
  CHECK(c.target_to_source[200] == 100);
}

TEST_CASE("matcher: finalists decide on their final maps (TOSCA cat0 → 4)", "[matcher][shared]") {
  // The chosen hypothesis by the rough verification maps is partly wrong (0.55–0.59 under
  // 0.25, 16 Dec); another finalist's final map is right (0.94–0.96) and the closest to a
  // bijection (cycle error 0.029 against 0.036–0.037).
  const std::string dir = std::string(MESHMATCH_SHARED_DATA) + "/tosca_5k_bcicp/";
  MESHMATCH_SKIP_IF(!have(dir + "cat0.off"), "../shared/data not present: skipped");
  const Mesh S = read_mesh_file(dir + "cat0.off"), T = read_mesh_file(dir + "cat4.off");
  // The finalists' maps are the align stage's; the refine stage (on by default) polishes the
  // winner's afterwards, so it is off here to compare them with the result's.
  MatchOptions off = qam_8_of_14();
  off.finalists = 1;
  off.refine = false;
  Matcher plain(S, T, off);
  const MatchResult& a = plain.run();
  CHECK(a.final_distortion.empty());
  CHECK(a.finalist_fields == 0);
  MatchOptions mo = qam_8_of_14();
  mo.finalists = 3;
  mo.finalist_margin = 0.1;
  mo.finalist_score = MatchOptions::FinalistScore::Cycle;  // the guarded rule: its own test below
  mo.keep_finalist_maps = true;
  mo.refine = false;
  std::vector<std::pair<int, double>> events;
  mo.progress = [&](MatchStage st, double f) {
    events.emplace_back(static_cast<int>(st), f);
    return true;
  };
  Matcher fin(S, T, mo);
  const MatchResult& b = fin.run();
  REQUIRE(b.final_distortion.size() == b.solutions.size());
  REQUIRE(b.final_curvature.size() == b.solutions.size());
  REQUIRE(b.final_cycle.size() == b.solutions.size());
  REQUIRE(b.final_orientation.size() == b.solutions.size());
  // The finalists: at most 3, all competing and verified, the plain choice among them. The
  // winner is the plain choice unless the lowest cycle error among those whose final map
  // preserves orientation is below 0.85 × the plain choice's: then that one.
  std::vector<std::size_t> fs;
  for (std::size_t q = 0; q < b.solutions.size(); ++q)
    if (std::isfinite(b.final_distortion[q])) {
      fs.push_back(q);
      CHECK(std::isfinite(b.distortion[q]));
    }
  REQUIRE(fs.size() >= 2);
  CHECK(fs.size() <= 3);
  CHECK(std::isfinite(b.final_distortion[static_cast<std::size_t>(a.chosen)]));
  REQUIRE(std::isfinite(b.final_distortion[static_cast<std::size_t>(b.chosen)]));
  const std::size_t win = static_cast<std::size_t>(b.chosen);
  CHECK(b.final_orientation[win] >= 0.5);
  for (std::size_t q : fs) {
    CHECK(std::isfinite(b.final_cycle[q]));
    CHECK(b.final_cycle[q] >= 0);
    CHECK(b.final_orientation[q] >= -1);
    CHECK(b.final_orientation[q] <= 1);
    if (b.final_orientation[q] >= 0.5) CHECK(b.final_cycle[win] <= b.final_cycle[q]);
  }
  // A right map is nearly a bijection: here the winner is another finalist, clearly closer.
  CHECK(b.chosen != a.chosen);
  CHECK(b.final_cycle[win] < 0.85 * b.final_cycle[static_cast<std::size_t>(a.chosen)]);
  // The winner's own sparse pairs and fields are what the result holds.
  const MatchSolution& w = b.solutions[static_cast<std::size_t>(b.chosen)];
  for (const auto& [s, t] : b.sparse) {
    const auto i = std::find(b.source_features.begin(), b.source_features.end(), s) - b.source_features.begin();
    REQUIRE(i < static_cast<long>(b.source_features.size()));
    CHECK(b.target_features[static_cast<std::size_t>(w.permutation[static_cast<std::size_t>(i)])] == t);
  }
  CHECK(b.finalist_fields > b.trilateration_fields);
  CHECK(b.finalist_fields_shared >= 0);
  // keep_finalist_maps: the finalists best-ranked first (the plain choice), each one run to the
  // end with its final maps (the winner's are the result's), the ones stopped early without.
  REQUIRE(b.finalists.size() >= fs.size());
  CHECK(b.finalists.front() == a.chosen);
  REQUIRE(b.finalist_source_to_target.size() == b.solutions.size());
  REQUIRE(b.finalist_target_to_source.size() == b.solutions.size());
  for (std::size_t q = 0; q < b.solutions.size(); ++q) {
    const bool ran = std::isfinite(b.final_cycle[q]);
    CHECK(b.finalist_source_to_target[q].size() == static_cast<std::size_t>(ran ? S.V.rows() : 0));
    CHECK(b.finalist_target_to_source[q].size() == static_cast<std::size_t>(ran ? T.V.rows() : 0));
  }
  CHECK(b.finalist_source_to_target[win] == b.source_to_target);
  CHECK(b.finalist_target_to_source[win] == b.target_to_source);
  CHECK(b.finalist_source_to_target[static_cast<std::size_t>(a.chosen)] != b.source_to_target);
  // The align stage's progress runs once over all finalists.
  const int align = static_cast<int>(MatchStage::Align);
  for (std::size_t i = 1; i < events.size(); ++i)
    if (events[i].first == align && events[i - 1].first == align) CHECK(events[i].second >= events[i - 1].second - 1e-12);
  // Align ends at 1, then the refine stage (here off: it completes at once).
  const auto last_align = std::find_if(events.rbegin(), events.rend(), [&](const auto& e) { return e.first == align; });
  REQUIRE(last_align != events.rend());
  CHECK(last_align->second == 1.0);
  CHECK(events.back() == std::make_pair(static_cast<int>(MatchStage::Refine), 1.0));
  const double fa = kim_fraction(S, T, a, dir, "cat0", "cat4");
  const double fb = kim_fraction(S, T, b, dir, "cat0", "cat4");
  INFO("plain " << fa << " (solution " << a.chosen << "), finalists " << fb << " (solution " << b.chosen << ")");
  CHECK(fa < 0.75);
  CHECK(fb >= 0.9);
  // Every finalist's map after the alignment was scored; one stopped there (no final scores)
  // clearly could not win (MatchOptions::finalist_prune_ratio 1.5, finalist_flip_prune_ratio 2
  // for the symmetric flips, orientation_threshold 0.5).
  REQUIRE(b.early_cycle.size() == b.solutions.size());
  REQUIRE(b.early_orientation.size() == b.solutions.size());
  const double e0 = b.early_cycle[static_cast<std::size_t>(a.chosen)];
  REQUIRE(std::isfinite(e0));
  for (std::size_t q = 0; q < b.solutions.size(); ++q) {
    if (std::isfinite(b.final_cycle[q])) CHECK(std::isfinite(b.early_cycle[q]));
    if (std::isfinite(b.early_cycle[q]) && !std::isfinite(b.final_cycle[q]))  // a symmetric flip: ratio 2
      CHECK((b.early_cycle[q] > (b.solutions[q].flipped_from >= 0 ? 2.0 : 1.5) * e0 || b.early_orientation[q] <= -0.5));
  }
  // With a prune ratio of 0 every challenger stops after its alignment, and the result is the
  // plain run's: the best-ranked finalist's final stage is the one that ran without finalists.
  MatchOptions stop = mo;
  stop.progress = nullptr;
  stop.finalist_prune_ratio = 0;
  stop.finalist_flip_prune_ratio = 0;  // the symmetric flips too
  Matcher pruned(S, T, stop);
  const MatchResult& c = pruned.run();
  CHECK(c.chosen == a.chosen);
  int early = 0, full = 0;
  for (std::size_t q = 0; q < c.solutions.size(); ++q) early += std::isfinite(c.early_cycle[q]), full += std::isfinite(c.final_cycle[q]);
  CHECK(early == static_cast<int>(fs.size()));
  CHECK(full == 1);
  CHECK(std::isfinite(c.final_cycle[static_cast<std::size_t>(a.chosen)]));
  CHECK(c.source_to_target == a.source_to_target);
  CHECK(c.target_to_source == a.target_to_source);
  CHECK(c.finalist_fields == a.trilateration_fields);
}

TEST_CASE("matcher: the guarded curvature rule among the finalists (TOSCA cat3 → 2)", "[matcher][shared]") {
  // The cycle rule keeps a map with the cat's parts swapped (0.10 under 0.25, 17 Dec); another
  // finalist, nearly as low in distortion, agrees far better in mean curvature and is right.
  const std::string dir = std::string(MESHMATCH_SHARED_DATA) + "/tosca_5k_bcicp/";
  MESHMATCH_SKIP_IF(!have(dir + "cat3.off"), "../shared/data not present: skipped");
  const Mesh S = read_mesh_file(dir + "cat3.off"), T = read_mesh_file(dir + "cat2.off");
  MatchOptions cy = qam_8_of_14();
  cy.finalist_score = MatchOptions::FinalistScore::Cycle;
  Matcher mc(S, T, cy);
  const MatchResult& c = mc.run();
  Matcher mg(S, T, qam_8_of_14());  // GuardedCurvature, finalist_distortion_ratio 1.1
  const MatchResult& g = mg.run();
  // The same finalists with the same final maps' scores; only the decision differs.
  REQUIRE(g.final_distortion.size() == g.solutions.size());
  REQUIRE(g.final_distortion_back.size() == g.solutions.size());
  REQUIRE(g.final_curvature_back.size() == g.solutions.size());
  REQUIRE(c.final_cycle.size() == g.final_cycle.size());
  const auto same = [](double x, double y) { return (std::isnan(x) && std::isnan(y)) || x == y; };
  int finals = 0;
  for (std::size_t q = 0; q < g.solutions.size(); ++q) {
    CHECK(same(c.final_cycle[q], g.final_cycle[q]));
    CHECK(same(c.final_curvature[q], g.final_curvature[q]));
    CHECK(same(c.final_distortion_back[q], g.final_distortion_back[q]));
    CHECK(std::isfinite(g.final_cycle[q]) == std::isfinite(g.final_curvature_back[q]));
    if (std::isfinite(g.final_cycle[q])) {
      ++finals;
      CHECK(g.final_distortion_back[q] > 0);
      CHECK(std::abs(g.final_curvature_back[q]) <= 1);
    }
  }
  CHECK(finals >= 2);
  CHECK(finals <= 6);
  // The winner passes the guard against the cycle rule's choice and has the highest two-way
  // curvature among those that pass.
  const std::size_t w = static_cast<std::size_t>(c.chosen), x = static_cast<std::size_t>(g.chosen);
  REQUIRE(std::isfinite(g.final_cycle[w]));
  REQUIRE(std::isfinite(g.final_cycle[x]));
  const auto d2 = [&](std::size_t q) { return g.final_distortion[q] + g.final_distortion_back[q]; };
  const auto h2 = [&](std::size_t q) { return g.final_curvature[q] + g.final_curvature_back[q]; };
  const MatchOptions dflt;
  const auto passes = [&](std::size_t q) {
    const bool guard = d2(q) <= 1.1 * d2(w) ||
                       (g.final_orientation[q] >= g.final_orientation[w] + dflt.finalist_oriented_margin && d2(q) <= dflt.finalist_oriented_distortion_ratio * d2(w));
    return std::isfinite(g.final_cycle[q]) && g.final_orientation[q] > -0.5 &&
           g.final_orientation[q] >= g.final_orientation[w] - dflt.finalist_orientation_drop && guard;
  };
  CHECK(passes(x));
  for (std::size_t q = 0; q < g.solutions.size(); ++q)
    if (passes(q)) CHECK(h2(q) <= h2(x));
  CHECK(g.chosen != c.chosen);
  const double fc = kim_fraction(S, T, c, dir, "cat3", "cat2", false), fg = kim_fraction(S, T, g, dir, "cat3", "cat2", false);
  INFO("cycle " << fc << " (solution " << c.chosen << "), guarded " << fg << " (solution " << g.chosen << ")");
  CHECK(fc < 0.3);
  CHECK(fg >= 0.85);
}

TEST_CASE("matcher: a more orientation-consistent challenger passes a wider distortion guard (FAUST 001 → 042)", "[matcher][shared]") {
  // The cycle rule's choice is the 180°-turned twin (front ↔ back; 0.19 under 0.25, right up to
  // the symmetric flip), whose two-way distortion is 0.70× the truth's (0.050 against 0.071,
  // 18 Dec): the guard of 1.1 keeps the truth out, although its mean curvature agrees better and
  // its orientation score is higher (1.00 against 0.81). MatchOptions::
  // finalist_oriented_distortion_ratio (1.5, for a challenger at least as high in orientation)
  // lets it in, and it wins.
  const std::string dir = std::string(MESHMATCH_SHARED_DATA) + "/faust_5k_bcicp/";
  MESHMATCH_SKIP_IF(!have(dir + "tr_reg_001.off"), "../shared/data not present: skipped");
  const Mesh S = read_mesh_file(dir + "tr_reg_001.off"), T = read_mesh_file(dir + "tr_reg_042.off");
  MatchOptions base;
  base.second_neighbourhood = 0;  // one run: the rule acts within it
  MatchOptions narrow = base;
  narrow.finalist_oriented_distortion_ratio = narrow.finalist_distortion_ratio;  // off: the rule before
  Matcher mn(S, T, narrow);
  const MatchResult& n = mn.run();
  Matcher md(S, T, base);
  const MatchResult& d = md.run();
  // The same finalists and scores; only the decision differs.
  REQUIRE(n.final_cycle.size() == d.final_cycle.size());
  for (std::size_t q = 0; q < d.final_cycle.size(); ++q)
    CHECK(((std::isnan(n.final_cycle[q]) && std::isnan(d.final_cycle[q])) || n.final_cycle[q] == d.final_cycle[q]));
  REQUIRE(n.chosen != d.chosen);
  const std::size_t w = static_cast<std::size_t>(n.chosen), x = static_cast<std::size_t>(d.chosen);
  REQUIRE(std::isfinite(d.final_cycle[w]));
  REQUIRE(std::isfinite(d.final_cycle[x]));
  const auto d2 = [&](std::size_t q) { return d.final_distortion[q] + d.final_distortion_back[q]; };
  const auto h2 = [&](std::size_t q) { return d.final_curvature[q] + d.final_curvature_back[q]; };
  const MatchOptions dflt;
  CHECK(d2(x) > dflt.finalist_distortion_ratio * d2(w));  // out under the plain guard
  CHECK(d2(x) <= dflt.finalist_oriented_distortion_ratio * d2(w));
  CHECK(d.final_orientation[x] >= d.final_orientation[w] + dflt.finalist_oriented_margin);
  CHECK(h2(x) > h2(w));
  const double fn = kim_fraction(S, T, n, dir, "tr_reg_001", "tr_reg_042", false),
               fnf = kim_fraction(S, T, n, dir, "tr_reg_001", "tr_reg_042", true),
               fd = kim_fraction(S, T, d, dir, "tr_reg_001", "tr_reg_042", false);
  INFO("narrow guard " << fn << " (" << fnf << " with the flip; solution " << n.chosen << "), default " << fd << " (solution " << d.chosen << ")");
  CHECK(fn < 0.4);
  CHECK(fnf >= 0.8);  // the turned twin: right up to the left/right flip on the limbs
  CHECK(fd >= 0.95);
}

TEST_CASE("matcher: a second, denser feature set replaces the first run's map only where it dominates (TOSCA cat2 → 3, michael0 → 1)", "[matcher][shared]") {
  // MatchOptions::second_neighbourhood. On cat2 → 3 four of the first run's ten source features
  // (spaced at 0.2 of the diameter) have no target candidate within 0.09–0.17 of their true
  // image, and its best map has a hind paw on the wrong paw (0.875 under 0.25, 18 Dec); the
  // features at 0.1 repeat, and that run's map agrees better in curvature and is less distorted
  // (1.00). On michael0 → 1 the second run's map is not better in both ways: the first run's
  // result must stand exactly as a single run gives it, rerun() included.
  const std::string dir = std::string(MESHMATCH_SHARED_DATA) + "/tosca_5k_bcicp/";
  MESHMATCH_SKIP_IF(!have(dir + "cat2.off"), "../shared/data not present: skipped");
  MatchOptions one;
  one.second_neighbourhood = 0;
  {
    const Mesh S = read_mesh_file(dir + "cat2.off"), T = read_mesh_file(dir + "cat3.off");
    Matcher m1(S, T, one);
    const MatchResult& a = m1.run();
    CHECK(a.feature_sets.empty());
    CHECK(a.feature_set == 0);
    Matcher m2(S, T);
    const MatchResult& b = m2.run();
    REQUIRE(b.feature_sets.size() == 2);
    CHECK(b.feature_set == 1);
    const FeatureSetRun &r0 = b.feature_sets[0], &r1 = b.feature_sets[1];
    CHECK(r0.neighbourhood == Approx(0.2));
    CHECK(r1.neighbourhood == Approx(0.1));
    // The first run is the single run: same choice, and its two-way distortion is the
    // finalists' figure of that map.
    CHECK(r0.chosen == a.chosen);
    const std::size_t c = static_cast<std::size_t>(a.chosen);
    REQUIRE(a.final_distortion.size() > c);
    CHECK(r0.distortion == Approx(a.final_distortion[c] + a.final_distortion_back[c]).epsilon(1e-9));
    CHECK(r0.curvature == Approx(a.final_curvature[c] + a.final_curvature_back[c]).epsilon(1e-9));
    // Dominance, and the result is the second run's.
    CHECK(r1.curvature > r0.curvature);
    CHECK(r1.distortion <= r0.distortion);
    CHECK(r1.orientation >= r0.orientation - MatchOptions{}.finalist_orientation_drop);
    CHECK(b.chosen == r1.chosen);
    CHECK(b.source_features != a.source_features);
    // Both runs' stage seconds are counted.
    CHECK(b.seconds[2] > 0);
    CHECK(r0.seconds + r1.seconds == Approx(b.seconds[1] + b.seconds[2] + b.seconds[3] + b.seconds[4]).epsilon(1e-6));
    const double fa = kim_fraction(S, T, a, dir, "cat2", "cat3", false), fb = kim_fraction(S, T, b, dir, "cat2", "cat3", false);
    INFO("one run " << fa << ", two runs " << fb);
    CHECK(fa < 0.92);
    CHECK(fb >= 0.97);
  }
  {
    const Mesh S = read_mesh_file(dir + "michael0.off"), T = read_mesh_file(dir + "michael1.off");
    Matcher m1(S, T, one);
    const MatchResult a = m1.run();
    Matcher m2(S, T);
    const MatchResult b = m2.run();
    REQUIRE(b.feature_sets.size() == 2);
    REQUIRE(b.feature_set == 0);
    CHECK_FALSE((b.feature_sets[1].curvature > b.feature_sets[0].curvature && b.feature_sets[1].distortion <= b.feature_sets[0].distortion));
    CHECK(b.source_features == a.source_features);
    CHECK(b.target_features == a.target_features);
    CHECK(b.chosen == a.chosen);
    CHECK(b.solutions.size() == a.solutions.size());
    CHECK(b.source_to_target == a.source_to_target);
    CHECK(b.target_to_source == a.target_to_source);
    CHECK(kim_fraction(S, T, b, dir, "michael0", "michael1", false) >= 0.97);
    // The restored state re-runs like the single run's.
    REQUIRE(a.solutions.size() >= 2);
    const std::vector<int> ra = m1.rerun(1, {}).source_to_target, rb = m2.rerun(1, {}).source_to_target;
    CHECK(ra == rb);
  }
}

TEST_CASE("matcher: the guarded curvature rule keeps out a mirror image (TOSCA victoria1 → 2)", "[matcher][shared]") {
  // Without the orientation check the left/right-swapped map wins: its mean curvature agrees
  // better and its distortion is within the guard (0.35 under 0.25, 17 Dec), but its
  // orientation votes are clearly fewer than the cycle rule's choice (0.77 against 0.96).
  const std::string dir = std::string(MESHMATCH_SHARED_DATA) + "/tosca_5k_bcicp/";
  MESHMATCH_SKIP_IF(!have(dir + "victoria1.off"), "../shared/data not present: skipped");
  const Mesh S = read_mesh_file(dir + "victoria1.off"), T = read_mesh_file(dir + "victoria2.off");
  MatchOptions off = qam_8_of_14();
  off.finalist_orientation_drop = 2;  // the check off
  Matcher mo(S, T, off);
  const MatchResult& o = mo.run();
  Matcher mg(S, T, qam_8_of_14());  // finalist_orientation_drop 0.15
  const MatchResult& g = mg.run();
  MatchOptions cy = qam_8_of_14();
  cy.finalist_score = MatchOptions::FinalistScore::Cycle;
  Matcher mc(S, T, cy);
  const std::size_t w = static_cast<std::size_t>(mc.run().chosen), x = static_cast<std::size_t>(g.chosen),
                    y = static_cast<std::size_t>(o.chosen);
  REQUIRE(std::isfinite(g.final_cycle[w]));
  REQUIRE(std::isfinite(g.final_cycle[x]));
  REQUIRE(std::isfinite(o.final_cycle[y]));
  CHECK(g.chosen != o.chosen);
  // The one chosen without the check is the mirror image: clearly fewer orientation votes than
  // the cycle rule's choice, though not reversing outright (so the threshold alone lets it in).
  const double drop = MatchOptions{}.finalist_orientation_drop;
  CHECK(o.final_orientation[y] < g.final_orientation[w] - drop);
  CHECK(o.final_orientation[y] > -0.5);
  CHECK(g.final_orientation[x] >= g.final_orientation[w] - drop);
  const double fo = kim_fraction(S, T, o, dir, "victoria1", "victoria2", false),
               fg = kim_fraction(S, T, g, dir, "victoria1", "victoria2", false),
               fof = kim_fraction(S, T, o, dir, "victoria1", "victoria2", true);
  INFO("without the check " << fo << " (" << fof << " with the flip; solution " << o.chosen << "), with " << fg
                            << " (solution " << g.chosen << ")");
  CHECK(fo < 0.5);
  CHECK(fof >= 0.85);  // right up to the symmetric flip: a mirror image
  CHECK(fg >= 0.9);
}

TEST_CASE("matcher: a symmetric flip among the finalists is stopped only by a wider ratio (TOSCA michael1 → 3)", "[matcher][shared]") {
  // The best-ranked finalist is the 180°-turned twin (0.18 under 0.25, right up to the flip);
  // its flip is the truth, but after the alignment its cycle error is 1.85× the twin's (it
  // starts from a composed feature matching), so the prune ratio 1.5 stopped it there (17 Dec);
  // MatchOptions::finalist_flip_prune_ratio 2 lets it run to the end.
  // Run to the end it has the lower two-way distortion and the higher curvature agreement.
  const std::string dir = std::string(MESHMATCH_SHARED_DATA) + "/tosca_5k_bcicp/";
  MESHMATCH_SKIP_IF(!have(dir + "michael1.off"), "../shared/data not present: skipped");
  const Mesh S = read_mesh_file(dir + "michael1.off"), T = read_mesh_file(dir + "michael3.off");
  MatchOptions base;
  base.second_neighbourhood = 0;  // one run: the rule acts within it
  MatchOptions pr = base;
  pr.finalist_flip_prune_ratio = pr.finalist_prune_ratio;  // as before: one ratio for all
  Matcher mp(S, T, pr);
  const MatchResult& p = mp.run();
  Matcher md(S, T, base);
  const MatchResult& d = md.run();
  MatchOptions one = base;
  one.finalists = 1;
  Matcher m1(S, T, one);
  const std::size_t b = static_cast<std::size_t>(m1.run().chosen), x = static_cast<std::size_t>(d.chosen);
  REQUIRE(x < d.solutions.size());
  CHECK(p.chosen == static_cast<int>(b));
  CHECK(d.chosen != p.chosen);
  // The winner is the best-ranked's flip; after the alignment it looked clearly worse (stopped
  // at 1.5, not at 2), at the end it is within the guard and agrees better in curvature.
  CHECK((d.solutions[x].flipped_from == static_cast<int>(b) || d.solutions[b].flipped_from == static_cast<int>(x)));
  REQUIRE(std::isfinite(d.early_cycle[x]));
  REQUIRE(std::isfinite(d.final_cycle[x]));
  REQUIRE(std::isfinite(d.final_cycle[b]));
  CHECK(d.early_cycle[x] > 1.5 * d.early_cycle[b]);
  CHECK(d.early_cycle[x] <= 2.0 * d.early_cycle[b]);
  CHECK(std::isfinite(p.early_cycle[x]));
  CHECK(!std::isfinite(p.final_cycle[x]));
  CHECK(d.final_distortion[x] + d.final_distortion_back[x] <= 1.1 * (d.final_distortion[b] + d.final_distortion_back[b]));
  CHECK(d.final_curvature[x] + d.final_curvature_back[x] > d.final_curvature[b] + d.final_curvature_back[b]);
  const double fp = kim_fraction(S, T, p, dir, "michael1", "michael3", false),
               fpf = kim_fraction(S, T, p, dir, "michael1", "michael3", true),
               fd = kim_fraction(S, T, d, dir, "michael1", "michael3", false);
  INFO("flip stopped " << fp << " (" << fpf << " with the flip; solution " << p.chosen << "), run to the end " << fd
                       << " (solution " << d.chosen << ")");
  CHECK(fp < 0.5);
  CHECK(fpf >= 0.85);
  CHECK(fd >= 0.95);
}

TEST_CASE("matcher: the same maps on one thread and on two, with and without the field memo; the profile names every sub-step", "[matcher]") {
  // The finalists run in phases on all threads (alignments, re-alignments and scores in
  // parallel, the trilaterations in rank order) and fields come from the memo where a source
  // repeats: neither may change a map. The page's default pair (3.4k vertices, two runs, four
  // finalists).
  const Mesh S = read_mesh_file(std::string(MESHMATCH_SOURCE_DIR) + "/web/assets/default_a.glb");
  const Mesh T = read_mesh_file(std::string(MESHMATCH_SOURCE_DIR) + "/web/assets/default_b.glb");
  MatchOptions one;
  one.finalist_margin = 10;  // every competing hypothesis a finalist (by default this pair has none)
  one.finalist_prune_ratio = 100;  // and none stopped at the checkpoint
  one.threads = 1;
  one.field_memo_bytes = 0;
  Matcher m1(S, T, one);
  const MatchResult a = m1.run();
  REQUIRE(a.feature_sets.size() == 2);
  REQUIRE(a.finalists.size() >= 2);
  CHECK(a.fields_memoized == 0);
  MatchOptions two = one;
  two.threads = 2;
  two.field_memo_bytes = MatchOptions{}.field_memo_bytes;
  Matcher m2(S, T, two);
  const MatchResult& b = m2.run();
  CHECK(b.fields_memoized > 0);
  CHECK(b.source_to_target == a.source_to_target);
  CHECK(b.target_to_source == a.target_to_source);
  CHECK(b.chosen == a.chosen);
  CHECK(b.finalists == a.finalists);
  CHECK(b.feature_set == a.feature_set);
  CHECK(b.finalist_fields_shared == a.finalist_fields_shared);
  for (std::size_t q = 0; q < a.final_cycle.size(); ++q)
    if (std::isfinite(a.final_cycle[q])) CHECK(b.final_cycle[q] == a.final_cycle[q]);
  REQUIRE(b.source_to_target_points.size() == a.source_to_target_points.size());
  for (std::size_t v = 0; v < a.source_to_target_points.size(); ++v) {
    CHECK(b.source_to_target_points[v].face == a.source_to_target_points[v].face);
    CHECK(b.source_to_target_points[v].b[1] == a.source_to_target_points[v].b[1]);
  }
  // The profile: each sub-step once by name, every stage represented, no negative seconds;
  // the prepare and refine entries lie within their stages' seconds.
  auto find = [&](const std::string& name) {
    for (const ProfileEntry& e : b.profile)
      if (e.name == name) return &e;
    return static_cast<const ProfileEntry*>(nullptr);
  };
  for (const char* name : {"prepare.source.surface", "prepare.target.landmark_fields", "prepare.source.spectrum", "prepare.aligner",
                           "run1.features", "run1.qap.feature_fields", "run1.qap.search", "run1.qap.verify", "run1.final.align",
                           "run1.final.trilateration_fields", "run1.final.realign", "run1.final.scores", "run2.features",
                           "run2.final.align", "refine.spectra", "refine.levels", "publish"}) {
    INFO(name);
    CHECK(find(name) != nullptr);
  }
  for (std::size_t i = 0; i < b.profile.size(); ++i) {
    CHECK(b.profile[i].seconds >= 0);
    CHECK(b.profile[i].count >= 1);
    for (std::size_t j = i + 1; j < b.profile.size(); ++j) CHECK(b.profile[i].name != b.profile[j].name);
  }
  CHECK(find("prepare.source.landmark_fields")->seconds <= b.seconds[0]);
  CHECK(find("refine.spectra")->seconds + find("refine.levels")->seconds <= b.seconds[5] + 1e-9);
  // The refine stage's spectra computed during the runs (on two threads) or in the stage: the
  // same maps; and a second run() of the same matcher (its background thread restarted).
  MatchOptions ahead = two;
  ahead.background_refine_spectra = true;
  Matcher m3(S, T, ahead);
  const MatchResult& c = m3.run();
  CHECK(c.source_to_target == a.source_to_target);
  CHECK(c.target_to_source == a.target_to_source);
  const std::vector<int> first = b.source_to_target;
  const MatchResult& again = m2.run();
  CHECK(again.source_to_target == first);
  CHECK(again.target_to_source == a.target_to_source);
}
