// QAP engine (thesis ch. 2.5 and ch. 6): LAP, QAPLIB I/O, lifted cost, QAM reduction,
// relaxation bounds, branch and bound, k-best. Tagged [qap].
#include <catch2/catch.hpp>

#include "skip.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <numeric>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <meshmatch/util/error.h>
#include <meshmatch/qap/lap.h>
#include <meshmatch/qap/qap_problem.h>
#include <meshmatch/qap/qap_relaxation.h>
#include <meshmatch/qap/qap_rounding.h>
#include <meshmatch/qap/qap_search.h>
#include <meshmatch/io/qaplib_io.h>

using namespace meshmatch;

namespace {

const double kInf = std::numeric_limits<double>::infinity();

std::string qaplib_dir() { return std::string(MESHMATCH_SHARED_DATA) + "/qaplib"; }
bool have_qaplib() { return std::ifstream(qaplib_dir() + "/optimal_values.tsv").good(); }
#define REQUIRE_QAPLIB() \
  MESHMATCH_SKIP_IF(!have_qaplib(), "shared QAPLIB data not found under " << qaplib_dir())

struct Instance {
  std::string name, path;
  int n = 0;
  bool has_opt = false;
  double opt = 0;
};

// optimal_values.tsv columns: set, name, n, OPT, BKS, .sln cost, flag, recomputed .sln cost,
// cross-check, brute-force optimum (n ≤ 9). A negative OPT is a lower bound; tai13a/14a/16a/
// 18a/19a have OPT 0 = unknown. The brute-force column wins when present (esc8f: 6, not 18).
std::vector<Instance> instances(int max_n) {
  std::vector<Instance> out;
  for (const std::vector<std::string>& c : read_tsv_rows(qaplib_dir() + "/optimal_values.tsv")) {
    if (c.size() < 5) continue;
    Instance I;
    I.name = c[1];
    I.n = std::stoi(c[2]);
    if (I.n > max_n) continue;
    I.path = qaplib_dir() + (c[0] == "QAPLIB-More" ? "/more/" : "/") + I.name + ".dat";
    const double opt = std::stod(c[3]), bks = std::stod(c[4]);
    if (c.size() > 9 && !c[9].empty()) I.has_opt = true, I.opt = std::stod(c[9]);
    else if (opt > 0 || (opt == 0 && bks == 0)) I.has_opt = true, I.opt = opt;
    out.push_back(I);
  }
  return out;
}

Eigen::MatrixXd random_int_matrix(std::mt19937& rng, int r, int c, int lo, int hi) {
  std::uniform_int_distribution<int> U(lo, hi);
  Eigen::MatrixXd M(r, c);
  for (int i = 0; i < r; ++i)
    for (int j = 0; j < c; ++j) M(i, j) = U(rng);
  return M;
}

std::vector<int> random_permutation(std::mt19937& rng, int n) {
  std::vector<int> p(static_cast<std::size_t>(n));
  std::iota(p.begin(), p.end(), 0);
  std::shuffle(p.begin(), p.end(), rng);
  return p;
}

// Brute-force LAP over injective maps rows → cols (rows ≤ cols).
double brute_lap(const Eigen::MatrixXd& C) {
  const int r = static_cast<int>(C.rows()), c = static_cast<int>(C.cols());
  double best = kInf;
  std::vector<int> used(static_cast<std::size_t>(c), 0);
  std::function<void(int, double)> rec = [&](int i, double acc) {
    if (i == r) {
      best = std::min(best, acc);
      return;
    }
    for (int j = 0; j < c; ++j)
      if (!used[static_cast<std::size_t>(j)] && std::isfinite(C(i, j))) {
        used[static_cast<std::size_t>(j)] = 1;
        rec(i + 1, acc + C(i, j));
        used[static_cast<std::size_t>(j)] = 0;
      }
  };
  rec(0, 0.0);
  return best;
}

QapRelaxationOptions relax_options(QapRelaxation kind, double seconds) {
  QapRelaxationOptions o;
  o.kind = kind;
  o.time_limit = seconds;
  o.roundings = 100;
  return o;
}

}  // namespace

// ------------------------------------------------------------------------------- LAP

