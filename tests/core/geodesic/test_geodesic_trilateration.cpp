// Geodesic trilateration of a dense map (core/include/meshmatch/geodesic/geodesic_trilateration.h): an exact isometry
// (a torus and its vertex-shuffled copy) is a fixed point, a map corrupted on a third of the
// surface is repaired exactly, both directions, several components, and bad input.
#include <catch2/catch.hpp>
#include <algorithm>
#include <numeric>
#include <random>

#include <meshmatch/util/error.h>
#include <meshmatch/geodesic/geodesic_distance.h>
#include <meshmatch/geodesic/geodesic_trilateration.h>
#include "shapes.h"

using namespace meshmatch;

namespace {

// The mesh with its vertices renumbered by a seeded random permutation: copy vertex perm[v] is
// mesh vertex v (so the true map is v → perm[v]).
Mesh shuffled(const Mesh& m, std::vector<int>& perm) {
  perm.resize(static_cast<std::size_t>(m.V.rows()));
  std::iota(perm.begin(), perm.end(), 0);
  std::mt19937 rng(7);
  std::shuffle(perm.begin(), perm.end(), rng);
  Mesh c = m;
  for (Eigen::Index v = 0; v < m.V.rows(); ++v) c.V.row(perm[static_cast<std::size_t>(v)]) = m.V.row(v);
  for (Eigen::Index f = 0; f < m.F.rows(); ++f)
    for (int k = 0; k < 3; ++k) c.F(f, k) = perm[static_cast<std::size_t>(m.F(f, k))];
  return c;
}

std::vector<int> random_anchors(int n, int count, unsigned seed) {
  std::vector<int> all(static_cast<std::size_t>(n));
  std::iota(all.begin(), all.end(), 0);
  std::mt19937 rng(seed);
  std::shuffle(all.begin(), all.end(), rng);
  all.resize(static_cast<std::size_t>(count));
  return all;
}

GeodesicFieldOptions exact() {
  GeodesicFieldOptions o;
  o.method = FieldMethod::Exact;
  return o;
}

double agreement(const std::vector<int>& a, const std::vector<int>& b) {
  std::size_t same = 0;
  for (std::size_t i = 0; i < a.size(); ++i) same += a[i] == b[i];
  return static_cast<double>(same) / static_cast<double>(a.size());
}

}  // namespace

TEST_CASE("trilateration: an exact isometry is a fixed point, in both directions", "[trilateration]") {
  const Mesh torus = test::torus(2.0, 0.7, 48, 20);
  std::vector<int> perm;
  const Mesh copy = shuffled(torus, perm);
  const std::vector<int> anchors = random_anchors(static_cast<int>(torus.V.rows()), 24, 3);
  const GeodesicFieldSolver S(torus, exact()), T(copy, exact());
  const RowMatrixXf Fs = S.fields(anchors).cast<float>();
  for (double scale : {0.0, 0.3}) {
    TrilaterationOptions o;
    o.distance_scale = scale;
    const TrilaterationResult r = trilaterate_map(Fs, anchors, T, perm, o);
    INFO("distance_scale " << scale);
    CHECK(agreement(r.source_to_target, perm) == 1.0);
    std::vector<int> inverse(perm.size());
    for (std::size_t v = 0; v < perm.size(); ++v) inverse[static_cast<std::size_t>(perm[v])] = static_cast<int>(v);
    CHECK(agreement(r.target_to_source, inverse) == 1.0);
    CHECK(r.anchors_used.size() == 17);  // round(0.7 × 24)
    for (double e : r.anchor_distortion) CHECK(e < 1e-6);  // (float source fields)
    CHECK(r.fields_computed == 24);  // the second iteration moves no anchor: no new fields
  }
}

