// meshmatch — Gilmore–Lawler bound and the (SDP-A) dual solver for the lifted relaxations.
//
// The dual of the regularised problem (SDP-A) (Eq. 6.16–6.19) is
//     d_γ(u) = −bᵀu − γ/2 ‖Π𝒦(C(u))‖²_F,  C(u) = −A0 − Σ_i u_i B_i,
//     ∂d_γ/∂u_i = γ⟨B_i, Π𝒦(C(u))⟩ − b_i   (the residual of the primal estimate Z = γΠ𝒦(C)),
// to be maximised over u_i ≥ 0 for the inequalities (Eq. 6.17). Derivation: the Lagrangian
// ⟨A0,Z⟩ + ‖Z‖²/(2γ) + Σu_i(⟨B_i,Z⟩ − b_i) = −bᵀu + ‖Z − γC‖²/(2γ) − γ‖C‖²/2 is minimised
// over Z ∈ 𝒦 by Z = γΠ𝒦(C) (Moreau: ‖C‖² = ‖Π𝒦C‖² + ‖Π𝒦°C‖²), giving d_γ. (The thesis's
// Eq. 6.19 omits the factor γ.) We minimise −d_γ with LBFGS++'s L-BFGS-B, whose box
// constraints carry u_i ≥ 0. Π𝒦 is a dense symmetric eigendecomposition (Eigen
// SelfAdjointEigenSolver) for the PSD cone and an entrywise max(0,·) for LIN.
//
// Every evaluated u yields the valid lower bounds (a) and (b) described in qap_relaxation.h;
// (c) is computed at the end of every γ stage.
#include <meshmatch/qap/qap_relaxation.h>

#include <LBFGS.h>
#include <LBFGSB.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <functional>

#include <meshmatch/util/error.h>
#include <meshmatch/qap/lap.h>

namespace meshmatch {

namespace {

using Clock = std::chrono::steady_clock;
constexpr double kInf = std::numeric_limits<double>::infinity();

double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// Relative safety margin of the GLB-type bounds (LAP sums, scalar products): the rounding
// error of these O(n²)-term sums is a few ulps of the cost scale; 1e-11·W is ~10⁴× that.
constexpr double kGlbMargin = 1e-11;

struct TimeUp {};
struct StageDone {};  // the periodic check decided that the current γ stage has stagnated

}  // namespace

// ------------------------------------------------------------------------------ names

const char* relaxation_name(QapRelaxation r) {
  switch (r) {
    case QapRelaxation::Glb: return "glb";
    case QapRelaxation::Lin: return "lin";
    case QapRelaxation::SdpR3: return "sdp-r3";
    case QapRelaxation::FastBqp: return "fastbqp";
    case QapRelaxation::Tight: return "tight";
  }
  return "?";
}

QapRelaxation relaxation_from_name(const std::string& s) {
  if (s == "glb") return QapRelaxation::Glb;
  if (s == "lin") return QapRelaxation::Lin;
  if (s == "sdp-r3" || s == "sdpr3") return QapRelaxation::SdpR3;
  if (s == "fastbqp") return QapRelaxation::FastBqp;
  if (s == "tight") return QapRelaxation::Tight;
  throw Error(ErrorKind::Usage, "unknown relaxation '" + s + "' (expected glb, lin, sdp-r3, fastbqp or tight)");
}

double qap_relative_gap(const QapProblem& P, double lower, double upper) {
  if (!(upper > lower)) return 0.0;
  const double den = P.integral ? std::max(std::fabs(upper), 1.0) : std::max(std::fabs(upper), 1e-12 * P.cost_scale());
  return den > 0 ? (upper - lower) / den : 0.0;
}

bool qap_certified(const QapProblem& P, double lower, double upper) {
  if (P.integral) return std::ceil(lower) >= upper;
  return upper - lower <= 1e-9 * std::max(1.0, std::fabs(upper));
}

// ------------------------------------------------------------------------ lifted forms

QapLiftedForm qap_lifted_form(const QapProblem& P) {
  const int n = P.n;
  if (n > 64) throw Error(ErrorKind::TooLarge, "lifted QAP form needs n ≤ 64 (n⁴ doubles)");
  const Eigen::Index N = static_cast<Eigen::Index>(n) * n;
  QapLiftedForm F;
  F.n = n;
  F.c0 = P.constant;
  F.L.resize(N);
  F.K.resize(N, N);
  F.allowed = P.allowed;
  F.exact = true;
  for (int i = 0; i < n; ++i)
    for (int q = 0; q < n; ++q) {
      const Eigen::Index a = static_cast<Eigen::Index>(i) * n + q;
      F.L[a] = P.lin(i, q) + P.quad(i, q, i, q);
      for (int j = 0; j < n; ++j)
        for (int s = 0; s < n; ++s) F.K(a, static_cast<Eigen::Index>(j) * n + s) = (a == j * n + s) ? 0.0 : P.quad(i, q, j, s);
    }
  return F;
}

double lifted_form_cost(const QapLiftedForm& F, const std::vector<int>& p) {
  const int n = F.n;
  long double s = F.c0;
  for (int i = 0; i < n; ++i) {
    const Eigen::Index a = static_cast<Eigen::Index>(i) * n + p[i];
    s += F.L[a];
    for (int j = 0; j < n; ++j)
      if (j != i) s += F.K(a, static_cast<Eigen::Index>(j) * n + p[j]);
  }
  return static_cast<double>(s);
}

// --------------------------------------------------------------------- Gilmore–Lawler

GlbResult lifted_form_glb(const QapLiftedForm& F) {
  const int n = F.n;
  GlbResult res;
  auto allowed = [&](int i, int q) { return F.allowed.empty() || F.allowed[static_cast<std::size_t>(i) * n + q]; };
  const Eigen::MatrixXd Kt = F.K.transpose();  // column a of Kt = row a of K (contiguous)
  std::vector<double> l(static_cast<std::size_t>(n) * n), sub(static_cast<std::size_t>(std::max(0, n - 1)) * std::max(0, n - 1));
  std::vector<int> tmp(static_cast<std::size_t>(n));
  LapSolver lap;
  double wmax = std::fabs(F.c0), lmax = 0, kmax = 0;
  for (int i = 0; i < n; ++i)
    for (int q = 0; q < n; ++q) {
      const Eigen::Index a = static_cast<Eigen::Index>(i) * n + q;
      if (!allowed(i, q)) {
        l[static_cast<std::size_t>(a)] = kInf;
        continue;
      }
      lmax = std::max(lmax, std::fabs(F.L[a]));
      const double* col = Kt.col(a).data();
      std::size_t t = 0;
      for (int r = 0; r < n; ++r) {
        if (r == i) continue;
        for (int s = 0; s < n; ++s) {
          if (s == q) continue;
          const double v = col[static_cast<std::size_t>(r) * n + s];
          sub[t++] = allowed(r, s) ? v : kInf;
          if (allowed(r, s)) kmax = std::max(kmax, std::fabs(v));
        }
      }
      const double g = n > 1 ? lap.solve(n - 1, n - 1, sub.data(), tmp.data()) : 0.0;
      l[static_cast<std::size_t>(a)] = F.L[a] + g;
    }
  res.permutation.assign(static_cast<std::size_t>(n), -1);
  const double v = lap.solve(n, n, l.data(), res.permutation.data());
  wmax += n * lmax + static_cast<double>(n) * n * kmax;
  if (!std::isfinite(v)) {
    res.bound = kInf;  // no feasible permutation at all
    res.permutation.clear();
    return res;
  }
  res.bound = F.c0 + v - kGlbMargin * wmax;
  return res;
}

GlbResult gilmore_lawler_bound(const QapProblem& P) {
  if (!P.koopmans_beckmann()) return lifted_form_glb(qap_lifted_form(P));
  const int n = P.n;
  const int m = n - 1;
  std::vector<double> ra(static_cast<std::size_t>(n) * std::max(m, 0)), rb(ra.size());
  for (int i = 0; i < n; ++i) {
    double* a = ra.data() + static_cast<std::size_t>(i) * m;
    double* b = rb.data() + static_cast<std::size_t>(i) * m;
    int t = 0;
    for (int j = 0; j < n; ++j)
      if (j != i) a[t] = P.A(i, j), b[t] = P.B(i, j), ++t;
    std::sort(a, a + m);
    std::sort(b, b + m, std::greater<double>());
  }
  std::vector<double> l(static_cast<std::size_t>(n) * n);
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < n; ++k) {
      if (!P.is_allowed(i, k)) {
        l[static_cast<std::size_t>(i) * n + k] = kInf;
        continue;
      }
      const double* a = ra.data() + static_cast<std::size_t>(i) * m;
      const double* b = rb.data() + static_cast<std::size_t>(k) * m;
      double s = P.A(i, i) * P.B(k, k) + P.lin(i, k);
      for (int t = 0; t < m; ++t) s += a[t] * b[t];  // minimal scalar product (rearrangement)
      l[static_cast<std::size_t>(i) * n + k] = s;
    }
  GlbResult res;
  res.permutation.assign(static_cast<std::size_t>(n), -1);
  LapSolver lap;
  const double v = lap.solve(n, n, l.data(), res.permutation.data());
  if (!std::isfinite(v)) {
    res.bound = kInf;
    res.permutation.clear();
    return res;
  }
  res.bound = P.constant + v - kGlbMargin * P.cost_scale();
  return res;
}

