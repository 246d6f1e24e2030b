// Green's-function alignment (thesis ch. 5).
#include <catch2/catch.hpp>

#include "skip.h"
#include <fstream>
#include <limits>
#include <numeric>
#include <random>

#include <meshmatch/util/error.h>
#include <meshmatch/spectral/green_alignment.h>
#include <meshmatch/maps/map_evaluation.h>
#include <meshmatch/io/mesh_io.h>
#include <meshmatch/operators/point_cloud_laplacian.h>
#include <meshmatch/spectral/shape_descriptors.h>
#include "shapes.h"

using namespace meshmatch;

namespace {
// An asymmetric blob: a sphere with a smooth, asymmetric radial bump field.
Mesh blob(int level) {
  Mesh m = test::icosphere(level);
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) {
    const double x = m.V(i, 0), y = m.V(i, 1), z = m.V(i, 2);
    m.V.row(i) *= 1.0 + 0.35 * x + 0.2 * y * y - 0.25 * z * z * z + 0.15 * x * y;
  }
  return m;
}

// Two different blobs (an inexact problem: the nearest neighbours are not trivially unique),
// their spectra (k = 20) and four point constraints.
struct BlobPair {
  Mesh a = blob(3), b = stretched(blob(3));
  SpectralShape M = spectral_shape(a, 20), N = spectral_shape(b, 20);
  std::vector<std::pair<int, int>> C = {{0, 0}, {100, 100}, {400, 400}, {600, 600}};
  static Mesh stretched(Mesh m) {
    for (Eigen::Index i = 0; i < m.V.rows(); ++i) m.V(i, 2) *= 1.0 + 0.1 * m.V(i, 0);
    return m;
  }
};
}  // namespace

TEST_CASE("a rigidly moved, shuffled copy is recovered from 3 point constraints", "[green]") {
  const Mesh a = blob(3);
  const int n = static_cast<int>(a.V.rows());
  std::vector<int> perm(static_cast<std::size_t>(n));
  std::iota(perm.begin(), perm.end(), 0);
  std::shuffle(perm.begin(), perm.end(), std::mt19937(42));  // b's vertex perm[i] is a's vertex i
  Mesh b;
  b.V.resize(n, 3);
  b.F.resize(a.F.rows(), 3);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  for (int i = 0; i < n; ++i) b.V.row(perm[static_cast<std::size_t>(i)]) = (R * a.V.row(i).transpose()).transpose() + Eigen::RowVector3d(5, -2, 1);
  for (Eigen::Index f = 0; f < a.F.rows(); ++f)
    for (int c = 0; c < 3; ++c) b.F(f, c) = perm[static_cast<std::size_t>(a.F(f, c))];
  const SpectralShape M = spectral_shape(a, 20), N = spectral_shape(b, 20);
  const std::vector<std::pair<int, int>> C = {{0, perm[0]}, {100, perm[100]}, {400, perm[400]}};
  AlignmentOptions o;
  o.iterations = 60;  // from only 3 constraints the ICP needs more than the default 20 rounds to lock in
  const AlignmentResult r = align_green(M, N, C, {}, o);
  int correct = 0, back = 0;
  for (int i = 0; i < n; ++i) {
    correct += r.source_to_target[static_cast<std::size_t>(i)] == perm[static_cast<std::size_t>(i)];
    back += r.target_to_source[static_cast<std::size_t>(perm[static_cast<std::size_t>(i)])] == i;
  }
  INFO("recovered " << correct << " / " << n << ", reverse " << back);
  CHECK(correct == n);
  CHECK(back == n);
  // The energy decreases over the iterations after the first rematch.
  CHECK(r.energy.back() <= r.energy[1] + 1e-12);

  // Theorem 12 / Eq. 5.11: F computed from (B, t) matches the pullback functional map of the
  // recovered point map.
  const Eigen::MatrixXd F_points = functional_map_from_points(M, N, r.source_to_target);
  const double rel = (r.F - F_points).norm() / F_points.norm();
  INFO("‖F(B,t) − F_T‖ / ‖F_T‖ = " << rel);
  CHECK(rel < 0.02);
  // For an isometry, F is orthogonal (area preserving) and commutes with the Laplacian.
  CHECK((F_points.transpose() * F_points - Eigen::MatrixXd::Identity(20, 20)).norm() < 1e-6);
}

