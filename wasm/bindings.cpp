// meshmatch — Embind bindings of the core library for the WebAssembly engine.
//
// Only free functions are bound (loadMesh, geometry, spectrum, freeMesh, distance,
// landmarks, bounds, boundPairs, align, qap, shapeQap, match, rematch, freeMatch, ensemble, heapBytes,
// reserveIds, setMaxThreads), and every one returns a plain JS object:
//   { ok: true, ... }                       on success
//   { ok: false, kind: "...", message }     on any failure
// No C++ exception ever leaves a binding (meshmatch::Error, std::bad_alloc and every other
// exception are caught here), and no Embind class object is ever handed to JS: meshes live
// in a C++-side table keyed by an integer id, together with what was computed on them and is
// worth reusing (geodesic solvers and their factorizations, landmark bounds, unit-area
// spectra); matchers (core/include/meshmatch/matcher/matcher.h) live in a second table keyed by match id and refer to
// the meshes of the first, so freeMesh frees a mesh's matches first. Typed arrays in the results are fresh copies
// (never views of the wasm heap), so the worker can transfer them to the page.
//
// The bindings are split by area: this file (meshes, spectra, geodesics, alignment, matcher),
// qap_bindings.cpp, ensemble_bindings.cpp, sharing bindings_common.h; pthread_unwind.cpp is
// the threaded build's libunwind fix. Only wasm/ includes Emscripten headers; core/ knows nothing of them.
#include <emscripten/bind.h>
#include <emscripten/heap.h>
#include <malloc.h>
#include <emscripten/val.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <stdint.h>
#include <exception>
#include <limits>
#include <map>
#include <memory>
#include <new>
#include <string>
#include <utility>
#include <vector>

#include <meshmatch/util/error.h>
#include <meshmatch/geodesic/exact_geodesic.h>
#include <meshmatch/geodesic/geodesic_bounds.h>
#include <meshmatch/geodesic/geodesic_distance.h>
#include <meshmatch/spectral/green_alignment.h>
#include <meshmatch/matcher/matcher.h>
#include <meshmatch/mesh/mesh.h>
#include <meshmatch/io/mesh_io.h>
#include <meshmatch/util/memory_estimate.h>
#include <meshmatch/mesh/mesh_report.h>
#include <meshmatch/util/parallel.h>
#include <meshmatch/mesh/point_cloud_mesh.h>
#include <meshmatch/qap/qap_problem.h>
#include <meshmatch/qap/qap_relaxation.h>
#include <meshmatch/qap/qap_search.h>
#include <meshmatch/io/qaplib_io.h>
#include <meshmatch/spectral/shape_descriptors.h>
#include <meshmatch/matcher/shape_qap.h>
#include <meshmatch/spectral/spectral_shape.h>
#include <meshmatch/spectral/spectrum.h>

#include "bindings_common.h"

using emscripten::val;
using meshmatch::Error;
using meshmatch::ErrorKind;
using namespace meshmatch_wasm;