TEST_CASE("trilateration: a map wrong on a third of the surface is repaired", "[trilateration]") {
  const Mesh torus = test::torus(2.0, 0.7, 48, 20);
  std::vector<int> perm;
  const Mesh copy = shuffled(torus, perm);
  const int n = static_cast<int>(torus.V.rows());
  // Every vertex with x > 0.9 (about a third of the torus, anchors included) goes to the true
  // image of its rotation by 100° about the axis: far off, but a plausible-looking map.
  std::vector<int> map = perm;
  const Eigen::Matrix3d R = Eigen::AngleAxisd(100.0 * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  int wrong = 0;
  for (int v = 0; v < n; ++v) {
    if (torus.V(v, 0) <= 0.9) continue;
    const Eigen::RowVector3d p = torus.V.row(v) * R.transpose();
    Eigen::Index u = 0;
    (torus.V.rowwise() - p).rowwise().squaredNorm().minCoeff(&u);
    map[static_cast<std::size_t>(v)] = perm[static_cast<std::size_t>(u)];
    ++wrong;
  }
  REQUIRE(wrong > n / 4);
  REQUIRE(agreement(map, perm) < 0.75);
  const std::vector<int> anchors = random_anchors(n, 30, 5);
  int wrong_anchors = 0;
  for (int a : anchors) wrong_anchors += map[static_cast<std::size_t>(a)] != perm[static_cast<std::size_t>(a)];
  REQUIRE(wrong_anchors > 3);
  const GeodesicFieldSolver S(torus, exact()), T(copy, exact());
  TrilaterationOptions o;
  o.keep_fraction = 0.6;
  o.iterations = 1;
  const TrilaterationResult r = trilaterate_map(S.fields(anchors).cast<float>(), anchors, T, map, o);
  // The wrong anchors are the least consistent ones and are left out; the rest locate every
  // vertex exactly.
  for (int i : r.anchors_used) CHECK(map[static_cast<std::size_t>(anchors[static_cast<std::size_t>(i)])] == perm[static_cast<std::size_t>(anchors[static_cast<std::size_t>(i)])]);
  CHECK(agreement(r.source_to_target, perm) == 1.0);
  // Two iterations, reusing the fields of anchors that stay within 0.05: the second one only
  // recomputes the fields of the anchors that were wrong.
  o.iterations = 2;
  o.reuse_radius = 0.05;
  const TrilaterationResult r2 = trilaterate_map(S.fields(anchors).cast<float>(), anchors, T, map, o);
  CHECK(agreement(r2.source_to_target, perm) == 1.0);
  CHECK(r2.fields_computed == 30 + wrong_anchors);
  // Progress: after each batch of 8 fields, increasing, ending at 1 (the second iteration's
  // batches included); returning false cancels.
  std::vector<double> seen;
  o.progress = [&](double f) {
    seen.push_back(f);
    return true;
  };
  const TrilaterationResult r4 = trilaterate_map(S.fields(anchors).cast<float>(), anchors, T, map, o);
  CHECK(r4.source_to_target == r2.source_to_target);
  CHECK(seen.size() == 4 + static_cast<std::size_t>((wrong_anchors + 7) / 8));  // 30 fields: 4 batches
  CHECK(std::is_sorted(seen.begin(), seen.end()));
  CHECK(seen.back() == Approx(1.0));
  CHECK(seen.front() == Approx(8.0 / 30.0 / 2.0));
  int calls = 0;
  o.progress = [&](double) { return ++calls < 2; };
  try {
    trilaterate_map(S.fields(anchors).cast<float>(), anchors, T, map, o);
    FAIL("not cancelled");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::Cancelled);
  }
  CHECK(calls == 2);
  o.progress = nullptr;
  // A field cache shared by calls (the matcher's finalists): a second identical call takes
  // every field from it and gives the same maps; with room for no field nothing is kept.
  {
    TrilaterationFieldCache cache;
    TrilaterationOptions oc = o;
    oc.cache = &cache;
    const TrilaterationResult c1 = trilaterate_map(S.fields(anchors).cast<float>(), anchors, T, map, oc);
    CHECK(c1.source_to_target == r2.source_to_target);
    CHECK(c1.fields_computed == r2.fields_computed);
    CHECK(static_cast<int>(cache.fields.size()) == r2.fields_computed);
    CHECK(cache.bytes() == cache.fields.size() * static_cast<std::size_t>(copy.V.rows()) * sizeof(double));
    CHECK(cache.hits == 0);
    const TrilaterationResult c2 = trilaterate_map(S.fields(anchors).cast<float>(), anchors, T, map, oc);
    CHECK(c2.source_to_target == c1.source_to_target);
    CHECK(c2.target_to_source == c1.target_to_source);
    CHECK(c2.fields_computed == 0);
    CHECK(cache.hits == r2.fields_computed);
    // The lookup: the kept field nearest to the vertex, within the radius (0: its own source).
    const int src = cache.sources.front();
    CHECK(cache.find(src, 0.0) == 0);
    const Eigen::VectorXd& f0 = cache.fields.front();
    int near = -1;
    for (int v = 0; v < n; ++v)
      if (v != src && f0[v] > 0 && (near < 0 || f0[v] < f0[near])) near = v;
    REQUIRE(near >= 0);
    CHECK(cache.find(near, 0.5 * f0[near]) != 0);
    CHECK(cache.find(near, f0[near]) >= 0);
    TrilaterationFieldCache tiny;
    tiny.max_bytes = 100;
    oc.cache = &tiny;
    const TrilaterationResult c3 = trilaterate_map(S.fields(anchors).cast<float>(), anchors, T, map, oc);
    CHECK(c3.source_to_target == r2.source_to_target);
    CHECK(tiny.fields.empty());
    CHECK(tiny.hits == 0);
  }
  // The kept-tolerance rule leaves right images alone and still moves the wrong ones.
  o.keep_tolerance = 0.01;
  const TrilaterationResult r3 = trilaterate_map(S.fields(anchors).cast<float>(), anchors, T, map, o);
  CHECK(agreement(r3.source_to_target, perm) == 1.0);
}

