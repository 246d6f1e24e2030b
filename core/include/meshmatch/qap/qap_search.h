// meshmatch — exact QAP search: branch and bound with Gilmore–Lawler-type bounds, and the
// enumeration of the k best permutations (thesis §6.2: "subspaces whose lower bound is larger
// than the cost of the best solution found so far are discarded"; §6.5 / Fig. 6.7: "finding
// the k best solutions with Branch&Bound").
//
// Strategy.
//  * Root: the chosen relaxation (qap_relaxation.h) gives a lower bound, a good incumbent
//    (LAP projection + ≥ 100 randomized roundings, each 2-opt improved) and its dual
//    multipliers u. Those define a Lagrangian reformulation of the problem,
//        cost(φ) ≥ c0 + Σ_a L_a x_a + Σ_{a≠b} K_ab x_a x_b  (equality without inequality
//    multipliers), whose Gilmore–Lawler bound is strong. It is improved further by
//    Hahn–Grant dual-ascent iterations [Hahn & Grant 1998]: every entry of the reformulation
//    is moved only along identities that hold on all permutations (Y_ab = Y_ba;
//    X_a = Σ_s Y_{a,(r,s)} for every other facility r), so the bound stays valid while it
//    increases monotonically towards the LIN (level-1 RLT) bound.
//  * Tree: depth-first, polytomic branching (one facility or location is assigned in every
//    possible way). At every node (1) the plain Gilmore–Lawler bound of the original
//    Koopmans–Beckmann data (O(m³ log m), cheap) is tried first; (2) if it does not prune,
//    the node inherits its parent's reformulation (restricted to the free facilities and
//    locations, the fixed pairs folded into the linear and constant terms), runs
//    `node_dual_ascent` Hahn–Grant iterations and takes its GLB. The LAP reduced costs of
//    both bounds give a lower bound for every child before it is visited; we branch on the
//    row or column that leaves the fewest surviving children and visit them best first.
//    Subproblems with ≤ `enumerate_below` free facilities are completed by enumeration.
//  * k-best: the incumbent is a k-sized pool of distinct permutations; a subtree is pruned
//    when its bound cannot beat the k-th best cost (for integral data: ceil(bound) ≥ k-th).
//  * Time limit / node limit: the search stops and returns the best permutations so far with
//    the honest global lower bound min(best cost, bounds of all unexplored subtrees).
#pragma once

#include <atomic>
#include <vector>

#include <meshmatch/qap/qap_problem.h>
#include <meshmatch/qap/qap_relaxation.h>
#include <meshmatch/qap/qap_rounding.h>

namespace meshmatch {

struct QapSearchOptions {
  // Root relaxation (its kind, seed, roundings, ...). Its time_limit is capped at a quarter
  // of time_limit below.
  QapRelaxationOptions root;
  int k_best = 1;               // number of best permutations to enumerate
  double time_limit = 60;       // seconds, root included
  long long max_nodes = 0;      // 0 = unlimited
  int root_dual_ascent = 100;   // Hahn–Grant iterations at the root (stops early on stagnation)
  int node_dual_ascent = 1;     // Hahn–Grant iterations at every node
  int enumerate_below = 3;      // complete by enumeration when ≤ this many facilities are free
  int max_lifted_n = 40;        // larger n: only the plain GLB in the tree (the reformulation needs n⁴ doubles)
  const std::atomic<bool>* cancel = nullptr;  // set → throws Error (Cancelled)
  // Relaxation progress of the root (phase Relaxation), then the search (phase Search:
  // global lower bound and incumbent) at most ~20 times per second and once at the end.
  QapProgressCallback progress;
};

struct QapSearchResult {
  int n = 0;
  double lower_bound = 0;        // valid global lower bound (= upper_bound when complete)
  double upper_bound = 0;        // exactly qap_cost(permutation)
  std::vector<int> permutation;  // best permutation found
  double gap = 0;                // qap_relative_gap(lower, upper)
  bool certified_optimal = false;
  bool complete = false;         // the tree was fully explored (no time or node limit hit)
  long long nodes = 0;
  int iterations = 0;            // L-BFGS-B iterations of the root relaxation
  double seconds = 0;
  double root_bound = 0;         // relaxation bound at the root
  double root_ascent_bound = 0;  // after the root dual ascent
  double root_seconds = 0;
  // The k best permutations found, ascending cost; when `complete` these are exactly k
  // cheapest permutations of the problem (fewer if n! < k).
  std::vector<QapCandidate> k_best;
};

// Throws Error: Usage (k < 1), TooLarge (see the relaxation), Cancelled.
QapSearchResult solve_qap_exact(const QapProblem& P, const QapSearchOptions& opt = {});

// All n! permutations (n ≤ 11, else Error TooLarge); the k cheapest, ascending.
std::vector<QapCandidate> qap_brute_force(const QapProblem& P, int k = 1);

}  // namespace meshmatch
