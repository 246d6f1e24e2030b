// meshmatch — Embind bindings of the core library for the WebAssembly engine.
//
// Only free functions are bound (loadMesh, geometry, spectrum, freeMesh, distance,
// landmarks, bounds, boundPairs, align, setMaxThreads), and every one returns a plain JS object:
//   { ok: true, ... }                       on success
//   { ok: false, kind: "...", message }     on any failure
// No C++ exception ever leaves a binding (meshmatch::Error, std::bad_alloc and every other
// exception are caught here), and no Embind class object is ever handed to JS: meshes live
// in a C++-side table keyed by an integer id, together with what was computed on them and is
// worth reusing (geodesic solvers and their factorizations, landmark bounds, unit-area
// spectra). Typed arrays in the results are fresh copies
// (never views of the wasm heap), so the worker can transfer them to the page.
//
// This file is the only place that includes Emscripten headers; core/ knows nothing of them.
#include <emscripten/bind.h>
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

#include "error.h"
#include "geodesic_bounds.h"
#include "geodesic_distance.h"
#include "green_alignment.h"
#include "mesh.h"
#include "mesh_io.h"
#include "mesh_report.h"
#include "parallel.h"
#include "shape_descriptors.h"
#include "spectral_shape.h"
#include "spectrum.h"

using emscripten::val;
using meshmatch::Error;
using meshmatch::ErrorKind;

namespace {

// One loaded mesh and what was computed on it. The solvers keep a reference to `mesh`
// (declared first, so destroyed last); the Entry itself never moves (unique_ptr in the table).
struct Entry {
  meshmatch::Mesh mesh;
  meshmatch::MeshReport report;
  meshmatch::MeshReadStats stats;
  // Geodesic field solvers (heat: factorizations; exact: adjacency), keyed by method and heat
  // time scale, most recently used last; at most kMaxSolvers are kept.
  struct Solver {
    meshmatch::FieldMethod method;
    double time_scale;  // 0 for exact
    std::unique_ptr<meshmatch::GeodesicFieldSolver> solver;
  };
  std::vector<Solver> solvers;
  // Landmark bounds of the last successful landmarks() call.
  std::unique_ptr<meshmatch::GeodesicBounds> bounds;
  std::string bounds_method;
  // Unit-area spectra for the alignment, keyed by k.
  std::map<int, std::unique_ptr<meshmatch::SpectralShape>> spectra;
};
constexpr std::size_t kMaxSolvers = 4;
constexpr std::size_t kMaxSpectra = 4;

// Threads parallel loops may use: the pthread pool size (threaded build, set by the worker
// through setMaxThreads right after start-up) or 1. A pthread beyond the pre-started pool
// would only start once this thread yields to the event loop, i.e. never while it blocks in
// join, so core's parallel_for must be capped at the pool size.
int pool_threads = 1;
[[maybe_unused]] const bool cap_initialized = [] {
  meshmatch::set_max_threads(1);
  return true;
}();

// Lowers the cap for one call (threads > 0), restoring it afterwards.
class ThreadCap {
 public:
  explicit ThreadCap(int threads) : saved_(meshmatch::max_threads_cap().load()) {
    if (threads > 0) meshmatch::set_max_threads(std::min(threads, pool_threads));
  }
  ~ThreadCap() { meshmatch::set_max_threads(saved_); }
  ThreadCap(const ThreadCap&) = delete;
  ThreadCap& operator=(const ThreadCap&) = delete;

