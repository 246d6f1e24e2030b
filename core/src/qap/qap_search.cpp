// meshmatch — branch and bound for QAPs (see qap_search.h for the strategy).
#include <meshmatch/qap/qap_search.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <numeric>

#include <meshmatch/util/error.h>
#include <meshmatch/qap/lap.h>

namespace meshmatch {

namespace {

using Clock = std::chrono::steady_clock;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kMargin = 1e-11;  // relative (to the cost scale W) safety margin of the node bounds

double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// Reformulated subproblem over the m free facilities R and free locations S (local pair
// a = i*m + j ↔ facility R[i] → location S[j]). For every completion φ of the node:
//     cost(φ) ≥ c0 + Σ_a L_a x_a + Σ_{a≠b, not gangster} K_ab x_a x_b.
struct Reform {
  int m = 0;
  double c0 = 0;
  std::vector<double> L;               // m²  (+inf: the pair cannot be used)
  std::vector<double> K;               // m⁴, row-major (a, b)
  std::vector<unsigned char> allowed;  // m²
};

struct Workspace {
  LapSolver lap;
  std::vector<double> sub, u, v, l, red;
  std::vector<int> r2c;
  void reserve(int m) {
    const std::size_t mm = static_cast<std::size_t>(m) * m;
    sub.resize(mm);
    l.resize(mm);
    red.resize(mm);
    u.resize(static_cast<std::size_t>(m));
    v.resize(static_cast<std::size_t>(m));
    r2c.resize(static_cast<std::size_t>(m));
  }
};

// Final LAP over L: c0 += Σu + Σv, L ← reduced costs. Returns the valid bound
// c0 + m·min(0, min L) + m(m−1)·min(0, min K) (kmin given).
double lap_on_linear(Reform& F, Workspace& w, double kmin) {
  const int m = F.m;
  const std::size_t mm = static_cast<std::size_t>(m) * m;
  if (m == 0) return F.c0;
  const double v = w.lap.solve(m, m, F.L.data(), w.r2c.data(), w.u.data(), w.v.data());
  if (!std::isfinite(v)) return kInf;  // no feasible completion
  double su = 0;
  for (int i = 0; i < m; ++i) su += w.u[static_cast<std::size_t>(i)] + w.v[static_cast<std::size_t>(i)];
  F.c0 += su;
  double lmin = 0;
  for (std::size_t a = 0; a < mm; ++a) {
    if (!std::isfinite(F.L[a])) continue;
    F.L[a] -= w.u[a / static_cast<std::size_t>(m)] + w.v[a % static_cast<std::size_t>(m)];
    lmin = std::min(lmin, F.L[a]);
  }
  return F.c0 + m * lmin + static_cast<double>(m) * (m - 1) * std::min(0.0, kmin);
}

// One Hahn–Grant dual-ascent iteration (spread = false: plain GLB of the form).
double hahn_grant_iteration(Reform& F, Workspace& w, bool spread) {
  const int m = F.m;
  const std::size_t mm = static_cast<std::size_t>(m) * m;
  if (m <= 1) {
    double kmin = 0;
    return lap_on_linear(F, w, kmin);
  }
  double* K = F.K.data();
  auto ok = [&](std::size_t a) { return F.allowed[a] && std::isfinite(F.L[a]); };
  if (spread) {
    // X_a = Σ_{s≠j} Y_{a,(r,s)} for each of the m−1 other facilities r: move L_a into row a of K.
    for (std::size_t a = 0; a < mm; ++a) {
      if (!ok(a) || F.L[a] == 0) continue;
      const double d = F.L[a] / (m - 1);
      const int i = static_cast<int>(a) / m, j = static_cast<int>(a) % m;
      double* row = K + a * mm;
      for (int r = 0; r < m; ++r) {
        if (r == i) continue;
        for (int s = 0; s < m; ++s)
          if (s != j && F.allowed[static_cast<std::size_t>(r) * m + s]) row[static_cast<std::size_t>(r) * m + s] += d;
      }
      F.L[a] = 0;
    }
    // Y_ab = Y_ba: share complementary costs equally.
    for (std::size_t a = 0; a < mm; ++a) {
      if (!ok(a)) continue;
      const int i = static_cast<int>(a) / m, j = static_cast<int>(a) % m;
      for (std::size_t b = a + 1; b < mm; ++b) {
        const int r = static_cast<int>(b) / m, s = static_cast<int>(b) % m;
        if (r == i || s == j || !ok(b)) continue;
        const double t = 0.5 * (K[a * mm + b] + K[b * mm + a]);
        K[a * mm + b] = K[b * mm + a] = t;
      }
    }
  }
  // Row LAPs: Σ_{r≠i} K_{a,(r,φ(r))} ≥ LAP_a; keep the reduced costs in K.
  const int m1 = m - 1;
  double kmin = 0;
  for (std::size_t a = 0; a < mm; ++a) {
    if (!ok(a)) continue;
    const int i = static_cast<int>(a) / m, j = static_cast<int>(a) % m;
    double* row = K + a * mm;
    std::size_t t = 0;
    for (int r = 0; r < m; ++r) {
      if (r == i) continue;
      for (int s = 0; s < m; ++s) {
        if (s == j) continue;
        const std::size_t b = static_cast<std::size_t>(r) * m + s;
        w.sub[t++] = ok(b) ? row[b] : kInf;
      }
    }
    const double g = w.lap.solve(m1, m1, w.sub.data(), w.r2c.data(), w.u.data(), w.v.data());
    if (!std::isfinite(g)) {
      F.L[a] = kInf;  // a cannot be part of any completion
      continue;
    }
    double su = 0;
    for (int t2 = 0; t2 < m1; ++t2) su += w.u[static_cast<std::size_t>(t2)] + w.v[static_cast<std::size_t>(t2)];
    int rr = 0;
    for (int r = 0; r < m; ++r) {
      if (r == i) continue;
      int ss = 0;
      for (int s = 0; s < m; ++s) {
        if (s == j) continue;
        const std::size_t b = static_cast<std::size_t>(r) * m + s;
        if (ok(b)) {
          row[b] -= w.u[static_cast<std::size_t>(rr)] + w.v[static_cast<std::size_t>(ss)];
          kmin = std::min(kmin, row[b]);
        }
        ++ss;
      }
      ++rr;
    }
    F.L[a] += su;
  }
  return lap_on_linear(F, w, kmin);
}

// Restriction of a reformulation to the child that fixes local pair (i*, j*).
void child_reform(const Reform& F, int is, int js, Reform& C) {
  const int m = F.m, c = m - 1;
  const std::size_t mm = static_cast<std::size_t>(m) * m, cc = static_cast<std::size_t>(c) * c;
  const std::size_t as = static_cast<std::size_t>(is) * m + js;
  C.m = c;
  C.c0 = F.c0 + F.L[as];
  C.L.resize(cc);
  C.K.resize(cc * cc);
  C.allowed.resize(cc);
  std::vector<std::size_t> map(cc);
  std::size_t t = 0;
  for (int i = 0; i < m; ++i) {
    if (i == is) continue;
    for (int j = 0; j < m; ++j)
      if (j != js) map[t++] = static_cast<std::size_t>(i) * m + j;
  }
  for (std::size_t a = 0; a < cc; ++a) {
    const std::size_t pa = map[a];
    const bool ok = F.allowed[pa] && std::isfinite(F.L[pa]);
    C.allowed[a] = ok;
    C.L[a] = ok ? F.L[pa] + F.K[pa * mm + as] + F.K[as * mm + pa] : kInf;
    const double* src = F.K.data() + pa * mm;
    double* dst = C.K.data() + a * cc;
    for (std::size_t b = 0; b < cc; ++b) dst[b] = src[map[b]];
  }
}

class Search {
 public:
  Search(const QapProblem& P, const QapSearchOptions& opt, Clock::time_point deadline)
      : P_(P), opt_(opt), deadline_(deadline), pool_(std::max(1, opt.k_best)), n_(P.n) {
    margin_ = kMargin * P.cost_scale();
    ws_.reserve(n_);
  }

