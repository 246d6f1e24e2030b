// meshmatch — QAP problem data, costs, lifted cost matrix and the QAM→QAP reduction.
#include <meshmatch/qap/qap_problem.h>

#include <algorithm>
#include <cmath>
#include <string>

#include <meshmatch/util/error.h>

namespace meshmatch {

namespace {

constexpr double kMaxExactInteger = 9007199254740992.0;  // 2^53

bool all_integral(const Eigen::MatrixXd& M) {
  for (Eigen::Index i = 0; i < M.size(); ++i) {
    const double v = M.data()[i];
    if (!(std::fabs(v) < kMaxExactInteger) || v != std::floor(v)) return false;
  }
  return true;
}

void require_finite(const Eigen::MatrixXd& M, const char* what) {
  if (!M.allFinite()) throw Error(ErrorKind::Usage, std::string("QAP: ") + what + " contains NaN or infinity");
}

// Exact integer accumulation; falls back to long double on overflow.
struct IntSum {
  long long s = 0;
  bool overflow = false;
  long double ld = 0;
  void add_product(double a, double b) {
    if (!overflow) {
      const long long x = static_cast<long long>(a), y = static_cast<long long>(b);
      long long p, t;
      if (!__builtin_mul_overflow(x, y, &p) && !__builtin_add_overflow(s, p, &t)) {
        s = t;
        return;
      }
      overflow = true;
      ld = static_cast<long double>(s);
    }
    ld += static_cast<long double>(a) * static_cast<long double>(b);
  }
};

}  // namespace

double QapProblem::cost_scale() const {
  double w = std::fabs(constant);
  if (L.size())
    for (int i = 0; i < n; ++i) w += L.row(i).cwiseAbs().maxCoeff();
  if (A.size()) {
    w += A.cwiseAbs().sum() * B.cwiseAbs().maxCoeff();
  } else if (K.size()) {
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) w += K.block(static_cast<Eigen::Index>(i) * n, static_cast<Eigen::Index>(j) * n, n, n).cwiseAbs().maxCoeff();
  }
  return w;
}

QapProblem qap_from_matrices(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& L) {
  if (A.rows() != A.cols() || B.rows() != B.cols() || A.rows() != B.rows())
    throw Error(ErrorKind::Usage, "QAP: A and B must be square matrices of the same size");
  if (A.rows() < 1) throw Error(ErrorKind::Usage, "QAP: n must be at least 1");
  if (L.size() && (L.rows() != A.rows() || L.cols() != A.rows()))
    throw Error(ErrorKind::Usage, "QAP: the linear cost must be n×n");
  require_finite(A, "A");
  require_finite(B, "B");
  require_finite(L, "the linear cost");
  QapProblem P;
  P.n = static_cast<int>(A.rows());
  P.A = A;
  P.B = B;
  P.L = L;
  P.integral = all_integral(A) && all_integral(B) && all_integral(L);
  return P;
}

QapProblem qap_from_lifted(const Eigen::MatrixXd& K, const Eigen::MatrixXd& L, std::vector<unsigned char> allowed) {
  const Eigen::Index N = K.rows();
  const int n = static_cast<int>(std::lround(std::sqrt(static_cast<double>(N))));
  if (K.cols() != N || static_cast<Eigen::Index>(n) * n != N || n < 1)
    throw Error(ErrorKind::Usage, "QAP: the lifted cost must be n²×n²");
  if (L.size() && (L.rows() != n || L.cols() != n)) throw Error(ErrorKind::Usage, "QAP: the linear cost must be n×n");
  if (!allowed.empty() && allowed.size() != static_cast<std::size_t>(N))
    throw Error(ErrorKind::Usage, "QAP: the allowed mask must have n² entries");
  require_finite(K, "the lifted cost");
  require_finite(L, "the linear cost");
  QapProblem P;
  P.n = n;
  P.K = K;
  P.L = L;
  P.allowed = std::move(allowed);
  P.integral = all_integral(K) && all_integral(L);
  return P;
}

bool is_permutation(const std::vector<int>& p, int n) {
  if (static_cast<int>(p.size()) != n) return false;
  std::vector<char> seen(static_cast<std::size_t>(n), 0);
  for (int v : p) {
    if (v < 0 || v >= n || seen[static_cast<std::size_t>(v)]) return false;
    seen[static_cast<std::size_t>(v)] = 1;
  }
  return true;
}

