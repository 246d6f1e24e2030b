# libFuzzer harnesses (clang only): configured by scripts/fuzz.sh in build/fuzz with
# -DMESHMATCH_FUZZ=ON, which also builds the core with -fsanitize=fuzzer-no-link,address,undefined.
foreach(h fuzz_mesh fuzz_text_readers)
  add_executable(meshmatch_${h} ${h}.cpp)
  target_link_libraries(meshmatch_${h} PRIVATE meshmatch_core)
  target_include_directories(meshmatch_${h} PRIVATE ${PROJECT_SOURCE_DIR}/cli)
  target_link_options(meshmatch_${h} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()