// --------------------------------------------------------------- constraint systems

namespace {

// Allowed assignments a = (i, q) numbered t = 0..Na−1; Z index of t is 1 + t.
struct PairIndex {
  int n = 0, Na = 0;
  std::vector<int> pos;       // i*n+q → t or −1
  std::vector<int> fac, loc;  // t → i, q
  explicit PairIndex(const QapProblem& P) : n(P.n) {
    pos.assign(static_cast<std::size_t>(n) * n, -1);
    for (int i = 0; i < n; ++i)
      for (int q = 0; q < n; ++q)
        if (P.is_allowed(i, q)) {
          pos[static_cast<std::size_t>(i) * n + q] = Na++;
          fac.push_back(i);
          loc.push_back(q);
        }
  }
  int at(int i, int q) const { return pos[static_cast<std::size_t>(i) * n + q]; }
  // Same facility or same location (a ≠ b): Y_ab = 0 on every permutation (Eq. 6.5c).
  bool gangster(int a, int b) const { return a != b && (fac[a] == fac[b] || loc[a] == loc[b]); }
};

// ⟨B_i, Z⟩ = Σ_k coef_k Z(r_k, c_k) over lower-triangle entries (r ≥ c) of the symmetric Z;
// an off-diagonal entry stands for B_i having coef/2 at (r,c) and at (c,r).
struct Constraints {
  int M = 0;
  std::vector<int> start{0};
  std::vector<int> idx;       // c*M + r (column-major, r ≥ c)
  std::vector<double> coef;   // coefficient in ⟨B_i, Z⟩
  std::vector<double> ccoef;  // coefficient of u_i in −C: coef on the diagonal, coef/2 off it
  std::vector<double> b;
  int num_eq = 0;
  bool in_inequalities = false;
  int off_gangster = -1, off_rowsum = -1, off_nonneg = -1;  // first constraint of these blocks