TEST_CASE("LAP: exact against brute force, square and rectangular, with forbidden entries", "[qap][lap]") {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> U01(0, 1);
  for (int trial = 0; trial < 120; ++trial) {
    const int r = 1 + trial % 6, c = r + (trial / 6) % 3;  // rows ≤ cols
    Eigen::MatrixXd C = random_int_matrix(rng, r, c, -20, 50);
    if (trial % 3 == 0)
      for (int i = 0; i < r; ++i)
        for (int j = 0; j < c; ++j)
          if (U01(rng) < 0.25) C(i, j) = kInf;
    const double bf = brute_lap(C);
    for (const bool transpose : {false, true}) {
      const Eigen::MatrixXd M = transpose ? Eigen::MatrixXd(C.transpose()) : C;
      const LapResult res = solve_lap(M);
      REQUIRE(res.feasible == std::isfinite(bf));
      if (!res.feasible) continue;
      CHECK(res.cost == Approx(bf));
      // The assignment is injective and consistent, and has the reported cost.
      double sum = 0;
      int assigned = 0;
      for (int i = 0; i < M.rows(); ++i) {
        const int j = res.row_to_col[static_cast<std::size_t>(i)];
        if (j < 0) continue;
        ++assigned;
        REQUIRE(res.col_to_row[static_cast<std::size_t>(j)] == i);
        sum += M(i, j);
      }
      CHECK(assigned == std::min(M.rows(), M.cols()));
      CHECK(sum == Approx(res.cost));
      // Dual feasibility u_i + v_j ≤ C_ij; for square problems also Σu + Σv = cost.
      for (int i = 0; i < M.rows(); ++i)
        for (int j = 0; j < M.cols(); ++j)
          if (std::isfinite(M(i, j))) CHECK(res.u[i] + res.v[j] <= M(i, j) + 1e-9);
      if (M.rows() == M.cols()) CHECK(res.u.sum() + res.v.sum() == Approx(res.cost));
    }
  }
  CHECK(solve_lap(Eigen::MatrixXd(0, 0)).cost == 0);
  Eigen::MatrixXd bad = Eigen::MatrixXd::Zero(2, 2);
  bad(0, 1) = std::nan("");
  CHECK_THROWS_AS(solve_lap(bad), Error);
}

// ---------------------------------------------------------------------------- QAPLIB I/O

TEST_CASE("QAPLIB reader: formats, quirks, solutions and errors", "[qap][io][shared]") {
  // In-memory parsing.
  const QapProblem P = parse_qaplib("3\n0 1 2\n1 0 3\n2 3 0\n\n0 5 1\n5 0 2\n1 2 0\n");
  REQUIRE(P.n == 3);
  CHECK(P.integral);
  CHECK(P.A(1, 2) == 3);
  CHECK(P.B(0, 1) == 5);
  // cost(p) = Σ_ij A_ij B_p(i)p(j) for p = identity: 2·(1·5 + 2·1 + 3·2) = 26.
  CHECK(qap_cost(P, {0, 1, 2}) == 26);
  // "n value" header: the second token is skipped when 2n²+2 numbers are present.
  const QapProblem Q = parse_qaplib("2 99\n0 1\n1 0\n0 7\n7 0\n");
  REQUIRE(Q.n == 2);
  CHECK(Q.B(0, 1) == 7);
  const QaplibSolution s = parse_qaplib_solution(" 3  26\n 1, 2,3\n");
  CHECK(s.n == 3);
  CHECK(s.cost == 26);
  CHECK(s.permutation == std::vector<int>{0, 1, 2});
  // Malformed input → Parse.
  for (const char* bad : {"", "x", "0", "-3 1 2", "2.5 1 1 1 1 1 1 1 1", "2\n0 1\n1 0\n0 7\n7\n", "2\n0 1\n1 0\n0 7\n7 0 4 4 4",
                          "2\n0 1\n1 zz\n0 7\n7 0\n", "2\n0 1\n1 nan\n0 7\n7 0\n"}) {
    try {
      parse_qaplib(bad);
      FAIL("accepted malformed data: " << bad);
    } catch (const Error& e) {
      CHECK(e.kind() == ErrorKind::Parse);
    }
  }
  for (const char* bad : {"3 26 1 2", "3 26 1 2 2", "3 26 1 2 4", "3 26 0 1 2"}) CHECK_THROWS_AS(parse_qaplib_solution(bad), Error);
  try {
    read_qaplib("/nonexistent/file.dat");
    FAIL("no error");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::Io);
  }

  REQUIRE_QAPLIB();
  const QapProblem nug12 = read_qaplib(qaplib_dir() + "/nug12.dat");
  CHECK(nug12.n == 12);
  CHECK(nug12.koopmans_beckmann());
  const QapProblem esc8b = read_qaplib(qaplib_dir() + "/esc8b.dat");
  CHECK(esc8b.n == 8);
  // Every .sln of an instance with n ≤ 32 has (possibly after inverting) its stated cost,
  // except kra32 whose permutation costs the known optimum 88700 instead of 88900.
  int checked = 0, inverted = 0;
  for (const Instance& I : instances(32)) {
    const std::string sln = I.path.substr(0, I.path.size() - 4) + ".sln";
    if (!std::ifstream(sln).good()) continue;
    const QapProblem Pi = read_qaplib(I.path);
    const ResolvedSolution r = qaplib_resolve_solution(Pi, read_qaplib_solution(sln));
    if (I.name == "kra32") {
      CHECK(!r.matches);
      CHECK(r.cost == 88700);
      continue;
    }
    INFO(I.name);
    CHECK(r.matches);
    if (I.has_opt) CHECK(r.cost == I.opt);
    inverted += r.inverted;
    ++checked;
  }
  CHECK(checked > 60);
  CHECK(inverted >= 3);  // kra30a, kra30b, tho30
}

