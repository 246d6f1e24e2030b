# meshmatch — WebAssembly engine (Emscripten only; included from the top-level
# CMakeLists.txt when EMSCRIPTEN). Two link targets share one object of the bindings:
#   meshmatch_engine.mjs (+ .wasm)        ES6 module for the browser (module Web Worker)
#   meshmatch_engine_node.cjs (+ .wasm)   CommonJS for Node (worker_threads)
# With MESHMATCH_WASM_THREADS=ON each also gets its pthread worker script
# (meshmatch_engine.worker.js, meshmatch_engine_node.worker.js).
#
# meshmatch_core already carries -fwasm-exceptions (and -pthread) as PUBLIC compile and
# link options, so everything linked against it inherits them.

# SIMD. Eigen 3.4 has no WebAssembly SIMD kernels, and the eigensolver spends ~70% of its
# time in Eigen's dense matrix-vector products (Lanczos reorthogonalisation), so:
#   OFF      scalar wasm
#   autovec  -msimd128 only: clang's auto-vectoriser, Eigen stays scalar
#   sse2 | ssse3 | sse4.1
#            -msimd128 -m<level>: Eigen's SSE kernels, compiled through Emscripten's
#            <emmintrin.h>... headers that map SSE intrinsics to WebAssembly SIMD. Plain
#            "-msse2" does not compile with Debian's Eigen 3.4 + clang 14 (clang 14 reports
#            GNUC 4.2, so Eigen's SSE pmin/pmax use x86 inline asm; and Eigen includes
#            <mmintrin.h>, which exists only for x86), so the build uses a copy of Eigen with
#            those two spots patched (below), and with SSE min/max mapped onto WebAssembly's
#            pmin/pmax (faster, bit-identical). Every TU of the link gets the same flags and
#            the same Eigen (PUBLIC on meshmatch_core), so there is no ODR mix.
# bench/README.md has the measurements that chose the default.
set(MESHMATCH_WASM_SIMD "sse2" CACHE STRING "Emscripten SIMD: OFF | autovec | sse2 | ssse3 | sse4.1")
set_property(CACHE MESHMATCH_WASM_SIMD PROPERTY STRINGS OFF autovec sse2 ssse3 sse4.1)
set(MESHMATCH_WASM_POOL_SIZE 4 CACHE STRING
    "Threaded build: default number of pre-started pthread workers (Module.pthreadPoolSize overrides it)")

if(MESHMATCH_WASM_SIMD STREQUAL "autovec")
  target_compile_options(meshmatch_core PUBLIC -msimd128)
  target_link_options(meshmatch_core PUBLIC -msimd128)
