// meshmatch — lower bounds for QAPs (thesis ch. 6): the Gilmore–Lawler bound and the lifted
// convex relaxations (LIN) Eq. 6.10, (SDP-R3) Eq. 6.11, (TIGHT) Eq. 6.12 and (FASTBQP)
// Eq. 6.13, all written in the unified form (SDP-F)
//     min ⟨A0, Z⟩  s.t. Z ∈ 𝒦, ⟨B_i, Z⟩ = b_i (i ≤ j), ⟨B_i, Z⟩ ≤ b_i (i > j),
// Z = Z[X, Y] = [[1, [X]^T], [[X], Y]] ∈ S^{N+1} (N = number of allowed assignments, n² without
// a mask), 𝒦 = PSD cone for the SDP relaxations and 𝒦 = {Z ≥ 0 entrywise, gangster entries 0}
// for LIN. Each is solved approximately through the dual of the regularised problem (SDP-A)
// (Eq. 6.14–6.19) maximised with L-BFGS-B (LBFGS++), following [WSV13; Wan+16].
//
// Validity of the reported lower bound (every number we report is a lower bound on the cost
// of EVERY permutation, whether or not the solver converged). For any multiplier vector u
// with u_i ≥ 0 on the inequalities, and any permutation φ with lifted point Z_φ (which
// satisfies all constraints of all four relaxations, is PSD and entrywise ≥ 0, has
// tr Z_φ = n + 1 and ‖Z_φ‖_F = n + 1):
//     cost(φ) = ⟨A0, Z_φ⟩ ≥ ⟨A0, Z_φ⟩ + Σ_i u_i (⟨B_i, Z_φ⟩ − b_i) = −bᵀu − ⟨C(u), Z_φ⟩,
// with C(u) = −A0 − Σ u_i B_i (Eq. 6.18). Three certificates bound ⟨C(u), Z_φ⟩ from above:
//  (a) Eq. 6.15: ⟨C, Z_φ⟩ ≤ ⟨Π𝒦(C), Z_φ⟩ ≤ γ/2‖Π𝒦(C)‖² + ‖Z_φ‖²/(2γ), hence
//        cost(φ) ≥ d_γ(u) − (n+1)²/(2γ),  d_γ(u) = −bᵀu − γ/2‖Π𝒦(C(u))‖² (Eq. 6.16).
//      The first step holds because C − Π𝒦(C) lies in the polar cone of 𝒦 (NSD for the PSD
//      cone; ≤ 0 on the free entries for LIN, whose gangster entries of Z_φ are 0). For LIN
//      the same (n+1)² also bounds ‖Z‖_F² on the whole LIN feasible set: with Y ≥ 0 and
//      Eq. 6.10c, Σ Y²_{pq,rs} ≤ Σ_pq X_pq Σ_rs Y_{pq,rs} = n Σ X²_pq ≤ n², 2‖x‖² ≤ 2n, Z_00 = 1.
//  (b) trace bound (PSD relaxations): ⟨C, Z_φ⟩ ≤ λ_max(C)·tr Z_φ = (n+1) λ_max(C), so
//        cost(φ) ≥ −bᵀu − (n+1) λ_max(C(u)); by AM–GM this is never below (a).
//  (c) reformulation bound: −bᵀu − ⟨C(u), Z_φ⟩ is itself a lifted QAP objective in φ (a
//      Lagrangian reformulation of the problem), and its Gilmore–Lawler bound is a valid
//      lower bound. It is what the branch and bound reuses inside the tree.
// The reported lower bound is the maximum over all evaluated dual points of (a), (b) and the
// (c) values computed along the way, each reduced by a floating-point safety margin.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <meshmatch/qap/qap_problem.h>
#include <meshmatch/qap/qap_rounding.h>

