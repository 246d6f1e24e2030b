// meshmatch — what the Embind binding files (wasm/*_bindings.cpp, bindings.cpp) share: the table
// of loaded meshes and what was computed on them, the thread cap, the heap ceiling, the
// failure objects every binding returns, and small JS-value helpers. Internal to wasm/.
#pragma once

#include <emscripten/heap.h>
#include <emscripten/val.h>
#include <malloc.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <memory>
#include <new>
#include <string>
#include <utility>
#include <vector>

#include <meshmatch/geodesic/geodesic_bounds.h>
#include <meshmatch/geodesic/geodesic_distance.h>
#include <meshmatch/io/mesh_io.h>
#include <meshmatch/mesh/mesh.h>
#include <meshmatch/mesh/mesh_report.h>
#include <meshmatch/spectral/spectral_shape.h>
#include <meshmatch/util/error.h>
#include <meshmatch/util/parallel.h>
#include <meshmatch/qap/qap_relaxation.h>

namespace meshmatch_wasm {

using emscripten::val;
using meshmatch::Error;
using meshmatch::ErrorKind;

// One loaded mesh and what was computed on it. The solvers keep a reference to `mesh`
// (declared first, so destroyed last); the Entry itself never moves (unique_ptr in the table).
struct Entry {
  meshmatch::Mesh mesh;
  meshmatch::MeshReport report;
  meshmatch::MeshReadStats stats;
  bool point_cloud = false;  // read without faces and meshed by point_cloud_mesh
  bool point_cloud_normals = false;  // … with the normals its file gave
  // Geodesic field solvers (heat: factorizations; exact: adjacency), keyed by method and heat
  // time scale, most recently used last; at most kMaxSolvers are kept.
  struct Solver {
    meshmatch::FieldMethod method;
    double time_scale;  // 0 for exact
    meshmatch::LaplacianKind laplacian;  // heat only (Intrinsic for exact)
    std::unique_ptr<meshmatch::GeodesicFieldSolver> solver;
  };
  std::vector<Solver> solvers;
  // Landmark bounds of the last successful landmarks() call.
  std::unique_ptr<meshmatch::GeodesicBounds> bounds;
  std::string bounds_method;
  // Unit-area spectra for the alignment, keyed by (k, operator).
  std::map<std::pair<int, int>, std::unique_ptr<meshmatch::SpectralShape>> spectra;
  // shapeQap: the unit-area copy, its heat solver and 64 landmark bounds (as the matcher's
  // prepare stage); `unit` is declared first so that the solver referring to it dies first.
  struct UnitGeodesics {
    meshmatch::Mesh unit;
    std::unique_ptr<meshmatch::GeodesicFieldSolver> solver;
    std::unique_ptr<meshmatch::GeodesicBounds> bounds;
  };
  std::unique_ptr<UnitGeodesics> unit;
};
inline constexpr std::size_t kMaxSolvers = 4;
inline constexpr std::size_t kMaxSpectra = 4;

// Threads parallel loops may use: the pthread pool size (threaded build, set by the worker
// through setMaxThreads right after start-up) or 1. A pthread beyond the pre-started pool
// would only start once this thread yields to the event loop, i.e. never while it blocks in
// join, so core's parallel_for must be capped at the pool size.
inline int pool_threads = 1;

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

inline std::map<int, std::unique_ptr<Entry>>& table() {
  static std::map<int, std::unique_ptr<Entry>> t;
  return t;
}
inline int next_id = 1;

inline Entry& entry(int id) {
  auto it = table().find(id);
  if (it == table().end()) throw Error(ErrorKind::Usage, "no mesh with id " + std::to_string(id) + " is loaded");
  return *it->second;
}

inline val failure(const char* kind, const std::string& message) {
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

// The heap ceiling (issue 34): work whose estimated peak (core/include/meshmatch/util/
// memory_estimate.h) does not fit in what the heap may still grow to is refused with
// "too_large" before it allocates anything. 0: the build's maximum (-sMAXIMUM_MEMORY, 4 GB);
// createEngine({ heapLimit }) lowers it.
inline std::size_t heap_limit = 0;

inline std::size_t heap_ceiling() {
  const std::size_t max = emscripten_get_heap_max();
  return heap_limit > 0 && heap_limit < max ? heap_limit : max;
}
inline std::size_t heap_in_use() { return static_cast<std::size_t>(static_cast<unsigned>(mallinfo().uordblks)); }

inline bool heap_fits(std::size_t need) {
  const std::size_t used = heap_in_use(), ceiling = heap_ceiling();
  return need <= ceiling && used <= ceiling - need;
}

inline void check_heap(std::size_t need, const std::string& what) {
  const std::size_t used = heap_in_use(), ceiling = heap_ceiling();
  if (need <= ceiling && used <= ceiling - need) return;
  auto mb = [](std::size_t b) { return std::to_string((b + (1u << 20) - 1) >> 20); };
  throw Error(ErrorKind::TooLarge, what + " needs about " + mb(need) + " MB of WebAssembly memory; " + mb(used) +
                                       " MB are in use and the heap is limited to " + mb(ceiling) +
                                       " MB (free meshes and matches, or use smaller meshes: maxVertices for match)");
}

inline void set_heap_limit(double bytes) {
  if (!(bytes >= 0) || bytes != std::floor(bytes)) throw Error(ErrorKind::Usage, "heapLimit must be a non-negative integer");
  heap_limit = bytes >= static_cast<double>(emscripten_get_heap_max()) ? 0 : static_cast<std::size_t>(bytes);
}

// A fresh JS typed array (own ArrayBuffer, not shared with the heap) holding a copy.
template <class T>
val typed_copy(const char* ctor, const T* data, std::size_t n) {
  return val::global(ctor).new_(emscripten::typed_memory_view(n, data));
}

inline double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// A JS Int32Array (or array of numbers) into a vector.
inline std::vector<int> int_vector(const val& a) {
  const std::size_t n = a["length"].as<std::size_t>();
  std::vector<int> v(n);
  if (n > 0) val(emscripten::typed_memory_view(n, v.data())).call<void>("set", a);
  return v;
}

inline void check_vertex(int v, int n, const char* what) {
  if (v < 0 || v >= n)
    throw Error(ErrorKind::Usage, std::string(what) + " " + std::to_string(v) + " is out of range (the mesh has " +
                                      std::to_string(n) + " vertices)");
}

// A JS callback or nothing. Returning exactly false cancels.
inline bool is_function(const val& f) { return f.typeOf().as<std::string>() == "function"; }

// A JS value that is neither undefined nor null.
inline bool given(const val& v) { return !v.isUndefined() && !v.isNull(); }
// o[key] as an integer in [lo, hi] into out; undefined / null leaves out as it is.
inline void int_option(const val& o, const char* key, int lo, int hi, int& out) {
  const val v = o[key];
  if (!given(v)) return;
  const double d = v.as<double>();
  if (!(d >= lo && d <= hi) || d != std::floor(d))
    throw Error(ErrorKind::Usage, std::string(key) + " must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  out = static_cast<int>(d);
}

// A QAP bound history as typed arrays (engine.qap, shapeQap and match results).
inline val history_val(const std::vector<meshmatch::QapProgress>& h) {
  std::vector<int> it(h.size());
  std::vector<double> nodes(h.size()), lo(h.size()), up(h.size()), sec(h.size());
  for (std::size_t i = 0; i < h.size(); ++i) {
    it[i] = h[i].iteration;
    nodes[i] = static_cast<double>(h[i].nodes);
    lo[i] = h[i].lower_bound;
    up[i] = h[i].upper_bound;
    sec[i] = h[i].seconds;
  }
  val o = val::object();
  o.set("iteration", typed_copy("Int32Array", it.data(), it.size()));
  o.set("nodes", typed_copy("Float64Array", nodes.data(), nodes.size()));
  o.set("lower", typed_copy("Float64Array", lo.data(), lo.size()));
  o.set("upper", typed_copy("Float64Array", up.data(), up.size()));
  o.set("seconds", typed_copy("Float64Array", sec.data(), sec.size()));
  return o;
}

}  // namespace meshmatch_wasm
