// Skipping a Catch2 case whose data are missing (Catch2 v2 has no SKIP).
//
// Under ctest (tests/CMakeLists.txt sets MESHMATCH_CTEST=1 and SKIP_RETURN_CODE 4; each case
// runs in its own process) the case exits with 4 and ctest reports it as *skipped*, not passed.
// Run directly (./meshmatch_tests) it WARNs and returns, so the other cases still run.
#pragma once

#include <catch2/catch.hpp>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

namespace meshmatch::test {

inline bool file_exists(const std::string& path) { return std::ifstream(path).good(); }

[[noreturn]] inline void exit_skipped(const std::string& why) {
  std::printf("skipped: %s\n", why.c_str());
  std::fflush(stdout);
  std::_Exit(4);
}

inline bool under_ctest() { return std::getenv("MESHMATCH_CTEST") != nullptr; }

}  // namespace meshmatch::test

// MESHMATCH_SKIP_IF(missing, "why" << ...): ends the case as skipped when `missing` holds.
#define MESHMATCH_SKIP_IF(missing, why)                            \
  do {                                                             \
    if (missing) {                                                 \
      std::ostringstream meshmatch_skip_why;                       \
      meshmatch_skip_why << why;                                   \
      if (::meshmatch::test::under_ctest())                        \
        ::meshmatch::test::exit_skipped(meshmatch_skip_why.str()); \
      WARN("skipped: " << meshmatch_skip_why.str());               \
      return;                                                      \
    }                                                              \
  } while (0)

// The case needs this file (under ../shared/data, usually).
#define MESHMATCH_REQUIRE_FILE(path) \
  MESHMATCH_SKIP_IF(!::meshmatch::test::file_exists(path), (path) << " is not present (../shared/data)")