TEST_CASE("a prepared GreenAligner gives align_green's maps, only the ones asked for, and checks its options", "[green]") {
  const BlobPair pair;
  const Mesh& a = pair.a;
  const SpectralShape &M = pair.M, &N = pair.N;
  const std::vector<std::pair<int, int>>& C = pair.C;
  AlignmentOptions o;
  o.iterations = 10;
  const AlignmentResult ref = align_green(M, N, C, {}, o);
  const GreenAligner aligner(M, N, o);
  for (int threads : {1, 3}) {
    AlignmentOptions ot = o;
    ot.threads = threads;
    const AlignmentResult r = aligner.solve(C, {}, ot);
    CHECK(r.source_to_target == ref.source_to_target);
    CHECK(r.target_to_source == ref.target_to_source);
    CHECK((r.B - ref.B).norm() == 0.0);
    // The same aligner again (its state is not changed by a solve).
    CHECK(aligner.solve(C, {}, ot).source_to_target == ref.source_to_target);
  }
  AlignmentOptions fwd = o, none = o;
  fwd.maps = AlignmentOptions::Maps::SourceToTarget;
  none.maps = AlignmentOptions::Maps::None;
  const AlignmentResult rf = aligner.solve(C, {}, fwd), rn = aligner.solve(C, {}, none);
  CHECK(rf.source_to_target == ref.source_to_target);
  CHECK(rf.target_to_source.empty());
  CHECK(rn.source_to_target.empty());
  CHECK(rn.target_to_source.empty());
  // images(): the dense map at chosen vertices, from B and t alone.
  const std::vector<int> vs = {5, 77, 300, static_cast<int>(a.V.rows()) - 1};
  const std::vector<int> im = aligner.images(rn, vs);
  for (std::size_t i = 0; i < vs.size(); ++i) CHECK(im[i] == ref.source_to_target[static_cast<std::size_t>(vs[i])]);
  CHECK_THROWS_AS(aligner.images(rn, {-1}), Error);
  AlignmentOptions other = o;
  other.samples = 150;
  CHECK_THROWS_AS(aligner.solve(C, {}, other), Error);
  CHECK_THROWS_AS(aligner.solve({}, {}, o), Error);
}

TEST_CASE("biharmonic distances converge as k grows, projected delta distances do not", "[green]") {
  const Mesh m = blob(4);
  const SpectralShape s = spectral_shape(m, 160);
  std::vector<double> green_change, delta_norm;
  Eigen::VectorXd prev;
  for (int k : {10, 20, 40, 80, 160}) {
    SpectralShape t = s;
    t.lambda = s.lambda.head(k);
    t.phi = s.phi.leftCols(k);
    const Eigen::VectorXd g = biharmonic_distances(t, 7);
    if (prev.size()) green_change.push_back((g - prev).norm() / g.norm());
    prev = g;
    const Eigen::MatrixXd D = point_embedding(t, EmbeddingKind::Delta);
    delta_norm.push_back((D.rowwise() - D.row(7)).rowwise().norm().mean());
  }
  for (std::size_t i = 1; i < green_change.size(); ++i) CHECK(green_change[i] < green_change[i - 1]);
  CHECK(green_change.back() < 0.01);
  // Delta distances keep growing with k (Eq. 5.15): no convergence.
  for (std::size_t i = 1; i < delta_norm.size(); ++i) CHECK(delta_norm[i] > 1.2 * delta_norm[i - 1]);
}

TEST_CASE("HKS constraints and label indicators are well formed", "[green]") {
  const SpectralShape s = spectral_shape(blob(2), 20);
  const Eigen::MatrixXd H = heat_kernel_signatures(s, 8);
  CHECK(H.rows() == s.num_vertices());
  CHECK(H.allFinite());
  for (int c = 0; c < 8; ++c) CHECK(std::sqrt(H.col(c).cwiseProduct(s.mass).dot(H.col(c))) == Approx(1.0));
  const Eigen::MatrixXd I = label_indicators({0, 1, 1, 2}, {1, 2});
  CHECK(I.col(0).sum() == 2.0);
  CHECK(I(3, 1) == 1.0);
}

