// meshmatch — orientation of a point-to-point map by local Jacobian signs (see the header).
#include <meshmatch/maps/map_orientation.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <functional>
#include <utility>
#include <string>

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

MapOrientationScorer::MapOrientationScorer(const Mesh& S, const Mesh& T, const MapOrientationOptions& options)
    : S_(S), T_(T), options_(options) {
  const int ns = static_cast<int>(S.V.rows());
  if (S.F.rows() == 0 || T.F.rows() == 0 || ns == 0 || options.samples <= 0) return;
  winding_ = mesh_winding(S) * mesh_winding(T);
  // Edge graph of the source (CSR), for the disks: each vertex's neighbours in the order the
  // faces list them (the order of the per-vertex lists this replaced: the same Dijkstra).
  adj_begin_.assign(static_cast<std::size_t>(ns) + 1, 0);
  for (Eigen::Index f = 0; f < S.F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      ++adj_begin_[static_cast<std::size_t>(S.F(f, k)) + 1];
      ++adj_begin_[static_cast<std::size_t>(S.F(f, (k + 1) % 3)) + 1];
    }
  for (int v = 0; v < ns; ++v) adj_begin_[static_cast<std::size_t>(v) + 1] += adj_begin_[static_cast<std::size_t>(v)];
  adj_.resize(static_cast<std::size_t>(adj_begin_.back()));
  std::vector<int> fill(adj_begin_.begin(), adj_begin_.end() - 1);
  for (Eigen::Index f = 0; f < S.F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int i = S.F(f, k), j = S.F(f, (k + 1) % 3);
      adj_[static_cast<std::size_t>(fill[static_cast<std::size_t>(i)]++)] = j;
      adj_[static_cast<std::size_t>(fill[static_cast<std::size_t>(j)]++)] = i;
    }
  radius_ = options.radius * std::sqrt(surface_area(S));
  NS_ = vertex_normals(S);
  NT_ = vertex_normals(T);
}

MapOrientationResult map_orientation(const Mesh& S, const Mesh& T, const std::vector<int>& map, const MapOrientationOptions& options) {
  return MapOrientationScorer(S, T, options).score(map);
}

MapOrientationResult MapOrientationScorer::score(const std::vector<int>& map) const {
  const Mesh& S = S_;
  const Mesh& T = T_;
  const MapOrientationOptions& options = options_;
  const int ns = static_cast<int>(S.V.rows()), nt = static_cast<int>(T.V.rows());
  if (static_cast<int>(map.size()) != ns)
    throw Error(ErrorKind::Usage, "map_orientation: the map has " + std::to_string(map.size()) + " entries for " + std::to_string(ns) + " source vertices");
  for (int t : map)
    if (t < 0 || t >= nt) throw Error(ErrorKind::Usage, "map_orientation: target vertex " + std::to_string(t) + " is out of range");
  MapOrientationResult result;
  if (S.F.rows() == 0 || T.F.rows() == 0 || ns == 0 || options.samples <= 0) return result;
  result.winding = winding_;
  const double radius = radius_;
  const Eigen::MatrixXd& NS = NS_;
  const Eigen::MatrixXd& NT = NT_;

  // Scratch for all the disks (one allocation each, not one per disk and image).
  std::vector<double> dist(static_cast<std::size_t>(ns), std::numeric_limits<double>::infinity());
  std::vector<int> disk;
  using Item = std::pair<double, int>;
  std::vector<Item> queue;  // a binary heap (std::priority_queue's operations on its vector)
  std::vector<int> seen(static_cast<std::size_t>(nt), -1);  // the disk that last counted a target vertex
  const int count = std::min(ns, options.samples);
  for (int s = 0; s < count; ++s) {
    const int a = static_cast<int>((static_cast<long long>(s) * ns) / count);
    // Dijkstra on edges out to the radius (Dijkstra's edge-path distance ≥ geodesic distance).
    disk.clear();
    queue.clear();
    dist[static_cast<std::size_t>(a)] = 0;
    queue.emplace_back(0.0, a);
    while (!queue.empty()) {
      std::pop_heap(queue.begin(), queue.end(), std::greater<Item>());
      const auto [d, v] = queue.back();
      queue.pop_back();
      if (d > dist[static_cast<std::size_t>(v)]) continue;
      disk.push_back(v);
      for (int e = adj_begin_[static_cast<std::size_t>(v)]; e < adj_begin_[static_cast<std::size_t>(v) + 1]; ++e) {
        const int u = adj_[static_cast<std::size_t>(e)];
        // The edge length as the per-vertex lists stored it ((a − b) and (b − a) have the same
        // norm bit for bit); not kept, to keep the scorer small (it lives through the runs).
        const double du = d + (S.V.row(v) - S.V.row(u)).norm();
        if (du <= radius && du < dist[static_cast<std::size_t>(u)]) {
          dist[static_cast<std::size_t>(u)] = du;
          queue.emplace_back(du, u);
          std::push_heap(queue.begin(), queue.end(), std::greater<Item>());
        }
      }
    }
    for (int v : disk) dist[static_cast<std::size_t>(v)] = std::numeric_limits<double>::infinity();
    int images = 0;  // distinct images of the disk
    for (int v : disk) {
      int& mark = seen[static_cast<std::size_t>(map[static_cast<std::size_t>(v)])];
      if (mark != s) mark = s, ++images;
    }
    if (static_cast<int>(disk.size()) < options.min_disk || images < std::max(3, options.min_disk / 2)) {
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
