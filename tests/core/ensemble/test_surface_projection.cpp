// SurfaceProjector::project (core/include/meshmatch/ensemble/surface_projection.h): the closest
// point near where a point was. It skips faces whose bounding sphere lies beyond the best point
// so far; this checks that the skipped faces never held the closest point.
#include <catch2/catch.hpp>

#include <limits>
#include <random>

#include <meshmatch/ensemble/surface_projection.h>
#include "../shapes.h"

using namespace meshmatch;

TEST_CASE("surface projection: the closest point of the whole mesh, for points moved a little", "[ensemble][projection]") {
  const Mesh M = test::jittered(test::icosphere(4), 0.004, 7);  // 2 562 vertices, uneven faces
  const SurfaceProjector P(M);
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> face(0, static_cast<int>(M.F.rows()) - 1);
  std::normal_distribution<double> step(0.0, 0.02);  // about half a mean edge
  int exact = 0, trials = 400;
  for (int t = 0; t < trials; ++t) {
    SurfacePoint from;
    from.face = face(rng);
    from.b[0] = from.b[1] = from.b[2] = 1.0 / 3.0;
    const Eigen::Vector3d q = P.position(from) + Eigen::Vector3d(step(rng), step(rng), step(rng));
    const SurfacePoint p = P.project(from, q);
    // brute force over every face, first minimum in face order
    double best = std::numeric_limits<double>::infinity();
    int best_face = -1;
    for (int f = 0; f < M.F.rows(); ++f) {
      double b[3];
      const double d = closest_point_on_triangle(q, M.V.row(M.F(f, 0)), M.V.row(M.F(f, 1)), M.V.row(M.F(f, 2)), b);
      if (d < best) best = d, best_face = f;
    }
    double b[3];
    const double d = closest_point_on_triangle(q, M.V.row(M.F(p.face, 0)), M.V.row(M.F(p.face, 1)), M.V.row(M.F(p.face, 2)), b);
    CHECK(d == best);  // the same squared distance (ties: another face with the same point)
    CHECK((P.position(p) - q).squaredNorm() == Approx(best).margin(1e-15));
    exact += p.face == best_face;
  }
  CHECK(exact >= trials * 9 / 10);  // ties between faces sharing the closest vertex or edge aside
}