elseif(MESHMATCH_WASM_SIMD MATCHES "^(sse2|ssse3|sse4\\.1)$")
  set(MESHMATCH_EIGEN_SRC /usr/include/eigen3)
  set(MESHMATCH_EIGEN_WASM ${CMAKE_CURRENT_BINARY_DIR}/eigen-wasm)
  set(stamp ${MESHMATCH_EIGEN_WASM}/.patched-4)
  if(NOT EXISTS ${stamp})
    file(REMOVE_RECURSE ${MESHMATCH_EIGEN_WASM})
    # unsupported/ too: its headers reach Eigen/ by relative paths.
    file(COPY ${MESHMATCH_EIGEN_SRC}/Eigen ${MESHMATCH_EIGEN_SRC}/unsupported DESTINATION ${MESHMATCH_EIGEN_WASM})
    function(meshmatch_patch file from to)
      file(READ ${file} text)
      string(FIND "${text}" "${from}" at)
      if(at LESS 0)
        message(FATAL_ERROR "MESHMATCH_WASM_SIMD=${MESHMATCH_WASM_SIMD}: cannot patch ${file} (Eigen version changed?); use OFF or autovec")
      endif()
      string(REPLACE "${from}" "${to}" text "${text}")
      file(WRITE ${file} "${text}")
    endfunction()
    # x86-only header (MMX); Eigen uses nothing from it.
    meshmatch_patch(${MESHMATCH_EIGEN_WASM}/Eigen/src/Core/util/ConfigureVectorization.h
      "#include <mmintrin.h>" "/* meshmatch wasm: no <mmintrin.h> */")
    # The GCC < 6.3 work-around is x86 inline asm; use the intrinsic path.
    meshmatch_patch(${MESHMATCH_EIGEN_WASM}/Eigen/src/Core/arch/SSE/PacketMath.h
      "#if EIGEN_COMP_GNUC && EIGEN_COMP_GNUC < 63" "#if 0 /* meshmatch wasm: no x86 inline asm */")
    # Emscripten 3.1.6 emulates _mm_{min,max}_{ps,pd}(a, b) with a compare and a bitselect;
    # f32x4/f64x2.pmin/pmax(b, a) compute exactly the same (NaN cases included: a < b ? a : b
    # and a > b ? a : b) in one instruction (minps/maxps on x64). Eigen's pmin/pmax and its
    # min/max reductions (cwiseMin, maxCoeff: landmark bounds, farthest-point sampling) use
    # them; results are bit-identical. (pmin/pmax are part of WebAssembly SIMD as shipped.)
    set(sse ${MESHMATCH_EIGEN_WASM}/Eigen/src/Core/arch/SSE/PacketMath.h)
    foreach(op min_ps max_ps min_pd max_pd)
      meshmatch_patch(${sse} "_mm_${op}(" "meshmatch_wasm_${op}(")
    endforeach()
    meshmatch_patch(${sse} "namespace Eigen {" "#include <wasm_simd128.h>
static EIGEN_STRONG_INLINE __m128 meshmatch_wasm_min_ps(__m128 a, __m128 b) { return (__m128)wasm_f32x4_pmin((v128_t)b, (v128_t)a); }
static EIGEN_STRONG_INLINE __m128 meshmatch_wasm_max_ps(__m128 a, __m128 b) { return (__m128)wasm_f32x4_pmax((v128_t)b, (v128_t)a); }
static EIGEN_STRONG_INLINE __m128d meshmatch_wasm_min_pd(__m128d a, __m128d b) { return (__m128d)wasm_f64x2_pmin((v128_t)b, (v128_t)a); }
static EIGEN_STRONG_INLINE __m128d meshmatch_wasm_max_pd(__m128d a, __m128d b) { return (__m128d)wasm_f64x2_pmax((v128_t)b, (v128_t)a); }
namespace Eigen {")
    file(WRITE ${stamp} "patched from ${MESHMATCH_EIGEN_SRC}\n")
  endif()
  target_include_directories(meshmatch_core SYSTEM BEFORE PUBLIC ${MESHMATCH_EIGEN_WASM})
  target_compile_options(meshmatch_core PUBLIC -msimd128 -m${MESHMATCH_WASM_SIMD})
  target_link_options(meshmatch_core PUBLIC -msimd128)
elseif(NOT MESHMATCH_WASM_SIMD STREQUAL "OFF")
  message(FATAL_ERROR "MESHMATCH_WASM_SIMD must be OFF, autovec, sse2, ssse3 or sse4.1, got '${MESHMATCH_WASM_SIMD}'")
endif()

# The bindings: bindings.cpp (meshes, spectra, geodesics, alignment, matcher), qap_bindings.cpp,
# ensemble_bindings.cpp (sharing bindings_common.h), and pthread_unwind.cpp: for the threaded build
# only, a replacement of libunwind's Unwind-wasm.o (with clang 14 + Emscripten 3.1.6's
# libunwind-mt, typed catch clauses never match under -pthread otherwise; see that file).
add_library(meshmatch_bindings OBJECT bindings.cpp qap_bindings.cpp ensemble_bindings.cpp pthread_unwind.cpp)
target_link_libraries(meshmatch_bindings PRIVATE meshmatch_core)

set(MESHMATCH_ENGINE_LINK_OPTIONS
  -O3
  --bind
  -sMODULARIZE=1
  -sEXPORT_NAME=createMeshmatchEngine
  -sALLOW_MEMORY_GROWTH=1
  -sMAXIMUM_MEMORY=4GB
  -sINITIAL_MEMORY=64MB
  -sFILESYSTEM=0)
if(MESHMATCH_WASM_THREADS)
  # Nothing in core spawns threads yet; the pool exists so that code which does (std::thread,
  # a parallel loop) finds its workers already started — a pthread that has to wait for a
  # new Worker would deadlock a synchronous join inside our engine worker.
  list(APPEND MESHMATCH_ENGINE_LINK_OPTIONS
    "-sPTHREAD_POOL_SIZE=Module.pthreadPoolSize>=0?Module.pthreadPoolSize:${MESHMATCH_WASM_POOL_SIZE}"
    # JS touches the (growable, shared) heap only to copy results out: no slowdown to warn of.
    -Wno-pthreads-mem-growth)
endif()

# Browser / worker ES6 module.
add_executable(meshmatch_engine $<TARGET_OBJECTS:meshmatch_bindings>)
target_link_libraries(meshmatch_engine PRIVATE meshmatch_core)
set_target_properties(meshmatch_engine PROPERTIES SUFFIX ".mjs")
target_link_options(meshmatch_engine PRIVATE ${MESHMATCH_ENGINE_LINK_OPTIONS}
  -sEXPORT_ES6=1 -sENVIRONMENT=web,worker)

# Node (CommonJS, loaded through createRequire; the caller passes wasmBinary).
add_executable(meshmatch_engine_node $<TARGET_OBJECTS:meshmatch_bindings>)
target_link_libraries(meshmatch_engine_node PRIVATE meshmatch_core)
set_target_properties(meshmatch_engine_node PROPERTIES SUFFIX ".cjs")
target_link_options(meshmatch_engine_node PRIVATE ${MESHMATCH_ENGINE_LINK_OPTIONS}
  -sENVIRONMENT=node)
