// meshmatch — Embind binding of the ensemble (thesis ch. 4.3, core/include/meshmatch/ensemble/):
// engine.ensemble. Shares the mesh table and helpers of bindings_common.h.
#include <emscripten/bind.h>

#include <chrono>
#include <string>
#include <vector>

#include "bindings_common.h"
#include <meshmatch/ensemble/ensemble.h>
#include <meshmatch/util/memory_estimate.h>

using namespace meshmatch_wasm;

namespace {

// engine.ensemble(ids, o, progress): a compact shape space over the meshes (thesis ch. 4.3,
// core/include/meshmatch/ensemble/ensemble.h). o: { hub (−1: lowest mean cycle error), iterations,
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
    auto int_in = [&](const char* key, int lo, int hi, int& out) { int_option(o, key, lo, hi, out); };
    int_in("hub", -1, n - 1, bo.hub);
    int_in("iterations", 0, 10000, bo.optimization.iterations);
    int modes = std::min(n - 1, 10);
    int_in("modes", 1, n - 1, modes);
    int seed = 1;
    int_in("seed", 0, 2147483647, seed);
    bo.model.seed = static_cast<std::uint64_t>(seed);
    int_in("maxVertices", 0, 100000000, bo.match.max_vertices);
    if (given(o["secondFeatureSet"]) && !o["secondFeatureSet"].as<bool>()) bo.match.second_neighbourhood = 0;
    if (given(o["refine"])) bo.match.refine = o["refine"].as<bool>();
    bo.match.threads = 0;
    // the largest pairwise match, plus the points, positions and gradients of the optimization
    check_heap(meshmatch::estimate_match_bytes(largest, largest, bo.match.max_vertices) +
                   static_cast<std::size_t>(total) * 600 + static_cast<std::size_t>(n) * static_cast<std::size_t>(largest) * 400,
               "an ensemble of " + std::to_string(n) + " meshes");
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
    auto measures = [&](const meshmatch::ShapeModel& s) {
      val x = val::object();
      x.set("compactness", typed_copy("Float64Array", s.compactness.data(), s.compactness.size()));
      x.set("generalization", typed_copy("Float64Array", s.generalization.data(), s.generalization.size()));
      x.set("specificity", typed_copy("Float64Array", s.specificity.data(), s.specificity.size()));
      return x;
    };
    val mm = measures(M);
    r.set("compactness", mm["compactness"]);
    r.set("generalization", mm["generalization"]);
    r.set("specificity", mm["specificity"]);
    r.set("initial", measures(E.initial));
    r.set("energy", typed_copy("Float64Array", E.optimization.energy.data(), E.optimization.energy.size()));
    val maps = val::array();
    for (int j = 0; j < n; ++j) maps.call<void>("push", typed_copy("Int32Array", E.maps[static_cast<std::size_t>(j)].data(), E.maps[static_cast<std::size_t>(j)].size()));
    r.set("maps", maps);
    meshmatch::Mesh meanMesh;
    meanMesh.V = (M.mean * s0).eval();
    meanMesh.F = E.urshape.F;
    const std::vector<std::uint8_t> glb = meshmatch::write_gltf_morphs(meanMesh, targets, names, true);
    r.set("glb", typed_copy("Uint8Array", glb.data(), glb.size()));
    val sec = val::object();
    sec.set("match", E.seconds_match);
    sec.set("optimize", E.seconds_optimize);
    sec.set("model", E.seconds_model);
    sec.set("maps", E.seconds_maps);
    sec.set("total", total_s);
    r.set("seconds", sec);
    return r;
  });
}

}  // namespace

EMSCRIPTEN_BINDINGS(meshmatch_ensemble) { emscripten::function("ensemble", &ensemble); }
