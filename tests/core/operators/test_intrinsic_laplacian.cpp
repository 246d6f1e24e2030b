// Intrinsic Delaunay Laplacian (core/include/meshmatch/operators/intrinsic_triangulation.h): invariants, Delaunay property,
// heat geodesics on slivers, non-manifold input through the tufted cover, bad input.
#include <Eigen/Eigenvalues>
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>

#include <meshmatch/util/error.h>
#include <meshmatch/geodesic/heat_geodesic.h>
#include <meshmatch/operators/intrinsic_triangulation.h>
#include <meshmatch/operators/laplacian.h>
#include <meshmatch/mesh/mesh_report.h>
#include "shapes.h"
#include <meshmatch/spectral/spectrum.h>

using namespace meshmatch;

namespace {
using SpMat = Eigen::SparseMatrix<double>;

double max_abs(const SpMat& A) {
  double m = 0;
  for (int k = 0; k < A.outerSize(); ++k)
    for (SpMat::InnerIterator it(A, k); it; ++it) m = std::max(m, std::abs(it.value()));
  return m;
}

// Symmetric, rows summing to 0, every off-diagonal entry ≤ 0 (edge weights ≥ 0), ΣW = area.
void check_operator(const Laplacian& L, double area) {
  const double scale = max_abs(L.C);
  REQUIRE(scale > 0);
  CHECK(max_abs(L.C - SpMat(L.C.transpose())) <= 1e-14 * scale);
  const Eigen::VectorXd ones = Eigen::VectorXd::Ones(L.C.rows());
  CHECK((L.C * ones).cwiseAbs().maxCoeff() <= 1e-12 * scale);
  double most_negative_weight = 0;
  for (int k = 0; k < L.C.outerSize(); ++k)
    for (SpMat::InnerIterator it(L.C, k); it; ++it) {
      REQUIRE(std::isfinite(it.value()));
      if (it.row() != it.col()) most_negative_weight = std::max(most_negative_weight, it.value());  // C_ij = −w_ij
    }
  CHECK(most_negative_weight <= 1e-12 * scale);
  CHECK(L.W.sum() == Approx(area).epsilon(1e-9));
  CHECK((L.W.array() > 0).all());
}

// Mean relative error against Euclidean distances (a planar convex patch), over the vertices
// farther than 5 % of the largest distance.
double planar_error(const Mesh& m, const Eigen::VectorXd& d, int source) {
  double mx = 0;
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) mx = std::max(mx, (m.V.row(i) - m.V.row(source)).norm());
  double s = 0;
  int n = 0;
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) {
    const double e = (m.V.row(i) - m.V.row(source)).norm();
    if (e > 0.05 * mx) s += std::abs(d[i] - e) / e, ++n;
  }
  return s / n;
}

int nearest_vertex(const Mesh& m, const Eigen::RowVector3d& p) {
  int best = 0;
  for (Eigen::Index i = 1; i < m.V.rows(); ++i)
    if ((m.V.row(i) - p).squaredNorm() < (m.V.row(best) - p).squaredNorm()) best = static_cast<int>(i);
  return best;
}
}  // namespace

TEST_CASE("intrinsic Laplacian: symmetric, rows sum to 0, every weight ≥ 0, ΣW = area", "[laplacian][intrinsic]") {
  for (const Mesh& m : {test::sliver_square(12, 8), test::jittered(test::torus(2, 0.5, 30, 12), 0.05, 3), test::rectangle(2, 1, 20, 10)}) {
    const IntrinsicTriangulation T = intrinsic_delaunay_triangulation(m);
    CHECK(T.non_delaunay == 0);
    CHECK(T.tufted == (mesh_report(m).boundary_edges > 0));  // the cover carries the boundary
    // Every edge is locally Delaunay: cot α + cot β ≥ 0 (the cover has no boundary).
    for (int h = 0; h < 3 * T.num_faces(); ++h) {
      const int t = T.twin[static_cast<std::size_t>(h)];
      REQUIRE(t >= 0);
      if (t > h) CHECK(T.opposite_cotan(h) + T.opposite_cotan(t) >= -1e-9);
    }
    const Laplacian L = intrinsic_laplacian(T);
    check_operator(L, mesh_report(m).area);
    CHECK(L.info.kind == LaplacianKind::Intrinsic);
    CHECK(L.info.flips == T.flips);
  }
  // The slivers' cotan operator has negative weights; the intrinsic one flips them away.
  const Mesh s = test::sliver_square(12, 8);
  const Laplacian Lc = cotan_laplacian(s);
  double positive_off_diagonal = 0;
  for (int k = 0; k < Lc.C.outerSize(); ++k)
    for (SpMat::InnerIterator it(Lc.C, k); it; ++it)
      if (it.row() != it.col()) positive_off_diagonal = std::max(positive_off_diagonal, it.value());
  CHECK(positive_off_diagonal > 1.0);
  CHECK(intrinsic_delaunay_triangulation(s).flips > 100);
}