TEST_CASE("FAUST pair, 6 GT constraints: Green beats delta at k = 20", "[green][shared]") {
  const std::string dir = std::string(MESHMATCH_SHARED_DATA) + "/faust_reg_6890/";
  MESHMATCH_SKIP_IF(!std::ifstream(dir + "tr_reg_000.off"), "../shared/data not present: skipped");
  const Mesh a = read_mesh_file(dir + "tr_reg_000.off"), b = read_mesh_file(dir + "tr_reg_012.off");
  const SpectralShape M = spectral_shape(a, 20), N = spectral_shape(b, 20);
  const std::vector<int> fps = farthest_point_samples(point_embedding(M, EmbeddingKind::Green), 6, 3);
  std::vector<std::pair<int, int>> C;
  for (int v : fps) C.emplace_back(v, v);  // same connectivity: vertex i ↔ vertex i
  MapEvaluationOptions eo;
  eo.method = FieldMethod::Heat;
  eo.max_pairs = 300;
  const Correspondences gt = identity_correspondences(6890, 6890);
  AlignmentOptions green, delta;
  delta.embedding = EmbeddingKind::Delta;
  const double eg = evaluate_map(b, align_green(M, N, C, {}, green).source_to_target, gt, eo).mean;
  const double ed = evaluate_map(b, align_green(M, N, C, {}, delta).source_to_target, gt, eo).mean;
  INFO("mean normalized geodesic error: green " << eg << ", delta " << ed);
  CHECK(eg < ed);
  CHECK(eg < 0.05);
}

TEST_CASE("ground-truth readers: 0/1-based detection, map files, errors", "[green][io]") {
  const std::string p = "meshmatch-test-gt.txt";  // in the test working directory (build tree)
  {
    std::ofstream o(p);
    o << "3\n1\n10\n";
  }
  CHECK(read_vertex_ids(p, 10) == std::vector<int>{2, 0, 9});  // contains n → 1-based
  CHECK(read_vertex_ids(p, 11, 0) == std::vector<int>{3, 1, 10});
  CHECK_THROWS_AS(read_vertex_ids(p, 5), Error);  // out of range
  {
    std::ofstream o(p);
    o << "0 0.1 0.2 0.3\n4 1 1 1\n";
  }
  CHECK(read_vertex_ids(p, 10) == std::vector<int>{0, 4});
  CHECK_THROWS_AS(read_map(p, 3, 10), Error);  // wrong length
  std::remove(p.c_str());
}

TEST_CASE("point-cloud Laplacian (§5.6): unit-sphere spectrum without faces", "[green][pointcloud]") {
  const Mesh s = test::icosphere(4);  // 2562 points
  SpectrumOptions o;
  o.k = 9;
  const SpectrumResult r = laplacian_spectrum(point_cloud_laplacian(s.V), o);
  INFO("λ = " << r.eigenvalues.transpose());
  CHECK(std::abs(r.eigenvalues[0]) < 1e-8);
  // Measured: 2.23 and 6.67, i.e. 11 % high: the πr²/3 area heuristic overestimates the
  // Voronoi areas of a regular sampling. The multiplicities and the ratio 3 are right.
  for (int i = 1; i <= 3; ++i) CHECK(r.eigenvalues[i] == Approx(2.0).epsilon(0.15));
  for (int i = 4; i <= 8; ++i) CHECK(r.eigenvalues[i] == Approx(6.0).epsilon(0.15));
  CHECK(r.eigenvalues[5] / r.eigenvalues[2] == Approx(3.0).epsilon(0.01));
  CHECK(r.eigenvalues[3] - r.eigenvalues[1] < 0.01 * r.eigenvalues[1]);
  // Area estimate: Σ πr²/3 within 25 % of 4π.
  CHECK(point_cloud_laplacian(s.V).W.sum() == Approx(4 * M_PI).epsilon(0.25));
}

TEST_CASE("a point cloud aligns to a shuffled mesh copy", "[green][pointcloud]") {
  const Mesh a = blob(4);
  const int n = static_cast<int>(a.V.rows());
  const SpectralShape M = spectral_shape_points(a.V, 20), N = spectral_shape(a, 20);
  AlignmentOptions o;
  o.iterations = 30;
  const AlignmentResult r = align_green(M, N, {{0, 0}, {500, 500}, {1500, 1500}, {2000, 2000}}, {}, o);
  double err = 0;
  for (int i = 0; i < n; ++i) err += (a.V.row(r.source_to_target[static_cast<std::size_t>(i)]) - a.V.row(i)).norm();
  err /= n;
  INFO("mean Euclidean error " << err << " (mean edge ~0.08)");
  CHECK(err < 0.1);
}

