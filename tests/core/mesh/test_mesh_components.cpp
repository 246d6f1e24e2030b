// The largest connected component of a mesh, and the matcher on meshes of several components
// (MatchOptions::largest_component): it must give exactly the map of the main components
// alone, taken back to the inputs' vertex indices, with the other vertices following their
// nearest points.
#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include <meshmatch/util/error.h>
#include <meshmatch/matcher/matcher.h>
#include <meshmatch/mesh/mesh_components.h>
#include <meshmatch/mesh/mesh_report.h>
#include "shapes.h"

using namespace meshmatch;

namespace {
int brute_nearest(const Mesh& m, const Eigen::RowVector3d& p) {
  int best = 0;
  double d = std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) {
    const double e = (m.V.row(i) - p).squaredNorm();
    if (e < d) d = e, best = static_cast<int>(i);
  }
  return best;
}
// The vertices of m nearest to p (several where distances tie, up to rounding).
std::vector<int> nearest_set(const Mesh& m, const Eigen::RowVector3d& p) {
  const double d = (m.V.row(brute_nearest(m, p)) - p).norm();
  std::vector<int> out;
  for (Eigen::Index i = 0; i < m.V.rows(); ++i)
    if ((m.V.row(i) - p).norm() <= d * (1 + 1e-9) + 1e-15) out.push_back(static_cast<int>(i));
  return out;
}
bool contains(const std::vector<int>& v, int x) { return std::find(v.begin(), v.end(), x) != v.end(); }
Mesh scaled(Mesh m, double s) {
  m.V *= s;
  return m;
}
}  // namespace

TEST_CASE("largest_component: one piece is returned whole", "[components]") {
  const Mesh m = test::icosphere(2);
  const LargestComponentResult r = largest_component(m);
  CHECK(r.whole);
  CHECK(r.components == 1);
  CHECK(r.unreferenced == 0);
  CHECK(r.area_fraction == 1.0);
  CHECK(r.mesh.V == m.V);
  CHECK(r.mesh.F == m.F);
  CHECK(r.to_input == test::identity_map(m));
  CHECK(r.from_input == test::identity_map(m));
  // A point cloud (no faces) too.
  Mesh cloud;
  cloud.V = m.V;
  const LargestComponentResult c = largest_component(cloud);
  CHECK(c.whole);
  CHECK(c.mesh.V.rows() == m.V.rows());
}

TEST_CASE("largest_component: the piece with the most area, whatever its position; the rest maps to nearest vertices", "[components]") {
  const Mesh big = test::icosphere(3);                 // 642 vertices, area ≈ 4π
  const Mesh small = scaled(test::icosphere(2), 0.5);  // 162 vertices, area ≈ π
  const double a_big = mesh_report(big).area, a_small = mesh_report(small).area;
  const Eigen::RowVector3d shift(1.2, 0.0, 0.0);  // the small sphere touches nothing but lies close by
  for (bool small_first : {false, true}) {
    INFO("small first " << small_first);
    const Mesh m = small_first ? test::disjoint_union(small, big, Eigen::RowVector3d(0, 0, 0)) : test::disjoint_union(big, small, shift);
    // (small first: the big sphere is the second block, unshifted; the small one at the origin
    // lies inside it, so that its nearest big-sphere vertices are the closest ones on the inside.)
    const int offset = small_first ? static_cast<int>(small.V.rows()) : 0;
    const LargestComponentResult r = largest_component(m);
    CHECK_FALSE(r.whole);
    CHECK(r.components == 2);
    CHECK(r.unreferenced == 0);
    CHECK(r.area_fraction == Approx(a_big / (a_big + a_small)).epsilon(1e-12));
    REQUIRE(r.mesh.V.rows() == big.V.rows());
    REQUIRE(r.mesh.F.rows() == big.F.rows());
    // The component's vertices keep their input order, its faces their corners.
    CHECK(r.mesh.V == big.V);
    CHECK(r.mesh.F == big.F);
    for (Eigen::Index i = 0; i < big.V.rows(); ++i) {
      CHECK(r.to_input[static_cast<std::size_t>(i)] == offset + i);
      CHECK(r.from_input[static_cast<std::size_t>(offset + i)] == i);
    }
    // Every other vertex: the component vertex nearest in space.
    const int other = small_first ? 0 : static_cast<int>(big.V.rows());
    for (Eigen::Index j = 0; j < small.V.rows(); ++j) {
      const int v = other + static_cast<int>(j);
      CHECK(contains(nearest_set(big, m.V.row(v)), r.from_input[static_cast<std::size_t>(v)]));
    }
  }
}

