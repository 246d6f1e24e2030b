// meshmatch — rounding of relaxed QAP solutions (§6.3.4).
#include <meshmatch/qap/qap_rounding.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include <meshmatch/qap/lap.h>

namespace meshmatch {

std::uint64_t QapRng::next() {
  std::uint64_t z = (s_ += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

double QapRng::uniform() { return (static_cast<double>(next() >> 11) + 0.5) * (1.0 / 9007199254740992.0); }

double QapRng::normal() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  const double u1 = uniform(), u2 = uniform();
  const double r = std::sqrt(-2.0 * std::log(u1)), t = 6.283185307179586 * u2;
  spare_ = r * std::sin(t);
  has_spare_ = true;
  return r * std::cos(t);
}

void QapCandidatePool::add(double cost, const std::vector<int>& p) {
  if (static_cast<int>(items_.size()) >= capacity_ && cost >= items_.back().cost) return;
  if (seen_.count(p)) return;
  QapCandidate c{cost, p};
  auto it = std::upper_bound(items_.begin(), items_.end(), cost, [](double v, const QapCandidate& x) { return v < x.cost; });
  items_.insert(it, std::move(c));
  seen_.insert(p);
  if (static_cast<int>(items_.size()) > capacity_) {
    seen_.erase(items_.back().permutation);
    items_.pop_back();
  }
}

namespace {

// argmin_φ Σ_i (|1 − T_iφ(i)| − |T_iφ(i)|), the LAP form of min ‖X^φ − T‖₁.
std::vector<int> project_scaled(const QapProblem& P, const double* T /* row-major n×n */) {
  const int n = P.n;
  std::vector<double> c(static_cast<std::size_t>(n) * n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const double t = T[static_cast<std::size_t>(i) * n + j];
      c[static_cast<std::size_t>(i) * n + j] =
          P.is_allowed(i, j) ? std::fabs(1.0 - t) - std::fabs(t) : std::numeric_limits<double>::infinity();
    }
  std::vector<int> p(static_cast<std::size_t>(n), -1);
  LapSolver lap;
  const double v = lap.solve(n, n, c.data(), p.data());
  if (!std::isfinite(v)) return {};
  return p;
}

}  // namespace

std::vector<int> project_to_permutation(const QapProblem& P, const Eigen::MatrixXd& X) {
  const int n = P.n;
  double sum = X.sum();
  if (!(std::fabs(sum) > 1e-300) || !std::isfinite(sum)) sum = n;
  std::vector<double> T(static_cast<std::size_t>(n) * n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) T[static_cast<std::size_t>(i) * n + j] = X(i, j) * n / sum;
  return project_scaled(P, T.data());
}

double improve_2opt(const QapProblem& P, std::vector<int>& p) {
  const int n = P.n;
  double cost = qap_cost(P, p);
  const double tol = P.integral ? 0.5 : 1e-12 * (std::fabs(cost) + P.cost_scale() * 1e-3 + 1e-300);
  bool improved = true;
  int passes = 0;
  while (improved && passes < 10 * n + 100) {
    improved = false;
    ++passes;
    for (int r = 0; r < n; ++r)
      for (int s = r + 1; s < n; ++s) {
        if (!P.is_allowed(r, p[s]) || !P.is_allowed(s, p[r])) continue;
        const double d = qap_swap_delta(P, p, r, s);
        if (d < -tol) {
          std::swap(p[r], p[s]);
          cost += d;
          improved = true;
        }
      }
  }
  return qap_cost(P, p);
}

std::vector<QapCandidate> round_relaxation(const QapProblem& P, const Eigen::MatrixXd& X, const Eigen::MatrixXd& F,
                                           const QapRoundingOptions& opt, const std::vector<std::vector<int>>& extra) {
  const int n = P.n;
  QapCandidatePool pool(opt.keep);
  auto consider = [&](std::vector<int> p) {
    if (!qap_feasible(P, p)) return;
    const double c = opt.local_search ? improve_2opt(P, p) : qap_cost(P, p);
    pool.add(c, p);
  };
  for (const auto& e : extra) consider(e);
  if (X.rows() == n && X.cols() == n) {
    std::vector<int> p = project_to_permutation(P, X);
    if (!p.empty()) consider(std::move(p));
  }
  const Eigen::Index N = static_cast<Eigen::Index>(n) * n;
  if (F.cols() > 0 && F.rows() == N + 1 && opt.samples > 0) {
    QapRng rng(opt.seed);
    Eigen::VectorXd g(F.cols()), xi(N + 1);
    std::vector<double> T(static_cast<std::size_t>(N));
    for (int t = 0; t < opt.samples; ++t) {
      for (Eigen::Index k = 0; k < g.size(); ++k) g[k] = rng.normal();
      xi.noalias() = F * g;
      double sum = 0, asum = 0;
      for (Eigen::Index a = 0; a < N; ++a) sum += xi[1 + a], asum += std::fabs(xi[1 + a]);
      if (!(std::fabs(sum) > 1e-12 * asum) || asum == 0) continue;
      for (Eigen::Index a = 0; a < N; ++a) T[static_cast<std::size_t>(a)] = xi[1 + a] * n / sum;
      std::vector<int> p = project_scaled(P, T.data());
      if (!p.empty()) consider(std::move(p));
    }
  }
  return pool.sorted();
}

}  // namespace meshmatch
