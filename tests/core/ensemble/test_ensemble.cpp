// The ensemble (thesis ch. 4.3): a synthetic collection with a known low-rank model —
// ellipsoids x = diag(a, b, c) s over the unit sphere s, three independent axes, each meshed
// differently (the sphere's icosphere turned by a random rotation) — started from slid
// correspondences (each shape's parameter turned by a random rotation of up to ~0.5 rad).
// The optimization must recover the model (compactness of 3 modes ≥ 0.99, clearly lower
// before) and bring the correspondences closer to the true ones; deterministic; the model's
// algebra (coefficients reconstruct the shapes, measures monotone) and the projector.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>

#include <meshmatch/ensemble/ensemble.h>
#include <meshmatch/ensemble/ensemble_optimization.h>
#include <meshmatch/ensemble/shape_model.h>
#include <meshmatch/ensemble/surface_projection.h>
#include <meshmatch/util/error.h>
#include "shapes.h"

using namespace meshmatch;

namespace {

struct Synthetic {
  std::vector<Mesh> shapes;
  std::vector<Eigen::Matrix3d> axes;
  std::vector<std::vector<SurfacePoint>> initial;
  Eigen::VectorXd weights;
};

Synthetic ellipsoids(int n, int level, double slide, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0, 1);
  auto rotation = [&](double angle) {
    Eigen::Vector3d axis(g(rng), g(rng), g(rng));
    return Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
  };
  const Mesh S = test::icosphere(level);
  Synthetic s;
  for (int i = 0; i < n; ++i) {
    const Eigen::Matrix3d D = Eigen::Vector3d(1 + 0.25 * g(rng), 0.7 + 0.15 * g(rng), 0.5 + 0.1 * g(rng)).asDiagonal();
    const Eigen::Matrix3d Q = i == 0 ? Eigen::Matrix3d::Identity() : rotation(3.0 * g(rng));  // another meshing
    Mesh m = S;
    for (Eigen::Index v = 0; v < m.V.rows(); ++v) m.V.row(v) = (D * Q * S.V.row(v).transpose().normalized()).transpose();
    s.shapes.push_back(m);
    s.axes.push_back(D);
  }
  s.initial.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const SurfaceProjector P(s.shapes[static_cast<std::size_t>(i)]);
    const Eigen::Matrix3d slid = i == 0 ? Eigen::Matrix3d::Identity() : rotation(slide * std::abs(g(rng)));
    for (Eigen::Index j = 0; j < S.V.rows(); ++j)
      s.initial[static_cast<std::size_t>(i)].push_back(P.project_global(s.axes[static_cast<std::size_t>(i)] * (slid * S.V.row(j).transpose().normalized())));
  }
  s.weights = urshape_weights(s.shapes[0]);
  return s;
}

std::vector<Eigen::MatrixXd> positions(const Synthetic& s, const std::vector<std::vector<SurfacePoint>>& pts) {
  std::vector<Eigen::MatrixXd> X;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const SurfaceProjector P(s.shapes[i]);
    Eigen::MatrixXd x(static_cast<Eigen::Index>(pts[i].size()), 3);
    for (std::size_t j = 0; j < pts[i].size(); ++j) x.row(static_cast<Eigen::Index>(j)) = P.position(pts[i][j]).transpose();
    X.push_back(x);
  }
  return X;
}

// Mean distance of each shape's points to where the true correspondence puts the hub's point
// (x on shape 0 ↦ parameter s = normalize(A_0⁻¹ x) ↦ A_i s on shape i).
double correspondence_error(const Synthetic& s, const std::vector<Eigen::MatrixXd>& X) {
  double e = 0;
  const int n = static_cast<int>(X.size());
  for (int i = 1; i < n; ++i) {
    Eigen::MatrixXd T(X[0].rows(), 3);
    for (Eigen::Index j = 0; j < X[0].rows(); ++j)
      T.row(j) = (s.axes[static_cast<std::size_t>(i)] * (s.axes[0].inverse() * X[0].row(j).transpose()).normalized()).transpose();
    e += weighted_mean_distance(X[static_cast<std::size_t>(i)], T, s.weights) / (n - 1);
  }
  return e;
}

}  // namespace