bool qap_feasible(const QapProblem& P, const std::vector<int>& p) {
  if (!is_permutation(p, P.n)) return false;
  for (int i = 0; i < P.n; ++i)
    if (!P.is_allowed(i, p[static_cast<std::size_t>(i)])) return false;
  return true;
}

std::vector<int> inverse_permutation(const std::vector<int>& p) {
  std::vector<int> q(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) q[static_cast<std::size_t>(p[i])] = static_cast<int>(i);
  return q;
}

double qap_cost(const QapProblem& P, const std::vector<int>& p) {
  if (!qap_feasible(P, p)) throw Error(ErrorKind::Usage, "QAP: not a feasible permutation of 0..n-1");
  const int n = P.n;
  if (P.integral && P.constant == std::floor(P.constant) && std::fabs(P.constant) < kMaxExactInteger) {
    IntSum acc;
    acc.s = static_cast<long long>(P.constant);
    for (int i = 0; i < n; ++i) {
      if (P.L.size()) acc.add_product(P.L(i, p[i]), 1.0);
      for (int j = 0; j < n; ++j) {
        if (P.koopmans_beckmann()) {
          const double a = P.A(i, j);
          if (a != 0) acc.add_product(a, P.B(p[i], p[j]));
        } else {
          acc.add_product(P.quad(i, p[i], j, p[j]), 1.0);
        }
      }
    }
    return acc.overflow ? static_cast<double>(acc.ld) : static_cast<double>(acc.s);
  }
  long double s = P.constant;
  for (int i = 0; i < n; ++i) {
    s += P.lin(i, p[i]);
    for (int j = 0; j < n; ++j) s += P.quad(i, p[i], j, p[j]);
  }
  return static_cast<double>(s);
}

double qap_swap_delta(const QapProblem& P, const std::vector<int>& p, int r, int s) {
  if (r == s) return 0.0;
  const int n = P.n;
  const int pr = p[r], ps = p[s];
  double d = 0;
  if (P.koopmans_beckmann()) {
    const Eigen::MatrixXd& A = P.A;
    const Eigen::MatrixXd& B = P.B;
    for (int k = 0; k < n; ++k) {
      if (k == r || k == s) continue;
      const int pk = p[k];
      d += (A(r, k) - A(s, k)) * (B(ps, pk) - B(pr, pk)) + (A(k, r) - A(k, s)) * (B(pk, ps) - B(pk, pr));
    }
    d += A(r, r) * (B(ps, ps) - B(pr, pr)) + A(s, s) * (B(pr, pr) - B(ps, ps)) + A(r, s) * (B(ps, pr) - B(pr, ps)) +
         A(s, r) * (B(pr, ps) - B(ps, pr));
  } else {
    for (int k = 0; k < n; ++k) {
      if (k == r || k == s) continue;
      const int pk = p[k];
      d += P.quad(r, ps, k, pk) - P.quad(r, pr, k, pk) + P.quad(k, pk, r, ps) - P.quad(k, pk, r, pr) +
           P.quad(s, pr, k, pk) - P.quad(s, ps, k, pk) + P.quad(k, pk, s, pr) - P.quad(k, pk, s, ps);
    }
    d += P.quad(r, ps, r, ps) + P.quad(s, pr, s, pr) + P.quad(r, ps, s, pr) + P.quad(s, pr, r, ps) -
         P.quad(r, pr, r, pr) - P.quad(s, ps, s, ps) - P.quad(r, pr, s, ps) - P.quad(s, ps, r, pr);
  }
  if (P.L.size()) d += P.L(r, ps) + P.L(s, pr) - P.L(r, pr) - P.L(s, ps);
  return d;
}

Eigen::MatrixXd qap_lifted_cost(const QapProblem& P) {
  const int n = P.n;
  const Eigen::Index N = static_cast<Eigen::Index>(n) * n;
  Eigen::MatrixXd A0 = Eigen::MatrixXd::Zero(N + 1, N + 1);
  A0(0, 0) = P.constant;
  for (int i = 0; i < n; ++i)
    for (int q = 0; q < n; ++q) {
      const Eigen::Index a = static_cast<Eigen::Index>(i) * n + q;
      A0(0, 1 + a) = A0(1 + a, 0) = 0.5 * P.lin(i, q);
      for (int j = 0; j < n; ++j)
        for (int s = 0; s < n; ++s) {
          const Eigen::Index b = static_cast<Eigen::Index>(j) * n + s;
          A0(1 + a, 1 + b) = 0.5 * (P.quad(i, q, j, s) + P.quad(j, s, i, q));
        }
    }
  return A0;
}