// --------------------------------------------------------------- costs and lifted form

TEST_CASE("lifted cost: <A0, Z(X^p, Y^p)> equals the QAPLIB cost, and swap deltas are exact", "[qap][problem]") {
  std::mt19937 rng(3);
  for (int n : {1, 2, 4, 6}) {
    // Non-symmetric A and B and a linear term: the thesis's ⟨A, Y⟩ + 2⟨B, X⟩ with K = A ⊗ B.
    const QapProblem P = qap_from_matrices(random_int_matrix(rng, n, n, -5, 9), random_int_matrix(rng, n, n, -3, 7),
                                           random_int_matrix(rng, n, n, -10, 10));
    const Eigen::MatrixXd A0 = qap_lifted_cost(P);
    REQUIRE(A0.rows() == n * n + 1);
    CHECK((A0 - A0.transpose()).cwiseAbs().maxCoeff() == 0);
    // The same data as a general lifted problem.
    Eigen::MatrixXd K(n * n, n * n);
    for (int i = 0; i < n; ++i)
      for (int q = 0; q < n; ++q)
        for (int j = 0; j < n; ++j)
          for (int s = 0; s < n; ++s) K(i * n + q, j * n + s) = P.A(i, j) * P.B(q, s);
    const QapProblem G = qap_from_lifted(K, P.L);
    const QapLiftedForm F = qap_lifted_form(P);
    for (int t = 0; t < 30; ++t) {
      const std::vector<int> p = random_permutation(rng, n);
      double direct = 0;
      for (int i = 0; i < n; ++i) {
        direct += P.L(i, p[static_cast<std::size_t>(i)]);
        for (int j = 0; j < n; ++j) direct += P.A(i, j) * P.B(p[static_cast<std::size_t>(i)], p[static_cast<std::size_t>(j)]);
      }
      const double c = qap_cost(P, p);
      CHECK(c == direct);
      CHECK((A0.array() * qap_lifted_point(p).array()).sum() == Approx(c).margin(1e-9));
      CHECK(qap_cost(G, p) == c);
      CHECK(lifted_form_cost(F, p) == Approx(c).margin(1e-9));
      for (int r = 0; r < n; ++r)
        for (int s = 0; s < n; ++s) {
          std::vector<int> q = p;
          std::swap(q[static_cast<std::size_t>(r)], q[static_cast<std::size_t>(s)]);
          CHECK(qap_swap_delta(P, p, r, s) == Approx(qap_cost(P, q) - c).margin(1e-9));
          CHECK(qap_swap_delta(G, p, r, s) == Approx(qap_cost(G, q) - c).margin(1e-9));
        }
    }
  }
  // Exact integer arithmetic beyond 2^53 partial products.
  Eigen::MatrixXd A = Eigen::MatrixXd::Constant(3, 3, 3e7), B = Eigen::MatrixXd::Constant(3, 3, 7e7);
  A(0, 1) = 3e7 + 1;
  const QapProblem big = qap_from_matrices(A, B);
  CHECK(big.integral);
  CHECK(qap_cost(big, {0, 1, 2}) == 9 * 2.1e15 + 7e7);
  CHECK_THROWS_AS(qap_cost(big, {0, 0, 1}), Error);
  CHECK_THROWS_AS(qap_from_matrices(Eigen::MatrixXd::Zero(2, 2), Eigen::MatrixXd::Zero(3, 3)), Error);
}