TEST_CASE("largest_component: vertices in no face follow their nearest vertex", "[components]") {
  Mesh m = test::icosphere(2);
  const Eigen::Index n = m.V.rows();
  m.V.conservativeResize(n + 2, 3);
  m.V.row(n) = Eigen::RowVector3d(0, 0, 3);   // above the north pole
  m.V.row(n + 1) = Eigen::RowVector3d(0.1, 0.05, 0.02);  // inside
  const LargestComponentResult r = largest_component(m);
  CHECK_FALSE(r.whole);
  CHECK(r.components == 1);
  CHECK(r.unreferenced == 2);
  CHECK(r.area_fraction == 1.0);
  CHECK(r.mesh.V.rows() == n);
  CHECK(contains(nearest_set(test::icosphere(2), m.V.row(n)), r.from_input[static_cast<std::size_t>(n)]));
  CHECK(contains(nearest_set(test::icosphere(2), m.V.row(n + 1)), r.from_input[static_cast<std::size_t>(n + 1)]));
  // extend_map: a map on the component, carried to the inputs.
  std::vector<int> shift(static_cast<std::size_t>(n));
  for (Eigen::Index i = 0; i < n; ++i) shift[static_cast<std::size_t>(i)] = static_cast<int>((i + 1) % n);
  const std::vector<int> out = extend_map(shift, r, r);
  REQUIRE(out.size() == static_cast<std::size_t>(n + 2));
  for (Eigen::Index i = 0; i < n + 2; ++i) CHECK(out[static_cast<std::size_t>(i)] == (r.from_input[static_cast<std::size_t>(i)] + 1) % n);
  CHECK_THROWS_AS(extend_map(std::vector<int>(3, 0), r, r), Error);
}

TEST_CASE("matcher: meshes of several components give the main components' map, in the inputs' indices", "[components][matcher]") {
  // The ellipsoid pair of the progress test (642 vertices each), each with a small sphere added:
  // first in the source (shifting the ellipsoid's indices), last in the target.
  const auto [S, T] = test::ellipsoid_pair();
  const Mesh bead = scaled(test::icosphere(1), 0.1);  // 42 vertices
  const Mesh S2 = test::disjoint_union(bead, S, Eigen::RowVector3d(0, 0, 0));
  const Mesh T2 = test::disjoint_union(T, bead, Eigen::RowVector3d(0, 0, 1.5));
  const int off = static_cast<int>(bead.V.rows()), ns = static_cast<int>(S.V.rows()), nt = static_cast<int>(T.V.rows());
  const MatchOptions mo = test::ellipsoid_match_options();
  Matcher plain(S, T, mo), parts(S2, T2, mo);
  const MatchResult a = plain.run();
  const MatchResult b = parts.run();
  CHECK(a.source_components == 1);
  CHECK(a.source_vertices_matched == ns);
  CHECK(b.source_components == 2);
  CHECK(b.target_components == 2);
  CHECK(b.source_vertices_matched == ns);
  CHECK(b.target_vertices_matched == nt);
  CHECK(b.source_area_matched < 1.0);
  CHECK(b.source_area_matched > 0.9);
  REQUIRE(b.source_to_target.size() == static_cast<std::size_t>(S2.V.rows()));
  REQUIRE(b.target_to_source.size() == static_cast<std::size_t>(T2.V.rows()));
  // The same map on the main components, indices shifted where the bead came first.
  CHECK(b.chosen == a.chosen);
  for (int i = 0; i < ns; ++i) REQUIRE(b.source_to_target[static_cast<std::size_t>(off + i)] == a.source_to_target[static_cast<std::size_t>(i)]);
  for (int j = 0; j < nt; ++j) REQUIRE(b.target_to_source[static_cast<std::size_t>(j)] == off + a.target_to_source[static_cast<std::size_t>(j)]);
  REQUIRE(b.sparse.size() == a.sparse.size());
  for (std::size_t k = 0; k < a.sparse.size(); ++k) CHECK(b.sparse[k] == std::make_pair(off + a.sparse[k].first, a.sparse[k].second));
  for (std::size_t k = 0; k < a.source_features.size(); ++k) CHECK(b.source_features[k] == off + a.source_features[k]);
  CHECK(b.target_features == a.target_features);
  // The beads' vertices take the image of their nearest main-component vertex.
  // (Nearest up to ties: the bead in the source sits at the ellipsoid's centre.)
  for (int v = 0; v < off; ++v) {
    std::vector<int> images;
    for (int k : nearest_set(S, S2.V.row(v))) images.push_back(a.source_to_target[static_cast<std::size_t>(k)]);
    CHECK(contains(images, b.source_to_target[static_cast<std::size_t>(v)]));
  }
  for (int w = nt; w < nt + off; ++w) {
    std::vector<int> images;
    for (int k : nearest_set(T, T2.V.row(w))) images.push_back(off + a.target_to_source[static_cast<std::size_t>(k)]);
    CHECK(contains(images, b.target_to_source[static_cast<std::size_t>(w)]));
  }
  // A re-run with a user pair given in the inputs' indices: the same as on the plain pair.
  const std::pair<int, int> pa{5, 17};
  const MatchResult a2 = plain.rerun(a.chosen, {pa}, {a.sparse[1].first});
  const MatchResult b2 = parts.rerun(b.chosen, {{off + pa.first, pa.second}}, {b.sparse[1].first});
  CHECK(std::count(b2.sparse.begin(), b2.sparse.end(), std::make_pair(off + pa.first, pa.second)) == 1);
  for (int i = 0; i < ns; ++i) REQUIRE(b2.source_to_target[static_cast<std::size_t>(off + i)] == a2.source_to_target[static_cast<std::size_t>(i)]);
  // Off: several components are a typed error naming the shape.
  MatchOptions strict = mo;
  strict.largest_component = false;
  Matcher whole(S2, T, strict);
  try {
    whole.run();
    FAIL("no error");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::InvalidMesh);
    CHECK(std::string(e.what()).find("source") != std::string::npos);
    CHECK(std::string(e.what()).find("2 connected components") != std::string::npos);
  }
}

