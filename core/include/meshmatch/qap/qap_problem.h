// meshmatch — quadratic assignment problems (thesis ch. 2.5.2 and ch. 6).
//
// Conventions used throughout the QAP engine (qap_*.h, lap.h):
//  * A permutation p maps facility i to location p[i]; its permutation matrix is
//    X^p with X_{i,p(i)} = 1 (thesis §2.5.1). Permutations are 0-based.
//  * The lifted index of the assignment (i,q) is i*n + q, exactly the thesis's
//    "A_{pq,rs} for A_{pn+q,rn+s}" (Eq. 6.2); [X] is the row-major vectorisation of X.
//  * Cost of p (thesis Eq. 6.2, written with our names):
//        cost(p) = constant + Σ_i L_{i,p(i)} + Σ_{i,j} K_{i p(i), j p(j)}
//    where K ∈ R^{n²×n²} is the lifted quadratic cost (the thesis's A) and L ∈ R^{n×n} the
//    linear cost (the thesis's 2B). The Koopmans–Beckmann / QAPLIB form stores the two
//    n×n matrices instead: K_{iq,js} = A_ij · B_qs, i.e. K = A ⊗ B (Kronecker product), and
//        cost(p) = Σ_{i,j} A_ij · B_{p(i)p(j)} (+ Σ_i L_{i,p(i)}),
//    A = first matrix of a QAPLIB .dat (flow), B = second (distance), as read.
//  * In the lifted variables Z = Z[X,Y] = [[1, [X]^T], [[X], Y]] (§6.3.3) the cost is
//    ⟨A0, Z⟩ with A0 = [[constant, L^T/2], [L/2, (K + K^T)/2]] (qap_lifted_cost).
//  * Optionally some assignments are forbidden (X_iq = 0), as needed by the QAM→QAP
//    reduction of §6.3.5; every solver here honours the mask.
#pragma once

#include <Eigen/Dense>
#include <cstdint>
#include <utility>
#include <vector>

namespace meshmatch {

struct QapProblem {
  int n = 0;
  // Koopmans–Beckmann form (both n×n, used when A is non-empty).
  Eigen::MatrixXd A, B;
  // General lifted quadratic cost (n²×n², used when A is empty).
  Eigen::MatrixXd K;
  // Linear cost (n×n) or empty (= 0).
  Eigen::MatrixXd L;
  double constant = 0;
  // n*n row-major flags (1 = allowed) or empty (= everything allowed).
  std::vector<unsigned char> allowed;
  // True when all data are integers (|v| < 2^53): every cost is then an integer, so a
  // lower bound lb certifies an upper bound ub as optimal iff ceil(lb) ≥ ub.
  bool integral = false;

  bool koopmans_beckmann() const { return A.size() > 0; }
  bool is_allowed(int i, int q) const { return allowed.empty() || allowed[static_cast<std::size_t>(i) * n + q] != 0; }
  // K_{iq,js}: cost of the ordered pair of assignments (i→q, j→s).
  double quad(int i, int q, int j, int s) const {
    return A.size() ? A(i, j) * B(q, s) : K(static_cast<Eigen::Index>(i) * n + q, static_cast<Eigen::Index>(j) * n + s);
  }
  double lin(int i, int q) const { return L.size() ? L(i, q) : 0.0; }
  // W = constant + Σ_i max_q |L_iq| + Σ_{ij} max_{q,s} |K_{iq,js}|: no permutation costs more than W
  // in absolute value. Used to size floating-point safety margins of the lower bounds.
  double cost_scale() const;
  // Granularity of the cost: 1 for integral data, 0 otherwise.
  double granularity() const { return integral ? 1.0 : 0.0; }
};

// Koopmans–Beckmann problem Σ A_ij B_p(i)p(j) (+ Σ L_{i,p(i)}); validates sizes and finiteness
// (throws Error kind Usage) and detects integrality.
QapProblem qap_from_matrices(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                             const Eigen::MatrixXd& L = Eigen::MatrixXd());
// General lifted problem Σ K_{i p(i), j p(j)} + Σ L_{i,p(i)}; `allowed` as in QapProblem.
QapProblem qap_from_lifted(const Eigen::MatrixXd& K, const Eigen::MatrixXd& L = Eigen::MatrixXd(),
                           std::vector<unsigned char> allowed = {});

bool is_permutation(const std::vector<int>& p, int n);
// p is a permutation of 0..n-1 using only allowed assignments.
bool qap_feasible(const QapProblem& P, const std::vector<int>& p);
// Cost of a permutation (throws Error kind Usage if p is not a feasible permutation).
// Integral data are summed in 64-bit integers, so the result is exact.
double qap_cost(const QapProblem& P, const std::vector<int>& p);
// Change of cost when the locations of facilities r and s are swapped, O(n).
double qap_swap_delta(const QapProblem& P, const std::vector<int>& p, int r, int s);
std::vector<int> inverse_permutation(const std::vector<int>& p);

// The lifted cost matrix A0 of (SDP-F) for all n² assignments ((n²+1)×(n²+1), symmetric):
// ⟨A0, Z[X^p, Y^p]⟩ = qap_cost(P, p) for every permutation p (Eq. 6.3 written as in §6.3.3).
Eigen::MatrixXd qap_lifted_cost(const QapProblem& P);
// Z[X^p, Y^p] = [1; [X^p]] [1; [X^p]]^T, the lifted (second-order) permutation of §6.3.1.
Eigen::MatrixXd qap_lifted_point(const std::vector<int>& p);

// ---------------------------------------------------------------------------------------
// Quadratic assignment matching (QAM, thesis Eq. 6.21): choose k pairs (φ(t), ψ(t)) with φ
// injective into [0,n) and ψ injective into [0,m), minimising
//     Σ_{t,u} A_{φ(t)ψ(t), φ(u)ψ(u)} + Σ_t B_{φ(t)ψ(t)}
// with A ∈ R^{nm×nm} (index p*m + q) and B ∈ R^{n×m} (or empty = 0). Note: the linear
// term enters with factor 1 (the thesis writes 2⟨B, X⟩ in the relaxations; our QAP linear
// cost L is the thesis's 2B, so the two agree).
struct QamProblem {
  int n = 0, m = 0, k = 0;
  Eigen::MatrixXd A;  // nm × nm
  Eigen::MatrixXd B;  // n × m or empty
};
using QamMatching = std::vector<std::pair<int, int>>;  // (p, q) pairs, p < n, q < m

double qam_cost(const QamProblem& Q, const QamMatching& match);
// (QAM-QAP) of §6.3.5: a QAP of size n̂ = n + m − k with rows [0,n) real and [n,n̂) dummy,
// columns [0,m) real and [m,n̂) dummy; A'/B' equal A/B on real×real and 0 elsewhere, and
// dummy→dummy assignments are forbidden (X_pq = 0 for p ≥ n, q ≥ m). Theorem 21: its
// permutations correspond to the k-matchings with equal cost.
QapProblem qam_to_qap(const QamProblem& Q);
// The k real→real pairs of a (QAM-QAP) permutation, sorted by p.
QamMatching qam_matching_from_permutation(const QamProblem& Q, const std::vector<int>& p);

}  // namespace meshmatch