  QapCandidatePool& pool() { return pool_; }
  long long nodes = 0;
  bool aborted = false;
  // Search progress (QapSearchOptions::progress), throttled to one event per 50 ms.
  Clock::time_point t0;
  int root_iterations = 0;
  double lb_floor = -kInf;  // the root bound: every reported bound is at least this
  Clock::time_point last_emit;

  // Valid global lower bound right now: min(best cost found, bounds of all subtrees not yet
  // explored). The open subtrees are, for every active DFS frame, the children not yet
  // visited (their bounds are sorted ascending, so the next one is the smallest) and, for
  // the frame still bounding its node, the node's own bound. Subtrees already explored
  // hold no permutation cheaper than the pool's best (they were pruned against the k-th
  // best cost ≥ the best, or enumerated into the pool).
  double global_lower_bound() const {
    const auto& s = pool_.sorted();
    double lb = s.empty() ? kInf : s.front().cost;
    for (const Frame& f : frames_) {
      if (!f.order) {
        lb = std::min(lb, f.lb);
      } else if (f.next < f.order->size()) {
        lb = std::min(lb, (*f.order)[f.next].first);
      }
    }
    const double best = s.empty() ? kInf : s.front().cost;
    return std::min(best, std::max(lb_floor, lb - margin_));
  }
  double best_cost() const {
    const auto& s = pool_.sorted();
    return s.empty() ? kInf : s.front().cost;
  }
  void emit(bool force) {
    if (!opt_.progress) return;
    const auto now = Clock::now();
    if (!force && now - last_emit < std::chrono::milliseconds(50)) return;
    last_emit = now;
    QapProgress e;
    e.phase = QapProgress::Phase::Search;
    e.iteration = root_iterations;
    e.nodes = nodes;
    e.lower_bound = global_lower_bound();
    e.upper_bound = best_cost();
    e.seconds = std::chrono::duration<double>(now - t0).count();
    if (!opt_.progress(e)) throw Error(ErrorKind::Cancelled, "QAP search cancelled");
  }

