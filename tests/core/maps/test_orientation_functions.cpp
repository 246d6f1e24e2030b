// Signed area functions ⟨n, ∇u × ∇v⟩ (core/include/meshmatch/maps/orientation_functions.h) and the smoothed mean
// curvature with map_correlation (core/include/meshmatch/operators/mean_curvature.h): analytic values on planes, spheres
// and a torus; oddness under reflection; winding correction; bad input.
#include <catch2/catch.hpp>
#include <cmath>

#include <meshmatch/util/error.h>
#include <meshmatch/maps/map_orientation.h>
#include <meshmatch/operators/mean_curvature.h>
#include <meshmatch/maps/orientation_functions.h>
#include "shapes.h"

using namespace meshmatch;

TEST_CASE("orientation functions: coordinate functions on a plane give ±1", "[orientation]") {
  const Mesh plane = test::rectangle(2.0, 1.0, 20, 10);
  Eigen::MatrixXd fields(plane.V.rows(), 3);
  fields.col(0) = plane.V.col(0);                                 // u = x
  fields.col(1) = plane.V.col(1);                                 // v = y
  fields.col(2) = 3.0 * plane.V.col(0) + 0.5 * plane.V.col(1);    // 3x + y/2
  // The rectangle is wound counter-clockwise seen from +z: n = e_z, ∇x × ∇y = e_z.
  const Eigen::MatrixXd W = orientation_functions(plane, fields, {{0, 1}, {1, 0}, {0, 2}, {0, 0}});
  for (Eigen::Index v = 0; v < plane.V.rows(); ++v) {
    CHECK(W(v, 0) == Approx(1.0));
    CHECK(W(v, 1) == Approx(-1.0));
    CHECK(W(v, 2) == Approx(0.5));  // ∇x × (3∇x + ½∇y) = ½ e_z
    CHECK(W(v, 3) == Approx(0.0).margin(1e-12));
  }
  // Passing winding −1 flips the sign.
  CHECK(orientation_functions(plane, fields, {{0, 1}}, -1)(5, 0) == Approx(-1.0));
}

TEST_CASE("orientation functions are odd under a reflection and follow the winding", "[orientation]") {
  const Mesh sphere = test::icosphere(3);
  // Two smooth functions: distances (chordal) from two points.
  Eigen::MatrixXd fields(sphere.V.rows(), 2);
  const Eigen::RowVector3d a(1, 0, 0), b(0, 0.6, 0.8);
  for (Eigen::Index v = 0; v < sphere.V.rows(); ++v) fields(v, 0) = (sphere.V.row(v) - a).norm(), fields(v, 1) = (sphere.V.row(v) - b).norm();
  const Eigen::MatrixXd W = orientation_functions(sphere, fields, {{0, 1}}, mesh_winding(sphere));
  CHECK(W.col(0).cwiseAbs().maxCoeff() > 0.3);
  // Mirror x → −x, same faces (now wound inward; mesh_winding compensates): same field values
  // per vertex, so an odd function changes sign at every vertex.
  Mesh mirror = sphere;
  mirror.V.col(0) *= -1;
  REQUIRE(mesh_winding(mirror) == -1);
  const Eigen::MatrixXd Wm = orientation_functions(mirror, fields, {{0, 1}}, mesh_winding(mirror));
  CHECK((W + Wm).cwiseAbs().maxCoeff() < 1e-9);
  // Reversing the faces of the original and compensating gives the original back.
  Mesh reversed = sphere;
  reversed.F.col(1).swap(reversed.F.col(2));
  const Eigen::MatrixXd Wr = orientation_functions(reversed, fields, {{0, 1}}, mesh_winding(reversed));
  CHECK((W - Wr).cwiseAbs().maxCoeff() < 1e-9);
}