namespace {


[[maybe_unused]] const bool cap_initialized = [] {
  meshmatch::set_max_threads(1);
  // The exact geodesic solver's per-thread storage outlives each call in every pool worker;
  // kept only while small (5k vertices: ~13 MB), so that a 28k mesh's ~80 MB per worker does
  // not stay allocated next to the later stages' memory.
  meshmatch::exact_geodesic_scratch_limit().store(std::size_t{64} << 20);
  return true;
}();


val report_val(const meshmatch::MeshReport& r, const meshmatch::MeshReadStats& s) {
  // Same keys as `meshmatch info` (cli/meshmatch.cpp). Counts go out as doubles: exact up
  // to 2^53 and independent of Embind's 64-bit integer support.
  val o = val::object();
  auto n = [&](const char* key, double v) { o.set(key, v); };
  n("vertices", static_cast<double>(r.vertices));
  n("faces", static_cast<double>(r.faces));
  n("components", static_cast<double>(r.components));
  n("boundary_loops", static_cast<double>(r.boundary_loops));
  n("non_manifold_edges", static_cast<double>(r.non_manifold_edges));
  n("non_manifold_vertices", static_cast<double>(r.non_manifold_vertices));
  n("degenerate_faces", static_cast<double>(r.degenerate_faces));
  n("area", r.area);
  n("euler_characteristic", static_cast<double>(r.euler_characteristic));
  n("genus", static_cast<double>(r.genus));
  n("edges", static_cast<double>(r.edges));
  n("boundary_edges", static_cast<double>(r.boundary_edges));
  n("unreferenced_vertices", static_cast<double>(r.unreferenced_vertices));
  n("inconsistent_edges", static_cast<double>(r.inconsistent_edges));
  n("bbox_diagonal", r.bbox_diagonal);
  n("mean_edge_length", r.mean_edge_length);
  o.set("manifold", r.manifold);
  n("welded_vertices", static_cast<double>(s.welded_vertices));
  return o;
}

meshmatch::WeldMode weld_mode(const std::string& s) {
  if (s == "auto") return meshmatch::WeldMode::Auto;
  if (s == "always") return meshmatch::WeldMode::Always;
  if (s == "never") return meshmatch::WeldMode::Never;
  throw Error(ErrorKind::Usage, "weld must be 'auto', 'always' or 'never', got '" + s + "'");
}

// bytes: a Uint8Array; format: "off" | "ply" | "obj" | "gltf" | "glb" | "xyz"; weld: see weld_mode.
// forced_id > 0: use this id (the JS side reloads meshes under their old ids after it had to
// recreate the worker); otherwise the next free one.
val load_mesh(val bytes, std::string format, std::string weld, int forced_id) {
  return guarded([&]() -> val {
    const meshmatch::MeshFormat f = meshmatch::format_from_name(format);
    meshmatch::MeshReadOptions options;
    options.weld = weld_mode(weld);
    const std::size_t size = bytes["length"].as<std::size_t>();
    check_heap(size + meshmatch::estimate_load_bytes(size), "loading a " + std::to_string(size >> 20) + " MB mesh file");
    std::vector<std::uint8_t> data(size);
    if (size > 0) val(emscripten::typed_memory_view(size, data.data())).call<void>("set", bytes);
    auto e = std::make_unique<Entry>();
    options.allow_points = true;
    e->mesh = meshmatch::read_mesh(data.data(), data.size(), f, options, &e->stats);
    std::vector<std::uint8_t>().swap(data);
    // A point cloud (PLY without faces, .xyz, OBJ/OFF without faces) is meshed over its points
    // (same vertices, same order), so that every call and the viewers work on it unchanged.
    if (e->mesh.F.rows() == 0) {
      e->point_cloud_normals = e->mesh.N.rows() > 0;
      e->mesh = meshmatch::point_cloud_mesh(e->mesh.V, e->mesh.N).mesh;
      e->point_cloud = true;
    }
    e->report = meshmatch::mesh_report(e->mesh);
    if (forced_id > 0 && table().count(forced_id)) throw Error(ErrorKind::Usage, "mesh id " + std::to_string(forced_id) + " is in use");
    const int id = forced_id > 0 ? forced_id : next_id++;
    next_id = std::max(next_id, id + 1);
    val o = val::object();
    o.set("ok", true);
    o.set("id", id);
    val report = report_val(e->report, e->stats);
    report.set("point_cloud", e->point_cloud);
    report.set("point_cloud_normals", e->point_cloud_normals);
    o.set("report", report);
    table().emplace(id, std::move(e));
    return o;
  });
}

val geometry(int id) {
  return guarded([&]() -> val {
    const meshmatch::Mesh& m = entry(id).mesh;
    std::vector<float> positions(static_cast<std::size_t>(m.V.size()));
    for (Eigen::Index i = 0; i < m.V.size(); ++i) positions[static_cast<std::size_t>(i)] = static_cast<float>(m.V.data()[i]);
    std::vector<std::uint32_t> indices(static_cast<std::size_t>(m.F.size()));
    for (Eigen::Index i = 0; i < m.F.size(); ++i) indices[static_cast<std::size_t>(i)] = static_cast<std::uint32_t>(m.F.data()[i]);
    val o = val::object();
    o.set("ok", true);
    o.set("positions", typed_copy("Float32Array", positions.data(), positions.size()));
    o.set("indices", typed_copy("Uint32Array", indices.data(), indices.size()));
    return o;
  });
}

// The JS form of an operator's report: { kind, flips, tufted, seconds }.
val laplacian_val(const meshmatch::LaplacianInfo& l) {
  val o = val::object();
  o.set("kind", std::string(meshmatch::laplacian_kind_name(l.kind)));
  o.set("flips", static_cast<double>(l.flips));
  o.set("tufted", l.tufted);
  o.set("seconds", l.seconds);
  return o;
}
// Two shapes: the kind, summed flips and seconds, and each shape's report.
val laplacian_val(const meshmatch::LaplacianInfo& s, const meshmatch::LaplacianInfo& t) {
  val o = val::object();
  o.set("kind", std::string(meshmatch::laplacian_kind_name(s.kind)));
  o.set("flips", static_cast<double>(s.flips + t.flips));
  o.set("seconds", s.seconds + t.seconds);
  o.set("source", laplacian_val(s));
  o.set("target", laplacian_val(t));
  return o;
}

// progress: a JS function (fraction) => boolean|undefined, or undefined/null. Returning
// exactly false cancels (kind "cancelled").
val spectrum(int id, int k, bool vectors, std::string laplacian, val progress) {
  return guarded([&]() -> val {
    const meshmatch::Mesh& m = entry(id).mesh;
    check_heap(meshmatch::estimate_spectrum_bytes(m.num_vertices(), k),
               std::to_string(k) + " eigenpairs of a mesh of " + std::to_string(m.num_vertices()) + " vertices");
    meshmatch::LaplacianOptions lo;
    lo.kind = meshmatch::laplacian_kind_from_name(laplacian);
    meshmatch::SpectrumOptions so;
    so.k = k;
    so.compute_vectors = vectors;
    if (progress.typeOf().as<std::string>() == "function") {
      so.progress = [&progress](double f) {
        const val r = progress(f);
        return !(r.isFalse());
      };
    }
    // Timed like `meshmatch spectrum` (Laplacian assembly + eigensolver).
    const auto t0 = std::chrono::steady_clock::now();
    const meshmatch::SpectrumResult r = meshmatch::mesh_spectrum(m, so, lo);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const std::size_t n = static_cast<std::size_t>(m.num_vertices());
    const std::size_t kk = static_cast<std::size_t>(r.eigenvalues.size());
    val o = val::object();
    o.set("ok", true);
    o.set("eigenvalues", typed_copy("Float64Array", r.eigenvalues.data(), kk));
    if (vectors) {
      // Vertex-major n×k: entry (vertex i, eigenvector j) at i*k + j.
      const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> rm = r.eigenvectors;
      o.set("eigenvectors", typed_copy("Float64Array", rm.data(), static_cast<std::size_t>(rm.size())));
    } else {
      o.set("eigenvectors", val::null());
    }
    o.set("n", static_cast<double>(n));
    o.set("k", static_cast<double>(kk));
    o.set("components", r.components);
    o.set("seconds", seconds);
    o.set("laplacian", laplacian_val(r.laplacian));
    return o;
  });
}

void free_matches_of(int mesh_id);

val free_mesh(int id) {
  return guarded([&]() -> val {
    if (table().count(id) == 0) throw Error(ErrorKind::Usage, "no mesh with id " + std::to_string(id) + " is loaded");
    free_matches_of(id);  // the matchers refer to the mesh
    table().erase(id);
    val o = val::object();
    o.set("ok", true);
    return o;
  });
}


meshmatch::FieldMethod method_of(const std::string& name) { return meshmatch::field_method_from_name(name); }



// The cached solver of an entry for (method, time scale); builds it (timed into *setup) if new.
const meshmatch::GeodesicFieldSolver& field_solver(Entry& e, meshmatch::FieldMethod method, double time_scale,
                                                   meshmatch::LaplacianKind laplacian, double* setup) {
  if (!(time_scale > 0) || !std::isfinite(time_scale))
    throw Error(ErrorKind::Usage, "timeScale must be a positive number");
  if (method == meshmatch::FieldMethod::Exact) time_scale = 0, laplacian = meshmatch::LaplacianKind::Intrinsic;
  *setup = 0;
  for (std::size_t i = 0; i < e.solvers.size(); ++i) {
    if (e.solvers[i].method == method && e.solvers[i].time_scale == time_scale && e.solvers[i].laplacian == laplacian) {
      // Most recently used goes last.
      std::rotate(e.solvers.begin() + static_cast<std::ptrdiff_t>(i), e.solvers.begin() + static_cast<std::ptrdiff_t>(i) + 1,
                  e.solvers.end());
      return *e.solvers.back().solver;
    }
  }
  meshmatch::GeodesicFieldOptions o;
  o.method = method;
  if (method == meshmatch::FieldMethod::Heat) o.heat.time_scale = time_scale;
  o.heat.laplacian.kind = laplacian;
  o.threads = 0;  // default_threads(): capped by set_max_threads
  const auto t0 = std::chrono::steady_clock::now();
  auto solver = std::make_unique<meshmatch::GeodesicFieldSolver>(e.mesh, o);
  *setup = seconds_since(t0);
  if (e.solvers.size() >= kMaxSolvers) e.solvers.erase(e.solvers.begin());
  e.solvers.push_back({method, time_scale, laplacian, std::move(solver)});
  return *e.solvers.back().solver;
}


// Distances from one source vertex to every vertex (+inf on other components).
val distance(int id, int source, std::string method, double time_scale, std::string laplacian) {
  return guarded([&]() -> val {
    Entry& e = entry(id);
    const int n = e.mesh.num_vertices();
    check_vertex(source, n, "source vertex");
    double setup = 0;
    const meshmatch::GeodesicFieldSolver& solver =
        field_solver(e, method_of(method), time_scale, meshmatch::laplacian_kind_from_name(laplacian), &setup);
    const auto t0 = std::chrono::steady_clock::now();
    const Eigen::VectorXd d = solver.field({source});
    const double seconds = seconds_since(t0);
    val o = val::object();
    o.set("ok", true);
    o.set("distances", typed_copy("Float64Array", d.data(), static_cast<std::size_t>(d.size())));
    o.set("seconds", seconds);
    o.set("setupSeconds", setup);
    o.set("laplacian", solver.heat() ? laplacian_val(solver.heat()->laplacian()) : val::null());
    return o;
  });
}

// Landmarks by farthest-point sampling (or the given ones) and their bounds, kept in the entry.
// given: Int32Array or null; progress: (fraction) => any, or undefined.
// Given landmarks have their fields computed by core's parallel_for (on up to `threads`
// pthreads in the threaded build). Everything a caller can get wrong is checked here first, so
// the parallel bodies do not throw; the one exception left there is the exact solver's window
// budget (Error Numerical, pathological meshes only), which parallel_for rethrows on this
// thread — the shared landing-pad context (end of this file) makes two pthreads unwinding at
// the same instant the remaining, unlikely, risk.
val landmarks(int id, int count, std::string method, double seed, val given, double time_scale, int threads,
              std::string laplacian, val progress) {
  return guarded([&]() -> val {
    Entry& e = entry(id);
    const int n = e.mesh.num_vertices();
    meshmatch::LandmarkOptions lo;
    if (!given.isNull() && !given.isUndefined()) {
      lo.landmarks = int_vector(given);
      if (lo.landmarks.empty()) throw Error(ErrorKind::Usage, "landmarks must not be empty");
      // Validated here, before the parallel part (exceptions stay on this thread).
      for (int v : lo.landmarks) check_vertex(v, n, "landmark vertex");
    } else {
      if (count < 1) throw Error(ErrorKind::Usage, "the landmark count must be at least 1");
      if (count > n)
        throw Error(ErrorKind::Usage, "more landmarks (" + std::to_string(count) + ") than vertices (" + std::to_string(n) + ")");
      lo.count = count;
    }
    if (!(seed >= 0) || seed > 9007199254740992.0 || seed != std::floor(seed))
      throw Error(ErrorKind::Usage, "seed must be a non-negative integer");
    lo.seed = static_cast<std::uint64_t>(seed);
    if (progress.typeOf().as<std::string>() == "function") {
      lo.progress = [&progress](double f) {
        const val r = progress(f);
        return !(r.isFalse());
      };
    }
    const meshmatch::FieldMethod fm = method_of(method);
    check_heap(meshmatch::estimate_fields_bytes(n, lo.landmarks.empty() ? lo.count : static_cast<int>(lo.landmarks.size())),
               "landmark fields on a mesh of " + std::to_string(n) + " vertices");
    double setup = 0;
    const meshmatch::GeodesicFieldSolver& solver = field_solver(e, fm, time_scale, meshmatch::laplacian_kind_from_name(laplacian), &setup);
    ThreadCap cap(threads);
    const auto t0 = std::chrono::steady_clock::now();
    meshmatch::LandmarkBoundsResult r = meshmatch::landmark_bounds(solver, lo);
    const double seconds = seconds_since(t0);
    e.bounds = std::make_unique<meshmatch::GeodesicBounds>(std::move(r.bounds));
    e.bounds_method = fm == meshmatch::FieldMethod::Heat ? "heat" : "exact";
    const std::vector<int>& L = e.bounds->landmarks();
    val o = val::object();
    o.set("ok", true);
    o.set("landmarks", typed_copy("Int32Array", L.data(), L.size()));
    o.set("method", e.bounds_method);
    o.set("seconds", seconds);
    o.set("setupSeconds", setup);
    o.set("laplacian", solver.heat() ? laplacian_val(solver.heat()->laplacian()) : val::null());
    return o;
  });
}

const meshmatch::GeodesicBounds& bounds_of(Entry& e) {
  if (!e.bounds) throw Error(ErrorKind::Usage, "no landmarks on this mesh: call landmarks() first");
  return *e.bounds;
}

// Bounds from one vertex to every vertex; the inducing landmarks as vertex ids.
val bounds(int id, int from) {
  return guarded([&]() -> val {
    Entry& e = entry(id);
    const meshmatch::GeodesicBounds& B = bounds_of(e);
    const int n = B.num_vertices();
    check_vertex(from, n, "vertex");
    const std::vector<int>& L = B.landmarks();
    std::vector<float> lo(static_cast<std::size_t>(n)), up(static_cast<std::size_t>(n));
    std::vector<int> llo(static_cast<std::size_t>(n)), lup(static_cast<std::size_t>(n));
    const float* dp = B.row(from);
    for (int v = 0; v < n; ++v) {
      const meshmatch::GeodesicBound b = B.bound(dp, B.row(v));
      const std::size_t i = static_cast<std::size_t>(v);
      lo[i] = b.lower;
      up[i] = b.upper;
      llo[i] = L[static_cast<std::size_t>(b.lower_landmark)];
      lup[i] = L[static_cast<std::size_t>(b.upper_landmark)];
    }
    val o = val::object();
    o.set("ok", true);
    o.set("lower", typed_copy("Float32Array", lo.data(), lo.size()));
    o.set("upper", typed_copy("Float32Array", up.data(), up.size()));
    o.set("lowerLandmark", typed_copy("Int32Array", llo.data(), llo.size()));
    o.set("upperLandmark", typed_copy("Int32Array", lup.data(), lup.size()));
    return o;
  });
}

// pairs: Int32Array (p0, q0, p1, q1, ...).
val bound_pairs(int id, val pairs) {
  return guarded([&]() -> val {
    Entry& e = entry(id);
    const meshmatch::GeodesicBounds& B = bounds_of(e);
    const int n = B.num_vertices();
    const std::vector<int> pq = int_vector(pairs);
    if (pq.size() % 2 != 0) throw Error(ErrorKind::Usage, "pairs must hold an even number of vertex ids");
    const std::size_t m = pq.size() / 2;
    std::vector<int> p(m), q(m);
    for (std::size_t i = 0; i < m; ++i) {
      p[i] = pq[2 * i];
      q[i] = pq[2 * i + 1];
      check_vertex(p[i], n, "vertex");
      check_vertex(q[i], n, "vertex");
    }
    std::vector<float> lo(m), up(m);
    const auto t0 = std::chrono::steady_clock::now();
    if (m > 0) B.bound_pairs(p.data(), q.data(), m, lo.data(), up.data());
    const double seconds = seconds_since(t0);
    val o = val::object();
    o.set("ok", true);
    o.set("lower", typed_copy("Float32Array", lo.data(), m));
    o.set("upper", typed_copy("Float32Array", up.data(), m));
    o.set("seconds", seconds);
    return o;
  });
}

// The unit-area spectrum of an entry for k (cached; timed into *seconds when computed).
const meshmatch::SpectralShape& spectral(Entry& e, int k, meshmatch::LaplacianKind kind, double* seconds) {
  const std::pair<int, int> key{k, static_cast<int>(kind)};
  auto it = e.spectra.find(key);
  if (it != e.spectra.end()) return *it->second;
  if (k > e.mesh.num_vertices())
    throw Error(ErrorKind::Usage, "k = " + std::to_string(k) + " exceeds the vertex count " + std::to_string(e.mesh.num_vertices()));
  const auto t0 = std::chrono::steady_clock::now();
  meshmatch::LaplacianOptions lo;
  lo.kind = kind;
  auto s = std::make_unique<meshmatch::SpectralShape>(meshmatch::spectral_shape(e.mesh, k, {}, lo));
  *seconds += seconds_since(t0);
  if (e.spectra.size() >= kMaxSpectra) e.spectra.erase(e.spectra.begin());
  return *e.spectra.emplace(key, std::move(s)).first->second;
}

// Green's-function alignment (Algorithm 1). o: { constraints: Int32Array (src, tgt pairs),
// k, iterations, samples, alpha, embedding: 'green'|'delta', hks: bool, seed,
// labelsSource, labelsTarget: Int32Array|null } (all present; meshmatch.mjs fills defaults);
// progress: (iteration, energy) => any, or undefined.
val align(int source_id, int target_id, val o, val progress) {
  return guarded([&]() -> val {
    Entry& src = entry(source_id);
    Entry& tgt = entry(target_id);
    const int k = o["k"].as<int>();
    if (k < 3 || k > 500) throw Error(ErrorKind::Usage, "k must be an integer in [3, 500], got " + std::to_string(k));
    meshmatch::AlignmentOptions ao;
    ao.iterations = o["iterations"].as<int>();
    if (ao.iterations < 0 || ao.iterations > 1000) throw Error(ErrorKind::Usage, "iterations must be in [0, 1000]");
    ao.samples = o["samples"].as<int>();
    if (ao.samples < 1 || ao.samples > 100000) throw Error(ErrorKind::Usage, "samples must be in [1, 100000]");
    ao.alpha = o["alpha"].as<double>();
    if (!(ao.alpha >= 0 && ao.alpha <= 1)) throw Error(ErrorKind::Usage, "alpha must lie in [0, 1]");
    const double seed = o["seed"].as<double>();
    if (!(seed >= 0) || seed > 9007199254740992.0 || seed != std::floor(seed))
      throw Error(ErrorKind::Usage, "seed must be a non-negative integer");
    ao.seed = static_cast<std::uint64_t>(seed);
    const std::string emb = o["embedding"].as<std::string>();
    if (emb == "green") ao.embedding = meshmatch::EmbeddingKind::Green;
    else if (emb == "delta") ao.embedding = meshmatch::EmbeddingKind::Delta;
    else throw Error(ErrorKind::Usage, "embedding must be 'green' or 'delta', got '" + emb + "'");
    const int ns = src.mesh.num_vertices(), nt = tgt.mesh.num_vertices();
    const std::vector<int> cv = int_vector(o["constraints"]);
    if (cv.size() % 2 != 0) throw Error(ErrorKind::Usage, "constraints must hold (source, target) vertex pairs");
    std::vector<std::pair<int, int>> C;
    for (std::size_t i = 0; i + 1 < cv.size(); i += 2) {
      check_vertex(cv[i], ns, "constraint source vertex");
      check_vertex(cv[i + 1], nt, "constraint target vertex");
      C.emplace_back(cv[i], cv[i + 1]);
    }
    const val ls = o["labelsSource"], lt = o["labelsTarget"];
    const bool has_ls = !ls.isNull() && !ls.isUndefined(), has_lt = !lt.isNull() && !lt.isUndefined();
    if (has_ls != has_lt) throw Error(ErrorKind::Usage, "labelsSource and labelsTarget go together");
    const bool hks = o["hks"].as<bool>();
    std::vector<int> labels_s, labels_t;
    if (has_ls) {
      labels_s = int_vector(ls);
      labels_t = int_vector(lt);
      if (static_cast<int>(labels_s.size()) != ns || static_cast<int>(labels_t.size()) != nt)
        throw Error(ErrorKind::Usage, "labelsSource / labelsTarget need one label per vertex");
    }
    if (C.empty() && !has_ls && !hks)
      throw Error(ErrorKind::Usage, "give constraints, labelsSource/labelsTarget or hks");
    double spectra_seconds = 0;
    const meshmatch::LaplacianKind lk = meshmatch::laplacian_kind_from_name(o["laplacian"].as<std::string>());
    const meshmatch::SpectralShape& M = spectral(src, k, lk, &spectra_seconds);
    const meshmatch::SpectralShape& N = spectral(tgt, k, lk, &spectra_seconds);
    std::vector<meshmatch::FunctionalConstraint> D;
    if (has_ls) {  // as `meshmatch align --labels-src/--labels-tgt`: the labels both shapes have
      std::vector<int> common;
      for (int l : labels_s)
        if (std::find(common.begin(), common.end(), l) == common.end() &&
            std::find(labels_t.begin(), labels_t.end(), l) != labels_t.end())
          common.push_back(l);
      const Eigen::MatrixXd Is = meshmatch::label_indicators(labels_s, common), It = meshmatch::label_indicators(labels_t, common);
      for (Eigen::Index c = 0; c < Is.cols(); ++c) D.push_back({Is.col(c), It.col(c)});
    }
    if (hks) {
      const Eigen::MatrixXd Hs = meshmatch::heat_kernel_signatures(M), Ht = meshmatch::heat_kernel_signatures(N);
      for (Eigen::Index c = 0; c < Hs.cols(); ++c) D.push_back({Hs.col(c), Ht.col(c)});
    }
    if (C.empty() && D.empty()) throw Error(ErrorKind::Usage, "the labels of the two shapes have no value in common");
    if (progress.typeOf().as<std::string>() == "function") {
      ao.progress = [&progress](int iteration, double energy) {
        const val r = progress(iteration, energy);
        return !(r.isFalse());
      };
    }
    const meshmatch::AlignmentResult r = meshmatch::align_green(M, N, C, D, ao);
    const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> F = r.F;
    val out = val::object();
    out.set("ok", true);
    out.set("sourceToTarget", typed_copy("Int32Array", r.source_to_target.data(), r.source_to_target.size()));
    out.set("targetToSource", typed_copy("Int32Array", r.target_to_source.data(), r.target_to_source.size()));
    out.set("energy", typed_copy("Float64Array", r.energy.data(), r.energy.size()));
    out.set("F", typed_copy("Float64Array", F.data(), static_cast<std::size_t>(F.size())));
    out.set("k", k);
    out.set("constraints", static_cast<double>(C.size()));
    out.set("functionalConstraints", static_cast<double>(D.size()));
    out.set("seconds", r.seconds);
    out.set("spectraSeconds", spectra_seconds);
    out.set("laplacian", laplacian_val(M.laplacian, N.laplacian));
    return out;
  });
}

// ---------------------------------------------------------------------------- matcher

struct MatchEntry {
  int source_id = 0, target_id = 0;
  std::unique_ptr<meshmatch::Matcher> matcher;  // refers to the two meshes' Entry::mesh
};

std::map<int, MatchEntry>& matches() {
  static std::map<int, MatchEntry> t;
  return t;
}
int next_match_id = 1;

void free_matches_of(int mesh_id) {
  for (auto it = matches().begin(); it != matches().end();) {
    if (it->second.source_id == mesh_id || it->second.target_id == mesh_id) it = matches().erase(it);
    else ++it;
  }
}

MatchEntry& match_entry(int id) {
  auto it = matches().find(id);
  if (it == matches().end())
    throw Error(ErrorKind::Usage, "no match with id " + std::to_string(id) + " (freed, or lost when the engine worker was recreated)");
  return it->second;
}

val pairs_val(const std::vector<std::pair<int, int>>& p) {
  std::vector<int> flat;
  flat.reserve(2 * p.size());
  for (const auto& [a, b] : p) flat.push_back(a), flat.push_back(b);
  return typed_copy("Int32Array", flat.data(), flat.size());
}

// Vertex-to-point maps (MatchResult::source_to_target_points …) as
// { faces: Int32Array(n), barycentric: Float32Array(3n) }: vertex i's point is on face
// faces[i] of the other mesh, at Σ_c barycentric[3i + c] · V(F(faces[i], c)).
val surface_points_val(const std::vector<meshmatch::SurfacePoint>& points) {
  std::vector<int> faces(points.size());
  std::vector<float> bary(3 * points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    faces[i] = points[i].face;
    for (int c = 0; c < 3; ++c) bary[3 * i + static_cast<std::size_t>(c)] = static_cast<float>(points[i].b[c]);
  }
  val o = val::object();
  o.set("faces", typed_copy("Int32Array", faces.data(), faces.size()));
  o.set("barycentric", typed_copy("Float32Array", bary.data(), bary.size()));
  return o;
}

val match_val(int id, const MatchEntry& m) {
  const meshmatch::MatchResult& r = m.matcher->result();
  val o = val::object();
  o.set("ok", true);
  o.set("id", id);
  o.set("sourceId", m.source_id);
  o.set("targetId", m.target_id);
  o.set("sourceToTarget", typed_copy("Int32Array", r.source_to_target.data(), r.source_to_target.size()));
  o.set("targetToSource", typed_copy("Int32Array", r.target_to_source.data(), r.target_to_source.size()));
  o.set("sourceFeatures", typed_copy("Int32Array", r.source_features.data(), r.source_features.size()));
  o.set("targetFeatures", typed_copy("Int32Array", r.target_features.data(), r.target_features.size()));
  val sols = val::array();
  for (const meshmatch::MatchSolution& s : r.solutions) {
    val x = val::object();
    x.set("permutation", typed_copy("Int32Array", s.permutation.data(), s.permutation.size()));
    x.set("cost", s.cost);
    x.set("flippedFrom", s.flipped_from);
    sols.call<void>("push", x);
  }
  o.set("solutions", sols);
  o.set("distortion", typed_copy("Float64Array", r.distortion.data(), r.distortion.size()));
  o.set("orientation", typed_copy("Float64Array", r.orientation.data(), r.orientation.size()));
  o.set("curvature", typed_copy("Float64Array", r.curvature.data(), r.curvature.size()));
  o.set("finalDistortion", typed_copy("Float64Array", r.final_distortion.data(), r.final_distortion.size()));
  o.set("finalCurvature", typed_copy("Float64Array", r.final_curvature.data(), r.final_curvature.size()));
  o.set("finalDistortionBack", typed_copy("Float64Array", r.final_distortion_back.data(), r.final_distortion_back.size()));
  o.set("finalCurvatureBack", typed_copy("Float64Array", r.final_curvature_back.data(), r.final_curvature_back.size()));
  o.set("finalCycle", typed_copy("Float64Array", r.final_cycle.data(), r.final_cycle.size()));
  o.set("finalOrientation", typed_copy("Float64Array", r.final_orientation.data(), r.final_orientation.size()));
  o.set("earlyCycle", typed_copy("Float64Array", r.early_cycle.data(), r.early_cycle.size()));
  o.set("earlyOrientation", typed_copy("Float64Array", r.early_orientation.data(), r.early_orientation.size()));
  o.set("chosen", r.chosen);
  val sets = val::array();
  for (const meshmatch::FeatureSetRun& f : r.feature_sets) {
    val x = val::object();
    x.set("neighbourhood", f.neighbourhood);
    x.set("chosen", f.chosen);
    x.set("distortion", f.distortion);
    x.set("curvature", f.curvature);
    x.set("orientation", f.orientation);
    x.set("seconds", f.seconds);
    sets.call<void>("push", x);
  }
  o.set("featureSets", sets);
  o.set("featureSet", r.feature_set);
  o.set("sparse", pairs_val(r.sparse));
  o.set("dense", pairs_val(r.dense_constraints));
  val q = val::object();
  q.set("lowerBound", r.qap_lower_bound);
  q.set("upperBound", r.qap_upper_bound);
  q.set("gap", r.qap_gap);
  q.set("certified", r.qap_certified);
  q.set("nodes", static_cast<double>(r.qap_nodes));
  q.set("searchSeconds", r.qap_search_seconds);
  q.set("history", history_val(r.qap_history));
  o.set("qap", q);
  val tri = val::object();
  tri.set("anchors", r.trilateration_anchors);
  tri.set("moved", r.trilateration_moved);
  tri.set("fields", r.trilateration_fields);
  o.set("trilateration", tri);
  auto part = [](int count, int vertices, double area, int reoriented, int welded, int simplified, int upsampled) {
    val c = val::object();
    c.set("count", count);
    c.set("verticesMatched", vertices);
    c.set("areaMatched", area);
    c.set("facesReoriented", reoriented);
    c.set("verticesWelded", welded);
    c.set("simplifiedFrom", simplified);
    c.set("upsampled", upsampled);
    return c;
  };
  val comps = val::object();
  comps.set("source", part(r.source_components, r.source_vertices_matched, r.source_area_matched, r.source_faces_reoriented, r.source_vertices_welded, r.source_simplified_from, r.source_upsampled));
  comps.set("target", part(r.target_components, r.target_vertices_matched, r.target_area_matched, r.target_faces_reoriented, r.target_vertices_welded, r.target_simplified_from, r.target_upsampled));
  o.set("components", comps);
  o.set("laplacian", laplacian_val(r.source_laplacian, r.target_laplacian));
  val sec = val::object();
  double total = 0;
  for (int i = 0; i < meshmatch::kMatchStages; ++i)
    sec.set(meshmatch::match_stage_name(static_cast<meshmatch::MatchStage>(i)), r.seconds[i]), total += r.seconds[i];
  sec.set("total", total);
  o.set("seconds", sec);
  // Wall seconds per sub-step (MatchResult::profile), in order: [{name, seconds, count}].
  val prof = val::array();
  for (const meshmatch::ProfileEntry& e : r.profile) {
    val x = val::object();
    x.set("name", e.name);
    x.set("seconds", e.seconds);
    x.set("count", e.count);
    prof.call<void>("push", x);
  }
  o.set("profile", prof);
  // The refine stage (MatchOptions::refine); the proxies are NaN when it did not run (as every
  // score of this result that was not computed).
  val ref = val::object();
  ref.set("method", r.refinement.method);
  ref.set("seconds", r.refinement.seconds);
  ref.set("iterations", r.refinement.iterations);
  ref.set("k", r.refinement.k);
  ref.set("moved", r.refinement.moved);
  ref.set("errorProxyBefore", r.refinement.error_proxy_before);
  ref.set("errorProxyAfter", r.refinement.error_proxy_after);
  o.set("refinement", ref);
  o.set("sourceToTargetPoints", surface_points_val(r.source_to_target_points));
  o.set("targetToSourcePoints", surface_points_val(r.target_to_source_points));
  return o;
}

// Matcher options cannot be changed after construction, so every stored matcher's progress
// callback forwards to the JS function of the call running now (match or rematch), if any.
// Stages are forwarded in order only (MatchProgressEvent): 'align' events before the call's
// 'pmf' stage (the matcher's short alignments that verify the QAP hypotheses, inside its qap
// stage) and events of a stage before the latest one forwarded go to the callback as polls
// (stage null), so progress bars never go back. The last stage, 'refine' (MatchOptions::refine),
// follows 'align' in match and rematch alike; with refine off it reports only its end (1).
val* current_match_progress = nullptr;
int current_match_stage = -1;
bool forward_match_progress(meshmatch::MatchStage s, double f) {
  if (!current_match_progress) return true;
  const int k = static_cast<int>(s);
  const bool early_align = s == meshmatch::MatchStage::Align && current_match_stage < static_cast<int>(meshmatch::MatchStage::Pmf);
  if (k < current_match_stage || early_align) return !(*current_match_progress)(val::null(), f).isFalse();
  current_match_stage = k;
  return !(*current_match_progress)(std::string(meshmatch::match_stage_name(s)), f).isFalse();
}
struct MatchProgressScope {
  explicit MatchProgressScope(val& progress) {
    current_match_progress = is_function(progress) ? &progress : nullptr;
    current_match_stage = -1;
  }
  ~MatchProgressScope() { current_match_progress = nullptr; }
  MatchProgressScope(const MatchProgressScope&) = delete;
  MatchProgressScope& operator=(const MatchProgressScope&) = delete;
};

// engine.match. o: { featurePoints, kBest, landmarks, pmf, symmetricFlips, symmetricFlipsAlways,
// selectByCurvature, verifyAll, trilaterate, largestComponent, maxVertices, upsampleMaps, secondFeatureSet, refine, laplacian, finalists, finalistScore, orientationWeight, pmfSamples, eigenpairs, iterations,
// qapTimeLimit }, each a value (meshmatch.mjs validated it) or undefined / null: then the
// default of core/include/meshmatch/matcher/matcher.h's MatchOptions holds. progress: (stage, fraction) => any.
val match(int source_id, int target_id, val o, val progress) {
  return guarded([&]() -> val {
    Entry& src = entry(source_id);
    Entry& tgt = entry(target_id);
    meshmatch::MatchOptions mo;
    auto int_in = [&](const char* key, int lo, int hi, int& out) { int_option(o, key, lo, hi, out); };
    int_in("featurePoints", 3, 30, mo.feature_points);
    int_in("kBest", 1, 100, mo.k_best);
    int_in("finalists", 1, 100, mo.finalists);
    if (given(o["finalistScore"])) {
      const std::string f = o["finalistScore"].as<std::string>();
      if (f == "guarded") mo.finalist_score = meshmatch::MatchOptions::FinalistScore::GuardedCurvature;
      else if (f == "cycle") mo.finalist_score = meshmatch::MatchOptions::FinalistScore::Cycle;
      else if (f == "curvature") mo.finalist_score = meshmatch::MatchOptions::FinalistScore::Curvature;
      else throw Error(ErrorKind::Usage, "finalistScore must be 'guarded', 'cycle' or 'curvature'");
    }
    int_in("landmarks", 1, 10000, mo.landmarks);
    // Booleans must be booleans (meshmatch.mjs checks them too; this guards direct callers).
    auto bool_in = [&](const char* key, bool& out) {
      const val v = o[key];
      if (!given(v)) return;
      if (v.typeOf().as<std::string>() != "boolean") throw Error(ErrorKind::Usage, std::string(key) + " must be a boolean");
      out = v.as<bool>();
    };
    bool_in("pmf", mo.pmf);
    bool_in("symmetricFlips", mo.symmetric_flips);
    bool_in("symmetricFlipsAlways", mo.symmetric_flips_always);
    bool_in("selectByCurvature", mo.select_by_curvature);
    bool_in("verifyAll", mo.verify_all);
    bool_in("trilaterate", mo.trilaterate);
    bool_in("upsampleMaps", mo.upsample_maps);
    // The refine stage (core/include/meshmatch/maps/map_refinement.h); its sub-options keep core's defaults.
    bool_in("refine", mo.refine);
    if (given(o["laplacian"])) mo.laplacian = meshmatch::laplacian_kind_from_name(o["laplacian"].as<std::string>());
    bool second_feature_set = true;
    bool_in("secondFeatureSet", second_feature_set);
    if (!second_feature_set) mo.second_neighbourhood = 0;
    bool_in("largestComponent", mo.largest_component);
    if (given(o["orientationWeight"])) {
      mo.orientation_weight = o["orientationWeight"].as<double>();
      if (!(mo.orientation_weight >= 0) || mo.orientation_weight > 100) throw Error(ErrorKind::Usage, "orientationWeight must be in [0, 100]");
    }
    int_in("pmfSamples", 1, 100000, mo.pmf_samples);
    if (given(o["maxVertices"])) {
      int_in("maxVertices", 0, 100000000, mo.max_vertices);
      if (mo.max_vertices > 0 && mo.max_vertices < 100) throw Error(ErrorKind::Usage, "maxVertices must be 0 (never simplify) or at least 100");
    }
    int_in("eigenpairs", 3, 500, mo.eigenpairs);
    // (A mesh smaller than the default basis is the matcher's invalid_mesh error: "too small".)
    if (given(o["eigenpairs"]) && (mo.eigenpairs > src.mesh.num_vertices() || mo.eigenpairs > tgt.mesh.num_vertices()))
      throw Error(ErrorKind::Usage, "eigenpairs exceeds a mesh's vertex count");
    int_in("iterations", 0, 1000, mo.alignment.iterations);
    if (given(o["qapTimeLimit"])) {
      mo.qap_time_limit = o["qapTimeLimit"].as<double>();
      if (!(mo.qap_time_limit > 0) || mo.qap_time_limit > 86400) throw Error(ErrorKind::Usage, "qapTimeLimit must be in (0, 86400] seconds");
    }
    mo.threads = 0;
    mo.progress = forward_match_progress;
    MatchProgressScope scope(progress);
    check_heap(meshmatch::estimate_match_bytes(src.mesh.num_vertices(), tgt.mesh.num_vertices(), mo.max_vertices),
               "matching meshes of " + std::to_string(src.mesh.num_vertices()) + " and " +
                   std::to_string(tgt.mesh.num_vertices()) + " vertices");
    MatchEntry m;
    m.source_id = source_id;
    m.target_id = target_id;
    m.matcher = std::make_unique<meshmatch::Matcher>(src.mesh, tgt.mesh, mo);
    m.matcher->run();
    const int id = next_match_id++;
    auto& stored = matches().emplace(id, std::move(m)).first->second;
    return match_val(id, stored);
  });
}

// engine.rematch: solution (-1: keep the current one), added (s0,t0,…), removed (source ids).
val rematch(int match_id, int solution, val added, val removed, val progress) {
  return guarded([&]() -> val {
    MatchEntry& m = match_entry(match_id);
    const meshmatch::MatchResult& r = m.matcher->result();
    const int chosen = solution < 0 ? r.chosen : solution;
    const std::vector<int> a = int_vector(added);
    if (a.size() % 2 != 0) throw Error(ErrorKind::Usage, "added must hold (source, target) vertex pairs");
    std::vector<std::pair<int, int>> pairs;
    for (std::size_t i = 0; i + 1 < a.size(); i += 2) pairs.emplace_back(a[i], a[i + 1]);
    const std::vector<int> rem = int_vector(removed);
    const int ns = entry(m.source_id).mesh.num_vertices();
    for (int v : rem) check_vertex(v, ns, "removed source vertex");
    MatchProgressScope scope(progress);
    m.matcher->rerun(chosen, pairs, rem);
    return match_val(match_id, m);
  });
}

val free_match(int match_id) {
  return guarded([&]() -> val {
    if (matches().erase(match_id) == 0)
      throw Error(ErrorKind::Usage, "no match with id " + std::to_string(match_id) + " (freed, or lost when the engine worker was recreated)");
    val o = val::object();
    o.set("ok", true);
    return o;
  });
}

// Current size of the WebAssembly memory (it only grows: the peak so far).

val heap_bytes() { return val(static_cast<double>(emscripten_get_heap_size())); }
// { size: the heap now (it only grows), inUse: bytes allocated (dlmalloc's mallinfo), limit: the
// ceiling work is checked against }
val heap_stats() {
  val o = val::object();
  o.set("size", static_cast<double>(emscripten_get_heap_size()));
  o.set("inUse", static_cast<double>(heap_in_use()));
  o.set("limit", static_cast<double>(heap_ceiling()));
  return o;
}
val set_heap_limit_val(double bytes) {
  return guarded([&]() -> val {
    set_heap_limit(bytes);
    val o = val::object();
    o.set("ok", true);
    return o;
  });
}

// After the JS side recreated the worker: ids handed out before must not be reused.
val reserve_ids(int mesh, int match) {
  next_id = std::max(next_id, mesh);
  next_match_id = std::max(next_match_id, match);
  val o = val::object();
  o.set("ok", true);
  return o;
}

// Threaded build: the worker passes the pthread pool size right after start-up.
val set_max_threads(int n) {
  return guarded([&]() -> val {
    if (n < 1) throw Error(ErrorKind::Usage, "setMaxThreads needs n >= 1");
#ifdef __EMSCRIPTEN_PTHREADS__
    pool_threads = n;
#else
    pool_threads = 1;  // no threads in this build
#endif
    meshmatch::set_max_threads(pool_threads);
    val o = val::object();
    o.set("ok", true);
    o.set("threads", pool_threads);
    return o;
  });
}

val mesh_count() { return val(static_cast<double>(table().size())); }

}  // namespace

EMSCRIPTEN_BINDINGS(meshmatch) {
  emscripten::function("loadMesh", &load_mesh);
  emscripten::function("geometry", &geometry);
  emscripten::function("spectrum", &spectrum);
  emscripten::function("freeMesh", &free_mesh);
  emscripten::function("meshCount", &mesh_count);
  emscripten::function("distance", &distance);
  emscripten::function("landmarks", &landmarks);
  emscripten::function("bounds", &bounds);
  emscripten::function("boundPairs", &bound_pairs);
  emscripten::function("align", &align);
  emscripten::function("match", &match);
  emscripten::function("rematch", &rematch);
  emscripten::function("freeMatch", &free_match);
  emscripten::function("heapBytes", &heap_bytes);
  emscripten::function("heapStats", &heap_stats);
  emscripten::function("setHeapLimit", &set_heap_limit_val);
  emscripten::function("reserveIds", &reserve_ids);
  emscripten::function("setMaxThreads", &set_max_threads);
}
