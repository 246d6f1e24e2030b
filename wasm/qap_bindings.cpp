// meshmatch — Embind bindings of the QAP solvers (thesis ch. 6): engine.qap (a QAPLIB problem)
// and engine.shapeQap (the shape-matching QAP of two loaded meshes). Shares bindings_common.h.
#include <emscripten/bind.h>

#include <chrono>
#include <functional>
#include <string>
#include <vector>

#include "bindings_common.h"
#include <meshmatch/geodesic/geodesic_bounds.h>
#include <meshmatch/io/qaplib_io.h>
#include <meshmatch/matcher/shape_qap.h>
#include <meshmatch/qap/qap_problem.h>
#include <meshmatch/qap/qap_relaxation.h>
#include <meshmatch/qap/qap_search.h>

using namespace meshmatch_wasm;

namespace {

// ------------------------------------------------------------------------------ QAP


// QAP options from JS (meshmatch.mjs validated and filled every field):
// { relaxation: 'glb'|'lin'|'sdp-r3'|'fastbqp'|'tight', exact: 1|0|-1 (-1: n ≤ 15),
//   kBest, timeLimit, seed }.
struct QapJsOptions {
  meshmatch::QapRelaxation kind = meshmatch::QapRelaxation::Lin;
  int exact = -1;
  int k_best = 1;
  double time_limit = 30;
  std::uint64_t seed = 1;
};

QapJsOptions qap_js_options(const val& o) {
  QapJsOptions q;
  q.kind = meshmatch::relaxation_from_name(o["relaxation"].as<std::string>());
  q.exact = o["exact"].as<int>();
  q.k_best = o["kBest"].as<int>();
  if (q.k_best < 1 || q.k_best > 1000) throw Error(ErrorKind::Usage, "kBest must be an integer in [1, 1000]");
  q.time_limit = o["timeLimit"].as<double>();
  if (!(q.time_limit > 0) || q.time_limit > 86400) throw Error(ErrorKind::Usage, "timeLimit must be in (0, 86400] seconds");
  const double seed = o["seed"].as<double>();
  if (!(seed >= 0) || seed > 9007199254740992.0 || seed != std::floor(seed))
    throw Error(ErrorKind::Usage, "seed must be a non-negative integer");
  q.seed = static_cast<std::uint64_t>(seed);
  return q;
}

val progress_event_val(const meshmatch::QapProgress& e) {
  val o = val::object();
  o.set("phase", std::string(e.phase == meshmatch::QapProgress::Phase::Search ? "search" : "relaxation"));
  o.set("iteration", e.iteration);
  o.set("nodes", static_cast<double>(e.nodes));
  o.set("lowerBound", e.lower_bound);
  o.set("upperBound", e.upper_bound);
  o.set("seconds", e.seconds);
  return o;
}

// Solves P as engine.qap / engine.shapeQap do: exact branch and bound (QapOptions.exact,
// default n ≤ 15, or kBest > 1) or the relaxation alone with its roundings. `progress`
// (JS, optional) receives each QapProgress as an object; every event also goes into the
// history. Returns the QapResult fields.
val solve_qap_val(const meshmatch::QapProblem& P, const QapJsOptions& q, const val& progress) {
  if (q.kind != meshmatch::QapRelaxation::Glb && P.n > 40)
    throw Error(ErrorKind::TooLarge, std::string("the lifted relaxation ") + meshmatch::relaxation_name(q.kind) +
                                         " needs n ≤ 40 here (n = " + std::to_string(P.n) + "); use relaxation 'glb'");
  std::vector<meshmatch::QapProgress> history;
  const bool has_progress = is_function(progress);
  auto cb = [&](const meshmatch::QapProgress& e) {
    history.push_back(e);
    if (!has_progress) return true;
    const val r = progress(progress_event_val(e));
    return !r.isFalse();
  };
  meshmatch::QapRelaxationOptions ro;
  ro.kind = q.kind;
  ro.seed = q.seed;
  ro.time_limit = q.time_limit;
  ro.keep_candidates = std::max(ro.keep_candidates, q.k_best);
  const bool exact = q.exact == 1 || (q.exact < 0 && P.n <= 15) || q.k_best > 1;
  val o = val::object();
  o.set("ok", true);
  o.set("n", P.n);
  std::vector<meshmatch::QapCandidate> kbest;
  auto common = [&](const auto& r) {
    o.set("lowerBound", r.lower_bound);
    o.set("upperBound", r.upper_bound);
    o.set("permutation", typed_copy("Int32Array", r.permutation.data(), r.permutation.size()));
    o.set("gap", r.gap);
    o.set("certified", r.certified_optimal);
    o.set("seconds", r.seconds);
    o.set("iterations", r.iterations);
  };
  if (exact) {
    meshmatch::QapSearchOptions so;
    so.root = ro;
    so.k_best = q.k_best;
    so.time_limit = q.time_limit;
    so.progress = cb;
    const meshmatch::QapSearchResult r = meshmatch::solve_qap_exact(P, so);
    common(r);
    o.set("nodes", static_cast<double>(r.nodes));
    o.set("complete", r.complete);
    o.set("exact", true);
    kbest = r.k_best;
  } else {
    ro.progress = cb;
    const meshmatch::QapRelaxationResult r = meshmatch::solve_qap_relaxation(P, ro);
    common(r);
    o.set("nodes", 0);
    o.set("complete", false);
    o.set("exact", false);
    kbest = r.candidates;
  }
  if (kbest.empty()) kbest.push_back({o["upperBound"].as<double>(), {}});
  if (static_cast<int>(kbest.size()) > q.k_best) kbest.resize(static_cast<std::size_t>(q.k_best));
  val list = val::array();
  for (const meshmatch::QapCandidate& c : kbest) {
    val s = val::object();
    s.set("permutation", typed_copy("Int32Array", c.permutation.data(), c.permutation.size()));
    s.set("cost", c.cost);
    list.call<void>("push", s);
  }
  o.set("kBest", list);
  o.set("relaxation", std::string(meshmatch::relaxation_name(q.kind)));
  o.set("history", history_val(history));
  return o;
}

// engine.qap: a QAPLIB .dat text.
val qap(std::string text, val options, val progress) {
  return guarded([&]() -> val {
    const QapJsOptions q = qap_js_options(options);
    const meshmatch::QapProblem P = meshmatch::parse_qaplib(text, "QAPLIB data");
    return solve_qap_val(P, q, progress);
  });
}

// The unit-area geodesics of an entry for shapeQap (cached), as Matcher::stage_prepare builds
// them: the mesh scaled to unit area, the heat method, 64 farthest-point landmarks (seed 1).
const Entry::UnitGeodesics& unit_geodesics(Entry& e, const std::function<bool(double)>& poll) {
  if (e.unit) return *e.unit;
  // (Point clouds are meshed on load, so every entry has triangles.)
  if (e.mesh.F.rows() == 0) throw Error(ErrorKind::InvalidMesh, "the mesh has no triangles");
  const double area = e.report.area;
  if (!(area > 0)) throw Error(ErrorKind::InvalidMesh, "the mesh has no area");
  auto u = std::make_unique<Entry::UnitGeodesics>();
  u->unit = e.mesh;
  u->unit.V /= std::sqrt(area);
  meshmatch::GeodesicFieldOptions go;
  go.method = meshmatch::FieldMethod::Heat;
  go.threads = 0;
  u->solver = std::make_unique<meshmatch::GeodesicFieldSolver>(u->unit, go);
  meshmatch::LandmarkOptions lo;
  lo.count = std::min(64, static_cast<int>(u->unit.V.rows()));
  lo.seed = 1;
  lo.progress = poll;
  u->bounds = std::make_unique<meshmatch::GeodesicBounds>(meshmatch::landmark_bounds(*u->solver, lo).bounds);
  e.unit = std::move(u);
  return *e.unit;
}

// engine.shapeQap: feature points on both meshes (shape_feature_points on the landmark bounds
// of the unit-area meshes, §6.4.2), their heat-method geodesic distances and the isometry QAP
// of Eq. 6.24, solved like engine.qap. `points` in [3, 20]. progress: QapProgress objects,
// and `null` while the geodesics are prepared (a cancellation poll; the answer false cancels).
val shape_qap(int source_id, int target_id, int points, val options, val progress) {
  return guarded([&]() -> val {
    const QapJsOptions q = qap_js_options(options);
    if (points < 3 || points > 20) throw Error(ErrorKind::Usage, "points must be an integer in [3, 20]");
    Entry& src = entry(source_id);
    Entry& tgt = entry(target_id);
    std::function<bool(double)> poll;
    if (is_function(progress)) poll = [&progress](double) { return !progress(val::null()).isFalse(); };
    const auto t0 = std::chrono::steady_clock::now();
    const Entry::UnitGeodesics& us = unit_geodesics(src, poll);
    const Entry::UnitGeodesics& ut = unit_geodesics(tgt, poll);
    meshmatch::FeaturePointOptions fo;
    fo.count = std::min({points, static_cast<int>(src.mesh.V.rows()), static_cast<int>(tgt.mesh.V.rows())});
    const std::vector<int> fs = meshmatch::shape_feature_points(*us.bounds, fo);
    const std::vector<int> ft = meshmatch::shape_feature_points(*ut.bounds, fo);
    if (fs.size() != ft.size() || fs.size() < 2)
      throw Error(ErrorKind::Numerical, "feature points: got " + std::to_string(fs.size()) + " and " + std::to_string(ft.size()));
    const double prepare = seconds_since(t0);
    const meshmatch::QapProblem P = meshmatch::isometry_qap(meshmatch::point_distances(*us.solver, fs),
                                                            meshmatch::point_distances(*ut.solver, ft));
    val o = solve_qap_val(P, q, progress);
    o.set("sourcePoints", typed_copy("Int32Array", fs.data(), fs.size()));
    o.set("targetPoints", typed_copy("Int32Array", ft.data(), ft.size()));
    o.set("prepareSeconds", prepare);
    return o;
  });
}


}  // namespace

EMSCRIPTEN_BINDINGS(meshmatch_qap) {
  emscripten::function("qap", &qap);
  emscripten::function("shapeQap", &shape_qap);
}
