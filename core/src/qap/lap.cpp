// meshmatch — shortest augmenting path LAP solver with potentials.
//
// Rows are inserted one at a time; for each new row a Dijkstra-like search over the
// reduced costs C_ij − u_i − v_j (kept ≥ 0) finds the cheapest augmenting path, after which
// the potentials are updated. Each insertion is O(rows·cols), the total O(rows²·cols).
#include <meshmatch/qap/lap.h>

#include <cmath>
#include <limits>

#include <meshmatch/util/error.h>

namespace meshmatch {

double LapSolver::solve(int rows, int cols, const double* cost, int* row_to_col, double* u_out, double* v_out) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  if (rows == 0) {
    if (v_out)
      for (int j = 0; j < cols; ++j) v_out[j] = 0;
    return 0.0;
  }
  const std::size_t nc = static_cast<std::size_t>(cols) + 1;
  u_.assign(static_cast<std::size_t>(rows) + 1, 0.0);
  v_.assign(nc, 0.0);
  p_.assign(nc, 0);
  way_.assign(nc, 0);
  minv_.resize(nc);
  used_.resize(nc);
  double* u = u_.data();
  double* v = v_.data();
  int* p = p_.data();
  int* way = way_.data();
  double* minv = minv_.data();
  char* used = used_.data();
  for (int i = 1; i <= rows; ++i) {
    p[0] = i;
    int j0 = 0;
    for (std::size_t j = 0; j < nc; ++j) minv[j] = kInf, used[j] = 0;
    do {
      used[j0] = 1;
      const int i0 = p[j0];
      const double* row = cost + static_cast<std::size_t>(i0 - 1) * cols;
      const double ui = u[i0];
      double delta = kInf;
      int j1 = -1;
      for (int j = 1; j <= cols; ++j) {
        if (used[j]) continue;
        const double cur = row[j - 1] - ui - v[j];
        if (cur < minv[j]) minv[j] = cur, way[j] = j0;
        if (minv[j] < delta) delta = minv[j], j1 = j;
      }
      if (j1 < 0) return kInf;  // every remaining column forbidden: infeasible
      for (int j = 0; j <= cols; ++j) {
        if (used[j]) {
          u[p[j]] += delta;
          v[j] -= delta;
        } else {
          minv[j] -= delta;
        }
      }
      j0 = j1;
    } while (p[j0] != 0);
    do {
      const int j1 = way[j0];
      p[j0] = p[j1];
      j0 = j1;
    } while (j0);
  }
  double total = 0;
  for (int j = 1; j <= cols; ++j)
    if (p[j]) {
      row_to_col[p[j] - 1] = j - 1;
      total += cost[static_cast<std::size_t>(p[j] - 1) * cols + (j - 1)];
    }
  if (u_out)
    for (int i = 0; i < rows; ++i) u_out[i] = u[i + 1];
  if (v_out)
    for (int j = 0; j < cols; ++j) v_out[j] = v[j + 1];
  return total;
}

LapResult solve_lap(const Eigen::MatrixXd& C) {
  for (Eigen::Index i = 0; i < C.size(); ++i) {
    const double x = C.data()[i];
    if (std::isnan(x) || x == -std::numeric_limits<double>::infinity())
      throw Error(ErrorKind::Usage, "LAP: the cost matrix contains NaN or -inf");
  }
  const int R = static_cast<int>(C.rows()), K = static_cast<int>(C.cols());
  const bool transposed = R > K;
  const int rows = transposed ? K : R, cols = transposed ? R : K;
  std::vector<double> buf(static_cast<std::size_t>(rows) * cols);
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < cols; ++j) buf[static_cast<std::size_t>(i) * cols + j] = transposed ? C(j, i) : C(i, j);
  std::vector<int> r2c(static_cast<std::size_t>(rows), -1);
  std::vector<double> u(static_cast<std::size_t>(rows)), v(static_cast<std::size_t>(cols));
  LapSolver solver;
  const double cost = solver.solve(rows, cols, buf.data(), r2c.data(), u.data(), v.data());
  LapResult res;
  res.feasible = std::isfinite(cost) || rows == 0;
  res.row_to_col.assign(static_cast<std::size_t>(R), -1);
  res.col_to_row.assign(static_cast<std::size_t>(K), -1);
  res.u = Eigen::VectorXd::Zero(R);
  res.v = Eigen::VectorXd::Zero(K);
  if (!res.feasible) {
    res.cost = std::numeric_limits<double>::infinity();
    return res;
  }
  res.cost = cost;
  for (int i = 0; i < rows; ++i) {
    const int j = r2c[static_cast<std::size_t>(i)];
    if (transposed) {
      res.col_to_row[static_cast<std::size_t>(i)] = j;
      res.row_to_col[static_cast<std::size_t>(j)] = i;
    } else {
      res.row_to_col[static_cast<std::size_t>(i)] = j;
      res.col_to_row[static_cast<std::size_t>(j)] = i;
    }
  }
  for (int i = 0; i < rows; ++i) (transposed ? res.v : res.u)[i] = u[static_cast<std::size_t>(i)];
  for (int j = 0; j < cols; ++j) (transposed ? res.u : res.v)[j] = v[static_cast<std::size_t>(j)];
  return res;
}

}  // namespace meshmatch