// ---------------------------------------------------------------------- QAM reduction

namespace {
// Brute force over all k-matchings of an n×m QAM.
double brute_qam(const QamProblem& Q) {
  double best = kInf;
  QamMatching cur;
  std::vector<char> used(static_cast<std::size_t>(Q.m), 0);
  std::function<void(int)> rec = [&](int p) {
    if (static_cast<int>(cur.size()) == Q.k) {
      best = std::min(best, qam_cost(Q, cur));
      return;
    }
    if (p == Q.n || Q.n - p < Q.k - static_cast<int>(cur.size())) return;
    rec(p + 1);  // p unmatched
    for (int q = 0; q < Q.m; ++q)
      if (!used[static_cast<std::size_t>(q)]) {
        used[static_cast<std::size_t>(q)] = 1;
        cur.emplace_back(p, q);
        rec(p + 1);
        cur.pop_back();
        used[static_cast<std::size_t>(q)] = 0;
      }
  };
  rec(0);
  return best;
}
}  // namespace

TEST_CASE("QAM ≡ QAM-QAP (Theorem 21) by brute force, and all solvers honour the mask", "[qap][qam]") {
  std::mt19937 rng(21);
  struct Dims {
    int n, m, k;
  };
  for (const Dims d : {Dims{3, 4, 2}, Dims{3, 3, 3}, Dims{4, 2, 1}, Dims{2, 3, 0}, Dims{3, 4, 3}}) {
    QamProblem Q;
    Q.n = d.n, Q.m = d.m, Q.k = d.k;
    Q.A = random_int_matrix(rng, d.n * d.m, d.n * d.m, -9, 9);
    Q.B = random_int_matrix(rng, d.n, d.m, -9, 9);
    const QapProblem P = qam_to_qap(Q);
    REQUIRE(P.n == d.n + d.m - d.k);
    const double qam_opt = brute_qam(Q);
    const std::vector<QapCandidate> bf = qap_brute_force(P, 1);
    REQUIRE(!bf.empty());
    INFO("n=" << d.n << " m=" << d.m << " k=" << d.k);
    CHECK(bf[0].cost == qam_opt);
    // Every feasible QAM-QAP permutation has exactly k real pairs and the same QAM cost.
    for (int t = 0; t < 200; ++t) {
      const std::vector<int> p = random_permutation(rng, P.n);
      if (!qap_feasible(P, p)) continue;
      const QamMatching m = qam_matching_from_permutation(Q, p);
      REQUIRE(static_cast<int>(m.size()) == d.k);
      CHECK(qam_cost(Q, m) == qap_cost(P, p));
    }
    // Search and relaxations on the masked, general lifted problem.
    QapSearchOptions so;
    so.root = relax_options(QapRelaxation::Lin, 2);
    const QapSearchResult r = solve_qap_exact(P, so);
    CHECK(r.complete);
    CHECK(r.upper_bound == qam_opt);
    CHECK(qap_feasible(P, r.permutation));
    for (QapRelaxation kind : {QapRelaxation::Glb, QapRelaxation::Lin, QapRelaxation::SdpR3, QapRelaxation::FastBqp, QapRelaxation::Tight}) {
      const QapRelaxationResult rr = solve_qap_relaxation(P, relax_options(kind, 1));
      INFO(relaxation_name(kind));
      CHECK(rr.lower_bound <= qam_opt + 1e-9);
      CHECK(rr.upper_bound >= qam_opt);
      CHECK(qap_feasible(P, rr.permutation));
      CHECK(rr.upper_bound == qap_cost(P, rr.permutation));
    }
  }
}

