#include <meshmatch/spectral/green_alignment.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <random>

#include <meshmatch/util/error.h>
#include <meshmatch/util/parallel.h>

#include "../util/kd_nearest.h"

namespace meshmatch {

namespace {

using RowMat = detail::KdRowMatrix;

// Σ w (aᵀx + c)² accumulated as normal equations over x = [vec_row(B); t; t̃].
struct Normal {
  int d;
  Eigen::MatrixXd H;
  Eigen::VectorXd g;
  double c = 0;
  explicit Normal(int d_) : d(d_), H(Eigen::MatrixXd::Zero(d_ * d_ + 2 * d_, d_ * d_ + 2 * d_)), g(Eigen::VectorXd::Zero(d_ * d_ + 2 * d_)) {}
  int b(int row, int col) const { return row * d + col; }
  int t(int j) const { return d * d + j; }
  int tt(int i) const { return d * d + d + i; }
  // One residual: Σ coef[k]·x[idx[k]] + constant.
  void add(const std::vector<int>& idx, const std::vector<double>& coef, double constant, double w) {
    for (std::size_t a = 0; a < idx.size(); ++a) {
      g[idx[a]] += w * coef[a] * constant;
      for (std::size_t b2 = 0; b2 < idx.size(); ++b2) H(idx[a], idx[b2]) += w * coef[a] * coef[b2];
    }
    c += w * constant * constant;
  }
  double energy(const Eigen::VectorXd& x) const { return x.dot(H * x) + 2 * g.dot(x) + c; }
};

// Point constraints (Eq. 5.25) as normal-equation blocks: each output row j of [B t] sees the
// same Gram matrix of [g_p; 1], so they are added blockwise (O(n k²) instead of O(n k⁴)).
void add_points(Normal& N, const Eigen::MatrixXd& Gs, const Eigen::MatrixXd& Gt, const std::vector<std::pair<int, int>>& pairs,
                const Eigen::VectorXd& lam_s, const Eigen::VectorXd& lam_t, double alpha, bool with_t) {
  if (pairs.empty()) return;
  const int d = N.d;
  const double w = 1.0 / static_cast<double>(pairs.size());
  // ‖B g_p + t − g_q‖²
  Eigen::MatrixXd gram = Eigen::MatrixXd::Zero(d + 1, d + 1);
  Eigen::MatrixXd cross = Eigen::MatrixXd::Zero(d, d + 1);  // Σ g_q[j] [g_p;1]ᵀ
  double cc = 0;
  Eigen::VectorXd a(d + 1);
  for (const auto& [p, q] : pairs) {
    a.head(d) = Gs.row(p).transpose();
    a[d] = 1.0;
    gram += a * a.transpose();
    cross += Gt.row(q).transpose() * a.transpose();
    cc += Gt.row(q).squaredNorm();
  }
  const int m = with_t ? d + 1 : d;
  for (int j = 0; j < d; ++j) {
    std::vector<int> idx(static_cast<std::size_t>(m));
    for (int i = 0; i < d; ++i) idx[static_cast<std::size_t>(i)] = N.b(j, i);
    if (with_t) idx[static_cast<std::size_t>(d)] = N.t(j);
    for (int u = 0; u < m; ++u) {
      N.g[idx[static_cast<std::size_t>(u)]] -= w * cross(j, u);
      for (int v = 0; v < m; ++v) N.H(idx[static_cast<std::size_t>(u)], idx[static_cast<std::size_t>(v)]) += w * gram(u, v);
    }
  }
  N.c += w * cc;
  if (alpha <= 0) return;
  // α ‖Π_M F g_q + t̃ − g_p‖²: row i of Π_M F g_q is Σ_j B_ji (λ^N_j / λ^M_i) g_q[j] (Eq. 5.11).
  Eigen::MatrixXd gram2 = Eigen::MatrixXd::Zero(d + 1, d + 1);
  Eigen::MatrixXd cross2 = Eigen::MatrixXd::Zero(d, d + 1);  // Σ g_p[i] [λ⊙g_q; 1]ᵀ
  double cc2 = 0;
  for (const auto& [p, q] : pairs) {
    a.head(d) = lam_t.cwiseProduct(Gt.row(q).transpose());
    a[d] = 1.0;
    gram2 += a * a.transpose();
    cross2 += Gs.row(p).transpose() * a.transpose();
    cc2 += Gs.row(p).squaredNorm();
  }
  for (int i = 0; i < d; ++i) {
    const double s = 1.0 / lam_s[i];
    std::vector<int> idx(static_cast<std::size_t>(m));
    std::vector<double> scale(static_cast<std::size_t>(m));
    for (int j = 0; j < d; ++j) idx[static_cast<std::size_t>(j)] = N.b(j, i), scale[static_cast<std::size_t>(j)] = s;
    if (with_t) idx[static_cast<std::size_t>(d)] = N.tt(i), scale[static_cast<std::size_t>(d)] = 1.0;
    for (int u = 0; u < m; ++u) {
      N.g[idx[static_cast<std::size_t>(u)]] -= alpha * w * scale[static_cast<std::size_t>(u)] * cross2(i, u);
      for (int v = 0; v < m; ++v)
        N.H(idx[static_cast<std::size_t>(u)], idx[static_cast<std::size_t>(v)]) +=
            alpha * w * scale[static_cast<std::size_t>(u)] * scale[static_cast<std::size_t>(v)] * gram2(u, v);
    }
  }
  N.c += alpha * w * cc2;
}

// Functional constraints (Eq. 5.26) in spectral coefficients f (on M) and h (on N), k each.
void add_functional(Normal& N, const std::vector<std::pair<Eigen::VectorXd, Eigen::VectorXd>>& fh, const Eigen::VectorXd& lam_s,
                    const Eigen::VectorXd& lam_t, double alpha, bool with_t) {
  if (fh.empty()) return;
  const int d = N.d;
  const double w = 1.0 / static_cast<double>(fh.size());
  std::vector<int> idx;
  std::vector<double> coef;
  for (const auto& [f, h] : fh) {
    // ‖F h − f‖², F from Eq. 5.11 with unit areas:
    //   (F h)_1   = h_1 + Σ_j t_j λ^N_j h_j
    //   (F h)_i+1 = Σ_j B_ji (λ^N_j / λ^M_i) h_j+1
    idx.clear();
    coef.clear();
    if (with_t)
      for (int j = 0; j < d; ++j) idx.push_back(N.t(j)), coef.push_back(lam_t[j] * h[j + 1]);
    N.add(idx, coef, h[0] - f[0], w);
    for (int i = 0; i < d; ++i) {
      idx.clear();
      coef.clear();
      for (int j = 0; j < d; ++j) idx.push_back(N.b(j, i)), coef.push_back(lam_t[j] / lam_s[i] * h[j + 1]);
      N.add(idx, coef, -f[i + 1], w);
    }
    if (alpha <= 0) continue;
    // α ‖Δ_N⁺ Fᵀ Δ_M f − Π_N h‖² = α ‖B f_{2..k} − h_{2..k}‖² (the t terms vanish).
    for (int j = 0; j < d; ++j) {
      idx.clear();
      coef.clear();
      for (int i = 0; i < d; ++i) idx.push_back(N.b(j, i)), coef.push_back(f[i + 1]);
      N.add(idx, coef, -h[j + 1], alpha * w);
    }
  }
}

// α = 0 (the default): the normal equations in Kronecker form. With Y = [B t] (d × m; m = d + 1
// with t, m = d for the initial solve of Eq. 5.27, where t = 0) the energy of Eq. 5.25/5.26 is
//   E(Y) = Σ_j Y_j G Y_jᵀ + Σ_i s_i Y_{:,i}ᵀ M Y_{:,i} + ε‖B‖² + 2⟨L, Y⟩ + c,
// G = Σ w [g_p; 1][g_p; 1]ᵀ over the point pairs (the same for every output row j), M = Σ w a aᵀ
// over the functional constraints with a_j = λ^N_j h_{j+1} (the same for every column i, scaled
// by s_i = 1/(λ^M_i)², s_t = 1: Eq. 5.11's (F h)_{i+1} = Σ_j B_ji λ^N_j/λ^M_i h_{j+1}, (F h)_1 =
// h_1 + Σ_j t_j λ^N_j h_{j+1}). Its stationarity, Y G + M Y S + ε Y = −L, decouples in M's
// eigenbasis (M = U Λ Uᵀ, Ỹ = Uᵀ Y) into one m × m system per row r: Ỹ_r (G + Λ_r S + ε I) =
// −(Uᵀ L)_r. The same quadratic as Normal's (its H is I ⊗ G plus Σ_i e_i e_iᵀ ⊗ s_i M, up to the
// order of the unknowns), so the same minimizer, up to rounding.
struct KronNormal {
  int d, m;
  Eigen::MatrixXd G, M, L;
  Eigen::VectorXd s;
  double c = 0, eps = 0;
  KronNormal(int d_, bool with_t, const Eigen::VectorXd& lam_s)
      : d(d_), m(with_t ? d_ + 1 : d_), G(Eigen::MatrixXd::Zero(m, m)), M(Eigen::MatrixXd::Zero(d_, d_)), L(Eigen::MatrixXd::Zero(d_, m)),
        s(Eigen::VectorXd::Ones(m)) {
    for (int i = 0; i < d; ++i) s[i] = 1.0 / (lam_s[i] * lam_s[i]);
  }
  double energy(const Eigen::MatrixXd& Y) const {
    double e = (Y * G).cwiseProduct(Y).sum() + (M * Y).cwiseProduct(Y * s.asDiagonal()).sum() + 2.0 * L.cwiseProduct(Y).sum() + c;
    return e + eps * Y.leftCols(d).squaredNorm();
  }
};

void add_points_kron(KronNormal& K, const Eigen::MatrixXd& Gs, const Eigen::MatrixXd& Gt, const std::vector<std::pair<int, int>>& pairs) {
  if (pairs.empty()) return;
  const int d = K.d, m = K.m;
  const double w = 1.0 / static_cast<double>(pairs.size());
  Eigen::MatrixXd gram = Eigen::MatrixXd::Zero(d + 1, d + 1);
  Eigen::MatrixXd cross = Eigen::MatrixXd::Zero(d, d + 1);  // Σ g_q [g_p; 1]ᵀ
  double cc = 0;
  Eigen::VectorXd a(d + 1);
  for (const auto& [p, q] : pairs) {
    a.head(d) = Gs.row(p).transpose();
    a[d] = 1.0;
    gram.selfadjointView<Eigen::Lower>().rankUpdate(a);
    cross += Gt.row(q).transpose() * a.transpose();
    cc += Gt.row(q).squaredNorm();
  }
  gram.triangularView<Eigen::StrictlyUpper>() = gram.transpose();
  K.G += w * gram.topLeftCorner(m, m);
  K.L -= w * cross.leftCols(m);
  K.c += w * cc;
}

void add_functional_kron(KronNormal& K, const std::vector<std::pair<Eigen::VectorXd, Eigen::VectorXd>>& fh, const Eigen::VectorXd& lam_s,
                         const Eigen::VectorXd& lam_t) {
  if (fh.empty()) return;
  const int d = K.d;
  const double w = 1.0 / static_cast<double>(fh.size());
  Eigen::VectorXd a(d);
  for (const auto& [f, h] : fh) {
    a = lam_t.cwiseProduct(h.segment(1, d));
    K.M.selfadjointView<Eigen::Lower>().rankUpdate(a, w);
    const double r0 = h[0] - f[0];
    if (K.m > d) K.L.col(d) += (w * r0) * a;  // the t residual
    K.c += w * r0 * r0;
    for (int i = 0; i < d; ++i) {
      K.L.col(i) -= (w * f[i + 1] / lam_s[i]) * a;
      K.c += w * f[i + 1] * f[i + 1];
    }
  }
  K.M.triangularView<Eigen::StrictlyUpper>() = K.M.transpose();
}

// M's eigenbasis, once per solve (M is the functional constraints', the same in every
// iteration), and the per-row systems' storage.
struct KronWorkspace {
  Eigen::MatrixXd U, Yt, Rt, A;
  Eigen::VectorXd lambda;
  void prepare(const KronNormal& K) {
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(K.M);
    if (es.info() != Eigen::Success) throw Error(ErrorKind::Numerical, "Green's alignment: the functional constraints' Gram matrix has no eigenbasis");
    U = es.eigenvectors();
    lambda = es.eigenvalues().cwiseMax(0.0);  // PSD: a negative one is rounding
  }
};

// The minimizer Y (d × m) of K's energy, with the dense path's ridge (1e-12 of the largest
// diagonal entry) on every unknown.
void solve_kron(const KronNormal& K, KronWorkspace& w, Eigen::MatrixXd& Y) {
  const int d = K.d, m = K.m;
  double diag = 0;
  for (int j = 0; j < d; ++j)
    for (int i = 0; i < m; ++i) diag = std::max(diag, std::abs(K.G(i, i) + K.s[i] * K.M(j, j) + (i < d ? K.eps : 0.0)));
  const double ridge = 1e-12 * std::max(1.0, diag);
  w.Rt.noalias() = -(w.U.transpose() * K.L);
  w.Yt.resize(d, m);
  for (int r = 0; r < d; ++r) {
    w.A = K.G;
    for (int i = 0; i < m; ++i) w.A(i, i) += w.lambda[r] * K.s[i] + (i < d ? K.eps : 0.0) + ridge;
    Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt(w.A);
    if (llt.info() != Eigen::Success) throw Error(ErrorKind::Numerical, "Green's alignment: the normal equations are singular");
    w.Yt.row(r) = llt.solve(w.Rt.row(r).transpose()).transpose();
  }
  Y.noalias() = w.U * w.Yt;
}

// solve_normal's storage, kept across an alignment's iterations (the same sizes every time:
// no allocation per iteration, which in the threaded WASM build serialized the finalists'
// alignments on the allocator's lock).
struct NormalWorkspace {
  std::vector<int> map;
  Eigen::MatrixXd H;
  Eigen::VectorXd g, y, x;
};

const Eigen::VectorXd& solve_normal(const Normal& N, const std::vector<char>& active, NormalWorkspace& w) {
  w.map.clear();
  for (int i = 0; i < static_cast<int>(active.size()); ++i)
    if (active[static_cast<std::size_t>(i)]) w.map.push_back(i);
  const std::vector<int>& map = w.map;
  const int m = static_cast<int>(map.size());
  Eigen::MatrixXd& H = w.H;
  Eigen::VectorXd& g = w.g;
  H.resize(m, m);
  g.resize(m);
  // The lower triangle only: all the factorization reads.
  for (int b = 0; b < m; ++b)
    for (int a = b; a < m; ++a) H(a, b) = N.H(map[static_cast<std::size_t>(a)], map[static_cast<std::size_t>(b)]);
  for (int a = 0; a < m; ++a) g[a] = N.g[map[static_cast<std::size_t>(a)]];
  // A tiny ridge keeps unconstrained directions at 0 rather than undefined.
  const double ridge = 1e-12 * std::max(1.0, H.diagonal().cwiseAbs().maxCoeff());
  H.diagonal().array() += ridge;
  // H is a sum of squares plus the ridge (and ε‖B‖² in the initial solve): symmetric positive
  // definite, so Cholesky without pivoting, blocked and in place (Eigen's LLT on a Ref). The
  // pivoting LDLᵀ it replaced is unblocked (a matrix–vector product per column): 1.93 → 1.53 ms
  // natively and 3.14 → 2.14 ms in WebAssembly for a 399 × 399 system (about 330 per match).
  Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt(H);
  if (llt.info() != Eigen::Success) throw Error(ErrorKind::Numerical, "Green's alignment: the normal equations are singular");
  g = -g;
  w.y = llt.solve(g);
  w.x.setZero(static_cast<Eigen::Index>(active.size()));
  for (int a = 0; a < m; ++a) w.x[map[static_cast<std::size_t>(a)]] = w.y[a];
  return w.x;
}

using KDTree = detail::KdTree;

std::vector<int> nearest(const KDTree& tree, const RowMat& queries) {
  std::vector<int> out(static_cast<std::size_t>(queries.rows()));
  for (Eigen::Index i = 0; i < queries.rows(); ++i) out[static_cast<std::size_t>(i)] = static_cast<int>(detail::kd_nearest(tree, queries.row(i).data(), -1));
  return out;
}

std::vector<int> nearest(const RowMat& data, const RowMat& queries) {
  KDTree tree(static_cast<std::size_t>(data.cols()), std::cref(data), 10);
  return nearest(tree, queries);
}

}  // namespace

namespace detail {
// nearest(data, queries) by a scan, for few queries against points that move every iteration
// (the moved source embedding, Eq. 5.28), warm-started from `out` (the previous iteration's
// answers, if it holds one per query): each squared distance is summed exactly as nanoflann's L2
// metric sums it (groups of four, then the rest), a point is dropped once its partial sum
// exceeds the best so far (partial sums of squares only grow), and of equal distances the
// lowest index wins — the k-d tree's exact answers, without building one per iteration (the
// warm start's small bound drops most points after their first four coordinates, the largest
// ones of the embedding).
//
// The points are visited outward from the query along their first coordinate (sorted by it
// once per call): a point whose first term alone, fl((q₀ − x₀)²), exceeds the best distance so
// far cannot win or tie (the sum only adds non-negative terms, and rounding is monotone, so it
// never falls below its first term), and neither can any point farther along that coordinate,
// so each direction stops there. The answer is the lexicographic minimum of (distance, index)
// over all points whatever the visiting order: the same as the full scan, bit for bit. (NaN
// coordinates: the full scan.)
void nearest_scan(const RowMatrix& data, const RowMatrix& queries, std::vector<int>& out) {
  const Eigen::Index n = data.rows(), dim = data.cols();
  const bool warm = static_cast<Eigen::Index>(out.size()) == queries.rows();
  if (!warm) out.assign(static_cast<std::size_t>(queries.rows()), 0);
  auto distance = [&](const double* q, const double* x, double bound) {
    double r = 0;
    Eigen::Index d = 0;
    for (; d + 3 < dim; d += 4) {
      const double e0 = q[d] - x[d], e1 = q[d + 1] - x[d + 1], e2 = q[d + 2] - x[d + 2], e3 = q[d + 3] - x[d + 3];
      r += e0 * e0 + e1 * e1 + e2 * e2 + e3 * e3;
      if (r > bound) return r;
    }
    for (; d < dim; ++d) {
      const double e0 = q[d] - x[d];
      r += e0 * e0;
    }
    return r;
  };
  // (first coordinate, index), ascending; empty where a first coordinate is NaN
  std::vector<std::pair<double, Eigen::Index>> axis;
  if (dim > 0 && data.col(0).allFinite()) {
    axis.resize(static_cast<std::size_t>(n));
    for (Eigen::Index p = 0; p < n; ++p) axis[static_cast<std::size_t>(p)] = {data(p, 0), p};
    std::sort(axis.begin(), axis.end());
  }
  for (Eigen::Index i = 0; i < queries.rows(); ++i) {
    const double* q = queries.row(i).data();
    Eigen::Index arg = warm ? out[static_cast<std::size_t>(i)] : 0;
    double best = distance(q, data.row(arg).data(), std::numeric_limits<double>::infinity());
    auto consider = [&](Eigen::Index p) {
      const double r = distance(q, data.row(p).data(), best);
      if (r < best || (r == best && p < arg)) best = r, arg = p;
    };
    if (axis.empty() || !std::isfinite(q[0])) {
      for (Eigen::Index p = 0; p < n; ++p) consider(p);
    } else {
      const double q0 = q[0];
      const std::size_t mid = static_cast<std::size_t>(
          std::lower_bound(axis.begin(), axis.end(), q0, [](const std::pair<double, Eigen::Index>& a, double v) { return a.first < v; }) - axis.begin());
      for (std::size_t j = mid; j < axis.size(); ++j) {
        const double e = q0 - axis[j].first;
        if (e * e > best) break;
        consider(axis[j].second);
      }
      for (std::size_t j = mid; j-- > 0;) {
        const double e = q0 - axis[j].first;
        if (e * e > best) break;
        consider(axis[j].second);
      }
    }
    out[static_cast<std::size_t>(i)] = static_cast<int>(arg);
  }
}

}  // namespace detail

std::vector<int> farthest_point_samples(const Eigen::MatrixXd& E, int count, std::uint64_t seed) {
  const int n = static_cast<int>(E.rows());
  count = std::min(count, n);
  std::vector<int> S;
  if (count <= 0) return S;
  std::mt19937_64 rng(seed);
  int next = static_cast<int>(rng() % static_cast<std::uint64_t>(n));
  Eigen::VectorXd dmin = Eigen::VectorXd::Constant(n, std::numeric_limits<double>::infinity());
  for (int s = 0; s < count; ++s) {
    S.push_back(next);
    dmin = dmin.cwiseMin((E.rowwise() - E.row(next)).rowwise().squaredNorm());
    Eigen::Index arg;
    dmin.maxCoeff(&arg);
    next = static_cast<int>(arg);
  }
  return S;
}

Eigen::MatrixXd functional_map_from_alignment(const SpectralShape& M, const SpectralShape& N, const Eigen::MatrixXd& B,
                                              const Eigen::VectorXd& t) {
  const int k = M.k(), d = k - 1;
  Eigen::MatrixXd F = Eigen::MatrixXd::Zero(k, k);
  // Eq. 5.11 with A_M = A_N = 1: F = Δ_M⁺ Bᵀ Δ_N + φ₁ tᵀ Δ_N + φ₁ φ₁ᵀ.
  F(0, 0) = 1.0;
  for (int j = 0; j < d; ++j) F(0, j + 1) = t[j] * N.lambda[j + 1];
  for (int i = 0; i < d; ++i)
    for (int j = 0; j < d; ++j) F(i + 1, j + 1) = B(j, i) * N.lambda[j + 1] / M.lambda[i + 1];
  return F;
}

Eigen::MatrixXd functional_map_from_points(const SpectralShape& M, const SpectralShape& N, const std::vector<int>& T) {
  if (static_cast<int>(T.size()) != M.num_vertices()) throw Error(ErrorKind::Usage, "the map needs one target per source vertex");
  Eigen::MatrixXd pulled(M.num_vertices(), N.k());
  for (int p = 0; p < M.num_vertices(); ++p) pulled.row(p) = N.phi.row(T[static_cast<std::size_t>(p)]);
  return M.phi.transpose() * M.mass.asDiagonal() * pulled;
}

struct GreenAligner::Impl {
  const SpectralShape& M;
  const SpectralShape& N;
  AlignmentOptions prepared;  // embedding, samples, seed, match_to_all
  int d = 0;
  Eigen::MatrixXd Gs, Gt;     // point embeddings (options.embedding), #V × (k − 1)
  RowMat target;              // Gt, row-major: the k-d tree's points
  std::unique_ptr<KDTree> target_tree;
  std::vector<int> samples_source, samples_target;
  RowMat St;                  // Gt at samples_target
  Impl(const SpectralShape& M_, const SpectralShape& N_, const AlignmentOptions& opt) : M(M_), N(N_), prepared(opt) {}
};

GreenAligner::GreenAligner(const SpectralShape& M, const SpectralShape& N, const AlignmentOptions& opt)
    : impl_(std::make_unique<Impl>(M, N, opt)) {
  if (M.k() != N.k()) throw Error(ErrorKind::Usage, "both shapes need the same number of eigenpairs");
  Impl& m = *impl_;
  m.d = M.k() - 1;
  m.Gs = point_embedding(M, opt.embedding);
  m.Gt = point_embedding(N, opt.embedding);
  m.target = m.Gt;
  m.target_tree = std::make_unique<KDTree>(static_cast<std::size_t>(m.d), std::cref(m.target), detail::kd_leaf_size);
  // Samples by farthest points in the biharmonic metric (Algorithm 1, line 2).
  m.samples_source = farthest_point_samples(point_embedding(M, EmbeddingKind::Green), opt.samples, opt.seed);
  m.samples_target = farthest_point_samples(point_embedding(N, EmbeddingKind::Green), opt.samples, opt.seed + 1);
  m.St.resize(static_cast<Eigen::Index>(m.samples_target.size()), m.d);
  for (std::size_t i = 0; i < m.samples_target.size(); ++i) m.St.row(static_cast<Eigen::Index>(i)) = m.Gt.row(m.samples_target[i]);
}

GreenAligner::~GreenAligner() = default;
GreenAligner::GreenAligner(GreenAligner&&) noexcept = default;
GreenAligner& GreenAligner::operator=(GreenAligner&&) noexcept = default;

namespace {
// nearest() over the rows of `queries` (the dense maps: every vertex), in chunks of 512 rows on
// `threads` threads (parallel_for; the same results for any thread count). Each query is seeded
// with the previous row's answer in its chunk (kd_nearest.h: the same points but where another
// lies at exactly that distance): where a mesh's consecutive vertices lie near each other the
// seed's radius prunes most of the tree at once, elsewhere it costs one distance.
std::vector<int> nearest_parallel(const KDTree& tree, const RowMat& queries, int threads) {
  std::vector<int> out(static_cast<std::size_t>(queries.rows()));
  const int chunk = 512, chunks = static_cast<int>((queries.rows() + chunk - 1) / chunk);
  parallel_for(chunks, threads, [&](int c) {
    const Eigen::Index begin = static_cast<Eigen::Index>(c) * chunk;
    const Eigen::Index end = std::min<Eigen::Index>(queries.rows(), begin + chunk);
    Eigen::Index seed = -1;
    for (Eigen::Index i = begin; i < end; ++i) {
      seed = detail::kd_nearest(tree, queries.row(i).data(), seed);
      out[static_cast<std::size_t>(i)] = static_cast<int>(seed);
    }
  });
  return out;
}
}  // namespace

std::vector<int> GreenAligner::images(const AlignmentResult& r, const std::vector<int>& source_vertices) const {
  const Impl& m = *impl_;
  RowMat q(static_cast<Eigen::Index>(source_vertices.size()), m.d);
  for (std::size_t i = 0; i < source_vertices.size(); ++i) {
    const int v = source_vertices[i];
    if (v < 0 || v >= m.M.num_vertices()) throw Error(ErrorKind::Usage, "vertex " + std::to_string(v) + " is out of range");
    q.row(static_cast<Eigen::Index>(i)) = (r.B * m.Gs.row(v).transpose() + r.t).transpose();
  }
  return nearest(*m.target_tree, q);
}

AlignmentResult GreenAligner::solve(const std::vector<std::pair<int, int>>& C0, const std::vector<FunctionalConstraint>& D0,
                                    const AlignmentOptions& opt) const {
  const auto t0 = std::chrono::steady_clock::now();
  const Impl& m = *impl_;
  const SpectralShape& M = m.M;
  const SpectralShape& N = m.N;
  if (opt.embedding != m.prepared.embedding || opt.samples != m.prepared.samples || opt.seed != m.prepared.seed ||
      opt.match_to_all != m.prepared.match_to_all)
    throw Error(ErrorKind::Usage, "the alignment's embedding, samples, seed and match_to_all must be those the aligner was prepared with");
  if (C0.empty() && D0.empty()) throw Error(ErrorKind::Usage, "at least one point or functional constraint is needed");
  if (opt.alpha < 0 || opt.alpha > 1) throw Error(ErrorKind::Usage, "alpha must lie in [0, 1]");
  for (const auto& [p, q] : C0)
    if (p < 0 || p >= M.num_vertices() || q < 0 || q >= N.num_vertices())
      throw Error(ErrorKind::Usage, "constraint (" + std::to_string(p) + ", " + std::to_string(q) + ") is out of range");
  const int d = m.d;
  const Eigen::MatrixXd& Gs = m.Gs;
  const Eigen::MatrixXd& Gt = m.Gt;
  // With the delta embedding the "eigenvalue" scaling of Eq. 5.11 does not apply: F and B are
  // then the same map (δ coefficients), so λ ≡ 1 there.
  const bool green = opt.embedding == EmbeddingKind::Green;
  const Eigen::VectorXd lam_s = green ? Eigen::VectorXd(M.lambda.tail(d)) : Eigen::VectorXd::Ones(d);
  const Eigen::VectorXd lam_t = green ? Eigen::VectorXd(N.lambda.tail(d)) : Eigen::VectorXd::Ones(d);
  std::vector<std::pair<Eigen::VectorXd, Eigen::VectorXd>> fh;
  for (const FunctionalConstraint& c : D0) fh.emplace_back(spectral_coefficients(M, c.source), spectral_coefficients(N, c.target));

  AlignmentResult res;
  const int U = d * d + 2 * d;
  auto unpack = [&](const Eigen::VectorXd& x) {
    res.B = Eigen::Map<const RowMat>(x.data(), d, d);
    res.t = x.segment(d * d, d);
    res.t_tilde = x.segment(d * d + d, d);
  };
  const bool kron = opt.alpha <= 0 && opt.kronecker_solve;
  KronWorkspace kw;
  Eigen::MatrixXd Y;
  // Initial solve, Eq. 5.27: t = t̃ = 0, ε‖B‖²_F.
  if (kron) {
    KronNormal Ke(d, false, lam_s);
    add_points_kron(Ke, Gs, Gt, C0);
    add_functional_kron(Ke, fh, lam_s, lam_t);
    Ke.eps = opt.epsilon;
    kw.prepare(Ke);
    solve_kron(Ke, kw, Y);
    res.B = Y;
    res.t = Eigen::VectorXd::Zero(d);
    res.t_tilde = Eigen::VectorXd::Zero(d);
    res.energy.push_back(Ke.energy(Y));
    if (opt.progress && !opt.progress(0, res.energy.back())) throw Error(ErrorKind::Cancelled, "alignment cancelled");
  } else {
    Normal Ne(d);
    add_points(Ne, Gs, Gt, C0, lam_s, lam_t, opt.alpha, false);
    add_functional(Ne, fh, lam_s, lam_t, opt.alpha, false);
    for (int i = 0; i < d * d; ++i) Ne.H(i, i) += opt.epsilon;
    std::vector<char> active(static_cast<std::size_t>(U), 0);
    for (int i = 0; i < d * d; ++i) active[static_cast<std::size_t>(i)] = 1;
    NormalWorkspace w0;
    const Eigen::VectorXd x = solve_normal(Ne, active, w0);
    unpack(x);
    res.energy.push_back(Ne.energy(x));
    if (opt.progress && !opt.progress(0, res.energy.back())) throw Error(ErrorKind::Cancelled, "alignment cancelled");
  }
  res.samples_source = m.samples_source;
  res.samples_target = m.samples_target;
  const RowMat& St = m.St;
  RowMat Ss(static_cast<Eigen::Index>(res.samples_source.size()), d);
  std::vector<char> all(static_cast<std::size_t>(U), 1);
  if (opt.alpha <= 0)
    for (int i = 0; i < d; ++i) all[static_cast<std::size_t>(d * d + d + i)] = 0;
  std::vector<std::pair<int, int>> previous, C1;  // the last iteration's correspondences, this one's
  Eigen::VectorXd moved_sample(d);  // (kept: no allocation per sample and iteration)
  // The normal equations of the constraints every iteration shares (C0, the functional ones),
  // summed once; each iteration starts from a copy (the same sums in the same order as
  // adding them afresh: the same bits).
  Normal base(kron ? 0 : d), Ne(kron ? 0 : d);
  KronNormal kbase(d, true, lam_s), ke(d, true, lam_s);
  if (kron) {
    add_points_kron(kbase, Gs, Gt, C0);
    add_functional_kron(kbase, fh, lam_s, lam_t);
  } else {
    add_points(base, Gs, Gt, C0, lam_s, lam_t, opt.alpha, true);
    add_functional(base, fh, lam_s, lam_t, opt.alpha, true);
  }
  NormalWorkspace work;
  RowMat moved_all(Gs.rows(), d);  // (match_to_all) the moved source embedding
  std::vector<int> bwd;            // and the target samples' nearest points in it
  std::vector<int> fwd;            // (match_to_all) the moved source samples' nearest target points
  for (int it = 1; it <= opt.iterations; ++it) {
    // Eq. 5.28 between the sample sets, both directions.
    for (std::size_t i = 0; i < res.samples_source.size(); ++i) {
      moved_sample.noalias() = res.B * Gs.row(res.samples_source[i]).transpose();
      moved_sample += res.t;
      Ss.row(static_cast<Eigen::Index>(i)) = moved_sample.transpose();
    }
    C1.clear();
    if (opt.match_to_all) {
      moved_all.noalias() = Gs * res.B.transpose();
      moved_all.rowwise() += res.t.transpose();
      // Each seeded with its previous answer (kd_nearest.h: the same points but where another
      // lies at exactly the previous one's distance).
      fwd.resize(static_cast<std::size_t>(Ss.rows()), -1);
      for (Eigen::Index i = 0; i < Ss.rows(); ++i)
        fwd[static_cast<std::size_t>(i)] = static_cast<int>(detail::kd_nearest(*m.target_tree, Ss.row(i).data(), fwd[static_cast<std::size_t>(i)]));
      detail::nearest_scan(moved_all, St, bwd);
      for (std::size_t i = 0; i < fwd.size(); ++i) C1.emplace_back(res.samples_source[i], fwd[i]);
      for (std::size_t j = 0; j < bwd.size(); ++j) C1.emplace_back(bwd[j], res.samples_target[j]);
    } else {
      const std::vector<int> fwd = nearest(St, Ss), bwd = nearest(Ss, St);
      for (std::size_t i = 0; i < fwd.size(); ++i) C1.emplace_back(res.samples_source[i], res.samples_target[static_cast<std::size_t>(fwd[i])]);
      for (std::size_t j = 0; j < bwd.size(); ++j) C1.emplace_back(res.samples_source[static_cast<std::size_t>(bwd[j])], res.samples_target[j]);
    }
    // A fixed point: the same correspondences as in the previous iteration give the same
    // normal equations, so the same solution, so the same correspondences again — every
    // further iteration would repeat this one exactly. Its energy is recorded for each of them
    // (the result is what all `iterations` give, bit for bit).
    if (it > 1 && C1 == previous) {
      for (; it <= opt.iterations; ++it) {
        res.energy.push_back(res.energy.back());
        if (opt.progress && !opt.progress(it, res.energy.back())) throw Error(ErrorKind::Cancelled, "alignment cancelled");
      }
      break;
    }
    // Eq. 5.29: the fixed constraints' part, then this iteration's correspondences.
    if (kron) {
      ke.G = kbase.G;
      ke.L = kbase.L;
      ke.c = kbase.c;
      if (it == 1) ke.M = kbase.M;
      add_points_kron(ke, Gs, Gt, C1);
      solve_kron(ke, kw, Y);
      res.B = Y.leftCols(d);
      res.t = Y.col(d);
      res.energy.push_back(ke.energy(Y));
    } else {
      Ne.H = base.H;
      Ne.g = base.g;
      Ne.c = base.c;
      add_points(Ne, Gs, Gt, C1, lam_s, lam_t, opt.alpha, true);
      const Eigen::VectorXd& x = solve_normal(Ne, all, work);
      unpack(x);
      res.energy.push_back(Ne.energy(x));
    }
    if (opt.progress && !opt.progress(it, res.energy.back())) throw Error(ErrorKind::Cancelled, "alignment cancelled");
    previous.swap(C1);
  }
  // Dense maps (Algorithm 1, line 7).
  if (opt.maps != AlignmentOptions::Maps::None) {
    const RowMat moved = ((Gs * res.B.transpose()).rowwise() + res.t.transpose());
    res.source_to_target = nearest_parallel(*m.target_tree, moved, opt.threads);
    if (opt.maps == AlignmentOptions::Maps::Both) {
      const KDTree moved_tree(static_cast<std::size_t>(d), std::cref(moved), detail::kd_leaf_size);
      res.target_to_source = nearest_parallel(moved_tree, m.target, opt.threads);
    }
  }
  res.F = green ? functional_map_from_alignment(M, N, res.B, res.t) : Eigen::MatrixXd();
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

AlignmentResult align_green(const SpectralShape& M, const SpectralShape& N, const std::vector<std::pair<int, int>>& C0,
                            const std::vector<FunctionalConstraint>& D0, const AlignmentOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  if (M.k() != N.k()) throw Error(ErrorKind::Usage, "both shapes need the same number of eigenpairs");
  if (C0.empty() && D0.empty()) throw Error(ErrorKind::Usage, "at least one point or functional constraint is needed");
  if (opt.alpha < 0 || opt.alpha > 1) throw Error(ErrorKind::Usage, "alpha must lie in [0, 1]");
  AlignmentResult r = GreenAligner(M, N, opt).solve(C0, D0, opt);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace meshmatch