TEST_CASE("orientation functions: bad input is a usage error", "[orientation]") {
  const Mesh plane = test::rectangle(1.0, 1.0, 4, 4);
  CHECK_THROWS_AS(orientation_functions(plane, Eigen::MatrixXd::Zero(3, 2), {{0, 1}}), Error);
  CHECK_THROWS_AS(orientation_functions(plane, Eigen::MatrixXd::Zero(plane.V.rows(), 2), {{0, 2}}), Error);
}

TEST_CASE("mean curvature: sphere 1/r, torus equators, plane 0, winding", "[orientation]") {
  MeanCurvatureOptions raw;
  raw.smoothing = 0;
  raw.clip = 0;
  Mesh sphere = test::icosphere(4);
  sphere.V *= 2.0;
  for (const MeanCurvatureOptions& o : {raw, MeanCurvatureOptions{}}) {
    const MeanCurvatureResult h = mean_curvature(sphere, o);
    // The cotan estimate is off by up to ~15 % at the 12 valence-5 vertices of the icosphere.
    CHECK(h.H.mean() == Approx(0.5).epsilon(0.01));
    CHECK((h.H.array() - 0.5).abs().maxCoeff() < 0.5 * 0.15);
    CHECK(((h.H.array() - 0.5).abs() < 0.5 * 0.03).count() > 0.9 * h.H.size());
    CHECK(h.mass.sum() == Approx(4 * M_PI * 4).epsilon(0.01));
  }
  Mesh inward = sphere;
  inward.F.col(1).swap(inward.F.col(2));
  CHECK(mean_curvature(inward, raw).H.mean() == Approx(0.5).epsilon(0.02));
  // Torus R = 2, r = 0.5: H = (R + 2r cos θ) / (2r (R + r cos θ)); outer equator 0.6, inner −0.333.
  const double R = 2.0, r = 0.5;
  const Mesh torus = test::torus(R, r, 200, 80);
  const MeanCurvatureResult ht = mean_curvature(torus, raw);
  for (Eigen::Index v = 0; v < torus.V.rows(); ++v) {
    const double rho = std::hypot(torus.V(v, 0), torus.V(v, 1));
    const double cos_t = (rho - R) / r;
    const double expected = (R + 2 * r * cos_t) / (2 * r * (R + r * cos_t));
    CHECK(ht.H[v] == Approx(expected).margin(0.03));
  }
  const Mesh plane = test::rectangle(1.0, 1.0, 10, 10);
  const MeanCurvatureResult hp = mean_curvature(plane);
  CHECK(hp.H.cwiseAbs().maxCoeff() < 1e-9);
}

TEST_CASE("map correlation: identity 1, negated −1, constant 0, bad maps rejected", "[orientation]") {
  const Mesh torus = test::torus(2.0, 0.7, 64, 24);
  const MeanCurvatureResult h = mean_curvature(torus);
  const std::vector<int> id = test::identity_map(torus);
  CHECK(map_correlation(h.H, h.mass, h.H, id) == Approx(1.0));
  CHECK(map_correlation(h.H, h.mass, -h.H, id) == Approx(-1.0));
  CHECK(map_correlation(h.H, h.mass, Eigen::VectorXd::Constant(h.H.size(), 2.0), id) == 0.0);
  // A map that sends everything to one vertex carries no information.
  CHECK(map_correlation(h.H, h.mass, h.H, std::vector<int>(id.size(), 7)) == Approx(0.0).margin(1e-9));
  // The identity onto a copy turned by a half turn about the x axis still correlates 1:
  // the mean curvature is invariant under rigid motions.
  Mesh turned = torus;
  turned.V.col(1) *= -1;
  turned.V.col(2) *= -1;
  CHECK(map_correlation(h.H, h.mass, mean_curvature(turned).H, id) == Approx(1.0));
  std::vector<int> bad = id;
  bad[3] = static_cast<int>(id.size());
  CHECK_THROWS_AS(map_correlation(h.H, h.mass, h.H, bad), Error);
  CHECK_THROWS_AS(map_correlation(h.H, h.mass.head(5), h.H, id), Error);
}
