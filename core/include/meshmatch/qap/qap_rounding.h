// meshmatch — from a relaxed solution to permutations (thesis §6.3.4): the LAP projection of X
// (Eq. 6.20), randomized rounding from N(0, Z) [Luo+10], and a 2-opt local improvement.
#pragma once

#include <Eigen/Dense>
#include <cstdint>
#include <set>
#include <vector>

#include <meshmatch/qap/qap_problem.h>

namespace meshmatch {

struct QapCandidate {
  double cost = 0;
  std::vector<int> permutation;
};

// The best `capacity` distinct permutations seen so far.
class QapCandidatePool {
 public:
  explicit QapCandidatePool(int capacity = 16) : capacity_(capacity < 1 ? 1 : capacity) {}
  void add(double cost, const std::vector<int>& p);
  const std::vector<QapCandidate>& sorted() const { return items_; }  // ascending cost
  bool empty() const { return items_.empty(); }

 private:
  int capacity_;
  std::vector<QapCandidate> items_;
  std::set<std::vector<int>> seen_;
};

// Eq. 6.20: argmin over permutations φ of ‖X^φ − n/(1ᵀ[X]) · X‖₁, a LAP with cost
// |1 − X̃_ij| − |X̃_ij|; forbidden assignments are excluded. X is n×n.
std::vector<int> project_to_permutation(const QapProblem& P, const Eigen::MatrixXd& X);

// First-improvement 2-opt: swaps the locations of two facilities while that lowers the cost.
// Returns the exact cost of the improved p.
double improve_2opt(const QapProblem& P, std::vector<int>& p);

struct QapRoundingOptions {
  int samples = 200;          // draws from N(0, Z)
  std::uint64_t seed = 1;
  bool local_search = true;   // 2-opt after each projection
  int keep = 16;              // distinct best candidates returned
};

// Candidates from: the projection of X, `samples` draws ξ ~ N(0, F Fᵀ) each projected with
// Eq. 6.20 applied to n/(1ᵀξ_x)·ξ_x (ξ_x = ξ without its first entry), and the permutations in
// `extra`; each optionally improved by 2-opt. F is (n²+1)×r (a factor of Z over all n²
// assignments, row 0 for the constant entry); F may have 0 columns (no sampling).
// Reproducible across platforms (own RNG and Box–Muller).
std::vector<QapCandidate> round_relaxation(const QapProblem& P, const Eigen::MatrixXd& X, const Eigen::MatrixXd& F,
                                           const QapRoundingOptions& opt,
                                           const std::vector<std::vector<int>>& extra = {});

// Small portable RNG (splitmix64) with uniform and normal draws.
class QapRng {
 public:
  explicit QapRng(std::uint64_t seed) : s_(seed * 0x9E3779B97F4A7C15ull + 0x632BE59BD9B4E019ull) {}
  std::uint64_t next();
  double uniform();  // (0, 1)
  double normal();

 private:
  std::uint64_t s_;
  bool has_spare_ = false;
  double spare_ = 0;
};

}  // namespace meshmatch