TEST_CASE("trilateration: two components, one reached by no anchor", "[trilateration]") {
  const Mesh a = test::torus(2.0, 0.7, 32, 12);
  const Mesh two = test::disjoint_union(a, a, Eigen::RowVector3d(10, 0, 0));
  const int na = static_cast<int>(a.V.rows()), n = static_cast<int>(two.V.rows());
  const std::vector<int> anchors = random_anchors(na, 12, 9);  // all on the first torus
  const GeodesicFieldSolver S(two, exact());
  const RowMatrixXf Fs = S.fields(anchors).cast<float>();
  REQUIRE(std::isinf(Fs(na, 0)));
  const TrilaterationResult r = trilaterate_map(Fs, anchors, S, test::identity_map(two));
  // The first torus is located exactly; the unreachable one stays on the unreachable one.
  for (int v = 0; v < n; ++v) {
    const int t = r.source_to_target[static_cast<std::size_t>(v)];
    REQUIRE(t >= 0);
    REQUIRE(t < n);
    if (v < na) CHECK(t == v);
    else CHECK(t >= na);
  }
}

TEST_CASE("trilateration: bad input gives typed errors", "[trilateration]") {
  const Mesh torus = test::torus(2.0, 0.7, 24, 10);
  const GeodesicFieldSolver S(torus, exact());
  const std::vector<int> anchors = random_anchors(static_cast<int>(torus.V.rows()), 6, 1);
  const RowMatrixXf Fs = S.fields(anchors).cast<float>();
  const std::vector<int> id = test::identity_map(torus);
  auto usage = [](const std::function<void()>& f) {
    try {
      f();
    } catch (const Error& e) {
      return e.kind() == ErrorKind::Usage;
    }
    return false;
  };
  CHECK(usage([&] { trilaterate_map(Fs, {1, 2, 3}, S, id); }));                              // anchors ≠ columns
  CHECK(usage([&] { trilaterate_map(Fs.leftCols(2), {1, 2}, S, id); }));                      // too few anchors
  CHECK(usage([&] { trilaterate_map(Fs, anchors, S, std::vector<int>(id.begin(), id.end() - 1)); }));  // short map
  std::vector<int> bad = id;
  bad[3] = static_cast<int>(torus.V.rows());
  CHECK(usage([&] { trilaterate_map(Fs, anchors, S, bad); }));  // out-of-range image
  TrilaterationOptions o;
  o.keep_fraction = 0;
  CHECK(usage([&] { trilaterate_map(Fs, anchors, S, id, o); }));
  o = {};
  o.iterations = 0;
  CHECK(usage([&] { trilaterate_map(Fs, anchors, S, id, o); }));
  o = {};
  o.reuse_radius = -1;
  CHECK(usage([&] { trilaterate_map(Fs, anchors, S, id, o); }));
  o = {};
  o.keep_tolerance = -1;
  CHECK(usage([&] { trilaterate_map(Fs, anchors, S, id, o); }));
  CHECK(usage([&] { trilaterate_map(Fs, anchors, S, id, {}, std::vector<int>(3, 0)); }));  // short inverse
  o = {};
  o.distance_scale = std::nan("");
  CHECK(usage([&] { trilaterate_map(Fs, anchors, S, id, o); }));
}
