cmake_minimum_required(VERSION 3.25)
project(meshmatch VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

option(MESHMATCH_WASM_THREADS "Emscripten: build with pthreads (needs cross-origin isolation)" OFF)
option(MESHMATCH_BUILD_TESTS "Native: build the Catch2 tests" ON)
option(MESHMATCH_BUILD_BENCHMARKS "Native: build the benchmarks in bench/ (bench/README.md)" OFF)

# Header-only dependencies, all from Debian packages. emcc must never see -I/usr/include
# (it would pick up glibc headers), so for Emscripten we build a folder of symlinks to
# exactly the headers we use and give emcc only that folder.
set(MESHMATCH_DEP_HEADERS
  /usr/include/eigen3/Eigen /usr/include/eigen3/unsupported /usr/include/Spectra /usr/include/LBFGSpp
  /usr/include/LBFGS.h /usr/include/LBFGSB.h /usr/include/nanoflann.hpp /usr/include/tiny_gltf.h
  /usr/include/tiny_obj_loader.h /usr/include/nlohmann)
set(MESHMATCH_DEP_DIR ${CMAKE_BINARY_DIR}/deps-include)
file(MAKE_DIRECTORY ${MESHMATCH_DEP_DIR})
foreach(h ${MESHMATCH_DEP_HEADERS})
  if(NOT EXISTS ${h})
    message(FATAL_ERROR "missing dependency header ${h}: run scripts/setup.sh (installs the Debian packages)")
  endif()
  get_filename_component(name ${h} NAME)
  if(NOT EXISTS ${MESHMATCH_DEP_DIR}/${name})
    file(CREATE_LINK ${h} ${MESHMATCH_DEP_DIR}/${name} SYMBOLIC)
  endif()
endforeach()

# Warnings on every target of the project (the dependencies' headers are SYSTEM: silent).
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  add_compile_options(-Wall -Wextra)
endif()

# Sanitizers (native): -DMESHMATCH_SANITIZE=ON builds everything with ASan + UBSan (scripts/
# sanitize.sh runs a fast subset of the Catch2 suite that way); -DMESHMATCH_FUZZ=ON (clang) also
# builds the libFuzzer harnesses of tests/fuzz (scripts/fuzz.sh).
option(MESHMATCH_SANITIZE "Native: build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(MESHMATCH_FUZZ "Native, clang: the libFuzzer harnesses in tests/fuzz (with the sanitizers)" OFF)
if(NOT EMSCRIPTEN AND (MESHMATCH_SANITIZE OR MESHMATCH_FUZZ))
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()
if(MESHMATCH_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "MESHMATCH_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

# The library: core/include/meshmatch/<area>/ (public headers, consumers include
# <meshmatch/<area>/x.h>) and core/src/<area>/ (sources, mirroring them). core/CMakeLists.txt
# also installs and exports it: find_package(meshmatch) gives the target meshmatch::core.
add_subdirectory(core)

if(EMSCRIPTEN)
  # -msse2 breaks Eigen under emcc; exceptions are native wasm exceptions (Chromium, Node 20).
  set(MESHMATCH_WASM_FLAGS -fwasm-exceptions)
  if(MESHMATCH_WASM_THREADS)
    list(APPEND MESHMATCH_WASM_FLAGS -pthread)
  endif()
  target_compile_options(meshmatch_core PUBLIC ${MESHMATCH_WASM_FLAGS})
  target_link_options(meshmatch_core PUBLIC ${MESHMATCH_WASM_FLAGS})
  add_subdirectory(wasm)
else()
  add_executable(meshmatch cli/meshmatch.cpp cli/align_command.cpp cli/qap_command.cpp cli/match_command.cpp cli/ensemble_command.cpp cli/synthesize_command.cpp)
  if(MESHMATCH_BUILD_BENCHMARKS)
    add_subdirectory(bench)
  endif()
  target_link_libraries(meshmatch PRIVATE meshmatch_core)
  install(TARGETS meshmatch RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  if(MESHMATCH_BUILD_TESTS)
    enable_testing()
    add_subdirectory(tests)
  endif()
  if(MESHMATCH_FUZZ)
    add_subdirectory(tests/fuzz)
  endif()
endif()