  int size() const { return static_cast<int>(b.size()); }
  void add(int r, int c, double v) {
    if (r < c) std::swap(r, c);
    idx.push_back(c * M + r);
    coef.push_back(v);
    ccoef.push_back(r == c ? v : 0.5 * v);
  }
  // Closes constraint i, normalised to ‖B_i‖_F = 1 (a diagonal rescaling of the dual
  // variables; dense rows such as 1ᵀY1 = n² would otherwise dominate the dual's curvature).
  void end(double rhs) {
    double norm2 = 0;
    for (std::size_t k = static_cast<std::size_t>(start.back()); k < idx.size(); ++k)
      norm2 += coef[k] * (coef[k] == ccoef[k] ? coef[k] : 0.5 * coef[k]);
    const double inv = norm2 > 0 ? 1.0 / std::sqrt(norm2) : 1.0;
    for (std::size_t k = static_cast<std::size_t>(start.back()); k < idx.size(); ++k) coef[k] *= inv, ccoef[k] *= inv;
    rhs *= inv;
    b.push_back(rhs);
    start.push_back(static_cast<int>(idx.size()));
    if (!in_inequalities) ++num_eq;
  }
};

struct RelaxationShape {
  bool psd = false;
  bool diag = false;      // diag(Y) = [X]                  (6.10b / 6.13b)
  bool gangster = false;  // explicit Y_kq,ks = Y_qk,sk = 0 (6.12d / 6.13c; implied for SDP-R3)
  bool rowsum = false;    // Σ_k Y_pq,ks = Σ_k Y_pq,sk = X_pq (6.10c)
  bool nonneg = false;    // Y ≥ 0 as inequalities (SDP-R3, TIGHT)
  bool tight = false;     // X ≥ 0, tr Y = n, 1ᵀY1 = n², Y_pq,ks ≤ X_pq (6.12a–c)
};

RelaxationShape shape_of(QapRelaxation k) {
  RelaxationShape s;
  switch (k) {
    case QapRelaxation::Lin: s.diag = s.rowsum = true; break;  // Y ≥ 0 and gangster zeros are the cone
    case QapRelaxation::SdpR3: s.psd = s.diag = s.gangster = s.rowsum = s.nonneg = true; break;
    case QapRelaxation::FastBqp: s.psd = s.diag = s.gangster = true; break;
    case QapRelaxation::Tight: s.psd = s.gangster = s.nonneg = s.tight = true; break;
    case QapRelaxation::Glb: break;
  }
  return s;
}

// Constraint counts, for the memory estimate before anything is allocated.
void estimate_size(const RelaxationShape& sh, long long n, long long Na, long long& J, long long& T) {
  const long long pairs = Na * (Na + 1) / 2;
  J = 1 + 2 * n;
  T = 1 + 2 * Na;
  if (sh.diag) J += Na, T += 2 * Na;
  if (sh.gangster) J += Na * (n - 1), T += Na * (n - 1);
  if (sh.rowsum) J += 2 * Na * (n - 1), T += 2 * Na * (n - 1) * n;
  if (sh.nonneg) J += pairs, T += pairs;
  if (sh.tight) J += 2 + Na + 2 * pairs, T += Na + 2 * pairs + Na + 4 * pairs;
}

Constraints build_constraints(const PairIndex& I, const RelaxationShape& sh) {
  const int n = I.n, Na = I.Na;
  Constraints S;
  S.M = Na + 1;
  auto z = [](int t) { return 1 + t; };
  // Z_00 = 1.
  S.add(0, 0, 1.0);
  S.end(1.0);
  // X1 = 1, Xᵀ1 = 1 (6.5a / 6.10a / 6.12a / 6.13a).
  for (int i = 0; i < n; ++i) {
    for (int q = 0; q < n; ++q)
      if (I.at(i, q) >= 0) S.add(z(I.at(i, q)), 0, 1.0);
    S.end(1.0);
  }
  for (int q = 0; q < n; ++q) {
    for (int i = 0; i < n; ++i)
      if (I.at(i, q) >= 0) S.add(z(I.at(i, q)), 0, 1.0);
    S.end(1.0);
  }
  if (sh.diag)
    for (int a = 0; a < Na; ++a) {
      S.add(z(a), z(a), 1.0);
      S.add(z(a), 0, -1.0);
      S.end(0.0);
    }
  S.off_gangster = S.size();
  if (sh.gangster)
    for (int a = 0; a < Na; ++a)
      for (int b = a + 1; b < Na; ++b)
        if (I.gangster(a, b)) {
          S.add(z(a), z(b), 1.0);
          S.end(0.0);
        }
  S.off_rowsum = S.size();
  if (sh.rowsum)
    for (int a = 0; a < Na; ++a) {
      const int i = I.fac[a], q = I.loc[a];
      for (int s = 0; s < n; ++s) {  // Σ_k Y_{(i,q),(k,s)} = X_iq, s ≠ q (s = q follows from 6.5c + diag)
        if (s == q) continue;
        for (int k = 0; k < n; ++k)
          if (k != i && I.at(k, s) >= 0) S.add(z(a), z(I.at(k, s)), 1.0);
        S.add(z(a), 0, -1.0);
        S.end(0.0);
      }
      for (int r = 0; r < n; ++r) {  // Σ_s Y_{(i,q),(r,s)} = X_iq, r ≠ i
        if (r == i) continue;
        for (int s = 0; s < n; ++s)
          if (s != q && I.at(r, s) >= 0) S.add(z(a), z(I.at(r, s)), 1.0);
        S.add(z(a), 0, -1.0);
        S.end(0.0);
      }
    }
  if (sh.tight) {
    for (int a = 0; a < Na; ++a) S.add(z(a), z(a), 1.0);  // tr Y = n
    S.end(n);
    for (int a = 0; a < Na; ++a) {  // 1ᵀY1 = n²
      S.add(z(a), z(a), 1.0);
      for (int b = a + 1; b < Na; ++b)
        if (!I.gangster(a, b)) S.add(z(a), z(b), 2.0);
    }
    S.end(static_cast<double>(n) * n);
  }
  // ---- inequalities ⟨B_i, Z⟩ ≤ b_i
  S.in_inequalities = true;
  S.off_nonneg = S.size();
  if (sh.nonneg)
    for (int a = 0; a < Na; ++a)
      for (int b = a; b < Na; ++b)
        if (!I.gangster(a, b)) {
          S.add(z(a), z(b), -1.0);
          S.end(0.0);
        }
  if (sh.tight) {
    for (int a = 0; a < Na; ++a) {  // X ≥ 0
      S.add(z(a), 0, -1.0);
      S.end(0.0);
    }
    for (int a = 0; a < Na; ++a)  // Y_ab ≤ X_a for all ordered (a, b) (6.12c)
      for (int b = a; b < Na; ++b) {
        if (I.gangster(a, b)) continue;
        S.add(z(a), z(b), 1.0);
        S.add(z(a), 0, -1.0);
        S.end(0.0);
        if (b != a) {
          S.add(z(a), z(b), 1.0);
          S.add(z(b), 0, -1.0);
          S.end(0.0);
        }
      }
  }
  return S;
}

// The dual function −d_γ(u) with gradient, plus the bookkeeping of the certificates.
class DualFunction {
 public:
  DualFunction(const Eigen::MatrixXd& A0s, const Constraints& S, const RelaxationShape& sh,
               const std::vector<unsigned char>& cone_free, int n, double w_scaled, Clock::time_point deadline_at,
               const std::atomic<bool>* cancel)
      : deadline(deadline_at), A0s_(A0s), S_(S), sh_(sh), free_(cone_free), n_(n), w_scaled_(w_scaled), cancel_(cancel) {
    const int M = S.M;
    C_.resize(M, M);
    P_.resize(M, M);
    best_u_ = Eigen::VectorXd::Zero(S.size());
    stage_u_ = best_u_;
  }

