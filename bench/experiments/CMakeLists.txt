# Experiments behind the matcher's defaults (bench/experiments/README.md): built with the
# benchmarks (-DMESHMATCH_BUILD_BENCHMARKS=ON).
add_executable(meshmatch_experiment_finalist_replay finalist_replay.cpp)
target_link_libraries(meshmatch_experiment_finalist_replay PRIVATE meshmatch_core)