// -------------------------------------------------------------------- bounds on QAPLIB

TEST_CASE("QAPLIB n ≤ 12: lower ≤ known optimum ≤ upper for every relaxation", "[qap][bounds][shared]") {
  REQUIRE_QAPLIB();
  int count = 0;
  for (const Instance& I : instances(12)) {
    if (!I.has_opt) continue;
    const QapProblem P = read_qaplib(I.path);
    for (QapRelaxation kind : {QapRelaxation::Glb, QapRelaxation::Lin, QapRelaxation::SdpR3, QapRelaxation::FastBqp, QapRelaxation::Tight}) {
      // The SDPs are run briefly on the larger instances: every reported bound must be valid
      // whether or not the solver converged.
      const bool sdp = kind != QapRelaxation::Glb && kind != QapRelaxation::Lin;
      if (sdp && I.n > 8 && I.name != "chr12a" && I.name != "nug12") continue;
      const QapRelaxationResult r = solve_qap_relaxation(P, relax_options(kind, sdp ? (I.n > 8 ? 1.5 : 0.4) : 5));
      INFO(I.name << " " << relaxation_name(kind) << " lb " << r.lower_bound << " opt " << I.opt << " ub " << r.upper_bound);
      CHECK(r.lower_bound <= I.opt);
      CHECK(r.upper_bound >= I.opt);
      CHECK(r.lower_bound >= r.glb);
      REQUIRE(qap_feasible(P, r.permutation));
      CHECK(r.upper_bound == qap_cost(P, r.permutation));
      CHECK(r.certified_optimal == (std::ceil(r.lower_bound) >= r.upper_bound));
      if (r.certified_optimal) CHECK(r.upper_bound == I.opt);
      CHECK(r.gap >= 0);
      ++count;
    }
  }
  CHECK(count >= 60);
}

TEST_CASE("relaxation bounds: LIN ≥ GLB-level bounds, LIN known values, validity on random data", "[qap][bounds][shared]") {
  REQUIRE_QAPLIB();
  // nug12: GLB = 493, the LIN (level-1 RLT / Adams–Johnson) bound is ≈ 523, optimum 578.
  const QapProblem nug12 = read_qaplib(qaplib_dir() + "/nug12.dat");
  const GlbResult g = gilmore_lawler_bound(nug12);
  CHECK(std::ceil(g.bound) == 493);
  CHECK(lifted_form_glb(qap_lifted_form(nug12)).bound == Approx(g.bound).epsilon(1e-9));
  const QapRelaxationResult lin = solve_qap_relaxation(nug12, relax_options(QapRelaxation::Lin, 10));
  CHECK(lin.lower_bound > 520);
  CHECK(lin.lower_bound <= 523.3);
  CHECK(lin.bound_eq615 <= lin.lower_bound);
  // Random non-symmetric data with a linear term (not integral): bounds stay valid.
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> U(-1, 2);
  for (int t = 0; t < 4; ++t) {
    const int n = 5 + t % 2;
    Eigen::MatrixXd A(n, n), B(n, n), L(n, n);
    for (int i = 0; i < n * n; ++i) A.data()[i] = U(rng), B.data()[i] = U(rng), L.data()[i] = U(rng);
    const QapProblem P = qap_from_matrices(A, B, L);
    CHECK(!P.integral);
    const double opt = qap_brute_force(P, 1)[0].cost;
    for (QapRelaxation kind : {QapRelaxation::Glb, QapRelaxation::Lin, QapRelaxation::SdpR3, QapRelaxation::FastBqp, QapRelaxation::Tight}) {
      const QapRelaxationResult r = solve_qap_relaxation(P, relax_options(kind, 0.5));
      INFO(relaxation_name(kind));
      CHECK(r.lower_bound <= opt + 1e-12);
      CHECK(r.upper_bound >= opt - 1e-12);
      CHECK(r.bound_eq615 <= opt + 1e-12);
    }
  }
}