TEST_CASE("closest_point_on_triangle and the projector: exact on a plane, stays on the surface", "[ensemble]") {
  double b[3];
  const Eigen::Vector3d a(0, 0, 0), c1(1, 0, 0), c2(0, 1, 0);
  CHECK(closest_point_on_triangle(Eigen::Vector3d(0.25, 0.25, 2), a, c1, c2, b) == Approx(4.0));
  CHECK(b[0] == Approx(0.5));
  CHECK(b[1] == Approx(0.25));
  CHECK(closest_point_on_triangle(Eigen::Vector3d(2, -1, 0), a, c1, c2, b) == Approx(2.0));  // nearest corner (1,0,0)
  CHECK(b[1] == Approx(1.0));
  const Mesh grid = test::rectangle(2, 1, 20, 10);
  const SurfaceProjector P(grid);
  SurfacePoint p = P.project_global(Eigen::Vector3d(0.3, 0.2, 0.5));
  CHECK((P.position(p) - Eigen::Vector3d(0.3, 0.2, 0)).norm() < 1e-12);
  // a long step from there: the local search widens until it finds the true closest point
  p = P.project(p, Eigen::Vector3d(1.7, 0.9, -0.3));
  CHECK((P.position(p) - Eigen::Vector3d(1.7, 0.9, 0)).norm() < 1e-12);
}

TEST_CASE("shape model: coefficients reconstruct the shapes; compactness rises to 1; generalization falls", "[ensemble]") {
  const Synthetic s = ellipsoids(6, 2, 0.0, 3);
  const std::vector<Eigen::MatrixXd> X = positions(s, s.initial);
  ShapeModelOptions o;
  o.specificity_samples = 100;
  const ShapeModel M = build_shape_model(X, s.weights, o);
  REQUIRE(M.modes.size() >= 3);
  for (int i = 0; i < 6; ++i) {
    const Eigen::MatrixXd r = model_instance(M, M.coefficients.row(i).transpose());
    CHECK(weighted_mean_distance(r, M.aligned[static_cast<std::size_t>(i)], s.weights) < 1e-9);
  }
  for (std::size_t d = 1; d < M.compactness.size(); ++d) {
    CHECK(M.compactness[d] >= M.compactness[d - 1] - 1e-12);
    CHECK(M.generalization[d] <= M.generalization[d - 1] + 1e-9);
  }
  CHECK(M.compactness.back() == Approx(1.0));
  CHECK(M.compactness[2] > 0.999);  // true correspondences: exactly three modes (up to the meshing)
  // modes are orthonormal in the weighted inner product
  for (std::size_t a = 0; a < M.modes.size(); ++a)
    for (std::size_t b = 0; b < M.modes.size(); ++b) {
      const double d = (M.modes[a].cwiseProduct(M.modes[b]).rowwise().sum().array() * M.weights.array()).sum();
      CHECK(d == Approx(a == b ? 1.0 : 0.0).margin(1e-9));
    }
  CHECK_THROWS_AS(build_shape_model({X[0]}, s.weights), Error);
}