  double threshold() const {
    const auto& s = pool_.sorted();
    return static_cast<int>(s.size()) < std::max(1, opt_.k_best) ? kInf : s.back().cost;
  }
  // No completion with cost ≥ lb can enter the pool.
  bool prunable(double lb) const {
    const double thr = threshold();
    if (!std::isfinite(thr)) return !std::isfinite(lb) && lb > 0;
    const double l = lb - margin_;
    if (P_.integral) return std::ceil(l) >= thr;
    return l >= thr - margin_;
  }

  void add(const std::vector<int>& p) { pool_.add(qap_cost(P_, p), p); }

  // DFS; returns the minimum bound over the parts of the subtree left unexplored (+inf if
  // none). `perm` holds the partial assignment, R/S the free facilities and locations.
  double dfs(std::vector<int>& perm, const std::vector<int>& R, const std::vector<int>& S, Reform* F, double lb_in) {
    ++nodes;
    frames_.push_back(Frame{lb_in, nullptr, 0});
    struct Pop {
      std::vector<Frame>& f;
      ~Pop() { f.pop_back(); }
    } pop{frames_};
    if ((nodes & 63) == 0) {
      if (opt_.cancel && opt_.cancel->load()) throw Error(ErrorKind::Cancelled, "QAP search cancelled");
      if (Clock::now() > deadline_) aborted = true;
    }
    if (!aborted) emit(false);  // (throttled; a clock read per node)
    if (opt_.max_nodes > 0 && nodes > opt_.max_nodes) aborted = true;
    if (aborted) return lb_in;
    const int m = static_cast<int>(R.size());
    if (m <= std::max(1, opt_.enumerate_below)) {
      enumerate(perm, R, S);
      return kInf;
    }
    const std::size_t mm = static_cast<std::size_t>(m) * m;
    std::vector<double> child(mm, -kInf);
    double lb = lb_in;
    // (1) plain GLB of the original data
    if (P_.koopmans_beckmann()) {
      const double g = kb_glb(perm, R, S, child);
      lb = std::max(lb, g);
      if (prunable(lb)) return kInf;
    }
    // (2) Hahn–Grant on the inherited reformulation
    if (F) {
      double g = -kInf;
      for (int it = 0; it < std::max(1, opt_.node_dual_ascent); ++it)
        g = std::max(g, hahn_grant_iteration(*F, ws_, true));
      lb = std::max(lb, g);
      if (prunable(lb)) return kInf;
      // child bounds from the reduced linear costs
      double lmin = 0;
      for (std::size_t a = 0; a < mm; ++a)
        if (std::isfinite(F->L[a])) lmin = std::min(lmin, F->L[a]);
      for (std::size_t a = 0; a < mm; ++a) {
        const double cb = std::isfinite(F->L[a]) ? F->c0 + F->L[a] + (m - 1) * lmin : kInf;
        child[a] = std::max(child[a], cb);
      }
    }
    for (std::size_t a = 0; a < mm; ++a) {
      const int i = static_cast<int>(a) / m, j = static_cast<int>(a) % m;
      if (!P_.is_allowed(R[static_cast<std::size_t>(i)], S[static_cast<std::size_t>(j)])) child[a] = kInf;
      child[a] = std::max(child[a], lb);
    }
    // Branch on the row (facility) or column (location) with the fewest surviving children.
    int best_line = -1, best_surv = std::numeric_limits<int>::max();
    double best_sum = -kInf;
    for (int line = 0; line < 2 * m; ++line) {
      int surv = 0;
      double sum = 0;
      for (int t = 0; t < m; ++t) {
        const std::size_t a = line < m ? static_cast<std::size_t>(line) * m + t : static_cast<std::size_t>(t) * m + (line - m);
        if (prunable(child[a])) continue;
        ++surv;
        sum += child[a];
      }
      if (surv < best_surv || (surv == best_surv && sum > best_sum)) best_line = line, best_surv = surv, best_sum = sum;
    }
    if (best_surv == 0) return kInf;
    std::vector<std::pair<double, std::size_t>> order;
    for (int t = 0; t < m; ++t) {
      const std::size_t a = best_line < m ? static_cast<std::size_t>(best_line) * m + t : static_cast<std::size_t>(t) * m + (best_line - m);
      order.emplace_back(child[a], a);
    }
    std::sort(order.begin(), order.end());
    double open = kInf;
    std::vector<int> R2(R.size() - 1), S2(S.size() - 1);
    frames_.back().order = &order;
    for (std::size_t k = 0; k < order.size(); ++k) {
      const double cb = order[k].first;
      const std::size_t a = order[k].second;
      frames_.back().next = k + 1;
      if (prunable(cb)) continue;
      if (aborted) {
        open = std::min(open, cb);
        continue;
      }
      const int i = static_cast<int>(a) / m, j = static_cast<int>(a) % m;
      const int fi = R[static_cast<std::size_t>(i)], lj = S[static_cast<std::size_t>(j)];
      std::size_t t = 0;
      for (int r = 0; r < m; ++r)
        if (r != i) R2[t++] = R[static_cast<std::size_t>(r)];
      t = 0;
      for (int s = 0; s < m; ++s)
        if (s != j) S2[t++] = S[static_cast<std::size_t>(s)];
      perm[static_cast<std::size_t>(fi)] = lj;
      double r;
      if (F) {
        Reform C;
        child_reform(*F, i, j, C);
        r = dfs(perm, R2, S2, &C, cb);
      } else {
        r = dfs(perm, R2, S2, nullptr, cb);
      }
      perm[static_cast<std::size_t>(fi)] = -1;
      open = std::min(open, r);
    }
    return open;
  }