namespace meshmatch {

enum class QapRelaxation { Glb, Lin, SdpR3, FastBqp, Tight };

const char* relaxation_name(QapRelaxation r);             // "glb", "lin", "sdp-r3", "fastbqp", "tight"
QapRelaxation relaxation_from_name(const std::string& s);  // throws Error (Usage)

// A lifted objective over permutations, cost(φ) ≥ (or =, see `exact`)
//     c0 + Σ_a L_a x_a + Σ_{a≠b} K_ab x_a x_b,   a = i*n + q, x_a = [φ(i) = q].
// Entries of K on "gangster" pairs (same i or same q) are never used.
struct QapLiftedForm {
  int n = 0;
  double c0 = 0;
  Eigen::VectorXd L;                   // n²
  Eigen::MatrixXd K;                   // n² × n²
  std::vector<unsigned char> allowed;  // as QapProblem::allowed
  bool exact = true;                   // equality for every permutation (no inequality multipliers)
};
// The exact lifted form of a problem (L_a = linear + diagonal quadratic cost). Needs n² ≤ 4096.
QapLiftedForm qap_lifted_form(const QapProblem& P);
// Cost of φ under the form (= qap_cost for the exact form of P).
double lifted_form_cost(const QapLiftedForm& F, const std::vector<int>& p);

struct GlbResult {
  double bound = 0;            // valid lower bound (safety margin included)
  std::vector<int> permutation;  // the assignment of the final LAP (a heuristic solution)
};
// Gilmore–Lawler bound [Gil62; Law63]. Koopmans–Beckmann form: for each (i,k),
// l_ik = A_ii B_kk + L_ik + (min scalar product of row i of A without A_ii and row k of B
// without B_kk), bound = LAP(l); O(n³ log n). General lifted form: the minimal scalar
// product is replaced by a LAP per (i,k), O(n⁵).
GlbResult gilmore_lawler_bound(const QapProblem& P);
GlbResult lifted_form_glb(const QapLiftedForm& F);

// Progress of a QAP solve, reported to QapRelaxationOptions::progress / QapSearchOptions::progress.
// lower_bound is always a valid bound (the best certificate so far, never an unconverged
// primal value); upper_bound is the cost of the best permutation found so far (+∞ before
// the first one).
struct QapProgress {
  enum class Phase { Relaxation = 0, Search = 1 };
  Phase phase = Phase::Relaxation;
  int iteration = 0;        // L-BFGS iterations so far (in Search: those of the root relaxation)
  long long nodes = 0;      // branch-and-bound nodes visited (Search)
  double lower_bound = 0;
  double upper_bound = 0;
  double seconds = 0;       // since the start of the solve
};
// Return false to cancel (the solver throws Error Cancelled).
using QapProgressCallback = std::function<bool(const QapProgress&)>;

struct QapRelaxationOptions {
  QapRelaxation kind = QapRelaxation::Lin;
  // γ rule (thesis §6.4.1 "we limit the approximation introduced error to 1% of the minimal
  // cost by choosing γ accordingly"): (n+1)²/(2γ) = gamma_relative_error · S, where the
  // unknown minimal cost is replaced by S = max(|U|, U − GLB) with U the cost of a quick
  // heuristic solution (GLB assignment + 2-opt) and GLB the Gilmore–Lawler bound.
  double gamma_relative_error = 0.01;
  double gamma = 0;            // > 0: use this γ (1/cost units) instead of the rule
  // Continuation: the dual is maximised for γ/10^(s−1), …, γ/10, γ (warm started); the
  // smaller γ's smooth the dual and make the early iterations cheap. (SDP-R3 with
  // warm_start: the LIN phase uses the stages, the SDP-R3 phase γ only.)
  int gamma_stages = 2;
  int max_iterations = 20000;  // L-BFGS-B iterations over all stages
  double time_limit = 60;      // seconds for the dual solve (the rounding comes on top)
  // Stop a stage when the largest constraint violation of the primal estimate γΠ(C(u))
  // falls below this (the entries of X are ≤ 1).
  double tolerance = 1e-4;
  // Every check_every dual evaluations (0: 200 for LIN, 20 for the SDPs) certificate (c) is
  // computed; a stage stops once the best certificate gained less than
  // stagnation_tolerance × (U − bound) over the last stagnation_checks checks (0: never).
  int check_every = 0;
  int stagnation_checks = 3;
  double stagnation_tolerance = 1e-3;
  int lbfgs_memory = 0;        // L-BFGS corrections; 0: 5 with inequality multipliers (SDP-R3, TIGHT), else 10
  // SDP-R3 only: start from a LIN dual point (LIN's constraints are a subset of SDP-R3's),
  // computed with up to 20% of time_limit.
  bool warm_start = true;
  int roundings = 200;         // randomized roundings from N(0, Z) (§6.3.4), at least 100 advised
  std::uint64_t seed = 1;
  bool local_search = true;    // 2-opt after every rounding
  int keep_candidates = 16;    // distinct best permutations kept in the result
  double memory_limit_bytes = 1.5e9;  // lifted relaxations larger than this throw TooLarge
  const std::atomic<bool>* cancel = nullptr;  // set → throws Error (Cancelled)
  // Called at every certificate check (every check_every evaluations) and once at the end,
  // at most ~20 times per second.
  QapProgressCallback progress;
};

struct QapRelaxationResult {
  QapRelaxation kind = QapRelaxation::Lin;
  int n = 0;
  // Valid lower bound on the QAP optimum: max(GLB, best certificate (a), (b), (c)) — see the
  // header comment; bound_eq615 / bound_trace / bound_reformulated give the parts.
  double lower_bound = 0;
  double upper_bound = 0;   // exactly qap_cost(permutation)
  std::vector<int> permutation;
  // (upper − lower) / max(|upper|, 1) for integral data, / max(|upper|, 1e-12·W) otherwise;
  // 0 when upper ≤ lower.
  double gap = 0;
  bool certified_optimal = false;  // integral: ceil(lower) ≥ upper; else upper − lower ≤ 1e-9·max(1,|upper|)
  int iterations = 0;       // L-BFGS(-B) iterations (0 for GLB; SDP-R3 includes its LIN warm start)
  int evaluations = 0;      // dual function evaluations (each: one eigendecomposition for SDP)
  double seconds = 0;       // total, including the rounding
  // Diagnostics.
  double gamma = 0;             // final γ in cost units⁻¹ (0 for GLB)
  double glb = 0;               // the Gilmore–Lawler bound
  double bound_eq615 = -1e300;  // best d_γ(u) − (n+1)²/(2γ), certificate (a)
  double bound_trace = -1e300;  // best −bᵀu − (n+1)λ_max(C(u)), certificate (b)
  double bound_reformulated = -1e300;  // best GLB of the Lagrangian reformulation, certificate (c)
  double dual_value = -1e300;   // last d_γ(u) (the regularised (SDP-A) optimum estimate)
  double max_violation = 0;     // largest constraint violation of γΠ(C(u)) at the end
  // The final stage reached `tolerance` (or the bound certified the solution). False when a
  // stage was ended by the stagnation rule or the time / iteration limit.
  bool converged = false;
  int constraints = 0;          // number of dual variables J
  Eigen::MatrixXd X;            // primal estimate of X (n×n), zero for GLB
  QapLiftedForm reformulation;  // Lagrangian reformulation at the best-(c) point (for the B&B)
  std::vector<QapCandidate> candidates;  // distinct best permutations found, sorted by cost
};

// Throws Error: TooLarge (lifted memory over the limit), Cancelled.
QapRelaxationResult solve_qap_relaxation(const QapProblem& P, const QapRelaxationOptions& opt = {});

// Gap and certification rules used by all QAP results.
double qap_relative_gap(const QapProblem& P, double lower, double upper);
bool qap_certified(const QapProblem& P, double lower, double upper);

}  // namespace meshmatch
