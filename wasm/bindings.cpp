// meshmatch — Embind bindings of the core library for the WebAssembly engine.
//
// Only free functions are bound, and every one returns a plain JS object:
//   { ok: true, ... }                       on success
//   { ok: false, kind: "...", message }     on any failure
// No C++ exception ever leaves a binding (meshmatch::Error, std::bad_alloc and every other
// exception are caught here), and no Embind class object is ever handed to JS: meshes live
// in a C++-side table keyed by an integer id. Typed arrays in the results are fresh copies
// (never views of the wasm heap), so the worker can transfer them to the page.
//
// This file is the only place that includes Emscripten headers; core/ knows nothing of them.
#include <emscripten/bind.h>
#include <emscripten/val.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <stdint.h>
#include <exception>
#include <map>
#include <memory>
#include <new>
#include <string>
#include <utility>
#include <vector>

#include "error.h"
#include "mesh.h"
#include "mesh_io.h"
#include "mesh_report.h"
#include "spectrum.h"

using emscripten::val;
using meshmatch::Error;
using meshmatch::ErrorKind;

namespace {

struct Entry {
  meshmatch::Mesh mesh;
  meshmatch::MeshReport report;
  meshmatch::MeshReadStats stats;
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

val mesh_count() { return val(static_cast<double>(table().size())); }

}  // namespace

EMSCRIPTEN_BINDINGS(meshmatch) {
  emscripten::function("loadMesh", &load_mesh);
  emscripten::function("geometry", &geometry);
  emscripten::function("spectrum", &spectrum);
  emscripten::function("freeMesh", &free_mesh);
  emscripten::function("meshCount", &mesh_count);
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