 private:
  // Gilmore–Lawler bound of the node on the original Koopmans–Beckmann data; fills the child
  // bounds (bound + LAP reduced cost). Needs the fixed cost: recomputed here (O(n²)).
  double kb_glb(const std::vector<int>& perm, const std::vector<int>& R, const std::vector<int>& S, std::vector<double>& child) {
    const int m = static_cast<int>(R.size()), m1 = m - 1;
    const std::size_t mm = static_cast<std::size_t>(m) * m;
    double fixed = 0;
    for (int f = 0; f < n_; ++f) {
      const int pf = perm[static_cast<std::size_t>(f)];
      if (pf < 0) continue;
      fixed += P_.lin(f, pf);
      for (int g = 0; g < n_; ++g) {
        const int pg = perm[static_cast<std::size_t>(g)];
        if (pg >= 0) fixed += P_.A(f, g) * P_.B(pf, pg);
      }
    }
    sa_.resize(mm);
    sb_.resize(mm);
    for (int i = 0; i < m; ++i) {
      double* a = sa_.data() + static_cast<std::size_t>(i) * m1;
      double* b = sb_.data() + static_cast<std::size_t>(i) * m1;
      int t = 0;
      for (int r = 0; r < m; ++r)
        if (r != i) a[t++] = P_.A(R[static_cast<std::size_t>(i)], R[static_cast<std::size_t>(r)]);
      t = 0;
      for (int s = 0; s < m; ++s)
        if (s != i) b[t++] = P_.B(S[static_cast<std::size_t>(i)], S[static_cast<std::size_t>(s)]);
      std::sort(a, a + m1);
      std::sort(b, b + m1, std::greater<double>());
    }
    std::vector<double>& l = ws_.l;
    for (int i = 0; i < m; ++i) {
      const int p = R[static_cast<std::size_t>(i)];
      for (int j = 0; j < m; ++j) {
        const int q = S[static_cast<std::size_t>(j)];
        const std::size_t a = static_cast<std::size_t>(i) * m + j;
        if (!P_.is_allowed(p, q)) {
          l[a] = kInf;
          continue;
        }
        double s = P_.A(p, p) * P_.B(q, q) + P_.lin(p, q);
        for (int f = 0; f < n_; ++f) {
          const int pf = perm[static_cast<std::size_t>(f)];
          if (pf >= 0) s += P_.A(p, f) * P_.B(q, pf) + P_.A(f, p) * P_.B(pf, q);
        }
        const double* x = sa_.data() + static_cast<std::size_t>(i) * m1;
        const double* y = sb_.data() + static_cast<std::size_t>(j) * m1;
        for (int t = 0; t < m1; ++t) s += x[t] * y[t];
        l[a] = s;
      }
    }
    const double v = ws_.lap.solve(m, m, l.data(), ws_.r2c.data(), ws_.u.data(), ws_.v.data());
    if (!std::isfinite(v)) {
      std::fill(child.begin(), child.end(), kInf);
      return kInf;
    }
    double su = 0;
    for (int i = 0; i < m; ++i) su += ws_.u[static_cast<std::size_t>(i)] + ws_.v[static_cast<std::size_t>(i)];
    double rmin = 0;
    for (std::size_t a = 0; a < mm; ++a) {
      if (!std::isfinite(l[a])) continue;
      ws_.red[a] = l[a] - ws_.u[a / static_cast<std::size_t>(m)] - ws_.v[a % static_cast<std::size_t>(m)];
      rmin = std::min(rmin, ws_.red[a]);
    }
    const double base = fixed + su;
    for (std::size_t a = 0; a < mm; ++a)
      child[a] = std::isfinite(l[a]) ? std::max(child[a], base + ws_.red[a] + (m - 1) * rmin) : kInf;
    return base + m * rmin;
  }

