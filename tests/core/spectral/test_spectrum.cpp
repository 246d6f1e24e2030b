// Spectrum of the cotan Laplacian against analytic spectra.
#include <catch2/catch.hpp>
#include <cmath>

#include <meshmatch/util/error.h>
#include <meshmatch/spectral/spectrum.h>
#include "shapes.h"

using namespace meshmatch;

namespace {
// Largest relative error of eigenvalues 1..24 of the unit sphere against ℓ(ℓ+1),
// multiplicity 2ℓ+1 (ℓ = 1..4).
double sphere_error(const SpectrumResult& r) {
  double err = 0;
  int i = 1;
  for (int l = 1; l <= 4; ++l)
    for (int m = 0; m < 2 * l + 1; ++m, ++i) err = std::max(err, std::abs(r.eigenvalues[i] - l * (l + 1.0)) / (l * (l + 1.0)));
  return err;
}
}  // namespace

TEST_CASE("unit sphere: λ = ℓ(ℓ+1) with multiplicity 2ℓ+1, error shrinking under refinement", "[spectrum]") {
  double prev = 1e9;
  for (int level : {2, 3, 4}) {
    const Mesh m = test::icosphere(level);
    SpectrumOptions o;
    o.k = 25;
    const SpectrumResult r = mesh_spectrum(m, o);
    CHECK(std::abs(r.eigenvalues[0]) < 1e-9);
    const double err = sphere_error(r);
    INFO("level " << level << " vertices " << m.V.rows() << " max rel error " << err);
    CHECK(err < prev / 3.0);  // second-order convergence: ~4× per level
    // The group boundaries are where they should be: λ₂₅ (ℓ = 5) is far above ℓ = 4.
    CHECK(r.eigenvalues[24] < 21.0);
    prev = err;
  }
  CHECK(prev < 0.01);  // 2562 vertices: better than 1 %
}

TEST_CASE("rectangle with Neumann boundary: λ = π²(m²/a² + n²/b²)", "[spectrum]") {
  const double a = 2.0, b = 1.0;
  std::vector<double> exact;
  for (int mm = 0; mm < 12; ++mm)
    for (int nn = 0; nn < 12; ++nn) exact.push_back(M_PI * M_PI * (mm * mm / (a * a) + nn * nn / (b * b)));
  std::sort(exact.begin(), exact.end());
  double prev = 1e9;
  for (int res : {16, 32}) {
    const Mesh m = test::rectangle(a, b, 2 * res, res);
    SpectrumOptions o;
    o.k = 12;
    const SpectrumResult r = mesh_spectrum(m, o);
    double err = 0;
    CHECK(std::abs(r.eigenvalues[0]) < 1e-9);
    for (int i = 1; i < 12; ++i) err = std::max(err, std::abs(r.eigenvalues[i] - exact[static_cast<std::size_t>(i)]) / exact[static_cast<std::size_t>(i)]);
    INFO("grid " << 2 * res << "x" << res << " max rel error " << err);
    CHECK(err < prev / 3.0);
    prev = err;
  }
  CHECK(prev < 0.01);
}

TEST_CASE("eigenvectors are W-orthonormal and solve Cφ = λWφ", "[spectrum]") {
  const Mesh m = test::torus(2, 0.6, 60, 24);  // 1440 vertices: sparse path
  const Laplacian L = cotan_laplacian(m);
  SpectrumOptions o;
  o.k = 40;
  const SpectrumResult r = laplacian_spectrum(L, o);
  REQUIRE(r.eigenvectors.rows() == m.V.rows());
  REQUIRE(r.eigenvectors.cols() == 40);
  const Eigen::MatrixXd G = r.eigenvectors.transpose() * L.W.asDiagonal() * r.eigenvectors;
  CHECK((G - Eigen::MatrixXd::Identity(40, 40)).cwiseAbs().maxCoeff() < 1e-9);
  const Eigen::MatrixXd R = L.C * r.eigenvectors - L.W.asDiagonal() * r.eigenvectors * r.eigenvalues.asDiagonal();
  CHECK(R.cwiseAbs().maxCoeff() < 1e-7 * std::max(1.0, r.eigenvalues.maxCoeff()));
  for (int i = 1; i < 40; ++i) CHECK(r.eigenvalues[i] >= r.eigenvalues[i - 1]);
  // The first eigenvector is constant 1/√area.
  const double c = 1.0 / std::sqrt(L.W.sum());
  CHECK((r.eigenvectors.col(0).array() - c).abs().maxCoeff() < 1e-8 * c);
}