TEST_CASE("dominance (Theorem 19): SDP-R3 ≥ LIN, FASTBQP, TIGHT within tolerance", "[qap][dominance][shared]") {
  REQUIRE_QAPLIB();
  for (const char* name : {"more/nug6", "more/nug7", "more/tai6a", "esc8c", "more/nug8"}) {
    const QapProblem P = read_qaplib(qaplib_dir() + "/" + name + ".dat");
    const double opt = qap_brute_force(P, 1)[0].cost;
    auto bound = [&](QapRelaxation kind) {
      // Deterministic: these solves end by the (evaluation-count based) stagnation rule or the
      // iteration cap, normally within 3 s; the wall-clock limit is only a safety net.
      QapRelaxationOptions o = relax_options(kind, 60);
      o.max_iterations = 8000;
      o.warm_start = false;  // SDP-R3 from scratch, not from the LIN dual
      o.gamma_relative_error = 1e-3;
      o.stagnation_tolerance = 1e-4;
      return solve_qap_relaxation(P, o).lower_bound;
    };
    const double glb = gilmore_lawler_bound(P).bound;
    const double sdp = bound(QapRelaxation::SdpR3), lin = bound(QapRelaxation::Lin), fast = bound(QapRelaxation::FastBqp),
                 tight = bound(QapRelaxation::Tight);
    const double tol = 0.02 * (opt - glb) + 1e-9;  // approximate solves: 2% of the GLB gap
    INFO(name << ": opt " << opt << " sdp-r3 " << sdp << " lin " << lin << " fastbqp " << fast << " tight " << tight);
    CHECK(sdp <= opt);
    CHECK(sdp >= lin - tol);
    CHECK(sdp >= fast - tol);
    CHECK(sdp >= tight - tol);
  }
}

// ------------------------------------------------------------------ exact search, k-best

TEST_CASE("exact search = brute force for n ≤ 8 (optimum and the k best)", "[qap][search][shared]") {
  auto check_problem = [](const QapProblem& P, const std::string& what, QapRelaxation kind) {
    const std::vector<QapCandidate> bf = qap_brute_force(P, 6);
    QapSearchOptions so;
    so.root = relax_options(kind, 1);
    so.k_best = 6;
    const QapSearchResult r = solve_qap_exact(P, so);
    INFO(what << " (" << relaxation_name(kind) << ")");
    REQUIRE(r.complete);
    CHECK(r.certified_optimal);
    CHECK(r.upper_bound == bf[0].cost);
    CHECK(r.lower_bound == r.upper_bound);
    CHECK(qap_cost(P, r.permutation) == r.upper_bound);
    REQUIRE(r.k_best.size() == bf.size());
    for (std::size_t t = 0; t < bf.size(); ++t) {
      CHECK(r.k_best[t].cost == Approx(bf[t].cost).margin(1e-9));
      CHECK(qap_cost(P, r.k_best[t].permutation) == Approx(r.k_best[t].cost).margin(1e-9));
    }
    for (std::size_t t = 1; t < r.k_best.size(); ++t) CHECK(r.k_best[t].permutation != r.k_best[t - 1].permutation);
    // Single best with the plain GLB root.
    QapSearchOptions s1;
    s1.root = relax_options(QapRelaxation::Glb, 1);
    CHECK(solve_qap_exact(P, s1).upper_bound == bf[0].cost);
  };
  std::mt19937 rng(5);
  for (int t = 0; t < 4; ++t) {
    const int n = 5 + t;
    check_problem(qap_from_matrices(random_int_matrix(rng, n, n, 0, 9), random_int_matrix(rng, n, n, -4, 9),
                                    random_int_matrix(rng, n, n, 0, 20)),
                  "random KB n=" + std::to_string(n), t % 2 ? QapRelaxation::Lin : QapRelaxation::Glb);
    Eigen::MatrixXd K = random_int_matrix(rng, n * n, n * n, -5, 12);
    std::vector<unsigned char> allowed(static_cast<std::size_t>(n) * n, 1);
    allowed[1] = allowed[static_cast<std::size_t>(n) + 2] = 0;
    check_problem(qap_from_lifted(K, Eigen::MatrixXd(), allowed), "random lifted masked n=" + std::to_string(n), QapRelaxation::Lin);
  }
  MESHMATCH_SKIP_IF(!have_qaplib(), "shared QAPLIB data not found under " << qaplib_dir() << ": QAPLIB part skipped");
  int count = 0;
  for (const Instance& I : instances(8)) {
    const QapProblem P = read_qaplib(I.path);
    check_problem(P, I.name, QapRelaxation::Lin);
    if (I.has_opt) CHECK(qap_brute_force(P, 1)[0].cost == I.opt);
    ++count;
  }
  CHECK(count >= 14);
  // esc8f: the brute-force optimum of this data is 6 (its header and .qap say 18).
  const QapProblem esc8f = read_qaplib(qaplib_dir() + "/esc8f.dat");
  CHECK(qap_brute_force(esc8f, 1)[0].cost == 6);
}