  Clock::time_point deadline;
  double gamma = 1;
  int evaluations = 0;
  double best_cert = -kInf, best_eq615 = -kInf, best_trace = -kInf;
  Eigen::VectorXd best_u_;   // u of the best certificate
  double stage_best_d = -kInf;
  Eigen::VectorXd stage_u_;  // u of the largest d_γ in the current stage
  double last_d = -kInf, last_violation = kInf;
  // Called every `check_every` evaluations; returning true ends the current stage.
  std::function<bool(const Eigen::VectorXd&)> check;
  int check_every = 0;

  void new_stage(double g) {
    gamma = g;
    stage_best_d = -kInf;
  }

  // Builds C(u) (lower triangle); returns bᵀu and Σ|b_i u_i|.
  void build_C(const Eigen::VectorXd& u, double& bu, double& abu) {
    C_ = -A0s_;
    double* c = C_.data();
    bu = abu = 0;
    const int J = S_.size();
    for (int i = 0; i < J; ++i) {
      const double ui = i < S_.num_eq ? u[i] : std::max(0.0, u[i]);
      if (ui == 0) continue;
      bu += S_.b[static_cast<std::size_t>(i)] * ui;
      abu += std::fabs(S_.b[static_cast<std::size_t>(i)] * ui);
      for (int k = S_.start[static_cast<std::size_t>(i)]; k < S_.start[static_cast<std::size_t>(i) + 1]; ++k)
        c[S_.idx[static_cast<std::size_t>(k)]] -= ui * S_.ccoef[static_cast<std::size_t>(k)];
    }
  }

  // Π𝒦(C) into P_ (lower triangle); returns ‖Π𝒦(C)‖² and, for the PSD cone, λ_min/λ_max.
  double project(double& lmin, double& lmax) {
    const int M = S_.M;
    if (sh_.psd) {
      es_.compute(C_, Eigen::ComputeEigenvectors);
      if (es_.info() != Eigen::Success) throw Error(ErrorKind::Numerical, "QAP relaxation: eigendecomposition failed");
      const Eigen::VectorXd& lam = es_.eigenvalues();
      const Eigen::MatrixXd& V = es_.eigenvectors();
      lmin = lam[0];
      lmax = lam[M - 1];
      int kpos = 0;
      double norm2 = 0;
      for (int t = 0; t < M; ++t)
        if (lam[t] > 0) ++kpos, norm2 += lam[t] * lam[t];
      if (kpos <= M / 2) {
        W_ = V.rightCols(kpos);
        for (int t = 0; t < kpos; ++t) W_.col(t) *= std::sqrt(lam[M - kpos + t]);
        P_.setZero();
        if (kpos) P_.selfadjointView<Eigen::Lower>().rankUpdate(W_);
      } else {
        const int kneg = M - kpos;
        W_ = V.leftCols(kneg);
        for (int t = 0; t < kneg; ++t) W_.col(t) *= std::sqrt(-lam[t]);
        P_.triangularView<Eigen::Lower>() = C_;
        if (kneg) P_.selfadjointView<Eigen::Lower>().rankUpdate(W_);
      }
      kpos_ = kpos;
      return norm2;
    }
    double norm2 = 0;
    for (int c = 0; c < M; ++c) {
      const double* cc = C_.data() + static_cast<std::size_t>(c) * M;
      double* pc = P_.data() + static_cast<std::size_t>(c) * M;
      const unsigned char* fc = free_.data() + static_cast<std::size_t>(c) * M;
      double s = 0;
      for (int r = c; r < M; ++r) {
        const double v = fc[r] && cc[r] > 0 ? cc[r] : 0.0;
        pc[r] = v;
        s += v * v;
      }
      norm2 += 2 * s - pc[c] * pc[c];
    }
    lmin = lmax = 0;
    return norm2;
  }

