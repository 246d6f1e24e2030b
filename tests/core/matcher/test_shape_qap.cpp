// Shape-matching QAPs (thesis §6.4.2): feature points, the isometry QAP (Eq. 6.24), PMF.
#include <catch2/catch.hpp>

#include "skip.h"
#include <algorithm>
#include <fstream>
#include <limits>
#include <numeric>
#include <random>

#include <meshmatch/util/error.h>
#include <meshmatch/io/mesh_io.h>
#include <meshmatch/qap/qap_problem.h>
#include <meshmatch/matcher/shape_qap.h>
#include "shapes.h"

using namespace meshmatch;

namespace {
// Brute force over all permutations (n ≤ 8).
std::vector<int> brute_force(const QapProblem& P) {
  std::vector<int> p(static_cast<std::size_t>(P.n)), best;
  std::iota(p.begin(), p.end(), 0);
  double bc = std::numeric_limits<double>::infinity();
  do {
    const double c = qap_cost(P, p);
    if (c < bc) bc = c, best = p;
  } while (std::next_permutation(p.begin(), p.end()));
  return best;
}
}  // namespace

TEST_CASE("isometry QAP: an isometric copy is matched by its true permutation (cost 0)", "[shapeqap]") {
  // Points on a torus with exact distances; the target is a shuffled copy.
  std::mt19937 rng(4);
  const int n = 7;
  Eigen::MatrixXd P(n, 3);
  for (int i = 0; i < n; ++i) P.row(i) = Eigen::RowVector3d::Random() * 3;
  Eigen::MatrixXd D(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) D(i, j) = (P.row(i) - P.row(j)).norm();
  std::vector<int> perm(n);
  std::iota(perm.begin(), perm.end(), 0);
  std::shuffle(perm.begin(), perm.end(), rng);
  Eigen::MatrixXd Dt(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) Dt(perm[static_cast<std::size_t>(i)], perm[static_cast<std::size_t>(j)]) = D(i, j);
  const QapProblem Q = isometry_qap(D, Dt);
  CHECK(qap_cost(Q, perm) == Approx(0.0).margin(1e-12));
  CHECK(brute_force(Q) == perm);
  // Points on different components (infinite geodesic distance): a typed error, not a NaN cost.
  Eigen::MatrixXd Dinf = Dt;
  Dinf(0, 1) = Dinf(1, 0) = std::numeric_limits<double>::infinity();
  CHECK_THROWS_AS(isometry_qap(D, Dinf), Error);
  try {
    isometry_qap(D, Dinf);
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::InvalidMesh);
  }
}

