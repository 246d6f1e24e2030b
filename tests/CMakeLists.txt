find_package(Catch2 REQUIRED)
include(Catch)
file(GLOB MESHMATCH_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/core/*.cpp)
add_executable(meshmatch_tests ${MESHMATCH_TEST_SOURCES})
target_link_libraries(meshmatch_tests PRIVATE meshmatch_core Catch2::Catch2)
target_compile_definitions(meshmatch_tests PRIVATE
  MESHMATCH_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
  MESHMATCH_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")
# Data-dependent cases exit with 4 when ../shared/data is missing: reported as skipped.
catch_discover_tests(meshmatch_tests PROPERTIES SKIP_RETURN_CODE 4)
