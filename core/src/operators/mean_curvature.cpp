#include <meshmatch/operators/mean_curvature.h>

#include <Eigen/SparseCholesky>
#include <algorithm>
#include <cmath>
#include <string>

#include <meshmatch/util/error.h>
#include <meshmatch/operators/laplacian.h>
#include <meshmatch/maps/map_orientation.h>

namespace meshmatch {

MeanCurvatureResult mean_curvature(const Mesh& M, const MeanCurvatureOptions& options) {
  const Eigen::Index n = M.V.rows();
  MeanCurvatureResult out;
  out.H = Eigen::VectorXd::Zero(n);
  out.mass = Eigen::VectorXd::Zero(n);
  if (M.F.rows() == 0 || n == 0) return out;
  const Laplacian L = cotan_laplacian(M);
  out.mass = L.W;
  // C x = −W Δx = 2 W H n (C is positive semi-definite, see laplacian.h).
  const Eigen::MatrixXd X = M.V;
  const Eigen::MatrixXd CX = L.C * X;
  Eigen::MatrixXd N = Eigen::MatrixXd::Zero(n, 3);
  for (Eigen::Index f = 0; f < M.F.rows(); ++f) {
    const Eigen::Vector3d a = M.V.row(M.F(f, 0)).transpose(), b = M.V.row(M.F(f, 1)).transpose(), c = M.V.row(M.F(f, 2)).transpose();
    const Eigen::RowVector3d nf = (b - a).cross(c - a).transpose();
    for (int k = 0; k < 3; ++k) N.row(M.F(f, k)) += nf;
  }
  const int winding = mesh_winding(M);
  for (Eigen::Index v = 0; v < n; ++v) {
    const double len = N.row(v).norm();
    if (L.W[v] > 0 && len > 0) out.H[v] = 0.5 * winding * CX.row(v).dot(N.row(v)) / (len * L.W[v]);
    if (!std::isfinite(out.H[v])) out.H[v] = 0;
  }
  if (options.clip > 0) {
    std::vector<double> mag(out.H.data(), out.H.data() + n);
    for (double& x : mag) x = std::abs(x);
    std::nth_element(mag.begin(), mag.begin() + n / 2, mag.end());
    const double c = options.clip * mag[static_cast<std::size_t>(n / 2)];
    out.H = out.H.cwiseMax(-c).cwiseMin(c);
  }
  if (options.smoothing > 0) {
    const double t = options.smoothing * L.W.sum();
    Eigen::SparseMatrix<double> A = t * L.C;
    for (Eigen::Index v = 0; v < n; ++v) A.coeffRef(v, v) += L.W[v] > 0 ? L.W[v] : 1e-12 * L.W.sum();
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(A);
    if (solver.info() == Eigen::Success) {
      const Eigen::VectorXd s = solver.solve(L.W.cwiseProduct(out.H));
      if (solver.info() == Eigen::Success && s.allFinite()) out.H = s;
    }
  }
  return out;
}

double map_correlation(const Eigen::VectorXd& f, const Eigen::VectorXd& w, const Eigen::VectorXd& g, const std::vector<int>& map) {
  const Eigen::Index n = f.size();
  if (w.size() != n || static_cast<Eigen::Index>(map.size()) != n)
    throw Error(ErrorKind::Usage, "map_correlation: the function, the areas and the map need one entry per source vertex");
  for (int t : map)
    if (t < 0 || t >= g.size()) throw Error(ErrorKind::Usage, "map_correlation: target vertex " + std::to_string(t) + " is out of range");
  double sw = 0, mf = 0, mg = 0;
  for (Eigen::Index v = 0; v < n; ++v) {
    sw += w[v];
    mf += w[v] * f[v];
    mg += w[v] * g[map[static_cast<std::size_t>(v)]];
  }
  if (!(sw > 0)) return 0;
  mf /= sw;
  mg /= sw;
  double sfg = 0, sff = 0, sgg = 0;
  for (Eigen::Index v = 0; v < n; ++v) {
    const double a = f[v] - mf, b = g[map[static_cast<std::size_t>(v)]] - mg;
    sfg += w[v] * a * b;
    sff += w[v] * a * a;
    sgg += w[v] * b * b;
  }
  return sff > 0 && sgg > 0 ? sfg / std::sqrt(sff * sgg) : 0.0;
}

}  // namespace meshmatch