  void enumerate(std::vector<int>& perm, const std::vector<int>& R, std::vector<int> S) {
    std::sort(S.begin(), S.end());
    do {
      bool ok = true;
      for (std::size_t t = 0; t < R.size(); ++t) {
        if (!P_.is_allowed(R[t], S[t])) ok = false;
        perm[static_cast<std::size_t>(R[t])] = S[t];
      }
      if (ok) {
        const double c = qap_cost(P_, perm);
        if (c < threshold() || static_cast<int>(pool_.sorted().size()) < opt_.k_best) pool_.add(c, perm);
      }
    } while (std::next_permutation(S.begin(), S.end()));
    for (int r : R) perm[static_cast<std::size_t>(r)] = -1;
  }

  struct Frame {
    double lb;                                                 // the node's bound (while bounding)
    const std::vector<std::pair<double, std::size_t>>* order;  // its children, ascending bound
    std::size_t next;                                          // first child not yet visited
  };
  std::vector<Frame> frames_;
  const QapProblem& P_;
  const QapSearchOptions& opt_;
  Clock::time_point deadline_;
  QapCandidatePool pool_;
  int n_;
  double margin_ = 0;
  Workspace ws_;
  std::vector<double> sa_, sb_;
};

Reform root_reform(const QapLiftedForm& F) {
  const int n = F.n;
  const std::size_t N = static_cast<std::size_t>(n) * n;
  Reform R;
  R.m = n;
  R.c0 = F.c0;
  R.L.resize(N);
  R.allowed.resize(N);
  R.K.assign(N * N, 0.0);
  for (std::size_t a = 0; a < N; ++a) {
    R.allowed[a] = F.allowed.empty() ? 1 : F.allowed[a];
    R.L[a] = R.allowed[a] ? F.L[static_cast<Eigen::Index>(a)] : kInf;
    const int i = static_cast<int>(a) / n, q = static_cast<int>(a) % n;
    for (std::size_t b = 0; b < N; ++b) {
      const int j = static_cast<int>(b) / n, s = static_cast<int>(b) % n;
      if (i == j || q == s) continue;
      R.K[a * N + b] = F.K(static_cast<Eigen::Index>(a), static_cast<Eigen::Index>(b));
    }
  }
  return R;
}

}  // namespace

QapSearchResult solve_qap_exact(const QapProblem& P, const QapSearchOptions& opt) {
  const auto t0 = Clock::now();
  if (opt.k_best < 1) throw Error(ErrorKind::Usage, "k-best: K must be at least 1");
  const int n = P.n;
  QapSearchResult res;
  res.n = n;
  const Clock::time_point deadline = t0 + std::chrono::microseconds(static_cast<long long>(std::max(0.0, opt.time_limit) * 1e6));

  // ---- root relaxation
  QapRelaxationOptions ro = opt.root;
  ro.time_limit = std::min(ro.time_limit, 0.25 * std::max(0.0, opt.time_limit));
  ro.keep_candidates = std::max(ro.keep_candidates, opt.k_best);
  ro.cancel = opt.cancel ? opt.cancel : ro.cancel;
  if (opt.progress) {
    // The root relaxation's events are forwarded as they are (phase Relaxation).
    QapProgressCallback own = ro.progress;
    ro.progress = [own, &opt](const QapProgress& e) { return (!own || own(e)) && opt.progress(e); };
  }
  if (n > opt.max_lifted_n && ro.kind != QapRelaxation::Glb) ro.kind = QapRelaxation::Glb;
  const QapRelaxationResult root = solve_qap_relaxation(P, ro);
  res.iterations = root.iterations;
  res.root_bound = root.lower_bound;
  Search S(P, opt, deadline);
  for (const auto& c : root.candidates) S.pool().add(c.cost, c.permutation);

  double lb_root = root.lower_bound;
  std::unique_ptr<Reform> F;
  if (n <= opt.max_lifted_n && n >= 2) {
    QapLiftedForm form = root.reformulation.n == n ? root.reformulation : qap_lifted_form(P);
    // Prefer the exact form of the problem when the relaxation's reformulation is weaker.
    F = std::make_unique<Reform>(root_reform(form));
    Workspace w;
    w.reserve(n);
    double best = -kInf, last = -kInf;
    int stagnant = 0;
    for (int it = 0; it < std::max(1, opt.root_dual_ascent); ++it) {
      const double g = hahn_grant_iteration(*F, w, true);
      best = std::max(best, g);
      if (g - last <= 1e-7 * std::max(1.0, std::fabs(g))) {
        if (++stagnant >= 3) break;
      } else {
        stagnant = 0;
      }
      last = g;
      if (Clock::now() > deadline) break;
      if (P.integral ? std::ceil(best - kMargin * P.cost_scale()) >= S.threshold() : false) break;
    }
    lb_root = std::max(lb_root, best - kMargin * P.cost_scale());
  }
  res.root_ascent_bound = lb_root;
  res.root_seconds = since(t0);

  S.t0 = t0;
  S.root_iterations = root.iterations;
  S.lb_floor = lb_root;
  S.last_emit = Clock::now();

  std::vector<int> perm(static_cast<std::size_t>(n), -1), R(static_cast<std::size_t>(n));
  std::iota(R.begin(), R.end(), 0);
  double open = kInf;
  if (!S.prunable(lb_root)) open = S.dfs(perm, R, R, F.get(), lb_root);
  res.nodes = S.nodes;
  res.complete = !S.aborted;

  const auto& best = S.pool().sorted();
  res.k_best = best;
  res.permutation = best.front().permutation;
  res.upper_bound = best.front().cost;
  if (res.complete) {
    res.lower_bound = res.upper_bound;
  } else {
    // optimum ≥ min(best found, bounds of the unexplored subtrees), and ≥ the root bound.
    const double rest = std::isfinite(open) ? open - kMargin * P.cost_scale() : res.upper_bound;
    res.lower_bound = std::min(res.upper_bound, std::max(lb_root, std::min(res.upper_bound, rest)));
  }
  res.gap = qap_relative_gap(P, res.lower_bound, res.upper_bound);
  res.certified_optimal = res.complete || qap_certified(P, res.lower_bound, res.upper_bound);
  res.seconds = since(t0);
  if (opt.progress) {  // the final event: exactly the result's bounds
    QapProgress e;
    e.phase = QapProgress::Phase::Search;
    e.iteration = res.iterations;
    e.nodes = res.nodes;
    e.lower_bound = res.lower_bound;
    e.upper_bound = res.upper_bound;
    e.seconds = res.seconds;
    if (!opt.progress(e)) throw Error(ErrorKind::Cancelled, "QAP search cancelled");
  }
  return res;
}

std::vector<QapCandidate> qap_brute_force(const QapProblem& P, int k) {
  if (P.n > 11) throw Error(ErrorKind::TooLarge, "brute force needs n ≤ 11");
  if (k < 1) throw Error(ErrorKind::Usage, "k must be at least 1");
  QapCandidatePool pool(k);
  std::vector<int> p(static_cast<std::size_t>(P.n));
  std::iota(p.begin(), p.end(), 0);
  do {
    if (!qap_feasible(P, p)) continue;
    const double c = qap_cost(P, p);
    const auto& s = pool.sorted();
    if (static_cast<int>(s.size()) < k || c < s.back().cost) pool.add(c, p);
  } while (std::next_permutation(p.begin(), p.end()));
  return pool.sorted();
}

}  // namespace meshmatch
