#include <meshmatch/mesh/surface_sampling.h>

#include <algorithm>
#include <cmath>
#include <nanoflann.hpp>

#include <meshmatch/util/error.h>

namespace meshmatch {

namespace {
// Knuth's MMIX LCG; the top 53 bits as a double in [0, 1).
struct Lcg {
  std::uint64_t s;
  double next() {
    s = s * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(s >> 11) * (1.0 / 9007199254740992.0);
  }
};
}  // namespace

SurfaceSamples sample_surface(const Mesh& M, int count, std::uint64_t seed) {
  if (count < 1) throw Error(ErrorKind::Usage, "sample_surface: count must be at least 1");
  std::vector<double> cum(static_cast<std::size_t>(M.F.rows()));
  double acc = 0;
  for (Eigen::Index f = 0; f < M.F.rows(); ++f) {
    const Eigen::Vector3d a = M.V.row(M.F(f, 0)).transpose(), b = M.V.row(M.F(f, 1)).transpose(), c = M.V.row(M.F(f, 2)).transpose();
    const double area = 0.5 * (b - a).cross(c - a).norm();
    acc += std::isfinite(area) ? area : 0.0;
    cum[static_cast<std::size_t>(f)] = acc;
  }
  if (!(acc > 0)) throw Error(ErrorKind::InvalidMesh, "sample_surface: the mesh has no area");
  Lcg rng{seed * 0x9E3779B97F4A7C15ULL + 1};
  SurfaceSamples out;
  out.points.resize(count, 3);
  out.face.resize(static_cast<std::size_t>(count));
  out.nearest.resize(static_cast<std::size_t>(count));
  out.normals.resize(count, 3);
  for (int i = 0; i < count; ++i) {
    const double x = rng.next() * acc;
    const int f = static_cast<int>(std::min<std::ptrdiff_t>(std::upper_bound(cum.begin(), cum.end(), x) - cum.begin(), M.F.rows() - 1));
    double u = rng.next(), v = rng.next();
    if (u + v > 1) u = 1 - u, v = 1 - v;
    const double w[3] = {1 - u - v, u, v};
    out.points.row(i) = w[0] * M.V.row(M.F(f, 0)) + w[1] * M.V.row(M.F(f, 1)) + w[2] * M.V.row(M.F(f, 2));
    out.face[static_cast<std::size_t>(i)] = f;
    const Eigen::Vector3d a = M.V.row(M.F(f, 0)).transpose(), b = M.V.row(M.F(f, 1)).transpose(), c = M.V.row(M.F(f, 2)).transpose();
    const Eigen::Vector3d nf = (b - a).cross(c - a);
    out.normals.row(i) = nf.norm() > 0 ? (nf / nf.norm()).transpose() : Eigen::RowVector3d(0, 0, 1);
    out.nearest[static_cast<std::size_t>(i)] = M.F(f, static_cast<int>(std::max_element(w, w + 3) - w));
  }
  return out;
}

std::vector<int> nearest_samples(const SurfaceSamples& s, const Mesh& M, const std::vector<int>& vertices) {
  using Tree = nanoflann::KDTreeEigenMatrixAdaptor<Vertices, 3, nanoflann::metric_L2, true>;
  Tree tree(3, std::cref(s.points), 10);
  std::vector<int> out;
  out.reserve(vertices.size());
  for (int v : vertices) {
    if (v < 0 || v >= M.V.rows()) throw Error(ErrorKind::Usage, "nearest_samples: vertex " + std::to_string(v) + " is out of range");
    Eigen::Index idx = 0;
    double d2 = 0;
    tree.query(M.V.row(v).data(), 1, &idx, &d2);
    out.push_back(static_cast<int>(idx));
  }
  return out;
}

}  // namespace meshmatch
