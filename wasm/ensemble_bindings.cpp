// meshmatch — Embind binding of the ensemble (thesis ch. 4.3, core/include/meshmatch/ensemble/):
// engine.ensemble. Shares the mesh table and helpers of bindings_common.h.
#include <emscripten/bind.h>

#include <chrono>
#include <map>
#include <string>
#include <vector>

#include "bindings_common.h"
#include <meshmatch/ensemble/ensemble.h>
#include <meshmatch/ensemble/part_ensemble.h>
#include <meshmatch/ensemble/part_synthesis.h>
#include <meshmatch/io/part_model_io.h>
#include <meshmatch/util/memory_estimate.h>

using namespace meshmatch_wasm;

namespace {

// The three measures of a model as typed arrays.
val measures_val(const meshmatch::ShapeModel& s) {
  val x = val::object();
  x.set("compactness", typed_copy("Float64Array", s.compactness.data(), s.compactness.size()));
  x.set("generalization", typed_copy("Float64Array", s.generalization.data(), s.generalization.size()));
  x.set("specificity", typed_copy("Float64Array", s.specificity.data(), s.specificity.size()));
  return x;
}

// The stage seconds of an ensemble (EnsembleModel or PartEnsemble) and the total.
template <class Ensemble>
val seconds_val(const Ensemble& E, double total) {
  val sec = val::object();
  sec.set("match", E.seconds_match);
  sec.set("optimize", E.seconds_optimize);
  sec.set("model", E.seconds_model);
  sec.set("maps", E.seconds_maps);
  sec.set("total", total);
  return sec;
}

// The options of engine.ensemble with and without parts: hub (from hub_lo: −1 allows the lowest
// mean cycle error), iterations, modes (returned; default min(N − 1, 10)), seed, and the
// matcher's maxVertices, secondFeatureSet, refine. undefined keeps the core default.
int common_options(const val& o, int n, int hub_lo, int& hub, int& iterations, meshmatch::ShapeModelOptions& model,
                   meshmatch::MatchOptions& match, meshmatch::MatchBatchOptions& batch) {
  int_option(o, "hub", hub_lo, n - 1, hub);
  int_option(o, "iterations", 0, 10000, iterations);
  int modes = std::min(n - 1, 10);
  int_option(o, "modes", 1, n - 1, modes);
  int seed = 1;
  int_option(o, "seed", 0, 2147483647, seed);
  model.seed = static_cast<std::uint64_t>(seed);
  int_option(o, "maxVertices", 0, 100000000, match.max_vertices);
  if (given(o["secondFeatureSet"]) && !o["secondFeatureSet"].as<bool>()) match.second_neighbourhood = 0;
  if (given(o["refine"])) match.refine = o["refine"].as<bool>();
  match.threads = 0;
  int_option(o, "concurrentMatches", 0, 64, batch.concurrent);
  return modes;
}

// Checks the heap for `matches` initial matches of the largest mesh at once plus `rest`; where
// several at once do not fit but one does, they run one after the other (batch.concurrent = 1).
void check_ensemble_heap(long long largest, const meshmatch::MatchOptions& match, meshmatch::MatchBatchOptions& batch, int pairs,
                         std::size_t rest, const std::string& what) {
  const std::size_t one = meshmatch::estimate_match_bytes(largest, largest, match.max_vertices);
  int k = batch.concurrent > 0 ? batch.concurrent : pool_threads;
  k = std::max(1, std::min({k, pool_threads, pairs}));
  if (largest > batch.concurrent_max_vertices) k = 1;
  if (k > 1 && !heap_fits(static_cast<std::size_t>(k) * one + rest)) batch.concurrent = k = 1;
  check_heap(static_cast<std::size_t>(k) * one + rest, what);
}

// engine.ensemble(ids, o, progress): a compact shape space over the meshes (thesis ch. 4.3,
// core/include/meshmatch/ensemble/ensemble.h). o: { hub (−1: lowest mean cycle error), syncRounds (hub −1 or
// syncNeighbours), syncNeighbours (a fixed hub: each other mesh also matched to its K/2 next ones),
// ringMaxVertices (those ring matches on simplified copies of at most this many vertices), iterations,
// modes, seed, maxVertices, secondFeatureSet, refine }, validated by meshmatch.mjs; undefined
// keeps the core default. progress: (stage, fraction) => false cancels.
val ensemble(val ids, val o, val progress) {
  return guarded([&]() -> val {
    const std::vector<int> id = int_vector(ids);
    if (id.size() < 3) throw Error(ErrorKind::Usage, "ensemble needs at least 3 meshes (got " + std::to_string(id.size()) + ")");
    std::vector<meshmatch::Mesh> inputs;
    long long largest = 0, total = 0;
    for (int i : id) {
      const Entry& e = entry(i);
      if (e.point_cloud) throw Error(ErrorKind::Usage, "mesh " + std::to_string(i) + " is a point cloud: an ensemble needs surfaces");
      inputs.push_back(e.mesh);
      largest = std::max<long long>(largest, e.mesh.num_vertices());
      total += e.mesh.num_vertices();
    }
    meshmatch::EnsembleBuildOptions bo;
    const int n = static_cast<int>(inputs.size());
    const int modes = common_options(o, n, -1, bo.hub, bo.optimization.iterations, bo.model, bo.match, bo.matches);
    int_option(o, "syncRounds", 0, 20, bo.synchronize.rounds);
    if (given(o["syncNeighbours"])) {
      int_option(o, "syncNeighbours", 0, 1000, bo.sync_neighbours);
      if (bo.sync_neighbours > 0 && bo.hub == -1) throw Error(ErrorKind::Usage, "syncNeighbours needs a fixed hub (hub 'auto' matches every pair)");
    }
    int_option(o, "ringMaxVertices", 0, 100000000, bo.ring_max_vertices);
    // The optimization, the models and the maps on the engine's threads (0: parallel_for's
    // default, the pool); the synchronization on this one. Measured on ten FAUST 5k shapes
    // (bench/README "Ensembles", 25 Dec): the optimization 11.3 s on one thread, 8.8–9.0 s on
    // the pool, now that its loops allocate nothing per evaluation (until 24 Dec they took 14.7 s
    // on two threads against 7.8 s on one); the synchronization on the pool: match stage
    // 77.1 → 79.5 s (its peak memory 200 MB, as in some runs with it on one thread).
    bo.synchronize.threads = 1;
    bo.optimization.threads = 0;
    bo.model.threads = 0;
    // the largest pairwise matches at once, plus the points, positions and gradients of the optimization
    // (hub −1 or syncNeighbours: every ordered pair's points (at most), twice while the maps are synchronized)
    const bool synced = bo.synchronize.rounds > 0 && (bo.hub == -1 || bo.sync_neighbours > 0);  // (as build_ensemble decides)
    const int matches = static_cast<int>(meshmatch::ensemble_match_pairs(n, bo).size());
    // (and every input prepared once, held while the matches run: ~2.5 KB per vertex)
    const std::size_t pair_points = synced ? 2 * static_cast<std::size_t>(total) * static_cast<std::size_t>(n - 1) * sizeof(meshmatch::SurfacePoint) +
                                                 static_cast<std::size_t>(total) * 2500
                                           : 0;
    check_ensemble_heap(largest, bo.match, bo.matches, matches,
                        static_cast<std::size_t>(total) * 600 + static_cast<std::size_t>(n) * static_cast<std::size_t>(largest) * 400 + pair_points,
                        "an ensemble of " + std::to_string(n) + " meshes (" + std::to_string(matches) + " matches" +
                            (synced && bo.hub >= 0 ? "; syncNeighbours: 0 matches from the hub only, with less memory)" : ")"));
    if (is_function(progress))
      bo.progress = [&progress](const std::string& stage, double f) { return !progress(stage, f).isFalse(); };
    const auto t0 = std::chrono::steady_clock::now();
    const meshmatch::EnsembleModel E = meshmatch::build_ensemble(inputs, bo);
    const double total_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const meshmatch::ShapeModel& M = E.model;
    const int d = std::min<int>(modes, static_cast<int>(M.modes.size()));
    const double s0 = E.scale[0];
    const std::size_t m = static_cast<std::size_t>(E.urshape.V.rows());
    val r = val::object();
    r.set("ok", true);
    r.set("hub", E.hub);
    r.set("vertices", static_cast<double>(m));
    r.set("modes", d);
    std::vector<float> mean(3 * m);
    for (std::size_t j = 0; j < m; ++j)
      for (int c = 0; c < 3; ++c) mean[3 * j + static_cast<std::size_t>(c)] = static_cast<float>(M.mean(static_cast<Eigen::Index>(j), c) * s0);
    r.set("mean", typed_copy("Float32Array", mean.data(), mean.size()));
    std::vector<std::uint32_t> faces(static_cast<std::size_t>(E.urshape.F.size()));
    for (Eigen::Index f = 0; f < E.urshape.F.rows(); ++f)
      for (int c = 0; c < 3; ++c) faces[static_cast<std::size_t>(3 * f + c)] = static_cast<std::uint32_t>(E.urshape.F(f, c));
    r.set("faces", typed_copy("Uint32Array", faces.data(), faces.size()));
    val mv = val::array();
    std::vector<double> sigma(static_cast<std::size_t>(d));
    std::vector<meshmatch::Vertices> targets;
    std::vector<std::string> names;
    for (int k = 0; k < d; ++k) {
      sigma[static_cast<std::size_t>(k)] = M.sigma[k] * s0;
      std::vector<float> v(3 * m);
      meshmatch::Vertices t(static_cast<Eigen::Index>(m), 3);
      for (std::size_t j = 0; j < m; ++j)
        for (int c = 0; c < 3; ++c) {
          const double x = M.modes[static_cast<std::size_t>(k)](static_cast<Eigen::Index>(j), c) * M.sigma[k] * s0;
          v[3 * j + static_cast<std::size_t>(c)] = static_cast<float>(x);
          t(static_cast<Eigen::Index>(j), c) = x;
        }
      mv.call<void>("push", typed_copy("Float32Array", v.data(), v.size()));
      targets.push_back(t);
      names.push_back("mode " + std::to_string(k + 1) + " (+1 sigma)");
    }
    r.set("modeVectors", mv);
    r.set("sigma", typed_copy("Float64Array", sigma.data(), sigma.size()));
    std::vector<double> coeffs(static_cast<std::size_t>(n) * static_cast<std::size_t>(d));
    for (int i = 0; i < n; ++i)
      for (int k = 0; k < d; ++k)
        coeffs[static_cast<std::size_t>(i * d + k)] = M.sigma[k] > 0 ? M.coefficients(i, k) / M.sigma[k] : 0.0;
    r.set("coefficients", typed_copy("Float64Array", coeffs.data(), coeffs.size()));
    val mm = measures_val(M);
    r.set("compactness", mm["compactness"]);
    r.set("generalization", mm["generalization"]);
    r.set("specificity", mm["specificity"]);
    r.set("initial", measures_val(E.initial));
    r.set("energy", typed_copy("Float64Array", E.optimization.energy.data(), E.optimization.energy.size()));
    r.set("synchronization", typed_copy("Float64Array", E.synchronization_changed.data(), E.synchronization_changed.size()));
    val maps = val::array();
    for (int j = 0; j < n; ++j) maps.call<void>("push", typed_copy("Int32Array", E.maps[static_cast<std::size_t>(j)].data(), E.maps[static_cast<std::size_t>(j)].size()));
    r.set("maps", maps);
    meshmatch::Mesh meanMesh;
    meanMesh.V = (M.mean * s0).eval();
    meanMesh.F = E.urshape.F;
    const std::vector<std::uint8_t> glb = meshmatch::write_gltf_morphs(meanMesh, targets, names, true);
    r.set("glb", typed_copy("Uint8Array", glb.data(), glb.size()));
    r.set("seconds", seconds_val(E, total_s));
    r.set("concurrentMatches", E.concurrent_matches);
    r.set("matches", E.matches);
    return r;
  });
}

// Part-based shape spaces kept for synthesize (thesis §4.4): id → space.
std::map<int, meshmatch::PartShapeSpace>& part_spaces() {
  static std::map<int, meshmatch::PartShapeSpace> s;
  return s;
}
int next_space = 1;
constexpr std::size_t kMaxSpaces = 8;

int keep_space(meshmatch::PartShapeSpace S) {
  auto& t = part_spaces();
  while (t.size() >= kMaxSpaces) t.erase(t.begin());  // the oldest goes
  const int id = next_space++;
  t[id] = std::move(S);
  return id;
}


val synthesis_val(const meshmatch::SynthesisResult& R, const meshmatch::Assembly& A, bool glb) {
  val r = val::object();
  r.set("ok", true);
  std::vector<float> v(static_cast<std::size_t>(R.mesh.V.size()));
  for (Eigen::Index i = 0; i < R.mesh.V.rows(); ++i)
    for (int c = 0; c < 3; ++c) v[static_cast<std::size_t>(3 * i + c)] = static_cast<float>(R.mesh.V(i, c));
  std::vector<std::uint32_t> f(static_cast<std::size_t>(R.mesh.F.size()));
  for (Eigen::Index i = 0; i < R.mesh.F.rows(); ++i)
    for (int c = 0; c < 3; ++c) f[static_cast<std::size_t>(3 * i + c)] = static_cast<std::uint32_t>(R.mesh.F(i, c));
  r.set("positions", typed_copy("Float32Array", v.data(), v.size()));
  r.set("indices", typed_copy("Uint32Array", f.data(), f.size()));
  r.set("faceType", typed_copy("Int32Array", R.face_type.data(), R.face_type.size()));
  r.set("facePart", typed_copy("Int32Array", R.face_part.data(), R.face_part.size()));
  r.set("welded", R.welded);
  r.set("tJunctions", R.t_junctions);
  r.set("blendedDocks", R.blended_docks);
  r.set("energy", R.energy);
  r.set("iterations", R.iterations);
  r.set("layout", meshmatch::assembly_to_json(A));
  if (glb) {
    const std::vector<std::uint8_t> g = meshmatch::write_gltf_morphs(R.mesh, {}, {}, true);
    r.set("glb", typed_copy("Uint8Array", g.data(), g.size()));
  }
  return r;
}

// engine.ensemble(ids, {parts}) → ensembleParts(ids, labels, o, progress): a part-based shape
// space (core/include/meshmatch/ensemble/part_ensemble.h). labels: one Int32Array per mesh (a
// part type per face). o: { hub, syncRounds, syncNeighbours, ringMaxVertices, iterations, modes, seed,
// maxVertices, secondFeatureSet, refine, boundaryRounds, partInit ("matcher" | "rigid"), releaseBoundaries, landmarks }. Keeps the space for
// synthesize (its id: spaceId).
val ensemble_parts(val ids, val labels, val o, val progress) {
  return guarded([&]() -> val {
    const std::vector<int> id = int_vector(ids);
    if (id.size() < 3) throw Error(ErrorKind::Usage, "ensemble needs at least 3 meshes (got " + std::to_string(id.size()) + ")");
    if (labels["length"].as<int>() != static_cast<int>(id.size())) throw Error(ErrorKind::Usage, "parts: one label array per mesh is needed");
    std::vector<meshmatch::Mesh> inputs;
    std::vector<std::vector<int>> lab;
    long long largest = 0, total = 0;
    for (std::size_t k = 0; k < id.size(); ++k) {
      const Entry& e = entry(id[k]);
      if (e.point_cloud) throw Error(ErrorKind::Usage, "mesh " + std::to_string(id[k]) + " is a point cloud: an ensemble needs surfaces");
      inputs.push_back(e.mesh);
      lab.push_back(int_vector(labels[k]));
      largest = std::max<long long>(largest, e.mesh.num_vertices());
      total += e.mesh.num_vertices();
    }
    meshmatch::PartEnsembleOptions po;
    const int n = static_cast<int>(inputs.size());
    const int modes = common_options(o, n, 0, po.hub, po.optimization.iterations, po.model, po.match, po.matches);
    po.optimization.threads = 1;  // (the types run side by side; each type's loops on its thread, as in ensemble above)
    po.model.threads = 1;
    int_option(o, "boundaryRounds", 0, 1000, po.boundary_rounds);
    // the ring and the synchronization, as for ensemble() above (its threads: this one)
    int_option(o, "syncRounds", 0, 20, po.synchronize.rounds);
    int_option(o, "syncNeighbours", 0, 1000, po.sync_neighbours);
    int_option(o, "ringMaxVertices", 0, 100000000, po.ring_max_vertices);
    po.synchronize.threads = 1;
    if (given(o["landmarks"])) {  // one Int32Array per mesh: landmark k's vertex (−1: absent)
      const val lm = o["landmarks"];
      if (lm["length"].as<int>() != n) throw Error(ErrorKind::Usage, "landmarks: one list per mesh is needed");
      for (int i = 0; i < n; ++i) po.landmarks.push_back(int_vector(lm[i]));
    }
    if (given(o["releaseBoundaries"])) po.release_boundaries = o["releaseBoundaries"].as<bool>();
    if (given(o["partInit"]))
      po.initialization = o["partInit"].as<std::string>() == "rigid" ? meshmatch::PartEnsembleOptions::Initialization::Rigid
                                                                       : meshmatch::PartEnsembleOptions::Initialization::Matcher;
    // (with the ring: every matched ordered pair's points, twice while they are synchronized, and
    // every input prepared once, as in ensemble() above)
    const bool synced = po.sync_neighbours > 0 && po.synchronize.rounds > 0 && po.initialization == meshmatch::PartEnsembleOptions::Initialization::Matcher;
    const std::size_t pair_points = synced ? 2 * static_cast<std::size_t>(total) * static_cast<std::size_t>(n - 1) * sizeof(meshmatch::SurfacePoint) +
                                                 static_cast<std::size_t>(total) * 2500
                                           : 0;
    check_ensemble_heap(largest, po.match, po.matches, n - 1,
                        static_cast<std::size_t>(total) * 800 + static_cast<std::size_t>(n) * static_cast<std::size_t>(largest) * 400 + pair_points,
                        "a part-based ensemble of " + std::to_string(n) + " meshes");
    if (is_function(progress))
      po.progress = [&progress](const std::string& stage, double f) { return !progress(stage, f).isFalse(); };
    const auto t0 = std::chrono::steady_clock::now();
    const meshmatch::PartEnsemble E = meshmatch::build_part_ensemble(inputs, lab, po);
    meshmatch::PartShapeSpace S = meshmatch::part_shape_space(E);
    const double total_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    val r = val::object();
    r.set("ok", true);
    r.set("parts", true);
    r.set("hub", E.hub);
    r.set("scale", S.scale);
    val types = val::array();
    for (const meshmatch::PartTypeModel& T : E.types) {
      if (T.shapes.empty()) continue;
      const meshmatch::ShapeModel& M = T.model;
      const int d = std::min<int>(modes, static_cast<int>(M.modes.size()));
      val t = val::object();
      t.set("type", T.type);
      t.set("source", T.source);
      t.set("shapes", typed_copy("Int32Array", T.shapes.data(), T.shapes.size()));
      t.set("vertices", static_cast<double>(T.urshape.V.rows()));
      t.set("modes", d);
      t.set("sites", static_cast<int>(T.sites.size()));
      std::vector<double> sigma;
      for (int k = 0; k < d; ++k) sigma.push_back(M.sigma[k] * S.scale);
      t.set("sigma", typed_copy("Float64Array", sigma.data(), sigma.size()));
      std::vector<double> coeffs(T.shapes.size() * static_cast<std::size_t>(d));
      for (std::size_t i = 0; i < T.shapes.size(); ++i)
        for (int k = 0; k < d; ++k) coeffs[i * static_cast<std::size_t>(d) + static_cast<std::size_t>(k)] = M.sigma[k] > 0 ? M.coefficients(static_cast<Eigen::Index>(i), k) / M.sigma[k] : 0.0;
      t.set("coefficients", typed_copy("Float64Array", coeffs.data(), coeffs.size()));
      val mm = measures_val(M);
      t.set("compactness", mm["compactness"]);
      t.set("generalization", mm["generalization"]);
      t.set("specificity", mm["specificity"]);
      t.set("initial", measures_val(T.initial));
      std::vector<int> rigid(T.rigid_initialized.begin(), T.rigid_initialized.end());
      t.set("rigidInitialized", typed_copy("Int32Array", rigid.data(), rigid.size()));
      t.set("energy", typed_copy("Float64Array", T.energy.data(), T.energy.size()));
      types.call<void>("push", t);
    }
    r.set("types", types);
    val docks = val::array();
    for (const meshmatch::PartDock& d : E.docks) {
      val x = val::object();
      x.set("typeA", d.type_a);
      x.set("siteA", d.site_a);
      x.set("typeB", d.type_b);
      x.set("siteB", d.site_b);
      x.set("shapes", typed_copy("Int32Array", d.shapes.data(), d.shapes.size()));
      docks.call<void>("push", x);
    }
    r.set("docks", docks);
    val layouts = val::array();
    for (int i = 0; i < n; ++i) layouts.call<void>("push", val(meshmatch::assembly_to_json(meshmatch::input_assembly(S, i))));
    r.set("layouts", layouts);
    val lb = val::array(), lb0 = val::array(), maps = val::array();
    for (int i = 0; i < n; ++i) {
      lb.call<void>("push", typed_copy("Int32Array", E.labels[static_cast<std::size_t>(i)].data(), E.labels[static_cast<std::size_t>(i)].size()));
      lb0.call<void>("push", typed_copy("Int32Array", E.labels_initial[static_cast<std::size_t>(i)].data(), E.labels_initial[static_cast<std::size_t>(i)].size()));
      maps.call<void>("push", typed_copy("Int32Array", E.maps[static_cast<std::size_t>(i)].data(), E.maps[static_cast<std::size_t>(i)].size()));
    }
    r.set("labels", lb);
    r.set("labelsInitial", lb0);
    r.set("maps", maps);
    r.set("relabeled", typed_copy("Int32Array", E.relabeled.data(), E.relabeled.size()));
    r.set("model", meshmatch::part_space_to_json(S));
    r.set("seconds", seconds_val(E, total_s));
    r.set("concurrentMatches", E.concurrent_matches);
    r.set("matches", E.matches);
    r.set("synchronization", typed_copy("Float64Array", E.synchronization_changed.data(), E.synchronization_changed.size()));
    r.set("spaceId", keep_space(std::move(S)));
    return r;
  });
}

// A part model JSON (what ensemble returns as .model, or a CLI parts_model.json) kept for synthesize.
val load_part_model(std::string json) {
  return guarded([&]() -> val {
    meshmatch::PartShapeSpace S = meshmatch::part_space_from_json(json);
    val r = val::object();
    r.set("ok", true);
    r.set("inputs", static_cast<int>(S.input_types.size()));
    r.set("spaceId", keep_space(std::move(S)));
    return r;
  });
}

// synthesize(spaceId, layoutJson, iterations, glb, blend): a new assembly (part_synthesis.h; the layout
// format of core/include/meshmatch/io/part_model_io.h).
val synthesize(int space, std::string layout, int iterations, bool glb, bool blend) {
  return guarded([&]() -> val {
    const auto it = part_spaces().find(space);
    if (it == part_spaces().end()) throw Error(ErrorKind::Usage, "no part model " + std::to_string(space) + " (freed, or more than 8 kept)");
    meshmatch::SynthesisOptions so;
    if (iterations > 0) so.iterations = iterations;
    so.blend = blend;
    const meshmatch::Assembly A = meshmatch::assembly_from_json(layout, it->second, &so);
    return synthesis_val(meshmatch::synthesize_assembly(it->second, A, so), A, glb);
  });
}

val free_part_model(int space) {
  return guarded([&]() -> val {
    part_spaces().erase(space);
    val r = val::object();
    r.set("ok", true);
    return r;
  });
}

}  // namespace

EMSCRIPTEN_BINDINGS(meshmatch_ensemble) {
  emscripten::function("ensemble", &ensemble);
  emscripten::function("ensembleParts", &ensemble_parts);
  emscripten::function("loadPartModel", &load_part_model);
  emscripten::function("synthesize", &synthesize);
  emscripten::function("freePartModel", &free_part_model);
}
