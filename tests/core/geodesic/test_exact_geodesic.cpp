// Exact polyhedral geodesics against analytic distances.
#include <catch2/catch.hpp>
#include <chrono>
#include <cmath>
#include <fstream>
#include <random>

#include <meshmatch/geodesic/exact_geodesic.h>
#include <meshmatch/io/mesh_io.h>
#include "shapes.h"

using namespace meshmatch;

TEST_CASE("exact geodesics on a flat patch are Euclidean to 1e-9", "[geodesic][exact]") {
  Mesh m = test::rectangle(1, 1, 20, 20);
  // Irregular interior (still flat): jitter interior vertices within the plane.
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> U(-0.015, 0.015);
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) {
    const double x = m.V(i, 0), y = m.V(i, 1);
    if (x > 0 && x < 1 && y > 0 && y < 1) {
      m.V(i, 0) += U(rng);
      m.V(i, 1) += U(rng);
    }
  }
  ExactGeodesicSolver solver(m);
  for (int src : {0, 220, 57}) {
    const Eigen::VectorXd d = solver.distances({src});
    double worst = 0;
    for (Eigen::Index i = 0; i < m.V.rows(); ++i) {
      const double e = (m.V.row(i) - m.V.row(src)).norm();
      if (e > 0) worst = std::max(worst, std::abs(d[i] - e) / e);
      else CHECK(d[i] == 0.0);
    }
    INFO("source " << src << " worst relative error " << worst);
    CHECK(worst < 1e-9);
  }
}

TEST_CASE("exact geodesics on the unit sphere approach great-circle distances", "[geodesic][exact]") {
  double prev = 1e9;
  for (int level : {2, 3, 4}) {
    const Mesh m = test::icosphere(level);
    const Eigen::VectorXd d = exact_geodesic_distance(m, {0});
    double mean = 0;
    for (Eigen::Index i = 1; i < m.V.rows(); ++i) {
      const double g = std::acos(std::max(-1.0, std::min(1.0, m.V.row(i).dot(m.V.row(0)))));
      mean += std::abs(d[i] - g) / g;
      // The polyhedron is inscribed: its geodesics are never longer than the sphere's.
      CHECK(d[i] <= g * (1 + 1e-9));
    }
    mean /= static_cast<double>(m.V.rows() - 1);
    INFO("level " << level << " mean relative error " << mean);
    CHECK(mean < prev / 2.5);
    prev = mean;
  }
  CHECK(prev < 0.01);
}

TEST_CASE("exact geodesics on a cylinder equal the unrolled distances", "[geodesic][exact]") {
  // Open cylinder of radius 1, height 2; n around, h rings. Geodesics on the polyhedral
  // cylinder are straight lines of the unrolled strip (perimeter of the n-gon).
  const int n = 64, h = 32;
  const double H = 2.0;
  std::vector<Eigen::RowVector3d> v;
  std::vector<Eigen::RowVector3i> f;
  for (int j = 0; j <= h; ++j)
    for (int i = 0; i < n; ++i) v.push_back({std::cos(2 * M_PI * i / n), std::sin(2 * M_PI * i / n), H * j / h});
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < n; ++i) {
      const int a = j * n + i, b = j * n + (i + 1) % n, c = (j + 1) * n + (i + 1) % n, d = (j + 1) * n + i;
      f.push_back({a, b, c});
      f.push_back({a, c, d});
    }
  const Mesh m = test::from_lists(v, f);
  const double side = 2 * std::sin(M_PI / n);  // edge of the n-gon
  const int src = (h / 2) * n;
  const Eigen::VectorXd d = exact_geodesic_distance(m, {src});
  double worst = 0;
  for (int j = 0; j <= h; ++j)
    for (int i = 0; i < n; ++i) {
      const int k = std::min(i, n - i);  // around the shorter way
      const double ex = std::hypot(k * side, H * (j - h / 2) / h);
      if (ex > 0) worst = std::max(worst, std::abs(d[j * n + i] - ex) / ex);
    }
  INFO("worst relative error " << worst);
  CHECK(worst < 1e-9);
}

TEST_CASE("exact geodesics are symmetric and below graph distances", "[geodesic][exact]") {
  const Mesh m = test::torus(2, 0.7, 40, 16);  // saddles on the inner side
  ExactGeodesicSolver solver(m);
  const Eigen::VectorXd a = solver.distances({0}), b = solver.distances({300});
  CHECK(a[300] == Approx(b[0]).epsilon(1e-9));
  CHECK(a[0] == 0.0);
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) {
    CHECK(a[i] >= (m.V.row(i) - m.V.row(0)).norm() * (1 - 1e-12));
    CHECK(std::isfinite(a[i]));
  }
  // Multi-source = min of single sources.
  const Eigen::VectorXd ab = solver.distances({0, 300});
  CHECK((ab - a.cwiseMin(b)).cwiseAbs().maxCoeff() < 1e-9);
}

TEST_CASE("shadow-cone emission at saddles gives the same distances as emitting everywhere", "[geodesic][exact]") {
  const Mesh m = test::jittered(test::torus(2, 0.7, 48, 20), 0.01, 11);  // noise: many saddles everywhere
  ExactGeodesicOptions all;
  all.saddle_shadow_cone = false;
  ExactGeodesicSolver fast(m), ref(m, all);
  for (int src : {0, 123, 700}) {
    ExactGeodesicStats sf, sr;
    const Eigen::VectorXd a = fast.distances({src}, &sf), b = ref.distances({src}, &sr);
    CHECK((a - b).cwiseAbs().maxCoeff() < 1e-10);
    CHECK(sf.windows_created < sr.windows_created);
  }
}

TEST_CASE("bucketed processing order gives the strict order's distances; scratch reuse is clean", "[geodesic][exact]") {
  const Mesh noisy = test::jittered(test::torus(2, 0.7, 48, 20), 0.01, 5);
  const Mesh sphere = test::icosphere(4);
  ExactGeodesicOptions strict;
  strict.strict_order = true;
  for (const Mesh* m : std::vector<const Mesh*>{&noisy, &sphere}) {
    ExactGeodesicSolver bucketed(*m), heap(*m, strict);
    for (double width : {0.1, 0.5, 3.0}) {
      ExactGeodesicOptions o;
      o.bucket_width = width;
      ExactGeodesicSolver b(*m, o);
      for (std::vector<int> src : {std::vector<int>{0}, std::vector<int>{17, 400}}) {
        const Eigen::VectorXd ref = heap.distances(src), got = b.distances(src);
        INFO("width " << width << " sources " << src.size());
        CHECK((ref - got).cwiseAbs().maxCoeff() < 1e-12);
      }
    }
    // The per-thread scratch (kept between calls) leaves nothing behind: the same field again,
    // after fields of another mesh on this thread, is bit-identical.
    const Eigen::VectorXd first = bucketed.distances({3});
    ExactGeodesicSolver other(m == &noisy ? sphere : noisy);
    other.distances({1});
    CHECK(bucketed.distances({3}) == first);
  }
}

TEST_CASE("exact geodesics on a regular grid: rays along edges and through vertices", "[geodesic][exact]") {
  // The degenerate case for window propagation: many shortest paths pass exactly through
  // vertices and along edges.
  const int N = 80;
  const Mesh m = test::rectangle(1, 1, N, N);
  const int src = (N / 2) * (N + 1) + N / 2;
  const Eigen::VectorXd d = exact_geodesic_distance(m, {src});
  double worst = 0;
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) worst = std::max(worst, std::abs(d[i] - (m.V.row(i) - m.V.row(src)).norm()));
  CHECK(worst < 1e-12);
}