TEST_CASE("feature points are extremal and spread; PMF grows seeds into the true matching", "[shapeqap][shared]") {
  const std::string dir = std::string(MESHMATCH_SHARED_DATA) + "/faust_reg_6890/";
  MESHMATCH_SKIP_IF(!std::ifstream(dir + "tr_reg_000.off"), "../shared/data not present: skipped");
  const Mesh a = read_mesh_file(dir + "tr_reg_000.off"), b = read_mesh_file(dir + "tr_reg_012.off");
  const GeodesicFieldSolver sa(a), sb(b);
  LandmarkOptions lo;
  lo.count = 64;
  const GeodesicBounds ba = landmark_bounds(sa, lo).bounds, bb = landmark_bounds(sb, lo).bounds;
  FeaturePointOptions fo;
  fo.count = 10;
  const std::vector<int> fa = shape_feature_points(ba, fo), fb = shape_feature_points(bb, fo);
  REQUIRE(fa.size() == 10);
  // Same subject class, same vertex order: most extremal points of one pose lie close to those
  // of the other (within 5 % of the diameter).
  double diameter = 0;
  for (int j = 0; j < ba.num_landmarks(); ++j)
    for (int v = 0; v < ba.num_vertices(); v += 97) diameter = std::max(diameter, static_cast<double>(ba.row(v)[j]));
  int close = 0;
  for (int v : fa) {
    double best = 1e30;
    for (int u : fb) best = std::min(best, static_cast<double>(ba.lower(v, u)));
    close += best < 0.05 * diameter;
  }
  CHECK(close >= 6);
  // PMF from 8 seeds recovers a 200-point matching (targets = the same vertices, shuffled).
  LandmarkOptions l2;
  l2.count = 200;
  const std::vector<int> S = landmark_bounds(sa, l2).bounds.landmarks();
  std::vector<int> T = S;
  std::shuffle(T.begin(), T.end(), std::mt19937(3));
  std::vector<int> pos(static_cast<std::size_t>(b.V.rows()), -1);
  for (int i = 0; i < 200; ++i) pos[static_cast<std::size_t>(T[static_cast<std::size_t>(i)])] = i;
  std::vector<std::pair<int, int>> seeds;
  for (int i = 0; i < 8; ++i) seeds.emplace_back(i * 25, pos[static_cast<std::size_t>(S[static_cast<std::size_t>(i * 25)])]);
  const PmfResult r = product_manifold_filter(point_distances(ba, S), point_distances(bb, T), seeds);
  int ok = 0;
  for (int i = 0; i < 200; ++i) ok += T[static_cast<std::size_t>(r.match[static_cast<std::size_t>(i)])] == S[static_cast<std::size_t>(i)];
  INFO("PMF correct " << ok << " / 200 after " << r.iterations << " iterations");
  CHECK(ok >= 190);
  // Theorem 23: the result is a stationary point of (PMF-LP'): one more LP step keeps it.
  CHECK(r.converged);
  std::vector<std::pair<int, int>> all;
  for (int i = 0; i < 200; ++i) all.emplace_back(i, r.match[static_cast<std::size_t>(i)]);
  PmfOptions once;
  once.anneal_steps = 1;
  once.sigma_start_fraction = 0;  // start at the final σ
  once.max_iterations = 2;
  const PmfResult again = product_manifold_filter(point_distances(ba, S), point_distances(bb, T), all, once);
  CHECK(again.match == r.match);
}

TEST_CASE("partial isometry QAM: the look-ahead cut keeps the plain search's k best, with fewer nodes", "[shapeqap]") {
  // 3D points: the target holds a noisy, permuted copy of 8 of the 9 source points plus 4
  // unrelated ones (the matcher's shape: a few source features, more target candidates).
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> U(0, 1);
  std::normal_distribution<double> N(0, 0.02);
  const int n = 9, m = 12;
  std::vector<Eigen::Vector3d> ps(n), pt(m);
  for (auto& p : ps) p = {U(rng), U(rng), U(rng)};
  std::vector<int> slots(m);
  std::iota(slots.begin(), slots.end(), 0);
  std::shuffle(slots.begin(), slots.end(), rng);
  for (int i = 0; i < 8; ++i) pt[static_cast<std::size_t>(slots[static_cast<std::size_t>(i)])] = ps[static_cast<std::size_t>(i)] + Eigen::Vector3d(N(rng), N(rng), N(rng));
  for (int i = 8; i < m; ++i) pt[static_cast<std::size_t>(slots[static_cast<std::size_t>(i)])] = {U(rng), U(rng), U(rng)};
  Eigen::MatrixXd Ds(n, n), Dt(m, m);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) Ds(i, j) = (ps[i] - ps[j]).norm();
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < m; ++j) Dt(i, j) = (pt[i] - pt[j]).norm();
  for (int pairs : {6, 9}) {  // with skipped source points, and every source point matched
    IsometryQamOptions cut, plain;
    cut.pairs = plain.pairs = pairs;
    cut.k_best = plain.k_best = 60;
    plain.look_ahead = false;
    const IsometryQamResult a = isometry_qam(Ds, Dt, cut), b = isometry_qam(Ds, Dt, plain);
    INFO("pairs " << pairs << ": nodes " << a.nodes << " with the cut, " << b.nodes << " without");
    REQUIRE(a.complete);
    REQUIRE(b.complete);
    REQUIRE(a.best.size() == b.best.size());
    for (std::size_t i = 0; i < a.best.size(); ++i) {
      CHECK(a.best[i].cost == b.best[i].cost);  // summed the same way: bit-identical
      CHECK(a.best[i].pairs == b.best[i].pairs);
    }
    CHECK(a.lower_bound == b.lower_bound);
    CHECK(a.nodes * 3 < b.nodes);
    // With 6 pairs the optimum is 6 of the 8 planted pairs (with 9 the source outlier, which
    // has to be matched, pulls a true pair away).
    if (pairs == 6)
      for (const auto& [p, q] : a.best[0].pairs) {
        CHECK(p < 8);
        CHECK(q == slots[static_cast<std::size_t>(p)]);
      }
  }
}