TEST_CASE("dense and sparse paths agree", "[spectrum]") {
  const Mesh m = test::icosphere(3);  // 642 vertices
  SpectrumOptions dense, sparse;
  dense.k = sparse.k = 30;
  dense.dense_threshold = 100000;
  sparse.dense_threshold = 0;
  const SpectrumResult a = mesh_spectrum(m, dense), b = mesh_spectrum(m, sparse);
  CHECK((a.eigenvalues - b.eigenvalues).cwiseAbs().maxCoeff() < 1e-9);
}

TEST_CASE("several components: zero has the multiplicity of the component count", "[spectrum]") {
  const Mesh s = test::icosphere(4);  // 2562 vertices each, sparse path per component
  const Mesh m = test::disjoint_union(test::disjoint_union(s, s, {3, 0, 0}), test::icosphere(1), {0, 3, 0});
  SpectrumOptions o;
  o.k = 12;
  const SpectrumResult r = mesh_spectrum(m, o);
  CHECK(r.components == 3);
  for (int i = 0; i < 3; ++i) CHECK(std::abs(r.eigenvalues[i]) < 1e-9);
  CHECK(r.eigenvalues[3] > 1.5);
  // Unit spheres: λ = 2 six times (three per refined sphere), before the coarse sphere's ℓ=1.
  for (int i = 3; i < 9; ++i) CHECK(r.eigenvalues[i] == Approx(2.0).epsilon(0.01));
  // Eigenvectors live on one component each and are W-orthonormal across components.
  const Laplacian L = cotan_laplacian(m);
  const Eigen::MatrixXd G = r.eigenvectors.transpose() * L.W.asDiagonal() * r.eigenvectors;
  CHECK((G - Eigen::MatrixXd::Identity(12, 12)).cwiseAbs().maxCoeff() < 1e-9);
}

TEST_CASE("k close to or above n is handled or refused clearly", "[spectrum]") {
  const Mesh tet = test::from_lists({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}}, {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}});
  SpectrumOptions o;
  o.k = 4;
  CHECK(mesh_spectrum(tet, o).eigenvalues.size() == 4);  // k = n: dense, exact
  o.k = 5;
  try {
    mesh_spectrum(tet, o);
    FAIL("k > n accepted");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::Usage);
  }
  const Mesh big = test::icosphere(5);  // 10242 vertices
  o.k = 6000;
  try {
    mesh_spectrum(big, o);
    FAIL("k = 6000 on 10242 vertices accepted");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::TooLarge);
  }
  // k = n − 1 on a mesh at the dense limit works.
  const Mesh mid = test::icosphere(3);  // 642
  o.k = 641;
  const SpectrumResult r = mesh_spectrum(mid, o);
  CHECK(r.eigenvalues.size() == 641);
  CHECK(r.eigenvalues[3] == Approx(2.0).epsilon(0.02));
}

TEST_CASE("vertices without area are refused", "[spectrum]") {
  Mesh m = test::icosphere(1);
  m.V.conservativeResize(m.V.rows() + 1, 3);
  m.V.row(m.V.rows() - 1) << 5, 5, 5;  // unreferenced
  SpectrumOptions o;
  o.k = 10;
  try {
    mesh_spectrum(m, o);
    FAIL("accepted");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::InvalidMesh);
  }
}

TEST_CASE("progress is reported and cancellation stops the solver", "[spectrum]") {
  const Mesh m = test::icosphere(4);
  SpectrumOptions o;
  o.k = 30;
  std::vector<double> seen;
  o.progress = [&](double f) {
    seen.push_back(f);
    return true;
  };
  mesh_spectrum(m, o);
  REQUIRE(seen.size() >= 2);
  for (std::size_t i = 1; i < seen.size(); ++i) CHECK(seen[i] >= seen[i - 1]);
  CHECK(seen.back() <= 1.0);
  o.progress = [](double) { return false; };
  try {
    mesh_spectrum(m, o);
    FAIL("not cancelled");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::Cancelled);
  }
}