  double operator()(const Eigen::VectorXd& u, Eigen::VectorXd& grad) {
    if (cancel_ && cancel_->load()) throw Error(ErrorKind::Cancelled, "QAP relaxation cancelled");
    if (Clock::now() > deadline) throw TimeUp{};
    ++evaluations;
    double bu, abu, lmin, lmax;
    build_C(u, bu, abu);
    const double norm2 = project(lmin, lmax);
    const double d = -bu - 0.5 * gamma * norm2;
    const int J = S_.size();
    const double* p = P_.data();
    double viol = 0;
    for (int i = 0; i < J; ++i) {
      double s = 0;
      for (int k = S_.start[static_cast<std::size_t>(i)]; k < S_.start[static_cast<std::size_t>(i) + 1]; ++k)
        s += S_.coef[static_cast<std::size_t>(k)] * p[S_.idx[static_cast<std::size_t>(k)]];
      const double resid = gamma * s - S_.b[static_cast<std::size_t>(i)];  // ∂d/∂u_i (Eq. 6.19)
      grad[i] = -resid;
      viol = std::max(viol, i < S_.num_eq ? std::fabs(resid) : std::max(0.0, resid));
    }
    // Certificates (scaled units), each minus a floating-point safety margin.
    const double n1 = n_ + 1.0;
    const double reg = n1 * n1 / (2 * gamma);
    const double cert_a = d - reg - 1e-10 * (abu + 0.5 * gamma * norm2 + reg) - 1e-12 * w_scaled_;  // Eq. 6.15
    double cert = cert_a;
    best_eq615 = std::max(best_eq615, cert_a);
    if (sh_.psd) {
      const double cert_b = -bu - n1 * lmax - 1e-10 * (abu + n1 * std::max(std::fabs(lmin), std::fabs(lmax))) - 1e-12 * w_scaled_;
      best_trace = std::max(best_trace, cert_b);
      cert = std::max(cert, cert_b);
    }
    if (cert > best_cert) {
      best_cert = cert;
      best_u_ = u;
    }
    if (d > stage_best_d) {
      stage_best_d = d;
      stage_u_ = u;
    }
    last_d = d;
    last_violation = viol;
    if (check && check_every > 0 && evaluations % check_every == 0 && check(u)) throw StageDone{};
    return -d;
  }

  const Eigen::MatrixXd& C() const { return C_; }
  const Eigen::MatrixXd& P() const { return P_; }
  int positive_rank() const { return kpos_; }
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>& eig() const { return es_; }
  bool psd() const { return sh_.psd; }

 private:
  const Eigen::MatrixXd& A0s_;
  const Constraints& S_;
  RelaxationShape sh_;
  const std::vector<unsigned char>& free_;
  int n_;
  double w_scaled_;
  const std::atomic<bool>* cancel_;
  Eigen::MatrixXd C_, P_, W_;
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es_;
  int kpos_ = 0;
};

// Lagrangian reformulation at u (certificate (c)): cost(φ) ≥ −bᵀu − ⟨C(u), Z_φ⟩
//   = scale·[(−bᵀu − C_00) + Σ_a −(2C_0a + C_aa) x_a + Σ_{a≠b} −C_ab x_a x_b].
QapLiftedForm reformulate(DualFunction& f, const Eigen::VectorXd& u, const PairIndex& I, double scale, bool exact,
                          const std::vector<unsigned char>& allowed) {
  double bu, abu;
  f.build_C(u, bu, abu);
  const Eigen::MatrixXd& C = f.C();
  const int n = I.n;
  const Eigen::Index N = static_cast<Eigen::Index>(n) * n;
  QapLiftedForm F;
  F.n = n;
  F.allowed = allowed;
  F.exact = exact;
  F.c0 = scale * (-bu - C(0, 0));
  F.L = Eigen::VectorXd::Zero(N);
  F.K = Eigen::MatrixXd::Zero(N, N);
  for (int a = 0; a < I.Na; ++a) {
    const Eigen::Index fa = static_cast<Eigen::Index>(I.fac[a]) * n + I.loc[a];
    F.L[fa] = -scale * (2 * C(1 + a, 0) + C(1 + a, 1 + a));
    for (int b = 0; b < I.Na; ++b) {
      if (b == a || I.gangster(a, b)) continue;
      const Eigen::Index fb = static_cast<Eigen::Index>(I.fac[b]) * n + I.loc[b];
      F.K(fa, fb) = -scale * (a > b ? C(1 + a, 1 + b) : C(1 + b, 1 + a));
    }
  }
  return F;
}

std::vector<unsigned char> make_cone(const PairIndex& I, const RelaxationShape& sh) {
  std::vector<unsigned char> free;  // LIN: entries of 𝒦 = {Z ≥ 0, gangster entries 0}
  if (sh.psd) return free;
  const int M = I.Na + 1;
  free.assign(static_cast<std::size_t>(M) * M, 1);
  for (int a = 0; a < I.Na; ++a)
    for (int b = 0; b < I.Na; ++b)
      if (I.gangster(a, b)) free[static_cast<std::size_t>(1 + b) * M + 1 + a] = 0;
  return free;
}

// One relaxation's dual: constraint system, dual function, multipliers, the γ-stage loop
// with L-BFGS(-B), and the best certificates found.
class DualSolve {
 public:
  DualSolve(const QapProblem& P, const PairIndex& I, const Eigen::MatrixXd& A0s, double scale, const RelaxationShape& sh,
            double W, double u0, const QapRelaxationOptions& opt)
      : cone_free(make_cone(I, sh)),
        S(build_constraints(I, sh)),
        f(A0s, S, sh, cone_free, P.n, W / scale, Clock::time_point::max(), opt.cancel),
        u(Eigen::VectorXd::Zero(S.size())),
        P_(P),
        I_(I),
        scale_(scale),
        u0_(u0),
        opt_(opt) {}
  DualSolve(const DualSolve&) = delete;
  DualSolve& operator=(const DualSolve&) = delete;

