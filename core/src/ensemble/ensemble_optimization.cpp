#include <meshmatch/ensemble/ensemble_optimization.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <set>
#include <string>

#include <Eigen/Cholesky>
#include <Eigen/Sparse>
#include <LBFGS.h>

#include <meshmatch/ensemble/shape_model.h>
#include <meshmatch/ensemble/surface_projection.h>
#include <meshmatch/util/error.h>
#include <meshmatch/util/parallel.h>

namespace meshmatch {

Eigen::VectorXd urshape_weights(const Mesh& U) {
  Eigen::VectorXd w = Eigen::VectorXd::Zero(U.V.rows());
  for (Eigen::Index f = 0; f < U.F.rows(); ++f) {
    const Eigen::Vector3d a = U.V.row(U.F(f, 0)), b = U.V.row(U.F(f, 1)), c = U.V.row(U.F(f, 2));
    const double A = 0.5 * (b - a).cross(c - a).norm();
    for (int k = 0; k < 3; ++k) w[U.F(f, k)] += A / 3;
  }
  const double s = w.sum();
  if (!(s > 0)) throw Error(ErrorKind::InvalidMesh, "the urshape has zero area");
  return w / s;
}

namespace {

using SpMat = Eigen::SparseMatrix<double>;

// K = Lᵀ D⁻¹ L: E_L of one shape is tr(Xᵀ K X).
//   Graph (Eq. 4.13): L = D − A the urshape's graph Laplacian, D_jj = |N_j|: zero when every
//     point sits at the centroid of its neighbours (a uniform triangulation).
//   Cotan: L the urshape's cotan Laplacian (Eq. 2.18, its own edge lengths), D the lumped
//     mass: the bi-Laplacian (thin-plate) energy Σ_j |Δx_j|² A_j of the deformed urshape. By
//     the cotan operator's linear precision the urshape's own vertices have no tangential
//     Laplacian whatever its triangulation, and an isometric image of it keeps that (the
//     weights are intrinsic): the term resists uneven sliding but not the true correspondence
//     of near-isometric shapes, where the graph Laplacian pulls every shape toward a uniform
//     sampling the inputs do not have.
struct Regularizer {
  SpMat L;
  Eigen::VectorXd dinv;
};

Regularizer laplacian_energy_matrix(const Mesh& U, EnsembleOptions::Regularizer kind) {
  const int m = static_cast<int>(U.V.rows());
  std::vector<Eigen::Triplet<double>> t, td;
  if (kind == EnsembleOptions::Regularizer::Graph) {
    std::vector<std::set<int>> nb(static_cast<std::size_t>(m));
    for (Eigen::Index f = 0; f < U.F.rows(); ++f)
      for (int c = 0; c < 3; ++c) {
        const int a = U.F(f, c), b = U.F(f, (c + 1) % 3);
        nb[static_cast<std::size_t>(a)].insert(b);
        nb[static_cast<std::size_t>(b)].insert(a);
      }
    for (int j = 0; j < m; ++j) {
      const double d = static_cast<double>(nb[static_cast<std::size_t>(j)].size());
      t.emplace_back(j, j, d);
      for (int k : nb[static_cast<std::size_t>(j)]) t.emplace_back(j, k, -1.0);
      td.emplace_back(j, j, d > 0 ? 1.0 / d : 0.0);
    }
  } else {
    Eigen::VectorXd mass = Eigen::VectorXd::Zero(m);
    for (Eigen::Index f = 0; f < U.F.rows(); ++f) {
      const int i[3] = {U.F(f, 0), U.F(f, 1), U.F(f, 2)};
      const Eigen::Vector3d p[3] = {U.V.row(i[0]), U.V.row(i[1]), U.V.row(i[2])};
      const double area = 0.5 * (p[1] - p[0]).cross(p[2] - p[0]).norm();
      if (!(area > 0)) continue;
      for (int c = 0; c < 3; ++c) {
        mass[i[c]] += area / 3;
        const Eigen::Vector3d u = p[(c + 1) % 3] - p[c], v = p[(c + 2) % 3] - p[c];
        const double cot = u.dot(v) / u.cross(v).norm();  // the angle at corner c, opposite edge (c+1, c+2)
        const int a = i[(c + 1) % 3], b = i[(c + 2) % 3];
        t.emplace_back(a, b, -0.5 * cot);
        t.emplace_back(b, a, -0.5 * cot);
        t.emplace_back(a, a, 0.5 * cot);
        t.emplace_back(b, b, 0.5 * cot);
      }
    }
    for (int j = 0; j < m; ++j) td.emplace_back(j, j, mass[j] > 0 ? 1.0 / mass[j] : 0.0);
  }
  Regularizer r;
  r.L.resize(m, m);
  r.L.setFromTriplets(t.begin(), t.end());
  r.dinv = Eigen::VectorXd::Zero(m);
  for (const auto& e : td) r.dinv[e.row()] = e.value();
  // An open urshape (a part, part_ensemble.h): a boundary vertex's row is no Laplacian (its
  // neighbours lie on one side, so even the urshape itself has a large one, pointing inward),
  // and penalizing it would pull every boundary into its part. Its row is dropped: the energy
  // sums over the interior vertices. A closed urshape has none.
  std::map<std::pair<int, int>, int> edge_faces;
  for (Eigen::Index f = 0; f < U.F.rows(); ++f)
    for (int c = 0; c < 3; ++c) {
      const int a = U.F(f, c), b = U.F(f, (c + 1) % 3);
      ++edge_faces[{std::min(a, b), std::max(a, b)}];
    }
  for (const auto& e : edge_faces)
    if (e.second == 1) r.dinv[e.first.first] = r.dinv[e.first.second] = 0;
  return r;
}

struct Problem {
  int n = 0;
  Eigen::Index m = 0;
  const Eigen::VectorXd* w = nullptr;
  Eigen::VectorXd sw;  // √w
  const Regularizer* K = nullptr;
  bool tangential = true;                             // EnsembleOptions::tangential_regularizer
  std::vector<Eigen::MatrixXd> nrm;                   // per shape m × 3 unit normals (of the base points' faces)
  double mu = 0, delta = 0;
  std::vector<Eigen::MatrixXd> base;                  // per shape m × 3
  std::vector<Eigen::MatrixXd> t1, t2;                // per shape m × 3 tangent bases
  std::vector<Eigen::Matrix3d> R;
  std::vector<Eigen::Vector3d> t;
  double last_entropy = 0, last_reg = 0, last_anchor = 0;
  std::vector<std::vector<EnsembleAnchor>> anchors;  // per shape (EnsembleOptions::anchors)
  int fixed = -1;  // a shape whose points do not move (EnsembleOptions::fixed_shape)
  bool normalized = true;  // EnsembleOptions::normalized_entropy