TEST_CASE("matcher: a triangle soup (every face its own vertices) is welded and gets the indexed mesh's map", "[components][matcher]") {
  const auto [S, T] = test::ellipsoid_pair();
  Mesh soup;
  soup.V.resize(3 * S.F.rows(), 3);
  soup.F.resize(S.F.rows(), 3);
  std::vector<int> orig(static_cast<std::size_t>(3 * S.F.rows())), first(static_cast<std::size_t>(S.V.rows()), -1);
  for (Eigen::Index f = 0; f < S.F.rows(); ++f)
    for (int c = 0; c < 3; ++c) {
      const int k = static_cast<int>(3 * f + c);
      soup.V.row(k) = S.V.row(S.F(f, c));
      soup.F(f, c) = k;
      orig[static_cast<std::size_t>(k)] = S.F(f, c);
      if (first[static_cast<std::size_t>(S.F(f, c))] < 0) first[static_cast<std::size_t>(S.F(f, c))] = k;
    }
  const MatchOptions mo = test::ellipsoid_match_options();
  const MatchResult& a = test::ellipsoid_plain_match();
  const MatchResult b = Matcher(soup, T, mo).run();
  CHECK(a.source_vertices_welded == 0);
  CHECK(b.source_vertices_welded == static_cast<int>(soup.V.rows() - S.V.rows()));
  CHECK(b.source_components == 1);
  CHECK(b.source_vertices_matched == static_cast<int>(S.V.rows()));
  REQUIRE(b.source_to_target.size() == static_cast<std::size_t>(soup.V.rows()));
  // (The welded mesh numbers its vertices by first use in the faces, so solutions may be
  // listed in another order; the maps must agree all the same.)
  for (std::size_t k = 0; k < orig.size(); ++k) REQUIRE(b.source_to_target[k] == a.source_to_target[static_cast<std::size_t>(orig[k])]);
  for (std::size_t j = 0; j < a.target_to_source.size(); ++j)
    REQUIRE(b.target_to_source[j] == first[static_cast<std::size_t>(a.target_to_source[j])]);
  // Without the weld (largest_component off) the soup stays an error.
  MatchOptions strict = mo;
  strict.largest_component = false;
  CHECK_THROWS_AS(Matcher(soup, T, strict).run(), Error);
}