  std::vector<unsigned char> cone_free;
  Constraints S;
  DualFunction f;
  Eigen::VectorXd u;
  int iterations = 0, evaluations = 0;  // (evaluations: of earlier solves this one continues)
  bool converged = false;
  double best_c = -kInf;  // certificate (c), cost units
  QapLiftedForm best_form;
  // Called after every certificate check with the best valid bound of this solve so far
  // (cost units) and the L-BFGS iterations so far (QapRelaxationOptions::progress).
  std::function<void(double, int)> on_check;

  double best_ab() const { return std::max(carried_ab_, f.best_cert * scale_); }
  double best_eq615() const { return std::max(carried_eq615_, f.best_eq615 * scale_); }
  void take_certificates(DualSolve& o) {
    carried_ab_ = o.best_ab();
    carried_eq615_ = o.best_eq615();
    if (o.best_c > best_c) best_c = o.best_c, best_form = std::move(o.best_form);
  }

  void certificate_c(const Eigen::VectorXd& uu) {
    QapLiftedForm F = reformulate(f, uu, I_, scale_, S.num_eq == S.size(), P_.allowed);
    const double g = lifted_form_glb(F).bound;
    if (g > best_c) best_c = g, best_form = std::move(F);
  }

  void run(double gamma_s, int stages, int max_iterations, Clock::time_point deadline) {
    const int J = S.size();
    f.deadline = deadline;
    Eigen::VectorXd lb(J), ub = Eigen::VectorXd::Constant(J, kInf);
    for (int i = 0; i < J; ++i) lb[i] = i < S.num_eq ? -kInf : 0.0;
    // L-BFGS-B (box u_i ≥ 0 on the inequality multipliers, Eq. 6.17). Without inequalities
    // (LIN, FASTBQP) L-BFGS-B has no active bounds and reduces to plain L-BFGS, so we call
    // LBFGS++'s unconstrained solver, whose iterations are much cheaper for large J.
    const bool boxed = S.num_eq < J;
    LBFGSpp::LBFGSBParam<double> param;
    param.m = opt_.lbfgs_memory > 0 ? std::max(3, opt_.lbfgs_memory) : (boxed ? 5 : 10);
    param.epsilon = opt_.tolerance;
    param.epsilon_rel = 0;
    param.past = 20;
    param.delta = 1e-13;
    param.max_linesearch = 40;
    LBFGSpp::LBFGSParam<double> uparam;
    uparam.m = param.m;
    uparam.epsilon = opt_.tolerance;
    uparam.epsilon_rel = 0;
    uparam.past = 20;
    uparam.delta = 1e-13;
    uparam.max_linesearch = 40;
    uparam.linesearch = LBFGSpp::LBFGS_LINESEARCH_BACKTRACKING_WOLFE;
    auto run_lbfgs = [&](int max_iter) {
      double fx;
      if (boxed) {
        param.max_iterations = max_iter;
        LBFGSpp::LBFGSBSolver<double> solver(param);
        return solver.minimize(f, u, fx, lb, ub);
      }
      uparam.max_iterations = max_iter;
      LBFGSpp::LBFGSSolver<double, LBFGSpp::LineSearchBacktracking> solver(uparam);
      return solver.minimize(f, u, fx);
    };
    // Periodic check: certificate (c) at the current u. A stage ends when neither the best
    // (a)/(b) certificate nor the best (c) gained more than stagnation_tolerance × (remaining
    // gap) over the last stagnation_checks checks; the whole solve ends once integral data
    // are certified.
    std::vector<std::pair<double, double>> history;
    bool certified = false;
    f.check_every = opt_.check_every > 0 ? opt_.check_every : (f.psd() ? 20 : 200);
    int stage_evals_before = f.evaluations;
    f.check = [&](const Eigen::VectorXd& uu) {
      certificate_c(uu);
      const double ab = best_ab(), best = std::max(best_c, ab);
      history.emplace_back(ab, best_c);
      // (iterations inside a running L-BFGS call are counted as evaluations, as on TimeUp)
      if (on_check) on_check(best, iterations + (f.evaluations - stage_evals_before));
      if (P_.integral && std::ceil(best) >= u0_) {
        certified = true;
        return true;
      }
      const int h = static_cast<int>(history.size());
      if (opt_.stagnation_checks <= 0 || h <= opt_.stagnation_checks) return false;
      const auto& old = history[static_cast<std::size_t>(h - 1 - opt_.stagnation_checks)];
      const double gap = std::max(u0_ - best, 1e-9 * std::max(1.0, std::fabs(u0_)));
      const double lim = opt_.stagnation_tolerance * gap;
      return ab - old.first <= lim && best_c - old.second <= lim;
    };
    int iters_left = std::max(1, max_iterations);
    bool timed_out = false;
    stages = std::max(1, stages);
    for (int st = 0; st < stages && !timed_out && !certified && iters_left > 0; ++st) {
      f.new_stage(gamma_s * std::pow(10.0, -(stages - 1 - st)));
      history.clear();
      int max_iter = st + 1 == stages ? iters_left : std::max(1, iters_left / (stages - st) / 2);
      const int evals_before = f.evaluations;
      for (int attempt = 0; attempt < 3; ++attempt) {
        stage_evals_before = f.evaluations;
        bool failed = false;
        try {
          const int k = run_lbfgs(max_iter);
          iterations += k;
          iters_left -= k;
        } catch (const TimeUp&) {
          timed_out = true;
          u = f.stage_u_;
          iterations += f.evaluations - evals_before;
          break;
        } catch (const StageDone&) {
          u = f.stage_u_;
          const int used = std::max(1, f.evaluations - evals_before);
          iterations += used;
          iters_left -= used;
          break;
        } catch (const Error&) {
          throw;
        } catch (const std::exception&) {  // line search failure: restart from the stage's best point
          failed = true;
          u = f.stage_u_;
          const int used = std::max(1, (f.evaluations - evals_before) / 2);
          iterations += used;
          iters_left -= used;
        }
        if (!failed || iters_left <= 0) break;
        max_iter = std::max(1, st + 1 == stages ? iters_left : iters_left / (stages - st) / 2);
      }
      if (st + 1 == stages) converged = !timed_out && f.last_violation <= opt_.tolerance * 10;
      certificate_c(u);
    }
    if (certified) converged = true;
    certificate_c(f.best_u_);
    f.check = nullptr;
    f.deadline = Clock::time_point::max();
  }