  int threads = 0;  // EnsembleOptions::threads: the per-shape work of each evaluation
  template <class Body>
  void each_shape(Body body) const {
    parallel_for(n, threads, body);
  }

  // Shape i's positions from the tangent offsets v (2 per point per shape: v[2(i m + j) + {0, 1}]).
  void position(const Eigen::VectorXd& v, int i, Eigen::MatrixXd& x) const {
    x = base[static_cast<std::size_t>(i)];
    for (Eigen::Index j = 0; j < m; ++j) {
      const double a = v[2 * (i * m + j)], b = v[2 * (i * m + j) + 1];
      x.row(j) += a * t1[static_cast<std::size_t>(i)].row(j) + b * t2[static_cast<std::size_t>(i)].row(j);
    }
  }
  void positions(const Eigen::VectorXd& v, std::vector<Eigen::MatrixXd>& X) const {
    X.resize(static_cast<std::size_t>(n));
    each_shape([&](int i) { position(v, i, X[static_cast<std::size_t>(i)]); });
  }

  // Per-shape work buffers, kept between evaluations (no m × 3 temporaries per evaluation).
  std::vector<Eigen::MatrixXd> Yb, KXb, Rb, Gyb, Xb, GXb;
  Eigen::MatrixXd meanb;
  std::vector<Eigen::VectorXd> RNb;
  void buffers() {
    for (auto* b : {&Yb, &KXb, &Rb, &Gyb, &Xb, &GXb})
      if (static_cast<int>(b->size()) != n) b->assign(static_cast<std::size_t>(n), Eigen::MatrixXd(m, 3));
    if (static_cast<int>(RNb.size()) != n) RNb.assign(static_cast<std::size_t>(n), Eigen::VectorXd(m));
  }