TEST_CASE("generalized Procrustes: rigid copies are brought onto the first; the model's alignment, on any thread count", "[ensemble]") {
  const Synthetic s = ellipsoids(5, 2, 0.0, 11);
  const Eigen::MatrixXd base = positions(s, s.initial)[0];
  std::mt19937 rng(5);
  std::normal_distribution<double> g(0, 1);
  std::vector<Eigen::MatrixXd> X;
  std::vector<Eigen::Matrix3d> Q;
  for (int i = 0; i < 5; ++i) {  // shape i = (Q_i x + t_i) for the same x
    const Eigen::Matrix3d q = i == 0 ? Eigen::Matrix3d::Identity()
                                     : Eigen::AngleAxisd(2.0 * g(rng), Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized()).toRotationMatrix();
    const Eigen::Vector3d t = i == 0 ? Eigen::Vector3d::Zero() : Eigen::Vector3d(g(rng), g(rng), g(rng));
    X.push_back((base * q.transpose()).rowwise() + t.transpose());
    Q.push_back(q);
  }
  const ProcrustesAlignment A = generalized_procrustes(X, s.weights, 10, 2);
  for (int i = 0; i < 5; ++i) {
    CHECK(weighted_mean_distance(A.aligned[static_cast<std::size_t>(i)], base, s.weights / s.weights.sum()) < 1e-9);
    CHECK((A.rotation[static_cast<std::size_t>(i)] * Q[static_cast<std::size_t>(i)] - Eigen::Matrix3d::Identity()).norm() < 1e-9);
  }
  // the same bits on one thread, and as the first step of build_shape_model
  const ProcrustesAlignment one = generalized_procrustes(X, s.weights, 10, 1);
  ShapeModelOptions o;
  o.measures = false;
  const ShapeModel M = build_shape_model(X, s.weights, o);
  for (std::size_t i = 0; i < 5; ++i) {
    CHECK((one.aligned[i] - A.aligned[i]).cwiseAbs().maxCoeff() == 0.0);
    CHECK((M.aligned[i] - A.aligned[i]).cwiseAbs().maxCoeff() == 0.0);
    CHECK((M.rotation[i] - A.rotation[i]).cwiseAbs().maxCoeff() == 0.0);
    CHECK((M.translation[i] - A.translation[i]).cwiseAbs().maxCoeff() == 0.0);
  }
  CHECK_THROWS_AS(generalized_procrustes({X[0]}, s.weights), Error);
  CHECK_THROWS_AS(generalized_procrustes(X, Eigen::VectorXd::Zero(s.weights.size())), Error);
  CHECK_THROWS_AS(generalized_procrustes({X[0], X[1].topRows(10)}, s.weights), Error);
}

TEST_CASE("ensemble optimization recovers a known three-mode model from slid correspondences", "[ensemble]") {
  const Synthetic s = ellipsoids(10, 3, 0.3, 7);
  ShapeModelOptions mo;
  mo.specificity_samples = 200;
  const std::vector<Eigen::MatrixXd> X0 = positions(s, s.initial);
  const ShapeModel before = build_shape_model(X0, s.weights, mo);
  EnsembleOptions eo;
  const EnsembleResult r = optimize_ensemble(s.shapes, s.shapes[0], s.initial, s.weights, eo);
  const ShapeModel after = build_shape_model(r.positions, s.weights, mo);
  INFO("compactness(3) before " << before.compactness[2] << ", after " << after.compactness[2]);
  CHECK(before.compactness[2] < 0.97);
  CHECK(after.compactness[2] >= 0.99);
  const double e0 = correspondence_error(s, X0), e1 = correspondence_error(s, r.positions);
  INFO("correspondence error before " << e0 << ", after " << e1);
  CHECK(e1 < 0.7 * e0);
  CHECK(after.generalization[2] < 0.5 * before.generalization[2]);
  CHECK(after.specificity[2] < before.specificity[2]);
  // the energy (at the final δ) went down
  CHECK(r.energy.back() < r.energy.front());
  // every point is on its surface
  for (std::size_t i = 0; i < s.shapes.size(); ++i) {
    const SurfaceProjector P(s.shapes[i]);
    for (Eigen::Index j = 0; j < r.positions[i].rows(); ++j) {
      const SurfacePoint& p = r.points[i][static_cast<std::size_t>(j)];
      REQUIRE(p.face >= 0);
      CHECK(std::abs(p.b[0] + p.b[1] + p.b[2] - 1) < 1e-9);
      CHECK((P.position(p) - r.positions[i].row(j).transpose()).norm() < 1e-12);
    }
  }
  // deterministic, and the same on one thread as on two (the per-shape work in parallel, every
  // sum over the shapes in shape order)
  eo.threads = 1;
  const EnsembleResult again = optimize_ensemble(s.shapes, s.shapes[0], s.initial, s.weights, eo);
  for (std::size_t i = 0; i < s.shapes.size(); ++i) CHECK((again.positions[i] - r.positions[i]).cwiseAbs().maxCoeff() == 0.0);
  CHECK(again.energy == r.energy);
  eo.threads = 2;
  const EnsembleResult two = optimize_ensemble(s.shapes, s.shapes[0], s.initial, s.weights, eo);
  for (std::size_t i = 0; i < s.shapes.size(); ++i) CHECK((two.positions[i] - r.positions[i]).cwiseAbs().maxCoeff() == 0.0);
  CHECK(two.energy == r.energy);
}

