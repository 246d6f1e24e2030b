// meshmatch — linear assignment problems (thesis §2.5.1, (LAP-φ)): an exact O(n²m) solver,
// the shortest-augmenting-path Hungarian method with potentials (Jonker–Volgenant /
// Kuhn–Munkres family), for square and rectangular cost matrices.
#pragma once

#include <Eigen/Dense>
#include <vector>

namespace meshmatch {

struct LapResult {
  double cost = 0;               // Σ_i C(i, row_to_col[i]) over the assigned rows
  std::vector<int> row_to_col;   // -1 for unassigned rows (only when rows > cols)
  std::vector<int> col_to_row;   // -1 for unassigned columns (only when cols > rows)
  // Dual potentials: u_i + v_j ≤ C_ij for every allowed entry, with equality on the
  // assignment; for square problems Σu + Σv = cost (LP duality), so C_ij − u_i − v_j is the
  // exact increase of the optimum when (i, j) is forced (a valid lower bound of it).
  Eigen::VectorXd u, v;
  bool feasible = true;          // false if +inf (forbidden) entries admit no full assignment
};

// Minimises Σ_i C(i, σ(i)) over injective σ: rows → cols when rows ≤ cols, otherwise over
// injective maps cols → rows (every column assigned). +inf entries are forbidden; NaN or
// −inf entries throw Error (kind Usage). An empty matrix has cost 0.
LapResult solve_lap(const Eigen::MatrixXd& C);

// Reusable workspace for many small problems (the QAP bounds solve O(n²) of them per node).
class LapSolver {
 public:
  // rows ≤ cols; `cost` is row-major rows×cols with +inf = forbidden. Writes row_to_col
  // (size rows) and, if non-null, u (size rows) and v (size cols). Returns the optimal cost,
  // or +inf if infeasible.
  double solve(int rows, int cols, const double* cost, int* row_to_col, double* u = nullptr, double* v = nullptr);

 private:
  std::vector<double> u_, v_, minv_;
  std::vector<int> p_, way_;
  std::vector<char> used_;
};

}  // namespace meshmatch