  // E and dE/dX (per shape m × 3) at positions X (v given: X is computed from it first, in
  // the same parallel pass). The per-shape work runs on `threads`; every sum over the shapes is
  // taken in shape order, so the value does not depend on the threads.
  // tangent (with grad): the gradient in the tangent offsets (operator()), in the same pass.
  double energy(std::vector<Eigen::MatrixXd>& X, std::vector<Eigen::MatrixXd>* grad, double d, const Eigen::VectorXd* v = nullptr,
                Eigen::VectorXd* tangent = nullptr) {
    buffers();
    // aligned, centred, weighted: Z_i = √w ⊙ (R_i x_i + t_i − mean)
    std::vector<Eigen::MatrixXd>& Y = Yb;
    // E_L = Σ_j d_j |P_j (L x)_j|² (P_j: the tangent projection at the point, or I); its
    // gradient Lᵀ (2 d ⊙ P L x).
    std::vector<Eigen::MatrixXd>& KX = KXb;
    std::vector<double> el_i(static_cast<std::size_t>(n), 0.0);
    if (v && static_cast<int>(X.size()) != n) X.assign(static_cast<std::size_t>(n), Eigen::MatrixXd(m, 3));
    each_shape([&](int i) {
      const std::size_t u = static_cast<std::size_t>(i);
      if (v) position(*v, i, X[u]);
      Y[u].noalias() = X[u] * R[u].transpose();
      Y[u].rowwise() += t[u].transpose();
      Eigen::MatrixXd& r = Rb[u];
      r.noalias() = K->L * X[u];
      if (tangential) {
        const Eigen::MatrixXd& N = nrm[u];
        Eigen::VectorXd& rn = RNb[u];
        rn = r.cwiseProduct(N).rowwise().sum();
        r -= (N.array().colwise() * rn.array()).matrix();
      }
      el_i[u] = (r.rowwise().squaredNorm().array() * K->dinv.array()).sum();
      r.array().colwise() *= K->dinv.array();
      KX[u].noalias() = K->L.transpose() * r;
    });
    // Centred and weighted, in blocks of rows on the threads: per block the mean over the
    // shapes in shape order, then each shape's rows (each entry the same operations as over
    // whole matrices: the same bits).
    Eigen::MatrixXd& mean = meanb;
    mean.setZero(m, 3);
    {
      const Eigen::Index block = 512, blocks = (m + block - 1) / block;
      parallel_for(static_cast<int>(blocks), threads, [&](int b) {
        const Eigen::Index r0 = b * block, len = std::min(block, m - r0);
        auto rows = mean.middleRows(r0, len);
        for (int i = 0; i < n; ++i) rows += Y[static_cast<std::size_t>(i)].middleRows(r0, len);
        rows /= n;
        for (int i = 0; i < n; ++i) {
          auto y = Y[static_cast<std::size_t>(i)].middleRows(r0, len);
          y -= rows;
          y.array().colwise() *= sw.segment(r0, len).array();
        }
      });
    }
    // G's upper triangle row by row on the threads (each entry one product's sum, as serially).
    Eigen::MatrixXd G(n, n);
    each_shape([&](int i) {
      for (int k = i; k < n; ++k) G(i, k) = Y[static_cast<std::size_t>(i)].cwiseProduct(Y[static_cast<std::size_t>(k)]).sum();
    });
    for (int i = 0; i < n; ++i)
      for (int k = i + 1; k < n; ++k) G(k, i) = G(i, k);
    // normalized: A = G / s + δ I with s = tr G / n (the spectrum's shape only: shrinking all
    // variance by sliding points to where the shapes agree gains nothing; δ is then relative)
    const double s = normalized ? std::max(G.trace() / n, 1e-300) : 1.0;
    Eigen::MatrixXd A = G / s;
    A.diagonal().array() += d;
    Eigen::LDLT<Eigen::MatrixXd> ldlt(A);
    const double eh = ldlt.vectorD().array().log().sum();
    double el = 0;
    for (int i = 0; i < n; ++i) el += el_i[static_cast<std::size_t>(i)];
    double ea = 0;  // E_A = Σ w |x − target|²
    for (std::size_t i = 0; i < anchors.size(); ++i)
      for (const EnsembleAnchor& a : anchors[i]) ea += a.weight * (X[i].row(a.vertex).transpose() - a.target).squaredNorm();
    last_entropy = eh;
    last_reg = mu * el;
    last_anchor = ea;
    if (grad) {
      // dE_H/dG = A⁻¹ / s − tr(A⁻¹ G) / (n s²) I  (the second term: normalized only)
      const Eigen::MatrixXd Ainv = ldlt.solve(Eigen::MatrixXd::Identity(n, n));
      Eigen::MatrixXd Ginv = Ainv / s;
      if (normalized) Ginv.diagonal().array() -= (Ainv * G).trace() / (n * s * s);
      if (static_cast<int>(grad->size()) != n) grad->assign(static_cast<std::size_t>(n), Eigen::MatrixXd(m, 3));
      each_shape([&](int i) {
        Eigen::MatrixXd& gy = Gyb[static_cast<std::size_t>(i)];  // dE_H/dZ_i = 2 Σ_k Z_k Ginv_ki
        gy.setZero();
        for (int k = 0; k < n; ++k) gy += (2.0 * Ginv(k, i)) * Y[static_cast<std::size_t>(k)];
        gy.array().colwise() *= sw.array();  // dZ/dY = √w (the centring drops out: Σ_i Z_i = 0)
        Eigen::MatrixXd& gi = (*grad)[static_cast<std::size_t>(i)];
        gi.noalias() = gy * R[static_cast<std::size_t>(i)];
        gi += 2.0 * mu * KX[static_cast<std::size_t>(i)];
        if (static_cast<std::size_t>(i) < anchors.size())
          for (const EnsembleAnchor& a : anchors[static_cast<std::size_t>(i)])
            gi.row(a.vertex) += (2.0 * a.weight * (X[static_cast<std::size_t>(i)].row(a.vertex).transpose() - a.target)).transpose();
        if (tangent) {
          Eigen::VectorXd& g = *tangent;
          const bool frozen = i == fixed;
          const Eigen::MatrixXd &a = t1[static_cast<std::size_t>(i)], &b = t2[static_cast<std::size_t>(i)];
          for (Eigen::Index j = 0; j < m; ++j) {
            g[2 * (i * m + j)] = frozen ? 0.0 : gi.row(j).dot(a.row(j));
            g[2 * (i * m + j) + 1] = frozen ? 0.0 : gi.row(j).dot(b.row(j));
          }
        }
      });
    }
    return eh + mu * el + ea;
  }