 private:
  int saved_;
};

std::map<int, std::unique_ptr<Entry>>& table() {
  static std::map<int, std::unique_ptr<Entry>> t;
  return t;
}
int next_id = 1;

Entry& entry(int id) {
  auto it = table().find(id);
  if (it == table().end()) throw Error(ErrorKind::Usage, "no mesh with id " + std::to_string(id) + " is loaded");
  return *it->second;
}

val failure(const char* kind, const std::string& message) {
  val o = val::object();
  o.set("ok", false);
  o.set("kind", std::string(kind));
  o.set("message", message);
  return o;
}

template <class F>
val guarded(F&& f) {
  try {
    return f();
  } catch (const Error& e) {
    return failure(e.kind_name(), e.what());
  } catch (const std::bad_alloc&) {
    return failure("too_large", "out of memory (the WebAssembly heap is limited to 4 GB)");
  } catch (const std::exception& e) {
    return failure("internal", std::string("internal error: ") + e.what());
  } catch (...) {
    return failure("internal", "internal error: unknown exception");
  }
}

// A fresh JS typed array (own ArrayBuffer, not shared with the heap) holding a copy.
template <class T>
val typed_copy(const char* ctor, const T* data, std::size_t n) {
  return val::global(ctor).new_(emscripten::typed_memory_view(n, data));
}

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

// bytes: a Uint8Array; format: "off" | "ply" | "obj" | "gltf" | "glb"; weld: see weld_mode.
val load_mesh(val bytes, std::string format, std::string weld) {
  return guarded([&]() -> val {
    const meshmatch::MeshFormat f = meshmatch::format_from_name(format);
    meshmatch::MeshReadOptions options;
    options.weld = weld_mode(weld);
    const std::size_t size = bytes["length"].as<std::size_t>();
    std::vector<std::uint8_t> data(size);
    if (size > 0) val(emscripten::typed_memory_view(size, data.data())).call<void>("set", bytes);
    auto e = std::make_unique<Entry>();
    e->mesh = meshmatch::read_mesh(data.data(), data.size(), f, options, &e->stats);
    std::vector<std::uint8_t>().swap(data);
    e->report = meshmatch::mesh_report(e->mesh);
    const int id = next_id++;
    val o = val::object();
    o.set("ok", true);
    o.set("id", id);
    o.set("report", report_val(e->report, e->stats));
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

// progress: a JS function (fraction) => boolean|undefined, or undefined/null. Returning
// exactly false cancels (kind "cancelled").
val spectrum(int id, int k, bool vectors, val progress) {
  return guarded([&]() -> val {
    const meshmatch::Mesh& m = entry(id).mesh;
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
    const meshmatch::SpectrumResult r = meshmatch::mesh_spectrum(m, so);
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
    return o;
  });
}

val free_mesh(int id) {
  return guarded([&]() -> val {
    if (table().erase(id) == 0) throw Error(ErrorKind::Usage, "no mesh with id " + std::to_string(id) + " is loaded");
    val o = val::object();
    o.set("ok", true);
    return o;
  });
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

meshmatch::FieldMethod method_of(const std::string& name) { return meshmatch::field_method_from_name(name); }

// The cached solver of an entry for (method, time scale); builds it (timed into *setup) if new.
const meshmatch::GeodesicFieldSolver& field_solver(Entry& e, meshmatch::FieldMethod method, double time_scale,
                                                   double* setup) {
  if (!(time_scale > 0) || !std::isfinite(time_scale))
    throw Error(ErrorKind::Usage, "timeScale must be a positive number");
  if (method == meshmatch::FieldMethod::Exact) time_scale = 0;
  *setup = 0;
  for (std::size_t i = 0; i < e.solvers.size(); ++i) {
    if (e.solvers[i].method == method && e.solvers[i].time_scale == time_scale) {
      // Most recently used goes last.
      std::rotate(e.solvers.begin() + static_cast<std::ptrdiff_t>(i), e.solvers.begin() + static_cast<std::ptrdiff_t>(i) + 1,
                  e.solvers.end());
      return *e.solvers.back().solver;
    }
  }
  meshmatch::GeodesicFieldOptions o;
  o.method = method;
  if (method == meshmatch::FieldMethod::Heat) o.heat.time_scale = time_scale;
  o.threads = 0;  // default_threads(): capped by set_max_threads
  const auto t0 = std::chrono::steady_clock::now();
  auto solver = std::make_unique<meshmatch::GeodesicFieldSolver>(e.mesh, o);
  *setup = seconds_since(t0);
  if (e.solvers.size() >= kMaxSolvers) e.solvers.erase(e.solvers.begin());
  e.solvers.push_back({method, time_scale, std::move(solver)});
  return *e.solvers.back().solver;
}

// A JS Int32Array (or array of numbers) into a vector.
std::vector<int> int_vector(const val& a) {
  const std::size_t n = a["length"].as<std::size_t>();
  std::vector<int> v(n);
  if (n > 0) val(emscripten::typed_memory_view(n, v.data())).call<void>("set", a);
  return v;
}

void check_vertex(int v, int n, const char* what) {
  if (v < 0 || v >= n)
    throw Error(ErrorKind::Usage, std::string(what) + " " + std::to_string(v) + " is out of range (the mesh has " +
                                      std::to_string(n) + " vertices)");
}

// Distances from one source vertex to every vertex (+inf on other components).
val distance(int id, int source, std::string method, double time_scale) {
  return guarded([&]() -> val {
    Entry& e = entry(id);
    const int n = e.mesh.num_vertices();
    check_vertex(source, n, "source vertex");
    double setup = 0;
    const meshmatch::GeodesicFieldSolver& solver = field_solver(e, method_of(method), time_scale, &setup);
    const auto t0 = std::chrono::steady_clock::now();
    const Eigen::VectorXd d = solver.field({source});
    const double seconds = seconds_since(t0);
    val o = val::object();
    o.set("ok", true);
    o.set("distances", typed_copy("Float64Array", d.data(), static_cast<std::size_t>(d.size())));
    o.set("seconds", seconds);
    o.set("setupSeconds", setup);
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
              val progress) {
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
    double setup = 0;
    const meshmatch::GeodesicFieldSolver& solver = field_solver(e, fm, time_scale, &setup);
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
const meshmatch::SpectralShape& spectral(Entry& e, int k, double* seconds) {
  auto it = e.spectra.find(k);
  if (it != e.spectra.end()) return *it->second;
  if (k > e.mesh.num_vertices())
    throw Error(ErrorKind::Usage, "k = " + std::to_string(k) + " exceeds the vertex count " + std::to_string(e.mesh.num_vertices()));
  const auto t0 = std::chrono::steady_clock::now();
  auto s = std::make_unique<meshmatch::SpectralShape>(meshmatch::spectral_shape(e.mesh, k));
  *seconds += seconds_since(t0);
  if (e.spectra.size() >= kMaxSpectra) e.spectra.erase(e.spectra.begin());
  return *e.spectra.emplace(k, std::move(s)).first->second;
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
    const meshmatch::SpectralShape& M = spectral(src, k, &spectra_seconds);
    const meshmatch::SpectralShape& N = spectral(tgt, k, &spectra_seconds);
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
    return out;
  });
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
  emscripten::function("setMaxThreads", &set_max_threads);
}

// ---------------------------------------------------------------------------------------
// Threaded build only: typed catch clauses under -pthread with Debian's Emscripten 3.1.6 +
// clang 14.
//
// With -fwasm-exceptions, every landing pad that clang 14 emits stores the landing-pad
// index and LSDA into the global __wasm_lpad_context and calls _Unwind_CallPersonality,
// which lets the C++ personality routine fill in the selector. clang 14 accesses that
// global as an ordinary (non-thread-local) variable, but Emscripten 3.1.6's libunwind
// (system/lib/libunwind/src/Unwind-wasm.c, built into libunwind-mt-except.a) declares it
// thread_local. In a -pthread link the compiler-generated code then writes into the TLS
// *template* while the personality routine reads the thread's own copy, so the selector
// never matches: catch (const meshmatch::Error&), catch (std::exception&), even
// catch (int) are all skipped and only catch (...) fires. (Single-threaded builds are not
// affected: there thread_local is a plain global.) Later LLVM releases emit the access as
// thread-local, matching libunwind.
//
// The code below replaces Unwind-wasm.o with the same code and a plain global, i.e. exactly
// what clang 14's code generation expects; wasm-ld then never pulls libunwind's member.
// Limitation (inherent to clang 14's code generation): two pthreads that are inside a
// landing pad at the same instant share the context. The engine throws and catches only
// on its own thread (the Web Worker / worker_thread that owns the module), so this is safe
// for meshmatch. Compiled only into the threaded build
// (__EMSCRIPTEN_PTHREADS__); tests/node checks that typed errors survive in both builds.
//
// Self-contained: the ABI types are restated here (from libunwind's unwind.h, wasm case)
// because clang's own <unwind.h> would shadow libunwind's and declares these differently.
#if defined(__EMSCRIPTEN_PTHREADS__) && defined(__wasm_exception_handling__)

namespace {
constexpr int kUrcForeignExceptionCaught = 1;  // _URC_FOREIGN_EXCEPTION_CAUGHT
constexpr int kUaCleanupPhase = 2;             // _UA_CLEANUP_PHASE
}  // namespace

extern "C" {

struct mm_unwind_exception {  // struct _Unwind_Exception (wasm layout, leading fields)
  uint64_t exception_class;
  void (*exception_cleanup)(int reason, mm_unwind_exception* exc);
};

int __gxx_personality_wasm0(int version, int actions, uint64_t exceptionClass, mm_unwind_exception* unwind_exception,
                            void* context);

struct mm_lpad_context {  // struct _Unwind_LandingPadContext
  uintptr_t lpad_index;  // input to the personality function: landing pad index
  uintptr_t lsda;        // input: LSDA address
  uintptr_t selector;    // output: selector value
};

// Deliberately not thread_local (see above).
mm_lpad_context __wasm_lpad_context;

int _Unwind_CallPersonality(void* exception_ptr) {
  mm_unwind_exception* exception_object = static_cast<mm_unwind_exception*>(exception_ptr);
  __wasm_lpad_context.selector = 0;
  return __gxx_personality_wasm0(1, kUaCleanupPhase, exception_object->exception_class, exception_object,
                                 &__wasm_lpad_context);
}

int _Unwind_RaiseException(mm_unwind_exception* exception_object) {
  __builtin_wasm_throw(0, exception_object);
  __builtin_unreachable();
}

void _Unwind_DeleteException(mm_unwind_exception* exception_object) {
  if (exception_object->exception_cleanup != nullptr)
    (*exception_object->exception_cleanup)(kUrcForeignExceptionCaught, exception_object);
}

void _Unwind_SetGR(void* context, int index, uintptr_t value) {
  if (index != 1) return;  // only the selector (index 1) is ever set
  static_cast<mm_lpad_context*>(context)->selector = value;
}

uintptr_t _Unwind_GetIP(void* context) {
  // Used as a 1-based index after decrementing 1, hence + 2.
  return static_cast<mm_lpad_context*>(context)->lpad_index + 2;
}

void _Unwind_SetIP(void*, uintptr_t) {}

uintptr_t _Unwind_GetLanguageSpecificData(void* context) { return static_cast<mm_lpad_context*>(context)->lsda; }

uintptr_t _Unwind_GetRegionStart(void*) { return 0; }

}  // extern "C"

#endif