 private:
  const QapProblem& P_;
  const PairIndex& I_;
  double scale_, u0_;
  const QapRelaxationOptions& opt_;
  double carried_ab_ = -kInf, carried_eq615_ = -kInf;
};

}  // namespace

// ------------------------------------------------------------------------- the solver

QapRelaxationResult solve_qap_relaxation(const QapProblem& P, const QapRelaxationOptions& opt) {
  const auto t0 = Clock::now();
  const int n = P.n;
  QapRelaxationResult res;
  res.kind = opt.kind;
  res.n = n;
  res.X = Eigen::MatrixXd::Zero(n, n);
  if (opt.cancel && opt.cancel->load()) throw Error(ErrorKind::Cancelled, "QAP relaxation cancelled");

  // Gilmore–Lawler bound and a quick heuristic solution (used by every kind, and for γ).
  const GlbResult glb = gilmore_lawler_bound(P);
  res.glb = glb.bound;
  if (!std::isfinite(glb.bound)) throw Error(ErrorKind::Usage, "QAP: no permutation satisfies the allowed mask");
  std::vector<int> p0 = glb.permutation;
  const double u0 = improve_2opt(P, p0);

  QapRoundingOptions ro;
  ro.samples = opt.roundings;
  ro.seed = opt.seed;
  ro.local_search = opt.local_search;
  ro.keep = std::max(1, opt.keep_candidates);

  // Progress (QapRelaxationOptions::progress): at every certificate check, at most every
  // 50 ms, and once at the end with exactly the result's bounds. The lower bound is the best
  // valid one so far: max(GLB, certificates (a), (b), (c)) — never an unconverged primal
  // value; the upper bound is the quick heuristic u0 until the rounding has run.
  Clock::time_point last_emit = t0;
  bool emitted = false;
  double lb_so_far = glb.bound;
  auto emit = [&](double lower, double upper, int iteration, bool final) {
    if (!opt.progress) return;
    const auto now = Clock::now();
    if (!final && emitted && now - last_emit < std::chrono::milliseconds(50)) return;
    last_emit = now;
    emitted = true;
    QapProgress e;
    e.phase = QapProgress::Phase::Relaxation;
    e.iteration = iteration;
    e.nodes = 0;
    e.lower_bound = lower;
    e.upper_bound = upper;
    e.seconds = since(t0);
    if (!opt.progress(e)) throw Error(ErrorKind::Cancelled, "QAP relaxation cancelled");
  };
  auto on_check = [&](double bound, int iteration) {
    lb_so_far = std::max(lb_so_far, bound);
    emit(std::min(lb_so_far, u0), u0, iteration, false);
  };

  auto finish = [&](double relax_bound, std::vector<QapCandidate> cands) {
    res.candidates = std::move(cands);
    res.permutation = res.candidates.front().permutation;
    res.upper_bound = res.candidates.front().cost;
    res.lower_bound = std::max(relax_bound, res.glb);
    res.lower_bound = std::min(res.lower_bound, res.upper_bound);  // (only rounding noise can exceed it)
    res.gap = qap_relative_gap(P, res.lower_bound, res.upper_bound);
    res.certified_optimal = qap_certified(P, res.lower_bound, res.upper_bound);
    res.seconds = since(t0);
    emit(res.lower_bound, res.upper_bound, res.iterations, true);
    return res;
  };

  const double W = P.cost_scale();
  if (opt.kind == QapRelaxation::Glb || n <= 1 || W == 0) {
    std::vector<int> id(static_cast<std::size_t>(n));
    std::iota(id.begin(), id.end(), 0);
    std::vector<std::vector<int>> extra{p0};
    if (qap_feasible(P, id)) extra.push_back(id);
    ro.samples = 0;
    if (n <= 1 || W == 0) res.bound_reformulated = res.glb;
    return finish(res.glb, round_relaxation(P, Eigen::MatrixXd(), Eigen::MatrixXd(), ro, extra));
  }

  // ---- sizes and memory
  const RelaxationShape sh = shape_of(opt.kind);
  const PairIndex I(P);
  const int Na = I.Na, M = Na + 1;
  {
    long long J, T;
    estimate_size(sh, n, Na, J, T);
    const double bytes = 8.0 * M * M * (sh.psd ? 6 : 4) + 20.0 * T + 8.0 * J * (8 + 2 * std::max(10, opt.lbfgs_memory)) +
                         16.0 * static_cast<double>(n) * n * n * n;
    if (bytes > opt.memory_limit_bytes)
      throw Error(ErrorKind::TooLarge, std::string("QAP relaxation ") + relaxation_name(opt.kind) + " for n = " + std::to_string(n) +
                                           " needs about " + std::to_string(static_cast<long long>(bytes / 1e6)) +
                                           " MB (limit " + std::to_string(static_cast<long long>(opt.memory_limit_bytes / 1e6)) +
                                           " MB): the lifted variable Z has (n²+1)² entries");
  }

  // ---- A0 over the allowed assignments (gangster entries zero: never used), scaled
  Eigen::MatrixXd A0 = Eigen::MatrixXd::Zero(M, M);
  A0(0, 0) = P.constant;
  for (int a = 0; a < Na; ++a) {
    const int i = I.fac[a], q = I.loc[a];
    A0(1 + a, 0) = A0(0, 1 + a) = 0.5 * P.lin(i, q);
    for (int b = 0; b < Na; ++b) {
      if (I.gangster(a, b)) continue;
      const int j = I.fac[b], s = I.loc[b];
      A0(1 + a, 1 + b) = 0.5 * (P.quad(i, q, j, s) + P.quad(j, s, i, q));
    }
  }
  double scale = A0.cwiseAbs().maxCoeff();
  if (!(scale > 0)) scale = 1;
  A0 /= scale;

  // ---- γ rule: (n+1)²/(2γ) = ε·S_cost with S_cost = max(|U|, U − GLB) (cost units)
  double gamma;
  if (opt.gamma > 0) {
    gamma = opt.gamma;
  } else {
    double Sc = std::max(std::fabs(u0), u0 - glb.bound);
    if (!(Sc > 0)) Sc = 1e-3 * W;
    gamma = (n + 1.0) * (n + 1.0) / (2.0 * opt.gamma_relative_error * Sc);
  }
  const double gamma_s = gamma * scale;  // in the scaled problem (costs / scale)
  res.gamma = gamma;
  const Clock::time_point deadline =
      t0 + std::chrono::microseconds(static_cast<long long>(std::max(0.0, opt.time_limit) * 1e6));

  DualSolve main(P, I, A0, scale, sh, W, u0, opt);
  main.on_check = on_check;
  res.constraints = main.S.size();
  int iters = std::max(1, opt.max_iterations);
  if (opt.kind == QapRelaxation::SdpR3 && opt.warm_start) {
    // SDP-R3 = LIN + the PSD constraint (6.11a): start from a LIN dual point. Its equality
    // multipliers carry over, the gangster multipliers are 0 (A0 vanishes there) and the
    // nonnegativity multipliers cancel the negative entries of C, so d_γ starts near the LIN
    // value. The LIN certificates are valid bounds too and are kept.
    DualSolve lin(P, I, A0, scale, shape_of(QapRelaxation::Lin), W, u0, opt);
    lin.on_check = on_check;
    const Clock::time_point lin_deadline =
        t0 + std::chrono::microseconds(static_cast<long long>(std::max(0.0, opt.time_limit) * 0.2e6));
    lin.run(gamma_s, opt.gamma_stages, iters, lin_deadline);
    iters = std::max(1, iters - lin.iterations);
    main.take_certificates(lin);
    main.iterations = lin.iterations;
    main.evaluations = lin.f.evaluations;
    double bu, abu;
    lin.f.build_C(lin.u, bu, abu);
    const Constraints& SL = lin.S;
    const Constraints& SS = main.S;
    for (int i = 0; i < SS.off_gangster; ++i) main.u[i] = lin.u[i];  // Z_00, X1, Xᵀ1, diag
    for (int i = SL.off_rowsum; i < SL.size(); ++i) main.u[SS.off_rowsum + (i - SL.off_rowsum)] = lin.u[i];
    const double* c = lin.f.C().data();
    for (int i = SS.off_nonneg; i < SS.size(); ++i) {
      const int k = SS.start[static_cast<std::size_t>(i)];
      main.u[i] = std::max(0.0, c[SS.idx[static_cast<std::size_t>(k)]] / SS.ccoef[static_cast<std::size_t>(k)]);
    }
    main.run(gamma_s, 1, iters, deadline);
  } else {
    main.run(gamma_s, opt.gamma_stages, iters, deadline);
  }
  res.iterations = main.iterations;
  res.converged = main.converged;
  DualFunction& f = main.f;
  Eigen::VectorXd& u = main.u;
  const int J = main.S.size();

  // ---- primal estimate Z = γΠ𝒦(C(u)) at the final u, its X and a factor for the sampling
  Eigen::VectorXd grad(J);
  f.check = nullptr;
  f.deadline = Clock::time_point::max();
  f(u, grad);
  res.dual_value = f.last_d * scale;
  res.max_violation = f.last_violation;
  res.evaluations = main.evaluations + f.evaluations;
  const Eigen::Index N = static_cast<Eigen::Index>(n) * n;
  Eigen::MatrixXd Zl = f.gamma * f.P();  // lower triangle valid
  for (int a = 0; a < Na; ++a) res.X(I.fac[a], I.loc[a]) = Zl(1 + a, 0);
  Eigen::MatrixXd F;  // (N+1) × r factor of Z (PSD part of Z for LIN)
  {
    Eigen::MatrixXd Zs = Zl.selfadjointView<Eigen::Lower>();
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(Zs);
    if (es.info() == Eigen::Success) {
      const Eigen::VectorXd& lam = es.eigenvalues();
      const double tiny = 1e-12 * std::max(1.0, lam.cwiseAbs().maxCoeff());
      int r = 0;
      for (int t = 0; t < M; ++t) r += lam[t] > tiny;
      F = Eigen::MatrixXd::Zero(N + 1, r);
      for (int c = 0, t = M - r; t < M; ++t, ++c) {
        const double sq = std::sqrt(lam[t]);
        F(0, c) = es.eigenvectors()(0, t) * sq;
        for (int a = 0; a < Na; ++a)
          F(1 + static_cast<Eigen::Index>(I.fac[a]) * n + I.loc[a], c) = es.eigenvectors()(1 + a, t) * sq;
      }
    }
  }

  res.bound_eq615 = main.best_eq615();
  res.bound_trace = sh.psd ? f.best_trace * scale : -1e300;
  res.bound_reformulated = main.best_c;
  res.reformulation = std::move(main.best_form);
  const double relax = std::max(main.best_ab(), main.best_c);
  std::vector<std::vector<int>> extra{p0};
  return finish(relax, round_relaxation(P, res.X, F, ro, extra));
}

}  // namespace meshmatch