TEST_CASE("ensemble maps go through the urshape: a → b → a returns near the start; bad input is typed", "[ensemble]") {
  const Synthetic s = ellipsoids(4, 2, 0.2, 11);
  EnsembleModel E;
  E.hub = 0;
  E.urshape = s.shapes[0];
  E.points = s.initial;
  std::vector<SurfacePoint> ab, ba;
  std::vector<int> vab, vba;
  ensemble_map(E, s.shapes, 1, 2, ab, vab);
  REQUIRE(ab.size() == static_cast<std::size_t>(s.shapes[1].V.rows()));
  // map each vertex of 1 to 2 and back through the same deformed urshapes
  ensemble_map(E, s.shapes, 2, 1, ba, vba);
  const SurfaceProjector P1(s.shapes[1]);
  double cycle = 0;
  for (Eigen::Index v = 0; v < s.shapes[1].V.rows(); ++v)
    cycle += (s.shapes[1].V.row(vba[static_cast<std::size_t>(vab[static_cast<std::size_t>(v)])]) - s.shapes[1].V.row(v)).norm();
  cycle /= static_cast<double>(s.shapes[1].V.rows());
  CHECK(cycle < 0.1);  // the mean edge length of these meshes is ~0.2
  // fewer than three inputs, a bad hub, given maps of the wrong size
  EnsembleBuildOptions o;
  CHECK_THROWS_AS(build_ensemble({s.shapes[0], s.shapes[1]}, o), Error);
  o.hub = 7;
  CHECK_THROWS_AS(build_ensemble({s.shapes[0], s.shapes[1], s.shapes[2]}, o), Error);
  o.hub = 0;
  std::vector<std::vector<SurfacePoint>> given(3);
  given[1] = s.initial[1];
  given[2] = std::vector<SurfacePoint>(3);
  CHECK_THROWS_AS(build_ensemble({s.shapes[0], s.shapes[1], s.shapes[2]}, o, &given), Error);
}

TEST_CASE("ensemble: the matched pairs — the hub's, the ring's with sync_neighbours, or every pair", "[ensemble]") {
  EnsembleBuildOptions o;
  o.hub = 0;
  CHECK(o.sync_neighbours == 4);  // the default: 7 + 7 · 2
  CHECK(ensemble_match_pairs(8, o).size() == 21);
  o.sync_neighbours = 0;  // the hub's matches only
  CHECK(ensemble_match_pairs(8, o).size() == 7);
  o.sync_neighbours = 4;
  const auto p = ensemble_match_pairs(8, o);
  CHECK(p.size() == 21);
  std::set<std::pair<int, int>> seen(p.begin(), p.end());
  CHECK(seen.size() == p.size());
  CHECK(seen.count({0, 5}) == 1);
  CHECK(seen.count({1, 3}) == 1);  // two apart in the ring 1 … 7
  CHECK(seen.count({1, 7}) == 1);  // across its end
  CHECK(seen.count({1, 6}) == 1);
  CHECK(seen.count({1, 4}) == 0);  // three apart
  o.sync_neighbours = 2;
  CHECK(ensemble_match_pairs(8, o).size() == 14);
  o.sync_neighbours = 6;  // N − 2: every pair
  CHECK(ensemble_match_pairs(8, o).size() == 28);
  o.hub = 3;  // the ring skips the hub: 0 1 2 4 5 6 7
  o.sync_neighbours = 2;
  const auto q = ensemble_match_pairs(8, o);
  CHECK(q.size() == 14);
  CHECK(std::count(q.begin(), q.end(), std::make_pair(2, 4)) == 1);
  o.synchronize.rounds = 0;  // nothing to synchronize: the hub's matches only
  CHECK(ensemble_match_pairs(8, o).size() == 7);
  o.hub = -1;
  CHECK(ensemble_match_pairs(8, o).size() == 28);
}

