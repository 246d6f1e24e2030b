#include <meshmatch/operators/point_cloud_laplacian.h>

#include <cmath>
#include <nanoflann.hpp>
#include <set>
#include <vector>

#include <meshmatch/util/error.h>

namespace meshmatch {

Laplacian point_cloud_laplacian(const Vertices& P, const PointCloudLaplacianOptions& o) {
  const int n = static_cast<int>(P.rows());
  const int kmax = std::max({o.time_neighbours, o.area_neighbours, o.keep_neighbours}) + 1;
  if (n < kmax + 1) throw Error(ErrorKind::InvalidMesh, "a point cloud needs at least " + std::to_string(kmax + 1) + " points");
  for (Eigen::Index i = 0; i < P.rows(); ++i)
    if (!P.row(i).allFinite()) throw Error(ErrorKind::InvalidMesh, "point " + std::to_string(i) + " has a non-finite coordinate");
  using Tree = nanoflann::KDTreeEigenMatrixAdaptor<Vertices, 3, nanoflann::metric_L2, true>;
  Tree tree(3, std::cref(P), 10);
  std::vector<std::vector<Eigen::Index>> knn(static_cast<std::size_t>(n));
  std::vector<std::vector<double>> kd(static_cast<std::size_t>(n));
  double dsum = 0;
  Eigen::VectorXd A(n);
  for (int i = 0; i < n; ++i) {
    std::vector<Eigen::Index> idx(static_cast<std::size_t>(kmax));
    std::vector<double> d2(static_cast<std::size_t>(kmax));
    tree.query(P.row(i).data(), static_cast<std::size_t>(kmax), idx.data(), d2.data());
    // Drop the point itself (and exact duplicates of it would stay as distance-0 neighbours).
    std::vector<Eigen::Index> ni;
    std::vector<double> nd;
    for (int j = 0; j < kmax; ++j)
      if (idx[static_cast<std::size_t>(j)] != i) ni.push_back(idx[static_cast<std::size_t>(j)]), nd.push_back(std::sqrt(d2[static_cast<std::size_t>(j)]));
    double s = 0;
    for (int j = 0; j < o.time_neighbours; ++j) s += nd[static_cast<std::size_t>(j)];
    dsum += s / o.time_neighbours;
    double r = 0;
    for (int j = 0; j < o.area_neighbours; ++j) r += nd[static_cast<std::size_t>(j)];
    r /= o.area_neighbours;
    A[i] = M_PI * r * r / 3.0;
    knn[static_cast<std::size_t>(i)] = ni;
    kd[static_cast<std::size_t>(i)] = nd;
  }
  const double d = dsum / n;
  if (!(d > 0)) throw Error(ErrorKind::InvalidMesh, "the point cloud has no extent (all points coincide)");
  for (int i = 0; i < n; ++i)
    if (!(A[i] > 0)) throw Error(ErrorKind::InvalidMesh, "point " + std::to_string(i) + " coincides with its neighbours");
  const double t = d * d / (4.0 * std::log(10.0));  // exp(−d²/4t) = 1/10
  const double scale = 1.0 / (4.0 * M_PI * t * t);
  // Marks: all neighbours within d, plus each point's keep_neighbours nearest; symmetric.
  std::vector<std::set<int>> mark(static_cast<std::size_t>(n));
  std::vector<std::pair<Eigen::Index, double>> found;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < o.keep_neighbours; ++j) {
      const int q = static_cast<int>(knn[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)]);
      mark[static_cast<std::size_t>(i)].insert(q);
      mark[static_cast<std::size_t>(q)].insert(i);
    }
    found.clear();
    nanoflann::SearchParams sp;
    tree.index->radiusSearch(P.row(i).data(), d * d, found, sp);
    for (const auto& it : found)
      if (it.first != i) {
        mark[static_cast<std::size_t>(i)].insert(static_cast<int>(it.first));
        mark[static_cast<std::size_t>(it.first)].insert(i);
      }
  }
  std::vector<Eigen::Triplet<double>> tr;
  for (int i = 0; i < n; ++i)
    for (int j : mark[static_cast<std::size_t>(i)]) {
      if (j <= i) continue;
      const double w = A[i] * A[j] * scale * std::exp(-(P.row(i) - P.row(j)).squaredNorm() / (4.0 * t));
      tr.emplace_back(i, j, -w);
      tr.emplace_back(j, i, -w);
      tr.emplace_back(i, i, w);
      tr.emplace_back(j, j, w);
    }
  Laplacian L;
  L.C.resize(n, n);
  L.C.setFromTriplets(tr.begin(), tr.end());
  L.C.makeCompressed();
  L.W = A;
  return L;
}

}  // namespace meshmatch
