// meshmatch — orientation of a point-to-point map by local Jacobian signs (see the header).
#include <meshmatch/maps/map_orientation.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>
#include <string>
#include <unordered_set>

#include <meshmatch/util/error.h>

namespace meshmatch {
namespace {

Eigen::MatrixXd vertex_normals(const Mesh& M) {  // area-weighted, unnormalized
  Eigen::MatrixXd N = Eigen::MatrixXd::Zero(M.V.rows(), 3);
  for (Eigen::Index f = 0; f < M.F.rows(); ++f) {
    const Eigen::Vector3d a = M.V.row(M.F(f, 0)).transpose(), b = M.V.row(M.F(f, 1)).transpose(), c = M.V.row(M.F(f, 2)).transpose();
    const Eigen::RowVector3d n = (b - a).cross(c - a).transpose();
    for (int k = 0; k < 3; ++k) N.row(M.F(f, k)) += n;
  }
  return N;
}

// Orthonormal tangent basis (rows) of the plane with normal n.
Eigen::Matrix<double, 2, 3> tangent_basis(const Eigen::Vector3d& n) {
  const Eigen::Vector3d z = n.normalized();
  const Eigen::Vector3d helper = std::abs(z.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  const Eigen::Vector3d u = z.cross(helper).normalized();
  const Eigen::Vector3d v = z.cross(u);
  Eigen::Matrix<double, 2, 3> B;
  B.row(0) = u.transpose();
  B.row(1) = v.transpose();
  return B;  // (u, v, z) is right-handed
}

}  // namespace

int mesh_winding(const Mesh& M) {
  double v = 0;
  for (Eigen::Index f = 0; f < M.F.rows(); ++f) {
    const Eigen::Vector3d a = M.V.row(M.F(f, 0)).transpose(), b = M.V.row(M.F(f, 1)).transpose(), c = M.V.row(M.F(f, 2)).transpose();
    v += a.dot(b.cross(c)) / 6;
  }
  return v < -1e-3 * std::pow(surface_area(M), 1.5) ? -1 : 1;
}

MapOrientationResult map_orientation(const Mesh& S, const Mesh& T, const std::vector<int>& map, const MapOrientationOptions& options) {
  const int ns = static_cast<int>(S.V.rows()), nt = static_cast<int>(T.V.rows());
  if (static_cast<int>(map.size()) != ns)
    throw Error(ErrorKind::Usage, "map_orientation: the map has " + std::to_string(map.size()) + " entries for " + std::to_string(ns) + " source vertices");
  for (int t : map)
    if (t < 0 || t >= nt) throw Error(ErrorKind::Usage, "map_orientation: target vertex " + std::to_string(t) + " is out of range");
  MapOrientationResult result;
  if (S.F.rows() == 0 || T.F.rows() == 0 || ns == 0 || options.samples <= 0) return result;
  result.winding = mesh_winding(S) * mesh_winding(T);

  // Edge graph of the source (CSR), for the disks.
  std::vector<std::vector<std::pair<int, double>>> adjacency(static_cast<std::size_t>(ns));
  for (Eigen::Index f = 0; f < S.F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int i = S.F(f, k), j = S.F(f, (k + 1) % 3);
      const double w = (S.V.row(i) - S.V.row(j)).norm();
      adjacency[static_cast<std::size_t>(i)].emplace_back(j, w);
      adjacency[static_cast<std::size_t>(j)].emplace_back(i, w);
    }
  const double radius = options.radius * std::sqrt(surface_area(S));
  const Eigen::MatrixXd NS = vertex_normals(S), NT = vertex_normals(T);

  std::vector<double> dist(static_cast<std::size_t>(ns), std::numeric_limits<double>::infinity());
  std::vector<int> disk;
  const int count = std::min(ns, options.samples);
  for (int s = 0; s < count; ++s) {
    const int a = static_cast<int>((static_cast<long long>(s) * ns) / count);
    // Dijkstra on edges out to the radius (Dijkstra's edge-path distance ≥ geodesic distance).
    disk.clear();
    using Item = std::pair<double, int>;
    std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
    dist[static_cast<std::size_t>(a)] = 0;
    queue.emplace(0.0, a);
    while (!queue.empty()) {
      const auto [d, v] = queue.top();
      queue.pop();
      if (d > dist[static_cast<std::size_t>(v)]) continue;
      disk.push_back(v);
      for (const auto& [u, w] : adjacency[static_cast<std::size_t>(v)]) {
        const double du = d + w;
        if (du <= radius && du < dist[static_cast<std::size_t>(u)]) {
          dist[static_cast<std::size_t>(u)] = du;
          queue.emplace(du, u);
        }
      }
    }
    for (int v : disk) dist[static_cast<std::size_t>(v)] = std::numeric_limits<double>::infinity();
    std::unordered_set<int> images;
    for (int v : disk) images.insert(map[static_cast<std::size_t>(v)]);
    if (static_cast<int>(disk.size()) < options.min_disk || static_cast<int>(images.size()) < std::max(3, options.min_disk / 2)) {
      ++result.skipped;
      continue;
    }
    // Centroids and normals of the disk and of its image.
    Eigen::Vector3d cs = Eigen::Vector3d::Zero(), ct = Eigen::Vector3d::Zero(), ns_ = Eigen::Vector3d::Zero(), nt_ = Eigen::Vector3d::Zero();
    double ls = 0, lt = 0;
    for (int v : disk) {
      const int t = map[static_cast<std::size_t>(v)];
      cs += S.V.row(v).transpose();
      ct += T.V.row(t).transpose();
      ns_ += NS.row(v).transpose();
      nt_ += NT.row(t).transpose();
      ls += NS.row(v).norm();
      lt += NT.row(t).norm();
    }
    if (!(ns_.norm() > 0 && nt_.norm() > 0 && ns_.norm() >= options.min_flatness * ls && nt_.norm() >= options.min_flatness * lt)) {
      ++result.skipped;
      continue;
    }
    const double k = static_cast<double>(disk.size());
    cs /= k;
    ct /= k;
    const Eigen::Matrix<double, 2, 3> BS = tangent_basis(ns_), BT = tangent_basis(nt_);
    // Least-squares linear map A with A p ≈ q (p, q: tangent coordinates about the centroids):
    // A = (Σ q pᵀ)(Σ p pᵀ)⁻¹, so sign det A = sign det(Σ q pᵀ).
    Eigen::Matrix2d QP = Eigen::Matrix2d::Zero();
    double pp = 0, qq = 0;
    for (int v : disk) {
      const Eigen::Vector2d p = BS * (S.V.row(v).transpose() - cs);
      const Eigen::Vector2d q = BT * (T.V.row(map[static_cast<std::size_t>(v)]).transpose() - ct);
      QP += q * p.transpose();
      pp += p.squaredNorm();
      qq += q.squaredNorm();
    }
    const double stretch = std::sqrt(qq / std::max(pp, 1e-300));
    const double det = QP.determinant();
    if (!(stretch <= options.max_stretch && stretch >= 1 / options.max_stretch) || det == 0) {
      ++result.skipped;
      continue;
    }
    (det * result.winding > 0 ? result.preserving : result.reversing) += 1;
  }
  const int votes = result.preserving + result.reversing;
  result.score = votes ? static_cast<double>(result.preserving - result.reversing) / votes : 0.0;
  return result;
}

}  // namespace meshmatch
