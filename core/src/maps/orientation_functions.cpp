#include <meshmatch/maps/orientation_functions.h>

#include <cmath>
#include <string>

#include <meshmatch/util/error.h>

namespace meshmatch {

Eigen::MatrixXd orientation_functions(const Mesh& M, const Eigen::MatrixXd& fields, const std::vector<std::pair<int, int>>& pairs, int winding) {
  const Eigen::Index nv = M.V.rows(), nf = M.F.rows(), m = fields.cols();
  if (fields.rows() != nv)
    throw Error(ErrorKind::Usage, "orientation_functions: " + std::to_string(fields.rows()) + " field values for " + std::to_string(nv) + " vertices");
  for (const auto& [a, b] : pairs)
    if (a < 0 || a >= m || b < 0 || b >= m) throw Error(ErrorKind::Usage, "orientation_functions: field pair out of range");
  Eigen::MatrixXd W = Eigen::MatrixXd::Zero(nv, static_cast<Eigen::Index>(pairs.size()));
  Eigen::VectorXd weight = Eigen::VectorXd::Zero(nv);
  // Per face: ∇u = Σ_i u_i (n × e_i) / (2A), e_i the edge opposite vertex i (counter-clockwise).
  Eigen::Matrix<double, 3, Eigen::Dynamic> grad(3, m);
  for (Eigen::Index f = 0; f < nf; ++f) {
    const int i0 = M.F(f, 0), i1 = M.F(f, 1), i2 = M.F(f, 2);
    const Eigen::Vector3d p0 = M.V.row(i0).transpose(), p1 = M.V.row(i1).transpose(), p2 = M.V.row(i2).transpose();
    const Eigen::Vector3d cr = (p1 - p0).cross(p2 - p0);
    const double area2 = cr.norm();
    if (!(area2 > 0) || !std::isfinite(area2)) continue;
    const Eigen::Vector3d n = cr / area2;
    const Eigen::Vector3d r0 = n.cross(p2 - p1) / area2, r1 = n.cross(p0 - p2) / area2, r2 = n.cross(p1 - p0) / area2;
    for (Eigen::Index c = 0; c < m; ++c) grad.col(c) = fields(i0, c) * r0 + fields(i1, c) * r1 + fields(i2, c) * r2;
    const double a = 0.5 * area2;
    for (std::size_t p = 0; p < pairs.size(); ++p) {
      const double w = a * winding * n.dot(Eigen::Vector3d(grad.col(pairs[p].first)).cross(Eigen::Vector3d(grad.col(pairs[p].second))));
      if (!std::isfinite(w)) continue;
      W(i0, static_cast<Eigen::Index>(p)) += w;
      W(i1, static_cast<Eigen::Index>(p)) += w;
      W(i2, static_cast<Eigen::Index>(p)) += w;
    }
    weight[i0] += a, weight[i1] += a, weight[i2] += a;
  }
  for (Eigen::Index v = 0; v < nv; ++v)
    if (weight[v] > 0) W.row(v) /= weight[v];
  return W;
}

}  // namespace meshmatch