  double operator()(const Eigen::VectorXd& v, Eigen::VectorXd& g) {
    std::vector<Eigen::MatrixXd>& X = Xb;
    std::vector<Eigen::MatrixXd>& GX = GXb;
    buffers();
    return energy(X, &GX, delta, &v, &g);
  }
};

}  // namespace

EnsembleResult optimize_ensemble(const std::vector<Mesh>& shapes, const Mesh& U,
                                 const std::vector<std::vector<SurfacePoint>>& initial, const Eigen::VectorXd& weights,
                                 const EnsembleOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  const int n = static_cast<int>(shapes.size());
  const Eigen::Index m = U.V.rows();
  if (n < 2) throw Error(ErrorKind::Usage, "an ensemble needs at least 2 shapes");
  if (static_cast<int>(initial.size()) != n) throw Error(ErrorKind::Usage, "one initial point set per shape is needed");
  for (int i = 0; i < n; ++i) {
    if (static_cast<Eigen::Index>(initial[static_cast<std::size_t>(i)].size()) != m)
      throw Error(ErrorKind::Usage, "shape " + std::to_string(i) + ": the initial points are not one per urshape vertex");
    for (const SurfacePoint& p : initial[static_cast<std::size_t>(i)])
      if (p.face < 0 || p.face >= shapes[static_cast<std::size_t>(i)].F.rows())
        throw Error(ErrorKind::Usage, "shape " + std::to_string(i) + ": an initial point's face is out of range");
  }
  if (weights.size() != m) throw Error(ErrorKind::Usage, "one weight per urshape vertex is needed");
  if (o.iterations < 0 || o.inner_iterations < 1 || !(o.delta_start > 0) || !(o.delta_end > 0) || !(o.laplacian_weight >= 0))
    throw Error(ErrorKind::Usage, "ensemble options: iterations ≥ 0, inner_iterations ≥ 1, δ > 0, laplacian_weight ≥ 0");

  std::vector<SurfaceProjector> proj;
  proj.reserve(static_cast<std::size_t>(n));
  for (const Mesh& s : shapes) proj.emplace_back(s);
  const Regularizer K = laplacian_energy_matrix(U, o.regularizer);
  Problem P;
  P.n = n;
  P.m = m;
  P.w = &weights;
  P.sw = weights.cwiseMax(0).cwiseSqrt();
  P.K = &K;
  P.fixed = o.fixed_shape;
  P.tangential = o.tangential_regularizer;
  P.normalized = o.normalized_entropy;
  P.threads = o.threads;
  const double areaU = surface_area(U);
  // Scale-invariant either way: the graph E_L grows with length², the cotan one does not.
  P.mu = o.regularizer == EnsembleOptions::Regularizer::Graph ? o.laplacian_weight / areaU : o.cotan_weight;

  std::vector<Eigen::MatrixXd> vnormals(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const Mesh& S = shapes[static_cast<std::size_t>(i)];
    Eigen::MatrixXd& N = vnormals[static_cast<std::size_t>(i)];
    N = Eigen::MatrixXd::Zero(S.V.rows(), 3);
    for (Eigen::Index f = 0; f < S.F.rows(); ++f) {
      const Eigen::Vector3d a = S.V.row(S.F(f, 0)), b = S.V.row(S.F(f, 1)), c = S.V.row(S.F(f, 2));
      const Eigen::RowVector3d fn = (b - a).cross(c - a).transpose();  // area-weighted
      for (int k = 0; k < 3; ++k) N.row(S.F(f, k)) += fn;
    }
  }
  EnsembleResult res;
  res.points = initial;
  Eigen::VectorXd wcur = weights;
  auto refresh = [&]() {  // positions, tangent frames, rigid fit of the current points
    // (every row is written below: the storage of the previous refresh is kept)
    for (auto* b : {&P.base, &P.t1, &P.t2, &P.nrm})
      if (static_cast<int>(b->size()) != n) b->assign(static_cast<std::size_t>(n), Eigen::MatrixXd(m, 3));
    parallel_for(n, o.threads, [&](int i) {  // per shape (each its own projector)
      for (Eigen::Index j = 0; j < m; ++j) {
        const SurfacePoint& p = res.points[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)];
        P.base[static_cast<std::size_t>(i)].row(j) = proj[static_cast<std::size_t>(i)].position(p).transpose();
        Eigen::Vector3d a, b, nn;
        proj[static_cast<std::size_t>(i)].frame(p.face, a, b, nn);
        P.t1[static_cast<std::size_t>(i)].row(j) = a.transpose();
        P.t2[static_cast<std::size_t>(i)].row(j) = b.transpose();
        // the smooth (Phong) normal at the point: area-weighted vertex normals interpolated
        const Mesh& Si = shapes[static_cast<std::size_t>(i)];
        Eigen::Vector3d ns = Eigen::Vector3d::Zero();
        for (int c = 0; c < 3; ++c) ns += p.b[c] * vnormals[static_cast<std::size_t>(i)].row(Si.F(p.face, c)).transpose();
        P.nrm[static_cast<std::size_t>(i)].row(j) = (ns.norm() > 0 ? ns.normalized() : nn).transpose();
      }
    });
    if (o.deformed_weights) {
      // Eq. 4.7 integrates over the deformed meshes x_i(U): each point's weight is its vertex
      // area on the deformed urshape, averaged over the shapes (lagged: fixed within an L-BFGS run).
      Eigen::VectorXd wd = Eigen::VectorXd::Zero(m);
      for (int i = 0; i < n; ++i) {
        Eigen::VectorXd wi = Eigen::VectorXd::Zero(m);
        const Eigen::MatrixXd& X = P.base[static_cast<std::size_t>(i)];
        for (Eigen::Index f = 0; f < U.F.rows(); ++f) {
          const Eigen::Vector3d a = X.row(U.F(f, 0)), b = X.row(U.F(f, 1)), c = X.row(U.F(f, 2));
          const double A = 0.5 * (b - a).cross(c - a).norm();
          for (int k = 0; k < 3; ++k) wi[U.F(f, k)] += A / 3;
        }
        if (wi.sum() > 0) wd += wi / wi.sum();
      }
      P.sw = (wd / n).cwiseSqrt();
      wcur = wd / n;
    }
    // the rigid alignment only (the model's PCA is not needed here)
    ProcrustesAlignment pa = generalized_procrustes(P.base, wcur, ShapeModelOptions{}.procrustes_iterations, o.threads);
    P.R = std::move(pa.rotation);
    P.t = std::move(pa.translation);
  };
  refresh();
  // δ relative to the mean eigenvalue of the initial G (tr G₀ / n).
  P.delta = 1;
  {
    std::vector<Eigen::MatrixXd> X = P.base;
    P.energy(X, nullptr, 0.0);
  }
  double trace0 = 0;
  {
    Eigen::MatrixXd mean = Eigen::MatrixXd::Zero(m, 3);
    std::vector<Eigen::MatrixXd> Y(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) {
      Y[static_cast<std::size_t>(i)] = (P.base[static_cast<std::size_t>(i)] * P.R[static_cast<std::size_t>(i)].transpose()).rowwise() + P.t[static_cast<std::size_t>(i)].transpose();
      mean += Y[static_cast<std::size_t>(i)];
    }
    mean /= n;
    for (int i = 0; i < n; ++i) trace0 += ((Y[static_cast<std::size_t>(i)] - mean).rowwise().squaredNorm().array() * weights.array()).sum();
  }
  const double scale = o.normalized_entropy ? 1.0 : std::max(trace0 / n, 1e-300);
  const double d_end = o.delta_end * scale;
  auto record = [&]() {
    const double e = P.energy(P.base, nullptr, d_end);
    res.energy.push_back(e);
    res.entropy.push_back(P.last_entropy);
    res.regularizer.push_back(P.last_reg);
    res.anchor.push_back(P.last_anchor);
  };
  auto set_anchors = [&]() {
    if (!o.anchors) return;
    P.anchors.assign(static_cast<std::size_t>(n), {});
    o.anchors(P.base, P.anchors);
    if (static_cast<int>(P.anchors.size()) != n) throw Error(ErrorKind::Usage, "ensemble anchors: one list per shape is needed");
    for (const auto& l : P.anchors)
      for (const EnsembleAnchor& a : l)
        if (a.vertex < 0 || a.vertex >= m || !(a.weight >= 0) || !a.target.allFinite())
          throw Error(ErrorKind::Usage, "ensemble anchors: a vertex out of range or a bad weight / target");
  };
  set_anchors();
  record();

