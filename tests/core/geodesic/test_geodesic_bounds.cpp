// Landmark bounds (thesis ch. 3): invariants that must hold for exact fields, and Theorem 8.
#include <catch2/catch.hpp>
#include <random>

#include <meshmatch/geodesic/exact_geodesic.h>
#include <meshmatch/geodesic/geodesic_bounds.h>
#include "shapes.h"

using namespace meshmatch;

namespace {
struct Fixture {
  Mesh mesh;
  GeodesicFieldSolver solver;
  GeodesicBounds bounds;
  Fixture(Mesh m, int k)
      : mesh(std::move(m)),
        solver(mesh, [] {
          GeodesicFieldOptions o;
          o.method = FieldMethod::Exact;
          return o;
        }()),
        bounds(landmark_bounds(solver, [k] {
                 LandmarkOptions o;
                 o.count = k;
                 o.seed = 7;
                 return o;
               }()).bounds) {}
};
}  // namespace

TEST_CASE("exact landmark fields: d_min ≤ d ≤ d_max, exact at landmarks, gap ≤ 2 min landmark distance", "[bounds]") {
  const Mesh m = test::jittered(test::torus(2, 0.7, 48, 20), 0.01, 5);
  Fixture fx(m, 24);
  const GeodesicBounds& B = fx.bounds;
  REQUIRE(B.num_landmarks() == 24);
  // Farthest-point sampling: landmarks are distinct.
  std::vector<int> lm = B.landmarks();
  std::sort(lm.begin(), lm.end());
  CHECK(std::unique(lm.begin(), lm.end()) == lm.end());

  const int n = static_cast<int>(m.V.rows());
  std::mt19937 rng(6);  // the query pairs
  std::uniform_int_distribution<int> U(0, n - 1);
  const float ftol = 1e-5f;  // float32 storage
  int checked = 0;
  for (int s = 0; s < 40; ++s) {
    const int p = U(rng);
    const Eigen::VectorXd d = fx.solver.field({p});  // ground truth from p
    for (int t = 0; t < 100; ++t) {
      const int q = U(rng);
      const GeodesicBound b = B.bound(p, q);
      const float scale = static_cast<float>(std::max(1.0, d[q]));
      CHECK(b.lower <= d[q] + ftol * scale);
      CHECK(b.upper >= d[q] - ftol * scale);
      // Eq. 3.13: e_max + e_min = d_max − d_min ≤ 2·min over landmarks r and z ∈ {p,q} of d(z,r).
      float closest = std::numeric_limits<float>::infinity();
      for (int j = 0; j < B.num_landmarks(); ++j) closest = std::min({closest, B.row(p)[j], B.row(q)[j]});
      CHECK(b.upper - b.lower <= 2 * closest + ftol * scale);
      CHECK(b.lower == Approx(B.lower(p, q)));
      CHECK(b.upper == Approx(B.upper(p, q)));
      ++checked;
    }
  }
  CHECK(checked == 4000);
  // Eq. 3.12: exact at the landmarks.
  for (int j = 0; j < 5; ++j) {
    const int r = B.landmarks()[static_cast<std::size_t>(j)];
    const Eigen::VectorXd d = fx.solver.field({r});
    for (int q = 0; q < n; q += 17) {
      CHECK(B.lower(r, q) == Approx(d[q]).margin(1e-5));
      CHECK(B.upper(r, q) == Approx(d[q]).margin(1e-5));
    }
  }
}

TEST_CASE("d_min is a pseudo-metric: symmetric, triangle inequality; d_max symmetric", "[bounds]") {
  Fixture fx(test::icosphere(3), 16);
  const GeodesicBounds& B = fx.bounds;
  std::mt19937 rng(9);
  std::uniform_int_distribution<int> U(0, B.num_vertices() - 1);
  for (int t = 0; t < 3000; ++t) {
    const int p = U(rng), q = U(rng), r = U(rng);
    CHECK(B.lower(p, q) == B.lower(q, p));
    CHECK(B.upper(p, q) == B.upper(q, p));
    CHECK(B.lower(p, p) == 0.0f);
    CHECK(B.lower(p, q) <= B.lower(p, r) + B.lower(r, q) + 1e-6f);
  }
}

TEST_CASE("Theorem 8 on the non-metric 1-2-4 triangle of §3.3.1", "[bounds]") {
  // Three landmarks with 'distances' 1, 2, 4 (violating the triangle inequality), as
  // distance fields over the three points themselves.
  Eigen::MatrixXd F(3, 3);
  F << 0, 1, 2,  //
      1, 0, 4,   //
      2, 4, 0;
  const GeodesicBounds B({0, 1, 2}, F);
  // The thesis: on the edges of length 1, 2, 4 (01, 02, 12) d_min is 2, 3, 4 and d_max 1, 2, 3.
  CHECK(B.lower(0, 1) == 2.0f);
  CHECK(B.lower(0, 2) == 3.0f);
  CHECK(B.lower(1, 2) == 4.0f);
  CHECK(B.upper(0, 1) == 1.0f);
  CHECK(B.upper(0, 2) == 2.0f);
  CHECK(B.upper(1, 2) == 3.0f);
  // d_min satisfies the triangle inequality although the input does not; d_max ≤ d_min
  // everywhere, since every edge violated it.
  CHECK(B.lower(1, 2) <= B.lower(1, 0) + B.lower(0, 2));
  for (auto [p, q] : {std::pair{0, 1}, {0, 2}, {1, 2}}) CHECK(B.upper(p, q) <= B.lower(p, q));
  // Eq. 3.22: d_max(r,·) ≤ d_r(·) ≤ d_min(r,·) at the landmarks.
  for (int r = 0; r < 3; ++r)
    for (int q = 0; q < 3; ++q) {
      CHECK(B.upper(r, q) <= F(q, r));
      CHECK(F(q, r) <= B.lower(r, q));
    }
}

TEST_CASE("surface points interpolate landmark distances; bounds still bracket", "[bounds]") {
  Fixture fx(test::rectangle(1, 1, 16, 16), 12);
  const GeodesicBounds& B = fx.bounds;
  SurfacePoint a, b;
  a.face = 10;
  a.b[0] = 0.2; a.b[1] = 0.3; a.b[2] = 0.5;
  b.face = 400;
  b.b[0] = 0.6; b.b[1] = 0.1; b.b[2] = 0.3;
  const std::vector<float> ra = B.point_row(fx.mesh, a), rb = B.point_row(fx.mesh, b);
  Eigen::RowVector3d pa = Eigen::RowVector3d::Zero(), pb = Eigen::RowVector3d::Zero();
  for (int c = 0; c < 3; ++c) {
    pa += a.b[c] * fx.mesh.V.row(fx.mesh.F(a.face, c));
    pb += b.b[c] * fx.mesh.V.row(fx.mesh.F(b.face, c));
  }
  const double truth = (pa - pb).norm();  // flat square, convex: Euclidean
  const GeodesicBound g = B.bound(ra.data(), rb.data());
  // Linear interpolation of a distance field inside a face is a lower estimate of the
  // (concave-in-face) planar distance, hence the small slack.
  CHECK(g.lower <= truth + 0.02);
  CHECK(g.upper >= truth - 0.02);
  Eigen::MatrixXf lo, up;
  B.all_pairs({0, 5, 100, 200}, lo, up);
  CHECK(lo(1, 2) == B.lower(5, 100));
  CHECK(up(3, 0) == B.upper(200, 0));
  CHECK(lo(2, 2) == 0.0f);
}
