#include <meshmatch/mesh/mesh_simplify.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <queue>
#include <string>

#include <meshmatch/util/error.h>

namespace meshmatch {

namespace {

// A symmetric 4×4 quadric, upper triangle row by row: a00 a01 a02 a03 a11 a12 a13 a22 a23 a33.
struct Quadric {
  double a[10] = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0};
  void add_plane(const Eigen::Vector3d& n, double d, double w) {
    a[0] += w * n[0] * n[0], a[1] += w * n[0] * n[1], a[2] += w * n[0] * n[2], a[3] += w * n[0] * d;
    a[4] += w * n[1] * n[1], a[5] += w * n[1] * n[2], a[6] += w * n[1] * d;
    a[7] += w * n[2] * n[2], a[8] += w * n[2] * d, a[9] += w * d * d;
  }
  void add(const Quadric& q) {
    for (int i = 0; i < 10; ++i) a[i] += q.a[i];
  }
  // [p 1] Q [p 1]ᵀ
  double error(const Eigen::Vector3d& p) const {
    const double x = p[0], y = p[1], z = p[2];
    return a[0] * x * x + 2 * a[1] * x * y + 2 * a[2] * x * z + 2 * a[3] * x + a[4] * y * y + 2 * a[5] * y * z +
           2 * a[6] * y + a[7] * z * z + 2 * a[8] * z + a[9];
  }
};

struct Candidate {
  float cost;
  int u, v;              // collapse u into v
  unsigned su, sv;       // the endpoints' stamps when it was computed
  bool operator>(const Candidate& o) const { return cost > o.cost; }
};

}  // namespace

