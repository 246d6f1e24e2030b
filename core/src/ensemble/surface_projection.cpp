#include <meshmatch/ensemble/surface_projection.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <memory>

#include <nanoflann.hpp>

#include <meshmatch/util/error.h>

namespace meshmatch {

double closest_point_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                 const Eigen::Vector3d& c, double out[3]) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  auto set = [&](double u, double v, double w) {
    out[0] = u, out[1] = v, out[2] = w;
    return (p - (u * a + v * b + w * c)).squaredNorm();
  };
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return set(1, 0, 0);
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return set(0, 1, 0);
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const double v = d1 / (d1 - d3);
    return set(1 - v, v, 0);
  }
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return set(0, 0, 1);
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const double w = d2 / (d2 - d6);
    return set(1 - w, 0, w);
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return set(0, 1 - w, w);
  }
  const double den = va + vb + vc;
  if (!(den > 0)) {  // degenerate triangle: the best of its corners
    double best = set(1, 0, 0), t[3] = {1, 0, 0};
    const double db = (p - b).squaredNorm(), dc = (p - c).squaredNorm();
    if (db < best) best = db, t[0] = 0, t[1] = 1, t[2] = 0;
    if (dc < best) best = dc, t[0] = 0, t[1] = 0, t[2] = 1;
    out[0] = t[0], out[1] = t[1], out[2] = t[2];
    return best;
  }
  const double v = vb / den, w = vc / den;
  return set(1 - v - w, v, w);
}

SurfaceProjector::SurfaceProjector(const Mesh& mesh) : mesh_(mesh) {
  const int nf = static_cast<int>(mesh.F.rows()), nv = static_cast<int>(mesh.V.rows());
  if (nf == 0) throw Error(ErrorKind::InvalidMesh, "SurfaceProjector: the mesh has no faces");
  face_neighbours_.assign(static_cast<std::size_t>(nf) * 3, -1);
  std::map<std::pair<int, int>, std::vector<int>> edges;
  for (int f = 0; f < nf; ++f)
    for (int c = 0; c < 3; ++c) {
      const int a = mesh.F(f, c), b = mesh.F(f, (c + 1) % 3);
      edges[{std::min(a, b), std::max(a, b)}].push_back(3 * f + c);
    }
  for (const auto& e : edges)
    if (e.second.size() == 2) {
      face_neighbours_[static_cast<std::size_t>(e.second[0])] = e.second[1] / 3;
      face_neighbours_[static_cast<std::size_t>(e.second[1])] = e.second[0] / 3;
    }
  vertex_face_start_.assign(static_cast<std::size_t>(nv) + 1, 0);
  for (int f = 0; f < nf; ++f)
    for (int c = 0; c < 3; ++c) vertex_face_start_[static_cast<std::size_t>(mesh.F(f, c)) + 1]++;
  for (int v = 0; v < nv; ++v) vertex_face_start_[static_cast<std::size_t>(v) + 1] += vertex_face_start_[static_cast<std::size_t>(v)];
  vertex_faces_.assign(static_cast<std::size_t>(nf) * 3, 0);
  std::vector<int> fill(vertex_face_start_.begin(), vertex_face_start_.end() - 1);
  for (int f = 0; f < nf; ++f)
    for (int c = 0; c < 3; ++c) vertex_faces_[static_cast<std::size_t>(fill[static_cast<std::size_t>(mesh.F(f, c))]++)] = f;
  mark_.assign(static_cast<std::size_t>(nf), 0);
  sphere_.assign(static_cast<std::size_t>(nf) * 4, 0.0);
  const double diagonal = (mesh.V.colwise().maxCoeff() - mesh.V.colwise().minCoeff()).norm();
  slack_ = 1e-6 * (std::isfinite(diagonal) ? diagonal : 0.0);
  for (int f = 0; f < nf; ++f) {
    const Eigen::RowVector3d c = (mesh.V.row(mesh.F(f, 0)) + mesh.V.row(mesh.F(f, 1)) + mesh.V.row(mesh.F(f, 2))) / 3.0;
    double r = 0;
    for (int k = 0; k < 3; ++k) r = std::max(r, (mesh.V.row(mesh.F(f, k)) - c).norm());
    double* S = &sphere_[4 * static_cast<std::size_t>(f)];
    S[0] = c[0], S[1] = c[1], S[2] = c[2];
    // (NaN coordinates: an infinite sphere, never skipped)
    S[3] = std::isfinite(r) && c.allFinite() ? r * (1.0 + 1e-9) : std::numeric_limits<double>::infinity();
  }
}

Eigen::Vector3d SurfaceProjector::position(const SurfacePoint& p) const {
  const Eigen::Index f = p.face;
  return p.b[0] * mesh_.V.row(mesh_.F(f, 0)).transpose() + p.b[1] * mesh_.V.row(mesh_.F(f, 1)).transpose() +
         p.b[2] * mesh_.V.row(mesh_.F(f, 2)).transpose();
}