Eigen::MatrixXd qap_lifted_point(const std::vector<int>& p) {
  const int n = static_cast<int>(p.size());
  if (!is_permutation(p, n)) throw Error(ErrorKind::Usage, "QAP: not a permutation");
  Eigen::VectorXd z = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(n) * n + 1);
  z[0] = 1;
  for (int i = 0; i < n; ++i) z[1 + static_cast<Eigen::Index>(i) * n + p[i]] = 1;
  return z * z.transpose();
}

// ------------------------------------------------------------------------------------ QAM

namespace {
void validate_qam(const QamProblem& Q) {
  if (Q.n < 1 || Q.m < 1) throw Error(ErrorKind::Usage, "QAM: n and m must be at least 1");
  if (Q.k < 0 || Q.k > std::min(Q.n, Q.m)) throw Error(ErrorKind::Usage, "QAM: k must be in [0, min(n, m)]");
  const Eigen::Index nm = static_cast<Eigen::Index>(Q.n) * Q.m;
  if (Q.A.rows() != nm || Q.A.cols() != nm) throw Error(ErrorKind::Usage, "QAM: A must be nm×nm");
  if (Q.B.size() && (Q.B.rows() != Q.n || Q.B.cols() != Q.m)) throw Error(ErrorKind::Usage, "QAM: B must be n×m");
  require_finite(Q.A, "QAM A");
  require_finite(Q.B, "QAM B");
}
}  // namespace

double qam_cost(const QamProblem& Q, const QamMatching& match) {
  validate_qam(Q);
  if (static_cast<int>(match.size()) != Q.k) throw Error(ErrorKind::Usage, "QAM: the matching must have k pairs");
  std::vector<char> used_p(static_cast<std::size_t>(Q.n), 0), used_q(static_cast<std::size_t>(Q.m), 0);
  for (const auto& [p, q] : match) {
    if (p < 0 || p >= Q.n || q < 0 || q >= Q.m || used_p[static_cast<std::size_t>(p)] || used_q[static_cast<std::size_t>(q)])
      throw Error(ErrorKind::Usage, "QAM: not an injective matching");
    used_p[static_cast<std::size_t>(p)] = used_q[static_cast<std::size_t>(q)] = 1;
  }
  long double s = 0;
  for (const auto& [p, q] : match) {
    if (Q.B.size()) s += Q.B(p, q);
    for (const auto& [r, t] : match) s += Q.A(static_cast<Eigen::Index>(p) * Q.m + q, static_cast<Eigen::Index>(r) * Q.m + t);
  }
  return static_cast<double>(s);
}

QapProblem qam_to_qap(const QamProblem& Q) {
  validate_qam(Q);
  const int n = Q.n, m = Q.m, nh = Q.n + Q.m - Q.k;
  const Eigen::Index N = static_cast<Eigen::Index>(nh) * nh;
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(N, N);
  Eigen::MatrixXd L = Eigen::MatrixXd::Zero(nh, nh);
  std::vector<unsigned char> allowed(static_cast<std::size_t>(N), 1);
  for (int p = 0; p < nh; ++p)
    for (int q = 0; q < nh; ++q) {
      if (p >= n && q >= m) allowed[static_cast<std::size_t>(p) * nh + q] = 0;  // dummy → dummy forbidden
      if (p >= n || q >= m) continue;
      if (Q.B.size()) L(p, q) = Q.B(p, q);
      for (int r = 0; r < n; ++r)
        for (int s = 0; s < m; ++s)
          K(static_cast<Eigen::Index>(p) * nh + q, static_cast<Eigen::Index>(r) * nh + s) =
              Q.A(static_cast<Eigen::Index>(p) * m + q, static_cast<Eigen::Index>(r) * m + s);
    }
  return qap_from_lifted(K, L, std::move(allowed));
}

QamMatching qam_matching_from_permutation(const QamProblem& Q, const std::vector<int>& p) {
  QamMatching out;
  for (int i = 0; i < Q.n && i < static_cast<int>(p.size()); ++i)
    if (p[static_cast<std::size_t>(i)] < Q.m) out.emplace_back(i, p[static_cast<std::size_t>(i)]);
  return out;
}

}  // namespace meshmatch