TEST_CASE("partial isometry QAM: exact k best against brute force over all partial matchings", "[shapeqap]") {
  // Random planar point sets: the target holds a noisy, permuted copy of 5 of the 6 source
  // points plus 2 unrelated ones, so the best 4-pair matching must avoid the outliers.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(0, 1);
  std::normal_distribution<double> N(0, 0.01);
  const int n = 6, m = 7, k = 4;
  std::vector<Eigen::Vector2d> ps(n), pt(m);
  for (auto& p : ps) p = {U(rng), U(rng)};
  const std::vector<int> image = {3, 0, 6, 1, 5};  // source i < 5 → target image[i]; source 5 has no partner
  for (int i = 0; i < 5; ++i) pt[static_cast<std::size_t>(image[static_cast<std::size_t>(i)])] = ps[static_cast<std::size_t>(i)] + Eigen::Vector2d(N(rng), N(rng));
  pt[2] = {U(rng), U(rng)};
  pt[4] = {U(rng), U(rng)};
  Eigen::MatrixXd Ds(n, n), Dt(m, m);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) Ds(i, j) = (ps[i] - ps[j]).norm();
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < m; ++j) Dt(i, j) = (pt[i] - pt[j]).norm();
  IsometryQamOptions o;
  o.pairs = k;
  o.k_best = 25;
  const IsometryQamResult r = isometry_qam(Ds, Dt, o);
  REQUIRE(r.complete);
  REQUIRE(r.best.size() == 25);
  // Brute force: every k-subset of source points, every injective assignment.
  const double s2 = r.sigma * r.sigma;
  std::vector<double> all;
  std::vector<int> sub(static_cast<std::size_t>(n), 0);
  std::fill(sub.begin(), sub.begin() + k, 1);
  std::sort(sub.begin(), sub.end());
  do {
    std::vector<int> src;
    for (int i = 0; i < n; ++i)
      if (sub[static_cast<std::size_t>(i)]) src.push_back(i);
    std::vector<int> tg(static_cast<std::size_t>(m));
    std::iota(tg.begin(), tg.end(), 0);
    // injective maps src → targets: permutations of the targets, first k entries, deduplicated
    std::vector<std::vector<int>> seen;
    do {
      std::vector<int> head(tg.begin(), tg.begin() + k);
      if (!seen.empty() && seen.back() == head) continue;
      seen.push_back(head);
      double c = 0;
      for (int a = 0; a < k; ++a)
        for (int b = 0; b < k; ++b)
          if (a != b) {
            const double e = Ds(src[a], src[b]) - Dt(head[a], head[b]);
            c += 1 - std::exp(-e * e / s2);
          }
      all.push_back(c);
    } while (std::next_permutation(tg.begin(), tg.end()));
  } while (std::next_permutation(sub.begin(), sub.end()));
  std::sort(all.begin(), all.end());
  for (int i = 0; i < 25; ++i) REQUIRE(r.best[static_cast<std::size_t>(i)].cost == Approx(all[static_cast<std::size_t>(i)]).margin(1e-9));
  REQUIRE(r.lower_bound == Approx(all[0]).margin(1e-12));
  // The optimum matches 4 of the 5 true pairs and neither the source outlier nor the target ones.
  for (const auto& [p, q] : r.best[0].pairs) {
    REQUIRE(p < 5);
    REQUIRE(q == image[static_cast<std::size_t>(p)]);
  }
  // Usage errors.
  o.pairs = 7;
  REQUIRE_THROWS_AS(isometry_qam(Ds, Dt, o), Error);
}
