// meshmatch — threaded WebAssembly build: a replacement of libunwind's Unwind-wasm.o (see below).
// Part of the bindings object (wasm/CMakeLists.txt); it includes nothing of meshmatch.
#include <stdint.h>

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
