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

add_library(meshmatch_core STATIC
  core/mesh_io.cpp core/off_io.cpp core/ply_io.cpp core/obj_io.cpp core/gltf_io.cpp
  core/weld.cpp core/mesh_report.cpp core/mesh_components.cpp core/face_orientation.cpp core/mesh_simplify.cpp core/laplacian.cpp core/intrinsic_triangulation.cpp core/spectrum.cpp
  core/mesh_topology.cpp core/exact_geodesic.cpp core/heat_geodesic.cpp
  core/geodesic_distance.cpp core/geodesic_bounds.cpp
  core/spectral_shape.cpp core/green_embedding.cpp core/green_alignment.cpp
  core/map_evaluation.cpp core/map_refinement.cpp core/shape_descriptors.cpp core/point_cloud_laplacian.cpp core/point_cloud_mesh.cpp core/surface_sampling.cpp
  core/qaplib_io.cpp core/lap.cpp core/qap_problem.cpp core/qap_relaxation.cpp core/qap_rounding.cpp core/qap_search.cpp
  core/shape_qap.cpp core/matcher.cpp core/map_orientation.cpp core/map_upsampling.cpp
  core/orientation_functions.cpp core/mean_curvature.cpp core/geodesic_trilateration.cpp)
target_include_directories(meshmatch_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/core)
target_include_directories(meshmatch_core SYSTEM PUBLIC ${MESHMATCH_DEP_DIR})
target_compile_definitions(meshmatch_core PUBLIC EIGEN_MPL2_ONLY)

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
  find_package(Threads REQUIRED)
  target_link_libraries(meshmatch_core PUBLIC Threads::Threads)
  if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(meshmatch_core PRIVATE -Wall -Wextra)
  endif()
  add_executable(meshmatch cli/meshmatch.cpp cli/align_command.cpp cli/qap_command.cpp cli/match_command.cpp)
  add_subdirectory(bench)
  target_link_libraries(meshmatch PRIVATE meshmatch_core)
  if(MESHMATCH_BUILD_TESTS)
    enable_testing()
    add_subdirectory(tests)
  endif()
endif()
