# Native benchmarks (not part of the tests; run by bench/run.sh or by hand).
add_executable(meshmatch_bench_geodesic geodesic_bench.cpp)
target_link_libraries(meshmatch_bench_geodesic PRIVATE meshmatch_core)
add_executable(meshmatch_bench_alignment alignment_bench.cpp)
target_link_libraries(meshmatch_bench_alignment PRIVATE meshmatch_core)
add_executable(meshmatch_bench_qap qap_bench.cpp)
target_link_libraries(meshmatch_bench_qap PRIVATE meshmatch_core)
add_executable(meshmatch_bench_shape_qap shape_qap_bench.cpp)
target_link_libraries(meshmatch_bench_shape_qap PRIVATE meshmatch_core)
add_executable(meshmatch_bench_match match_bench.cpp)
target_link_libraries(meshmatch_bench_match PRIVATE meshmatch_core)
add_executable(meshmatch_bench_upsampling map_upsampling_bench.cpp)
target_link_libraries(meshmatch_bench_upsampling PRIVATE meshmatch_core)
# Heat geodesics on both operators vs exact distances; with CGAL's Heat_method_3 (iDT) side by
# side when Debian's libcgal-dev is installed (an outside reference: the core never uses CGAL).
add_executable(meshmatch_bench_heat_operator heat_operator_bench.cpp)
target_link_libraries(meshmatch_bench_heat_operator PRIVATE meshmatch_core)
if(EXISTS /usr/include/CGAL/Heat_method_3/Surface_mesh_geodesic_distances_3.h AND EXISTS /usr/include/boost/graph/graph_traits.hpp)
  target_compile_definitions(meshmatch_bench_heat_operator PRIVATE MESHMATCH_BENCH_CGAL CGAL_EIGEN3_ENABLED)
  message(STATUS "meshmatch_bench_heat_operator: with CGAL's heat method")
endif()
# Eigenvalue convergence under refinement (sphere, torus; well shaped and slivers), both operators.
add_executable(meshmatch_bench_spectrum_operator spectrum_operator_bench.cpp)
target_link_libraries(meshmatch_bench_spectrum_operator PRIVATE meshmatch_core)
target_include_directories(meshmatch_bench_spectrum_operator PRIVATE ${PROJECT_SOURCE_DIR}/tests/core)
# Precise maps: the papers' protocol (all ground-truth points, exact geodesics) before and after
# the refine stage (core/include/meshmatch/maps/map_refinement.h), on every same-class pair of the shared data.
add_executable(meshmatch_bench_refinement refinement_bench.cpp)
target_link_libraries(meshmatch_bench_refinement PRIVATE meshmatch_core)
add_subdirectory(experiments)
# Soak: 200 mixed jobs in one process, heap and RSS growth (issue 34); WASM: soak_wasm_bench.mjs.
add_executable(meshmatch_bench_soak soak_bench.cpp)
target_link_libraries(meshmatch_bench_soak PRIVATE meshmatch_core)
target_compile_definitions(meshmatch_bench_soak PRIVATE MESHMATCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# The ensemble (issue 33): ground-truth error of the maps before / after, the model measures.
add_executable(meshmatch_bench_ensemble ensemble_bench.cpp)
target_link_libraries(meshmatch_bench_ensemble PRIVATE meshmatch_core)
target_compile_definitions(meshmatch_bench_ensemble PRIVATE MESHMATCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Part-based shape spaces (issue 36): single-part vs part-based ensembles on shared collections.
add_executable(meshmatch_bench_parts parts_bench.cpp)
target_link_libraries(meshmatch_bench_parts PRIVATE meshmatch_core)
target_compile_definitions(meshmatch_bench_parts PRIVATE MESHMATCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