TEST_CASE("ensemble: the ring's matches on simplified copies, and the keep distance that goes with them", "[ensemble]") {
  EnsembleBuildOptions o;
  o.hub = 2;
  o.sync_neighbours = 4;
  MatchOptions mo;
  mo.max_vertices = 50000;
  mo.threads = 1;  // (as a batch sets it: kept)
  CHECK(o.ring_max_vertices == 2000);
  CHECK(ensemble_pair_match_options(o, mo, 2, 5).max_vertices == 50000);  // the hub's pairs as given
  CHECK(ensemble_pair_match_options(o, mo, 0, 2).max_vertices == 50000);
  const MatchOptions r = ensemble_pair_match_options(o, mo, 0, 1);  // a ring pair
  CHECK(r.max_vertices == 2000);
  CHECK(r.threads == 1);
  mo.max_vertices = 0;  // never simplify the hub's: the ring still at 2000
  CHECK(ensemble_pair_match_options(o, mo, 3, 4).max_vertices == 2000);
  mo.max_vertices = 1500;  // already smaller: kept
  CHECK(ensemble_pair_match_options(o, mo, 3, 4).max_vertices == 1500);
  o.ring_max_vertices = 0;  // the ring like the hub's pairs
  CHECK(ensemble_pair_match_options(o, mo, 3, 4).max_vertices == 1500);
  o.hub = -1;  // every pair matched alike
  o.ring_max_vertices = 2000;
  mo.max_vertices = 50000;
  CHECK(ensemble_pair_match_options(o, mo, 3, 4).max_vertices == 50000);

  // keep distance: two mean edges of a unit-area copy of ring_max_vertices vertices
  // (2V faces of area 1 / 2V, equilateral: edge² = 4 / (√3 · 2V))
  o.hub = 0;
  CHECK(ensemble_synchronization_options(o).keep_direct_within == Approx(2 * std::sqrt(4.0 / (std::sqrt(3.0) * 4000.0))));
  CHECK(ensemble_synchronization_options(o).keep_direct_within == Approx(0.048).margin(0.001));
  o.synchronize.keep_direct_within = 0.2;  // a larger one asked for: kept
  CHECK(ensemble_synchronization_options(o).keep_direct_within == 0.2);
  o.synchronize.keep_direct_within = 0;
  o.ring_max_vertices = 0;  // no simplified ring: as given
  CHECK(ensemble_synchronization_options(o).keep_direct_within == 0);
  o.ring_max_vertices = 2000;
  o.sync_neighbours = 0;  // no ring at all
  CHECK(ensemble_synchronization_options(o).keep_direct_within == 0);
  o.hub = -1;  // every pair at full resolution
  CHECK(ensemble_synchronization_options(o).keep_direct_within == 0);

  // typed errors
  EnsembleBuildOptions bad;
  bad.ring_max_vertices = -1;
  const std::vector<Mesh> three(3, test::icosphere(1));
  try {
    build_ensemble(three, bad);
    FAIL("no error");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::Usage);
  }
}