TEST_CASE("Green's alignment: once its correspondences repeat, further iterations change nothing", "[green]") {
  // The iterations stop at an exact fixed point (the same correspondences give the same normal
  // equations): then the result of I iterations is the result of any I' > I, bit for bit, and
  // the energy curve has I + 1 entries, constant from the fixed point on.
  const BlobPair pair;
  const SpectralShape &M = pair.M, &N = pair.N;
  const std::vector<std::pair<int, int>>& C = pair.C;
  const GreenAligner aligner(M, N, AlignmentOptions{});
  AlignmentOptions o;
  o.iterations = 40;
  const AlignmentResult r40 = aligner.solve(C, {}, o);
  REQUIRE(r40.energy.size() == 41);
  // Where it became constant (the fixed point), and that it did well before 40 iterations.
  std::size_t fixed = r40.energy.size() - 1;
  while (fixed > 1 && r40.energy[fixed - 1] == r40.energy.back()) --fixed;
  REQUIRE(fixed < 30);
  o.iterations = 80;
  const AlignmentResult r80 = aligner.solve(C, {}, o);
  REQUIRE(r80.energy.size() == 81);
  CHECK((r80.B - r40.B).norm() == 0.0);
  CHECK((r80.t - r40.t).norm() == 0.0);
  CHECK(r80.source_to_target == r40.source_to_target);
  CHECK(r80.target_to_source == r40.target_to_source);
  for (std::size_t i = fixed; i < r80.energy.size(); ++i) CHECK(r80.energy[i] == r40.energy.back());
  // Fewer iterations than the fixed point needs: a different (earlier) state, and progress is
  // reported once per iteration either way.
  o.iterations = static_cast<int>(fixed) - 1;
  int calls = 0;
  o.progress = [&](int, double) { return ++calls, true; };
  const AlignmentResult early = aligner.solve(C, {}, o);
  CHECK(calls == o.iterations + 1);
  CHECK(early.energy.size() == fixed);
  o.iterations = 60;
  calls = 0;
  aligner.solve(C, {}, o);
  CHECK(calls == 61);
}

TEST_CASE("green alignment: the moved points' nearest-neighbour scan gives the brute-force answer, ties to the lowest index", "[green][scan]") {
  // The scan visits points outward along the first coordinate and stops where that coordinate
  // alone is farther than the best so far: it must agree with a full scan of every point (the
  // same sums: groups of four, then the rest), cold or warm-started, with duplicate points (ties)
  // and a NaN coordinate (then the full scan).
  for (const int dim : {2, 5, 19}) {  // (in few dimensions the first coordinate often decides)
    INFO("dimension " << dim);
    std::mt19937 rng(5);
    std::normal_distribution<double> g(0.0, 1.0);
    const int n = 600, queries = 80;
    detail::RowMatrix data(n, dim), Q(queries, dim);
    for (int p = 0; p < n; ++p)
      for (int k = 0; k < dim; ++k) data(p, k) = g(rng) / (1.0 + 0.1 * k);
    for (int p = 0; p < 40; ++p) data.row(n - 1 - p) = data.row(p);  // duplicates: ties
    for (int i = 0; i < queries; ++i) {
      Q.row(i) = data.row(i % 4 == 0 ? i * 3 % n : i * 7 % n);  // every fourth exactly on a point
      if (i % 4 != 0)
        for (int k = 0; k < dim; ++k) Q(i, k) += 0.3 * g(rng);
    }
    auto brute = [&](const detail::RowMatrix& D, const detail::RowMatrix& Qs) {
      std::vector<int> out;
      for (int i = 0; i < Qs.rows(); ++i) {
        double best = std::numeric_limits<double>::infinity();
        int arg = -1;
        for (int p = 0; p < D.rows(); ++p) {
          double r = 0;
          int k = 0;
          for (; k + 3 < dim; k += 4) {
            const double e0 = Qs(i, k) - D(p, k), e1 = Qs(i, k + 1) - D(p, k + 1), e2 = Qs(i, k + 2) - D(p, k + 2), e3 = Qs(i, k + 3) - D(p, k + 3);
            r += e0 * e0 + e1 * e1 + e2 * e2 + e3 * e3;
          }
          for (; k < dim; ++k) r += (Qs(i, k) - D(p, k)) * (Qs(i, k) - D(p, k));
          if (r < best) best = r, arg = p;
        }
        out.push_back(arg);
      }
      return out;
    };
    const std::vector<int> want = brute(data, Q);
    std::vector<int> cold;
    detail::nearest_scan(data, Q, cold);
    CHECK(cold == want);
    std::vector<int> warm(static_cast<std::size_t>(queries));
    for (int i = 0; i < queries; ++i) warm[static_cast<std::size_t>(i)] = (i * 13) % n;  // a poor warm start
    detail::nearest_scan(data, Q, warm);
    CHECK(warm == want);
    std::vector<int> again = want;  // warm from the answer itself, the ties' higher copies included
    for (int i = 0; i < queries; ++i)
      if (want[static_cast<std::size_t>(i)] < 40) again[static_cast<std::size_t>(i)] = n - 1 - want[static_cast<std::size_t>(i)];
    detail::nearest_scan(data, Q, again);
    CHECK(again == want);
    detail::RowMatrix bad = data;
    bad(7, 0) = std::numeric_limits<double>::quiet_NaN();
    std::vector<int> with_nan;
    detail::nearest_scan(bad, Q, with_nan);
    CHECK(with_nan == brute(bad, Q));
  }
}

