// GeodesicFieldSolver: its memo of single-source fields (GeodesicFieldOptions::memo_bytes).
#include <catch2/catch.hpp>

#include <meshmatch/geodesic/geodesic_distance.h>

#include "shapes.h"

using namespace meshmatch;

TEST_CASE("geodesic field memo: the same values as computing them, within its byte budget, cleared on request", "[geodesic]") {
  const Mesh m = test::icosphere(3);
  for (FieldMethod method : {FieldMethod::Exact, FieldMethod::Heat}) {
    GeodesicFieldOptions plain;
    plain.method = method;
    GeodesicFieldOptions memo = plain;
    memo.memo_bytes = 3 * static_cast<std::size_t>(m.V.rows()) * sizeof(double);  // room for three fields
    const GeodesicFieldSolver ref(m, plain), cached(m, memo);
    const std::vector<int> sources = {0, 17, 0, 101, 17, 250, 0, 250};
    for (int s : sources) CHECK((cached.field({s}) - ref.field({s})).cwiseAbs().maxCoeff() == 0.0);
    // 0, 17, 101 kept (the budget's three); 250 computed each time; the repeats of 0 and 17 hit.
    CHECK(cached.memo_hits() == 3);
    CHECK(cached.memo_bytes_used() == memo.memo_bytes);
    // Batches go through the memo too (one source per column), multi-source fields do not.
    const Eigen::MatrixXd batch = cached.fields({101, 17, 3});
    CHECK((batch - ref.fields({101, 17, 3})).cwiseAbs().maxCoeff() == 0.0);
    CHECK(cached.memo_hits() == 5);
    CHECK((cached.field({0, 17}) - ref.field({0, 17})).cwiseAbs().maxCoeff() == 0.0);
    CHECK(cached.memo_hits() == 5);
    cached.clear_memo();
    CHECK(cached.memo_bytes_used() == 0);
    CHECK((cached.field({0}) - ref.field({0})).cwiseAbs().maxCoeff() == 0.0);
    CHECK(cached.memo_hits() == 5);
    // Off by default.
    CHECK(ref.memo_bytes_used() == 0);
    CHECK(ref.memo_hits() == 0);
  }
}