TEST_CASE("exact search on QAPLIB n = 12 instances, and limits give honest bounds", "[qap][search][shared]") {
  REQUIRE_QAPLIB();
  for (const char* name : {"nug12", "had12", "scr12", "rou12", "chr12b"}) {
    const QapProblem P = read_qaplib(qaplib_dir() + "/" + name + ".dat");
    double opt = 0;
    for (const Instance& I : instances(12))
      if (I.name == name) opt = I.opt;
    QapSearchOptions so;
    so.root = relax_options(QapRelaxation::Lin, 5);
    so.time_limit = 60;
    const QapSearchResult r = solve_qap_exact(P, so);
    INFO(name);
    CHECK(r.complete);
    CHECK(r.certified_optimal);
    CHECK(r.upper_bound == opt);
    CHECK(qap_cost(P, r.permutation) == opt);
  }
  // A node limit stops the search: lower ≤ optimum ≤ upper, gap consistent.
  const QapProblem P = read_qaplib(qaplib_dir() + "/tai12b.dat");
  QapSearchOptions so;
  so.root = relax_options(QapRelaxation::Glb, 1);
  so.max_nodes = 40;
  const QapSearchResult r = solve_qap_exact(P, so);
  CHECK(!r.complete);
  CHECK(r.lower_bound <= 39464925);
  CHECK(r.upper_bound >= 39464925);
  CHECK(r.gap == Approx(qap_relative_gap(P, r.lower_bound, r.upper_bound)));
  CHECK(r.certified_optimal == qap_certified(P, r.lower_bound, r.upper_bound));
}

// ----------------------------------------------------------------- rounding, errors

TEST_CASE("rounding: LAP projection (Eq. 6.20) and 2-opt", "[qap][rounding]") {
  std::mt19937 rng(9);
  const int n = 7;
  const QapProblem P = qap_from_matrices(random_int_matrix(rng, n, n, 0, 9), random_int_matrix(rng, n, n, 0, 9));
  const std::vector<int> p = random_permutation(rng, n);
  Eigen::MatrixXd X = Eigen::MatrixXd::Constant(n, n, 0.02);
  for (int i = 0; i < n; ++i) X(i, p[static_cast<std::size_t>(i)]) = 0.9;
  CHECK(project_to_permutation(P, X) == p);
  CHECK(project_to_permutation(P, 3.0 * X) == p);  // scale invariant (n / 1ᵀ[X])
  std::vector<int> q = p;
  const double c = improve_2opt(P, q);
  CHECK(c <= qap_cost(P, p));
  CHECK(c == qap_cost(P, q));
  for (int r = 0; r < n; ++r)
    for (int s = r + 1; s < n; ++s) CHECK(qap_swap_delta(P, q, r, s) >= 0);  // a 2-opt local minimum
}

TEST_CASE("errors: names, sizes, too large lifted relaxations", "[qap][errors]") {
  CHECK(relaxation_from_name("sdp-r3") == QapRelaxation::SdpR3);
  try {
    relaxation_from_name("spectral");
    FAIL("no error");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::Usage);
  }
  std::mt19937 rng(1);
  const int n = 120;  // (n²+1)² doubles ≈ 1.7 GB > 1.5 GB
  const QapProblem P = qap_from_matrices(random_int_matrix(rng, n, n, 0, 3), random_int_matrix(rng, n, n, 0, 3));
  try {
    solve_qap_relaxation(P, relax_options(QapRelaxation::Lin, 1));
    FAIL("no error");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::TooLarge);
  }
  const QapRelaxationResult g = solve_qap_relaxation(P, relax_options(QapRelaxation::Glb, 1));  // GLB needs no lifting
  CHECK(g.lower_bound <= g.upper_bound);
  QapSearchOptions so;
  so.k_best = 0;
  CHECK_THROWS_AS(solve_qap_exact(P, so), Error);
}