TEST_CASE("intrinsic Laplacian is positive semi-definite with a one-dimensional kernel", "[laplacian][intrinsic]") {
  const Mesh m = test::sliver_square(6, 6);
  const Laplacian L = build_laplacian(m);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es{Eigen::MatrixXd(L.C)};
  CHECK(es.eigenvalues()[0] > -1e-10);
  CHECK(std::abs(es.eigenvalues()[0]) < 1e-10);
  CHECK(es.eigenvalues()[1] > 1e-3);
}

TEST_CASE("intrinsic Laplacian equals the cotan Laplacian on a Delaunay mesh", "[laplacian][intrinsic]") {
  const Mesh m = test::icosphere(3);
  for (bool tufted : {false, true}) {
    IntrinsicTriangulationOptions o;
    o.force_tufted_cover = tufted;  // a closed mesh's cover is two copies: the same operator
    const IntrinsicTriangulation T = intrinsic_delaunay_triangulation(m, o);
    CHECK(T.tufted == tufted);
    CHECK(T.flips == 0);
    const Laplacian Li = intrinsic_laplacian(T), Lc = cotan_laplacian(m);
    CHECK(max_abs(Li.C - Lc.C) <= 1e-10 * max_abs(Lc.C));
    CHECK((Li.W - Lc.W).cwiseAbs().maxCoeff() <= 1e-12 * Lc.W.maxCoeff());
  }
}

TEST_CASE("heat method on a fan of slivers: cotan far off, intrinsic within a few percent of exact", "[geodesic][heat][intrinsic]") {
  const Mesh m = test::sliver_square(20, 8);  // 152° caps everywhere
  const int c = nearest_vertex(m, Eigen::RowVector3d(0.5, 0.5, 0));
  HeatGeodesicOptions oc, oi;
  oc.laplacian.kind = LaplacianKind::Cotan;
  oi.laplacian.kind = LaplacianKind::Intrinsic;
  const HeatGeodesicSolver cotan(m, oc), intrinsic(m, oi);
  const double ec = planar_error(m, cotan.distances({c}), c), ei = planar_error(m, intrinsic.distances({c}), c);
  INFO("cotan " << ec << ", intrinsic " << ei);
  CHECK(ec > 0.15);  // measured 0.24
  CHECK(ei < 0.03);  // measured 0.013
  CHECK(intrinsic.laplacian().kind == LaplacianKind::Intrinsic);
  CHECK(intrinsic.laplacian().flips > 1000);
  CHECK(cotan.laplacian().flips == 0);
  // The default operator is the intrinsic one.
  CHECK(HeatGeodesicSolver(m).laplacian().kind == LaplacianKind::Intrinsic);
}

TEST_CASE("non-manifold input gets a valid operator and spectrum through the tufted cover", "[laplacian][intrinsic][spectrum]") {
  // Three pages of slivers on a common spine: λ₁ = (π/2)² twice (Kirchhoff conditions).
  const Mesh m = test::book(3, 8, 4);
  const MeshReport rep = mesh_report(m);
  REQUIRE(rep.non_manifold_edges > 0);
  const IntrinsicTriangulation T = intrinsic_delaunay_triangulation(m);
  CHECK(T.tufted);
  CHECK(T.face_weight == 0.5);
  CHECK(T.flips > 0);
  CHECK(T.non_delaunay == 0);
  const Laplacian L = intrinsic_laplacian(T);
  check_operator(L, rep.area);
  SpectrumOptions so;
  so.k = 4;
  const SpectrumResult r = laplacian_spectrum(L, so);
  CHECK(r.components == 1);
  CHECK(std::abs(r.eigenvalues[0]) < 1e-8);
  const double l1 = M_PI * M_PI / 4;
  CHECK(r.eigenvalues[1] == Approx(l1).epsilon(0.02));
  CHECK(r.eigenvalues[2] == Approx(l1).epsilon(0.02));
  CHECK(r.eigenvalues[3] > 3 * l1);  // next: π² (the single page's first mode)
  CHECK(r.laplacian.tufted);
  // A bowtie (two fans sharing one vertex) and an inconsistently oriented face: valid operators.
  Mesh bow = test::from_lists({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {-1, 0, 0}, {0, -1, 0}, {1, 1, 0}},
                              {{0, 1, 2}, {0, 3, 4}, {1, 5, 2}});
  check_operator(build_laplacian(bow), mesh_report(bow).area);
  Mesh flipped = test::rectangle(1, 1, 4, 4);
  std::swap(flipped.F(5, 1), flipped.F(5, 2));
  const Laplacian Lf = build_laplacian(flipped);
  CHECK(Lf.info.tufted);
  check_operator(Lf, 1.0);
}