SimplifyResult simplify_mesh(const Mesh& mesh, int target_vertices, const SimplifyOptions& options) {
  if (target_vertices < 4) throw Error(ErrorKind::Usage, "simplify_mesh: target_vertices must be at least 4");
  const int nv = static_cast<int>(mesh.V.rows());
  const int nf = static_cast<int>(mesh.F.rows());
  SimplifyResult out;
  std::vector<std::array<int, 3>> F(static_cast<std::size_t>(nf));
  std::vector<char> alive(static_cast<std::size_t>(nf), 0);
  std::vector<std::vector<int>> vf(static_cast<std::size_t>(nv));  // alive faces per vertex
  for (int f = 0; f < nf; ++f) {
    const std::array<int, 3> t{mesh.F(f, 0), mesh.F(f, 1), mesh.F(f, 2)};
    for (int c : t)
      if (c < 0 || c >= nv) throw Error(ErrorKind::InvalidMesh, "face " + std::to_string(f) + " has a vertex index out of range");
    F[static_cast<std::size_t>(f)] = t;
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) continue;  // degenerate: dropped
    alive[static_cast<std::size_t>(f)] = 1;
    for (int c : t) vf[static_cast<std::size_t>(c)].push_back(f);
  }
  int remaining = 0;
  for (int v = 0; v < nv; ++v) remaining += !vf[static_cast<std::size_t>(v)].empty();

  auto pos = [&](int v) -> Eigen::Vector3d { return mesh.V.row(v).transpose(); };
  auto finish_unchanged = [&]() {
    out.mesh = mesh;
    out.to_input.resize(static_cast<std::size_t>(nv));
    out.from_input.resize(static_cast<std::size_t>(nv));
    for (int v = 0; v < nv; ++v) out.to_input[static_cast<std::size_t>(v)] = v, out.from_input[static_cast<std::size_t>(v)] = v;
    return out;
  };
  if (remaining <= target_vertices) return finish_unchanged();

  // Quadrics: each face's plane on its corners (weighted by area), and for each boundary edge
  // the plane through it perpendicular to its face (weighted by squared length).
  std::vector<Quadric> Q(static_cast<std::size_t>(nv));
  for (int f = 0; f < nf; ++f) {
    if (!alive[static_cast<std::size_t>(f)]) continue;
    const auto& t = F[static_cast<std::size_t>(f)];
    const Eigen::Vector3d p = pos(t[0]), q = pos(t[1]), r = pos(t[2]);
    const Eigen::Vector3d c = (q - p).cross(r - p);
    const double len = c.norm();
    if (!(len > 0)) continue;
    const Eigen::Vector3d n = c / len;
    for (int k : t) Q[static_cast<std::size_t>(k)].add_plane(n, -n.dot(p), 0.5 * len);
  }
  // Faces on an edge, from the corners' face lists.
  auto faces_on_edge = [&](int a, int b, int* first, int* count) {
    *count = 0;
    for (int f : vf[static_cast<std::size_t>(a)]) {
      const auto& t = F[static_cast<std::size_t>(f)];
      if (t[0] == b || t[1] == b || t[2] == b) {
        if (*count == 0) *first = f;
        ++*count;
      }
    }
  };
  for (int f = 0; f < nf; ++f) {
    if (!alive[static_cast<std::size_t>(f)]) continue;
    const auto& t = F[static_cast<std::size_t>(f)];
    for (int k = 0; k < 3; ++k) {
      const int a = t[static_cast<std::size_t>(k)], b = t[static_cast<std::size_t>((k + 1) % 3)];
      int first = -1, count = 0;
      faces_on_edge(a, b, &first, &count);
      if (count != 1) continue;
      const Eigen::Vector3d p = pos(a), q = pos(b), r = pos(t[static_cast<std::size_t>((k + 2) % 3)]);
      const Eigen::Vector3d e = q - p, fn = e.cross(r - p);
      Eigen::Vector3d n = e.cross(fn);
      const double nl = n.norm();
      if (!(nl > 0)) continue;
      n /= nl;
      const double w = options.boundary_weight * e.squaredNorm();
      Q[static_cast<std::size_t>(a)].add_plane(n, -n.dot(p), w);
      Q[static_cast<std::size_t>(b)].add_plane(n, -n.dot(p), w);
    }
  }

  std::vector<unsigned> stamp(static_cast<std::size_t>(nv), 0);
  std::vector<int> into(static_cast<std::size_t>(nv), -1);
  std::priority_queue<Candidate, std::vector<Candidate>, std::greater<Candidate>> heap;
  auto push = [&](int u, int v) {
    Quadric q = Q[static_cast<std::size_t>(u)];
    q.add(Q[static_cast<std::size_t>(v)]);
    const double l2 = (pos(v) - pos(u)).squaredNorm();
    const double e = std::max(0.0, q.error(pos(v))) + options.edge_length_weight * l2 * l2;
    heap.push({static_cast<float>(e), u, v, stamp[static_cast<std::size_t>(u)], stamp[static_cast<std::size_t>(v)]});
  };
  for (int f = 0; f < nf; ++f) {
    if (!alive[static_cast<std::size_t>(f)]) continue;
    const auto& t = F[static_cast<std::size_t>(f)];
    for (int k = 0; k < 3; ++k) {
      const int a = t[static_cast<std::size_t>(k)], b = t[static_cast<std::size_t>((k + 1) % 3)];
      push(a, b);  // the reverse half-edge comes from the neighbouring face …
      int first = -1, count = 0;
      faces_on_edge(a, b, &first, &count);
      if (count == 1) push(b, a);  // … except on a boundary
    }
  }

  std::vector<int> nu, nvv, common, scratch;
  auto neighbours = [&](int a, std::vector<int>& out_n) {
    out_n.clear();
    for (int f : vf[static_cast<std::size_t>(a)])
      for (int c : F[static_cast<std::size_t>(f)])
        if (c != a) out_n.push_back(c);
    std::sort(out_n.begin(), out_n.end());
    out_n.erase(std::unique(out_n.begin(), out_n.end()), out_n.end());
  };
  auto on_boundary = [&](int a) {  // some edge at a has exactly one face
    neighbours(a, scratch);
    for (int b : scratch) {
      int first = -1, count = 0;
      faces_on_edge(a, b, &first, &count);
      if (count == 1) return true;
    }
    return false;
  };

  const int to_remove = remaining - target_vertices;
  while (remaining > target_vertices && !heap.empty()) {
    if (options.progress && (out.collapses & 4095) == 4095 && !options.progress(static_cast<double>(out.collapses) / to_remove))
      throw Error(ErrorKind::Cancelled, "simplification cancelled");
    const Candidate c = heap.top();
    heap.pop();
    const int u = c.u, v = c.v;
    if (into[static_cast<std::size_t>(u)] >= 0 || into[static_cast<std::size_t>(v)] >= 0) continue;
    if (c.su != stamp[static_cast<std::size_t>(u)] || c.sv != stamp[static_cast<std::size_t>(v)]) continue;
    // Faces on the edge (1: boundary, 2: interior; 0: gone; more: non-manifold).
    common.clear();
    for (int f : vf[static_cast<std::size_t>(u)]) {
      const auto& t = F[static_cast<std::size_t>(f)];
      if (t[0] == v || t[1] == v || t[2] == v) common.push_back(f);
    }
    if (common.empty() || common.size() > 2) continue;
    // Link condition: the common neighbours of u and v are exactly the faces' third corners.
    neighbours(u, nu);
    neighbours(v, nvv);
    std::size_t shared = 0;
    for (std::size_t i = 0, j = 0; i < nu.size() && j < nvv.size();) {
      if (nu[i] < nvv[j]) ++i;
      else if (nvv[j] < nu[i]) ++j;
      else ++shared, ++i, ++j;
    }
    if (shared != common.size()) continue;
    if (common.size() == 2 && on_boundary(u)) continue;  // would pinch the boundary at u
    // The faces that move with u must not turn over or collapse.
    const Eigen::Vector3d pv = pos(v);
    bool ok = true;
    for (int f : vf[static_cast<std::size_t>(u)]) {
      const auto& t = F[static_cast<std::size_t>(f)];
      if (t[0] == v || t[1] == v || t[2] == v) continue;
      Eigen::Vector3d p[3], q[3];
      for (int k = 0; k < 3; ++k) p[k] = pos(t[static_cast<std::size_t>(k)]), q[k] = t[static_cast<std::size_t>(k)] == u ? pv : p[k];
      const Eigen::Vector3d n0 = (p[1] - p[0]).cross(p[2] - p[0]), n1 = (q[1] - q[0]).cross(q[2] - q[0]);
      const double l0 = n0.norm(), l1 = n1.norm();
      const double scale = std::max({(q[1] - q[0]).squaredNorm(), (q[2] - q[0]).squaredNorm(), (q[2] - q[1]).squaredNorm()});
      const double scale0 = std::max({(p[1] - p[0]).squaredNorm(), (p[2] - p[0]).squaredNorm(), (p[2] - p[1]).squaredNorm()});
      // Shape quality 2·area / (longest edge)² (sin 60° for an equilateral triangle, ~ the
      // smallest angle for a sliver) must not fall below min_quality, unless the face was
      // already worse and does not get worse: slivers make the cotan Laplacian so badly
      // conditioned that its shifted factorization fails (a midpoint-subdivided TOSCA cat,
      // 111k vertices simplified to 50k, left an angle of 3e-5°).
      const double quality = l1 / scale, quality0 = scale0 > 0 ? l0 / scale0 : 0.0;
      if (!(l1 > 1e-12 * scale) || quality < std::min(options.min_quality, quality0) ||
          n0.dot(n1) < options.min_normal_cos * l0 * l1) {
        ok = false;
        break;
      }
    }
    if (!ok) continue;
    // Collapse: the edge's faces go, u's other faces move to v.
    for (int f : common) {
      alive[static_cast<std::size_t>(f)] = 0;
      for (int k : F[static_cast<std::size_t>(f)]) {
        if (k == u) continue;
        auto& l = vf[static_cast<std::size_t>(k)];
        l.erase(std::remove(l.begin(), l.end(), f), l.end());
      }
    }
    for (int f : vf[static_cast<std::size_t>(u)]) {
      if (!alive[static_cast<std::size_t>(f)]) continue;
      for (int& k : F[static_cast<std::size_t>(f)])
        if (k == u) k = v;
      vf[static_cast<std::size_t>(v)].push_back(f);
    }
    vf[static_cast<std::size_t>(u)].clear();
    vf[static_cast<std::size_t>(u)].shrink_to_fit();
    into[static_cast<std::size_t>(u)] = v;
    Q[static_cast<std::size_t>(v)].add(Q[static_cast<std::size_t>(u)]);
    ++stamp[static_cast<std::size_t>(v)];
    --remaining;
    ++out.collapses;
    for (int f : common)  // a third corner left without faces (cannot happen on a manifold)
      for (int k : F[static_cast<std::size_t>(f)])
        if (k != u && k != v && vf[static_cast<std::size_t>(k)].empty() && into[static_cast<std::size_t>(k)] < 0) into[static_cast<std::size_t>(k)] = v, --remaining;
    neighbours(v, nvv);
    for (int w : nvv) push(w, v), push(v, w);
  }
  if (out.collapses == 0) return finish_unchanged();

  // Compact: kept vertices in input order, faces re-indexed.
  std::vector<int> index(static_cast<std::size_t>(nv), -1);
  for (int v = 0; v < nv; ++v)
    if (into[static_cast<std::size_t>(v)] < 0 && !vf[static_cast<std::size_t>(v)].empty()) {
      index[static_cast<std::size_t>(v)] = static_cast<int>(out.to_input.size());
      out.to_input.push_back(v);
    }
  const Eigen::Index m = static_cast<Eigen::Index>(out.to_input.size());
  out.mesh.V.resize(m, 3);
  for (Eigen::Index i = 0; i < m; ++i) out.mesh.V.row(i) = mesh.V.row(out.to_input[static_cast<std::size_t>(i)]);
  int kept_faces = 0;
  for (int f = 0; f < nf; ++f) kept_faces += alive[static_cast<std::size_t>(f)];
  out.mesh.F.resize(kept_faces, 3);
  for (int f = 0, r = 0; f < nf; ++f) {
    if (!alive[static_cast<std::size_t>(f)]) continue;
    for (int k = 0; k < 3; ++k) out.mesh.F(r, k) = index[static_cast<std::size_t>(F[static_cast<std::size_t>(f)][static_cast<std::size_t>(k)])];
    ++r;
  }
  // Removed vertices: follow the collapses (with path compression) to the kept vertex whose
  // region absorbed them, then walk downhill over the simplified mesh's edges to the kept
  // vertex nearest in space (chains of collapses drift, most on flat regions; the walk stays on
  // the surface, so it does not jump across thin gaps as a plain nearest-point search would).
  std::vector<int> start(static_cast<std::size_t>(m) + 1, 0), adj;
  {
    std::vector<std::pair<int, int>> e;
    e.reserve(static_cast<std::size_t>(6 * kept_faces));
    for (Eigen::Index f = 0; f < out.mesh.F.rows(); ++f)
      for (int k = 0; k < 3; ++k) e.emplace_back(out.mesh.F(f, k), out.mesh.F(f, (k + 1) % 3)), e.emplace_back(out.mesh.F(f, (k + 1) % 3), out.mesh.F(f, k));
    std::sort(e.begin(), e.end());
    e.erase(std::unique(e.begin(), e.end()), e.end());
    for (const auto& [a, b] : e) ++start[static_cast<std::size_t>(a) + 1];
    for (Eigen::Index i = 0; i < m; ++i) start[static_cast<std::size_t>(i) + 1] += start[static_cast<std::size_t>(i)];
    adj.resize(e.size());
    for (std::size_t i = 0; i < e.size(); ++i) adj[i] = e[i].second;  // sorted by first: CSR order
  }
  out.from_input.assign(static_cast<std::size_t>(nv), -1);
  for (int v = 0; v < nv; ++v) {
    int r = v;
    while (into[static_cast<std::size_t>(r)] >= 0) r = into[static_cast<std::size_t>(r)];
    for (int x = v; into[static_cast<std::size_t>(x)] >= 0;) {
      const int nx = into[static_cast<std::size_t>(x)];
      into[static_cast<std::size_t>(x)] = r;
      x = nx;
    }
    int k = index[static_cast<std::size_t>(r)];
    if (k < 0 || r == v) {
      out.from_input[static_cast<std::size_t>(v)] = k;
      continue;
    }
    const Eigen::RowVector3d p = mesh.V.row(v);
    double d = (out.mesh.V.row(k) - p).squaredNorm();
    for (bool moved = true; moved;) {
      moved = false;
      for (int j = start[static_cast<std::size_t>(k)]; j < start[static_cast<std::size_t>(k) + 1]; ++j) {
        const int w = adj[static_cast<std::size_t>(j)];
        const double dw = (out.mesh.V.row(w) - p).squaredNorm();
        if (dw < d) d = dw, k = w, moved = true;
      }
    }
    out.from_input[static_cast<std::size_t>(v)] = k;
  }
  out.simplified = true;
  return out;
}

}  // namespace meshmatch
