// Cotan Laplacian (Eq. 2.18/2.19): algebraic invariants and robustness.
#include <Eigen/Eigenvalues>
#include <catch2/catch.hpp>

#include <meshmatch/operators/laplacian.h>
#include <meshmatch/mesh/mesh_report.h>
#include "shapes.h"

using namespace meshmatch;

namespace {
double max_abs(const Eigen::SparseMatrix<double>& A) {
  double m = 0;
  for (int k = 0; k < A.outerSize(); ++k)
    for (Eigen::SparseMatrix<double>::InnerIterator it(A, k); it; ++it) m = std::max(m, std::abs(it.value()));
  return m;
}
}  // namespace

TEST_CASE("cotan Laplacian: C symmetric, C·1 = 0, ΣW = area", "[laplacian]") {
  for (const Mesh& m : {test::icosphere(3), test::rectangle(2, 1, 20, 10), test::torus(2, 0.5, 30, 12)}) {
    const Laplacian L = cotan_laplacian(m, {true});
    const Eigen::SparseMatrix<double> asym = L.C - Eigen::SparseMatrix<double>(L.C.transpose());
    CHECK(max_abs(asym) == 0.0);
    const Eigen::VectorXd ones = Eigen::VectorXd::Ones(m.V.rows());
    CHECK((L.C * ones).cwiseAbs().maxCoeff() <= 1e-12 * max_abs(L.C));
    const double area = mesh_report(m).area;
    CHECK(L.W.sum() == Approx(area).epsilon(1e-12));
    CHECK(ones.dot(L.W_full * ones) == Approx(area).epsilon(1e-12));  // consistent mass, Eq. 2.18
    CHECK((L.W.array() > 0).all());
    CHECK(L.zero_area_faces == 0);
  }
}

TEST_CASE("cotan Laplacian is positive semi-definite with a one-dimensional kernel", "[laplacian]") {
  const Mesh m = test::icosphere(2);
  const Laplacian L = cotan_laplacian(m);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es{Eigen::MatrixXd(L.C)};
  CHECK(es.eigenvalues()[0] > -1e-12);
  CHECK(std::abs(es.eigenvalues()[0]) < 1e-12);
  CHECK(es.eigenvalues()[1] > 1e-3);
}

TEST_CASE("cotan Laplacian has linear precision on planar meshes, obtuse triangles included", "[laplacian]") {
  // For any planar triangulation, (C x)_i = 0 at interior vertices for x a linear function.
  Mesh m = test::rectangle(1, 1, 8, 8);
  // Shear interior vertices to create obtuse triangles.
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) {
    const double x = m.V(i, 0), y = m.V(i, 1);
    if (x > 0 && x < 1 && y > 0 && y < 1) m.V(i, 0) += 0.06 * std::sin(17 * i);
  }
  const Laplacian L = cotan_laplacian(m);
  const Eigen::VectorXd fx = 3.0 * m.V.col(0) - 2.0 * m.V.col(1);
  const Eigen::VectorXd r = L.C * fx;
  int interior = 0;
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) {
    const double x = test::rectangle(1, 1, 8, 8).V(i, 0), y = m.V(i, 1);
    if (x > 0 && x < 1 && y > 0 && y < 1) {
      CHECK(std::abs(r[i]) < 1e-12);
      ++interior;
    }
  }
  CHECK(interior == 49);
  // And the boundary does not vanish (the test can fail).
  CHECK(r.cwiseAbs().maxCoeff() > 1e-3);
}

TEST_CASE("cotan Laplacian stays finite on needles, caps and zero-area triangles", "[laplacian]") {
  Mesh m = test::rectangle(1, 1, 4, 4);
  // A cap: an interior vertex pushed to within 1e-13 of the diagonal (angle → π),
  // a needle: a vertex almost on top of its neighbour.
  m.V(6, 0) = 0.5 - 1e-13;
  m.V(6, 1) = 0.5 + 1e-13;
  m.V(8, 0) = m.V(7, 0) + 1e-14;
  // A zero-area triangle (three collinear vertices) attached to the mesh.
  std::vector<Eigen::RowVector3d> v;
  std::vector<Eigen::RowVector3i> f;
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) v.push_back(m.V.row(i));
  for (Eigen::Index i = 0; i < m.F.rows(); ++i) f.push_back(m.F.row(i));
  f.push_back({0, 1, 2});  // vertices 0,1,2 are collinear along y = 0
  const Mesh d = test::from_lists(v, f);
  const Laplacian L = cotan_laplacian(d);
  CHECK(L.zero_area_faces == 1);
  for (int k = 0; k < L.C.outerSize(); ++k)
    for (Eigen::SparseMatrix<double>::InnerIterator it(L.C, k); it; ++it) REQUIRE(std::isfinite(it.value()));
  CHECK(L.W.allFinite());
  CHECK(L.clamped_cotangents > 0);
  const Eigen::VectorXd ones = Eigen::VectorXd::Ones(d.V.rows());
  CHECK((L.C * ones).cwiseAbs().maxCoeff() <= 1e-9 * max_abs(L.C));
}
