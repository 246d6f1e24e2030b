// VertexRings (core/include/meshmatch/mesh/vertex_rings.h): on an icosphere every vertex has 5
// (the 12 original corners) or 6 neighbours, ascending, without itself, and the relation is
// symmetric; a face with a repeated corner adds no self-neighbour.
#include <catch2/catch.hpp>

#include <algorithm>

#include <meshmatch/mesh/vertex_rings.h>

#include "../shapes.h"

using namespace meshmatch;

TEST_CASE("vertex rings: an icosphere's valences, sorted, symmetric, no self", "[mesh][rings]") {
  const Mesh M = test::icosphere(2);
  const VertexRings R(M);
  REQUIRE(static_cast<Eigen::Index>(R.start.size()) == M.V.rows() + 1);
  int fives = 0;
  for (int v = 0; v < M.V.rows(); ++v) {
    const auto b = R.next.begin() + R.start[v], e = R.next.begin() + R.start[v + 1];
    CHECK((R.degree(v) == 5 || R.degree(v) == 6));
    fives += R.degree(v) == 5;
    CHECK(std::is_sorted(b, e));
    CHECK(std::adjacent_find(b, e) == e);
    CHECK(std::find(b, e, v) == e);
    for (auto it = b; it != e; ++it) {
      const int u = *it;
      CHECK(std::binary_search(R.next.begin() + R.start[u], R.next.begin() + R.start[u + 1], v));
    }
  }
  CHECK(fives == 12);
  // 2 · #edges = Σ degree; an icosphere has #E = 3 #F / 2
  CHECK(static_cast<Eigen::Index>(R.next.size()) == 3 * M.F.rows());

  Mesh D = M;
  D.F(0, 1) = D.F(0, 0);  // a degenerate face
  const VertexRings RD(D);
  const int v = D.F(0, 0);
  CHECK(std::find(RD.next.begin() + RD.start[v], RD.next.begin() + RD.start[v + 1], v) == RD.next.begin() + RD.start[v + 1]);
}