TEST_CASE("Green's alignment: the α = 0 Kronecker solve gives the dense Cholesky's solution", "[green]") {
  // Point and functional constraints together (the functional ones give the Gram matrix M of
  // the Kronecker form its weight), the initial solve (Eq. 5.27, t = 0 and ε‖B‖²) and the
  // iterations (Eq. 5.29, with t): B, t and the energies of both solvers agree to rounding, and
  // the dense maps are the same.
  const BlobPair pair;
  const Mesh &a = pair.a, &b = pair.b;
  const SpectralShape &M = pair.M, &N = pair.N;
  const std::vector<std::pair<int, int>>& C = pair.C;
  std::vector<FunctionalConstraint> D;
  for (int c = 0; c < 3; ++c) D.push_back({a.V.col(c), b.V.col(c)});
  D.push_back({a.V.col(0).cwiseProduct(a.V.col(1)), b.V.col(0).cwiseProduct(b.V.col(1))});
  const GreenAligner aligner(M, N, AlignmentOptions{});
  for (int iterations : {0, 1, 3, 10}) {
    for (bool functional : {false, true}) {
      AlignmentOptions dense, kron;
      dense.iterations = kron.iterations = iterations;
      dense.kronecker_solve = false;
      REQUIRE(kron.kronecker_solve);  // the default
      const std::vector<FunctionalConstraint> d = functional ? D : std::vector<FunctionalConstraint>{};
      const AlignmentResult rd = aligner.solve(C, d, dense), rk = aligner.solve(C, d, kron);
      INFO("iterations " << iterations << ", functional " << functional);
      REQUIRE(rd.energy.size() == rk.energy.size());
      CHECK((rk.B - rd.B).norm() <= 1e-9 * rd.B.norm());
      CHECK((rk.t - rd.t).norm() <= 1e-9 * std::max(1.0, rd.t.norm()));
      CHECK(rk.t_tilde.norm() == 0.0);
      for (std::size_t i = 0; i < rd.energy.size(); ++i) CHECK(std::abs(rk.energy[i] - rd.energy[i]) <= 1e-9 * std::abs(rd.energy[i]));
      CHECK(rk.source_to_target == rd.source_to_target);
      CHECK(rk.target_to_source == rd.target_to_source);
      if (iterations == 0) CHECK(rk.t.norm() == 0.0);
    }
  }
  // α > 0 (the conformal terms couple B's rows and columns differently) always solves densely:
  // the option changes nothing there, bit for bit.
  AlignmentOptions c1, c2;
  c1.alpha = c2.alpha = 0.3;
  c1.iterations = c2.iterations = 3;
  c2.kronecker_solve = false;
  const AlignmentResult r1 = aligner.solve(C, D, c1), r2 = aligner.solve(C, D, c2);
  CHECK((r1.B - r2.B).norm() == 0.0);
  CHECK(r1.energy == r2.energy);
}