TEST_CASE("the spectrum converges on slivers with the intrinsic operator", "[spectrum][intrinsic]") {
  // Unit square with Neumann boundary: λ = π²(a² + b²); the first non-zero ones are π² (twice).
  const Mesh m = test::sliver_square(16, 8);
  SpectrumOptions so;
  so.k = 3;
  LaplacianOptions lc, li;
  lc.kind = LaplacianKind::Cotan;
  const SpectrumResult rc = mesh_spectrum(m, so, lc), ri = mesh_spectrum(m, so, li);
  const double pi2 = M_PI * M_PI;
  CHECK(ri.eigenvalues[1] == Approx(pi2).epsilon(0.01));
  CHECK(ri.eigenvalues[2] == Approx(pi2).epsilon(0.01));
  CHECK(ri.laplacian.kind == LaplacianKind::Intrinsic);
  CHECK(rc.laplacian.kind == LaplacianKind::Cotan);
}

TEST_CASE("intrinsic Laplacian: bad input is an invalid_mesh error, never NaN", "[laplacian][intrinsic][errors]") {
  // Every vertex in one place: no extent.
  Mesh point = test::from_lists({{1, 1, 1}, {1, 1, 1}, {1, 1, 1}}, {{0, 1, 2}});
  try {
    (void)build_laplacian(point);
    FAIL("no error");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::InvalidMesh);
    CHECK(std::string(e.what()).find("no extent") != std::string::npos);
  }
  // A NaN coordinate.
  Mesh nan = test::rectangle(1, 1, 2, 2);
  nan.V(4, 1) = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_AS(build_laplacian(nan), Error);
  try {
    (void)build_laplacian(nan);
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::InvalidMesh);
  }
  // Zero-area faces (collinear vertices) are mollified into a valid, finite operator …
  Mesh flat = test::rectangle(1, 1, 4, 4);
  flat.V.row(6) = flat.V.row(7);  // an edge of length 0: two faces of zero area
  const Laplacian Lm = build_laplacian(flat);
  CHECK(Lm.info.mollified_by > 0);
  check_operator(Lm, Lm.W.sum());
  // … and without mollification they are an error with the face named.
  IntrinsicTriangulationOptions off;
  off.mollify = 0;
  Mesh degenerate = test::from_lists({{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {0, 1, 0}}, {{0, 1, 2}, {0, 2, 3}});
  CHECK_THROWS_AS(intrinsic_delaunay_triangulation(degenerate, off), Error);
  CHECK(build_laplacian(degenerate).W.allFinite());
  // Unknown operator names are a usage error.
  CHECK_THROWS_AS(laplacian_kind_from_name("robust"), Error);
  CHECK(laplacian_kind_from_name("cotan") == LaplacianKind::Cotan);
  CHECK(std::string(laplacian_kind_name(LaplacianKind::Intrinsic)) == "intrinsic");
}

TEST_CASE("matcher: MatchOptions::laplacian picks the spectra's operator and the result says which", "[matcher][intrinsic]") {
  const auto [S, T] = test::ellipsoid_pair();
  const MatchResult& plain = test::ellipsoid_plain_match();
  CHECK(MatchOptions{}.laplacian == LaplacianKind::Cotan);  // the measured default (bench/README)
  CHECK(plain.source_laplacian.kind == LaplacianKind::Cotan);
  CHECK(plain.source_laplacian.flips == 0);
  MatchOptions o = test::ellipsoid_match_options();
  o.laplacian = LaplacianKind::Intrinsic;
  const MatchResult r = Matcher(S, T, o).run();
  CHECK(r.source_laplacian.kind == LaplacianKind::Intrinsic);
  CHECK(r.target_laplacian.kind == LaplacianKind::Intrinsic);
  CHECK(r.source_laplacian.seconds > 0);
  // The pair is vertex for vertex the same shape (rotated, scaled): both maps find it.
  int same = 0;
  for (std::size_t i = 0; i < r.source_to_target.size(); ++i) same += r.source_to_target[i] == static_cast<int>(i);
  int same_plain = 0;
  for (std::size_t i = 0; i < plain.source_to_target.size(); ++i) same_plain += plain.source_to_target[i] == static_cast<int>(i);
  INFO("identity hits: intrinsic " << same << ", cotan " << same_plain);
  CHECK(same > 0.9 * static_cast<double>(r.source_to_target.size()));
}
