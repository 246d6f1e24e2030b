# Native benchmarks (not part of the tests; run by bench/run.sh or by hand).
add_executable(meshmatch_bench_geodesic geodesic_bench.cpp)
target_link_libraries(meshmatch_bench_geodesic PRIVATE meshmatch_core)
add_executable(meshmatch_bench_alignment alignment_bench.cpp)
target_link_libraries(meshmatch_bench_alignment PRIVATE meshmatch_core)
add_executable(meshmatch_bench_qap qap_bench.cpp)
target_link_libraries(meshmatch_bench_qap PRIVATE meshmatch_core)