  LBFGSpp::LBFGSParam<double> param;
  param.m = 8;
  param.max_iterations = o.inner_iterations;
  param.epsilon = 1e-8;
  param.epsilon_rel = 0;
  param.max_linesearch = 30;
  // One solver for all outer iterations: minimize() resets its state (LBFGS.h reset(): no
  // correction pair of an earlier run is read), and its n × 2m history keeps its storage (a
  // fresh solver per run allocated it anew each time: 13 MB for ten 5k shapes, page faults
  // on every first touch).
  LBFGSpp::LBFGSSolver<double, LBFGSpp::LineSearchBacktracking> solver(param);
  std::vector<Eigen::MatrixXd> X;
  Eigen::VectorXd v;
  for (int it = 0; it < o.iterations; ++it) {
    const double f = o.iterations > 1 ? static_cast<double>(it) / (o.iterations - 1) : 1.0;
    P.delta = scale * o.delta_start * std::pow(o.delta_end / o.delta_start, f);
    res.delta.push_back(P.delta);
    v.setZero(2 * n * m);
    double fx = 0;
    try {
      solver.minimize(P, v, fx);
    } catch (const std::runtime_error&) {
      // LBFGS++ throws when the line search fails (e.g. at a kink of the projection): keep
      // the best point it reached, which v holds.
    }
    P.positions(v, X);
    parallel_for(n, o.threads, [&](int i) {
      for (Eigen::Index j = 0; j < m; ++j) {
        SurfacePoint& p = res.points[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)];
        p = proj[static_cast<std::size_t>(i)].project(p, X[static_cast<std::size_t>(i)].row(j).transpose());
      }
    });
    refresh();
    set_anchors();
    record();
    if (o.progress && !o.progress(static_cast<double>(it + 1) / o.iterations))
      throw Error(ErrorKind::Cancelled, "ensemble optimization cancelled");
  }
  res.positions = P.base;
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

}  // namespace meshmatch