void SurfaceProjector::frame(int face, Eigen::Vector3d& t1, Eigen::Vector3d& t2, Eigen::Vector3d& n) const {
  const Eigen::Vector3d a = mesh_.V.row(mesh_.F(face, 0)), b = mesh_.V.row(mesh_.F(face, 1)), c = mesh_.V.row(mesh_.F(face, 2));
  n = (b - a).cross(c - a);
  const double ln = n.norm();
  Eigen::Vector3d e = b - a;
  if (!(ln > 0) || !(e.norm() > 0)) {  // degenerate face: any frame (the step then slides off it)
    n = Eigen::Vector3d::UnitZ();
    t1 = Eigen::Vector3d::UnitX();
    t2 = Eigen::Vector3d::UnitY();
    return;
  }
  n /= ln;
  t1 = e.normalized();
  t2 = n.cross(t1);
}

SurfacePoint SurfaceProjector::project(const SurfacePoint& from, const Eigen::Vector3d& q, int rings, int max_rings) const {
  // Breadth-first over face neighbours (and faces sharing a vertex: across non-manifold
  // vertices and boundary corners) from from.face, `rings` levels deep.
  for (;;) {
    if (++stamp_ == std::numeric_limits<int>::max()) {
      std::fill(mark_.begin(), mark_.end(), 0);
      stamp_ = 1;
    }
    std::vector<int>& level = level_;
    std::vector<int>& next = next_;
    level.assign(1, from.face);
    next.clear();
    mark_[static_cast<std::size_t>(from.face)] = stamp_;
    double best = std::numeric_limits<double>::infinity();
    double reach = best;  // √best
    SurfacePoint out = from;
    int best_level = 0;
    for (int r = 0; r <= rings && !level.empty(); ++r) {
      for (int f : level) {
        // Skipped if its sphere lies beyond √best (widened by 1e-6 relative and slack_, far
        // beyond the few ulps either distance can be off): its closest point cannot win.
        const double* S = &sphere_[4 * static_cast<std::size_t>(f)];
        const double dx = q[0] - S[0], dy = q[1] - S[1], dz = q[2] - S[2];
        const double R = (S[3] + reach) * (1.0 + 1e-6) + slack_;
        if (!(dx * dx + dy * dy + dz * dz > R * R)) {
          double b[3];
          const double d = closest_point_on_triangle(q, mesh_.V.row(mesh_.F(f, 0)), mesh_.V.row(mesh_.F(f, 1)),
                                                     mesh_.V.row(mesh_.F(f, 2)), b);
          if (d < best) {
            best = d;
            reach = std::sqrt(d);
            out.face = f;
            out.b[0] = b[0], out.b[1] = b[1], out.b[2] = b[2];
            best_level = r;
          }
        }
        if (r == rings) continue;
        for (int c = 0; c < 3; ++c) {
          const int v = mesh_.F(f, c);
          for (int k = vertex_face_start_[static_cast<std::size_t>(v)]; k < vertex_face_start_[static_cast<std::size_t>(v) + 1]; ++k) {
            const int g = vertex_faces_[static_cast<std::size_t>(k)];
            if (mark_[static_cast<std::size_t>(g)] == stamp_) continue;
            mark_[static_cast<std::size_t>(g)] = stamp_;
            next.push_back(g);
          }
        }
      }
      level.swap(next);
      next.clear();
    }
    if (best_level < rings || rings >= max_rings) return out;
    rings *= 2;  // the closest face is on the rim: the true closest point may lie beyond it
  }
}

struct SurfaceProjector::VertexTree {
  using Tree = nanoflann::KDTreeEigenMatrixAdaptor<Vertices, 3, nanoflann::metric_L2, true>;
  explicit VertexTree(const Vertices& V) : tree(3, std::cref(V), 10) {}
  Tree tree;
};

SurfacePoint SurfaceProjector::project_global(const Eigen::Vector3d& q) const {
  if (!tree_) tree_ = std::make_shared<VertexTree>(mesh_.V);
  auto* tree = &tree_->tree;
  Eigen::Index idx[4];
  double d2[4];
  const std::size_t k = std::min<std::size_t>(4, static_cast<std::size_t>(mesh_.V.rows()));
  const std::size_t found = tree->index->knnSearch(q.data(), k, idx, d2);
  double best = std::numeric_limits<double>::infinity();
  SurfacePoint out;
  for (std::size_t i = 0; i < found; ++i) {
    const int v = static_cast<int>(idx[i]);
    const int s = vertex_face_start_[static_cast<std::size_t>(v)], e = vertex_face_start_[static_cast<std::size_t>(v) + 1];
    if (s == e) continue;  // a vertex in no face
    SurfacePoint start;
    start.face = vertex_faces_[static_cast<std::size_t>(s)];
    const SurfacePoint p = project(start, q, 2, 8);
    const double d = (position(p) - q).squaredNorm();
    if (d < best) best = d, out = p;
  }
  if (!(best < std::numeric_limits<double>::infinity())) throw Error(ErrorKind::InvalidMesh, "SurfaceProjector: no face near the point");
  return out;
}

}  // namespace meshmatch
