find_package(Catch2 REQUIRED)
include(Catch)
# tests/core/<area>/test_*.cpp mirror core/src/<area>/ (tests/core/shapes.h: shared test shapes).
file(GLOB_RECURSE MESHMATCH_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/core/*.cpp)
add_executable(meshmatch_tests ${MESHMATCH_TEST_SOURCES})
target_link_libraries(meshmatch_tests PRIVATE meshmatch_core Catch2::Catch2)
target_include_directories(meshmatch_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/core
  ${PROJECT_SOURCE_DIR}/core/src)  # (the library's internal headers, e.g. util/kd_nearest.h)
target_compile_definitions(meshmatch_tests PRIVATE
  MESHMATCH_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
  MESHMATCH_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data"
  MESHMATCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# Cases tagged [shared] need ../shared/data (tests/core/skip.h): without it they exit with 4
# under ctest and are reported as skipped. ctest -L shared / -LE shared selects them (label
# shared; the others: core. One label each: catch_discover_tests flattens a list.)
catch_discover_tests(meshmatch_tests TEST_SPEC "[shared]"
  PROPERTIES SKIP_RETURN_CODE 4 ENVIRONMENT MESHMATCH_CTEST=1 LABELS shared)
catch_discover_tests(meshmatch_tests TEST_SPEC "~[shared]"
  PROPERTIES SKIP_RETURN_CODE 4 ENVIRONMENT MESHMATCH_CTEST=1 LABELS core)
# The installed tree: cmake --install into a temporary prefix, then find_package(meshmatch)
# from a project outside the tree (tests/install/consumer).
add_test(NAME install.find_package COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install/run.sh ${CMAKE_BINARY_DIR})
set_tests_properties(install.find_package PROPERTIES LABELS install)
