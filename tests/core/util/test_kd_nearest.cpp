// The seeded k-d tree query (core/src/util/kd_nearest.h, used by Green's alignment and the
// trilateration): against a brute-force scan that sums each squared distance as nanoflann does,
// whatever the seed (none, random, the answer itself, a near miss); of rows at exactly the
// seed's distance the seed is kept.
#include <catch2/catch.hpp>

#include <limits>
#include <random>
#include <vector>

#include "util/kd_nearest.h"

using meshmatch::detail::kd_nearest;
using meshmatch::detail::KdRowMatrix;
using meshmatch::detail::KdTree;

namespace {

// nanoflann's L2 sum: groups of four, then the rest.
double nanoflann_distance(const double* q, const double* x, Eigen::Index dim) {
  double r = 0;
  Eigen::Index d = 0;
  for (; d + 3 < dim; d += 4) {
    const double e0 = q[d] - x[d], e1 = q[d + 1] - x[d + 1], e2 = q[d + 2] - x[d + 2], e3 = q[d + 3] - x[d + 3];
    r += e0 * e0 + e1 * e1 + e2 * e2 + e3 * e3;
  }
  for (; d < dim; ++d) r += (q[d] - x[d]) * (q[d] - x[d]);
  return r;
}

// The smallest distance and every row attaining it.
std::pair<double, std::vector<Eigen::Index>> brute(const KdRowMatrix& data, const double* q) {
  double best = std::numeric_limits<double>::infinity();
  std::vector<Eigen::Index> arg;
  for (Eigen::Index p = 0; p < data.rows(); ++p) {
    const double r = nanoflann_distance(q, data.row(p).data(), data.cols());
    if (r < best) best = r, arg.clear();
    if (r == best) arg.push_back(p);
  }
  return {best, arg};
}

}  // namespace

TEST_CASE("kd_nearest: the exact nearest row whatever the seed", "[util][kd]") {
  std::mt19937 rng(7);
  for (int dim : {3, 7, 19}) {
    INFO("dim " << dim);
    // Decaying scales, like a spectral embedding's coordinates.
    KdRowMatrix data(1500, dim), queries(300, dim);
    std::normal_distribution<double> g(0.0, 1.0);
    for (Eigen::Index r = 0; r < data.rows(); ++r)
      for (int c = 0; c < dim; ++c) data(r, c) = g(rng) / (1.0 + c);
    for (Eigen::Index r = 0; r < queries.rows(); ++r)
      for (int c = 0; c < dim; ++c) queries(r, c) = g(rng) / (1.0 + c);
    const KdTree tree(static_cast<std::size_t>(dim), std::cref(data), 10);
    std::uniform_int_distribution<Eigen::Index> any(0, data.rows() - 1);
    for (Eigen::Index i = 0; i < queries.rows(); ++i) {
      const double* q = queries.row(i).data();
      const auto [best, arg] = brute(data, q);
      REQUIRE(arg.size() == 1);  // (no ties in random data)
      // The seeds: none, a random row, the answer, and the answer's nearest other row.
      Eigen::Index near_miss = arg[0] == 0 ? 1 : 0;
      double nd = std::numeric_limits<double>::infinity();
      for (Eigen::Index p = 0; p < data.rows(); ++p) {
        const double r = nanoflann_distance(data.row(arg[0]).data(), data.row(p).data(), dim);
        if (p != arg[0] && r < nd) nd = r, near_miss = p;
      }
      for (Eigen::Index seed : {Eigen::Index{-1}, any(rng), arg[0], near_miss}) {
        double d = -1;
        CHECK(kd_nearest(tree, q, seed, &d) == arg[0]);
        CHECK(d == best);
      }
    }
  }
}

TEST_CASE("kd_nearest: of rows at exactly the seed's distance the seed is kept", "[util][kd]") {
  // Rows 0 … 99 random, then each of them again (rows 100 … 199): every query's nearest row is
  // tied with its copy.
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  KdRowMatrix data(200, 5);
  for (Eigen::Index r = 0; r < 100; ++r)
    for (int c = 0; c < 5; ++c) data(r, c) = data(r + 100, c) = u(rng);
  const KdTree tree(5, std::cref(data), 4);
  for (int i = 0; i < 50; ++i) {
    double q[5];
    for (double& x : q) x = u(rng);
    const auto [best, arg] = brute(data, q);
    REQUIRE(arg.size() == 2);
    for (Eigen::Index seed : arg) {
      double d = -1;
      CHECK(kd_nearest(tree, q, seed, &d) == seed);
      CHECK(d == best);
    }
    // Unseeded: one of the two.
    const Eigen::Index free = kd_nearest(tree, q, -1);
    CHECK((free == arg[0] || free == arg[1]));
  }
}
