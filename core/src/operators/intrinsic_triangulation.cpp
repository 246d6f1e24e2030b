#include <meshmatch/operators/intrinsic_triangulation.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <deque>
#include <string>

#include <meshmatch/util/error.h>

namespace meshmatch {

namespace {

inline int next_he(int h) { return h - h % 3 + (h % 3 + 1) % 3; }
inline int prev_he(int h) { return h - h % 3 + (h % 3 + 2) % 3; }

// Area from three side lengths (Kahan's stable Heron: sort a ≥ b ≥ c).
double heron(double a, double b, double c) {
  if (a < b) std::swap(a, b);
  if (a < c) std::swap(a, c);
  if (b < c) std::swap(b, c);
  const double p = (a + (b + c)) * (c - (a - b)) * (c + (a - b)) * (a + (b - c));
  return p > 0 ? 0.25 * std::sqrt(p) : 0.0;
}

// Cotangent of the angle opposite side a in a triangle with sides a, b, c.
double cotan_opposite(double a, double b, double c) {
  const double A = heron(a, b, c);
  const double num = b * b + c * c - a * a;
  if (!(A > 0)) return num >= 0 ? 1e300 : -1e300;
  return num / (4.0 * A);
}

// Position of the apex of a triangle over the base (0,0)–(L,0), at distance q from the
// origin and r from (L,0), on the +y side.
Eigen::Vector2d apex(double L, double q, double r) {
  const double x = (L * L + q * q - r * r) / (2.0 * L);
  return {x, std::sqrt(std::max(0.0, q * q - x * x))};
}

bool triangle_ok(double a, double b, double c) { return a + b > c && b + c > a && c + a > b && heron(a, b, c) > 0; }

struct EdgeKey {
  std::uint64_t key;
  int face;   // input face
  int corner; // halfedge corner in the input face
};

}  // namespace

double IntrinsicTriangulation::face_area(int f) const {
  const std::size_t h = static_cast<std::size_t>(3 * f);
  return heron(length[h], length[h + 1], length[h + 2]);
}

double IntrinsicTriangulation::opposite_cotan(int h) const {
  return cotan_opposite(length[static_cast<std::size_t>(h)], length[static_cast<std::size_t>(next_he(h))],
                        length[static_cast<std::size_t>(prev_he(h))]);
}

std::array<Eigen::Vector2d, 3> IntrinsicTriangulation::layout(int f) const {
  const std::size_t h = static_cast<std::size_t>(3 * f);
  const double l01 = length[h], l12 = length[h + 1], l20 = length[h + 2];
  return {Eigen::Vector2d(0, 0), Eigen::Vector2d(l01, 0), apex(l01, l20, l12)};
}

IntrinsicTriangulation intrinsic_delaunay_triangulation(const Mesh& mesh, const IntrinsicTriangulationOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  const int nf = static_cast<int>(mesh.F.rows()), nv = static_cast<int>(mesh.V.rows());
  if (nf == 0) throw Error(ErrorKind::InvalidMesh, "intrinsic Laplacian: the mesh has no faces");
  for (int f = 0; f < nf; ++f)
    for (int c = 0; c < 3; ++c)
      if (mesh.F(f, c) < 0 || mesh.F(f, c) >= nv)
        throw Error(ErrorKind::InvalidMesh, "intrinsic Laplacian: face " + std::to_string(f) + " has a vertex index out of range");

  // 1. Group the input halfedges by undirected edge.
  std::vector<EdgeKey> keys;
  keys.reserve(static_cast<std::size_t>(3 * nf));
  for (int f = 0; f < nf; ++f)
    for (int c = 0; c < 3; ++c) {
      const std::uint32_t a = static_cast<std::uint32_t>(mesh.F(f, c)), b = static_cast<std::uint32_t>(mesh.F(f, (c + 1) % 3));
      keys.push_back({(static_cast<std::uint64_t>(std::min(a, b)) << 32) | std::max(a, b), f, c});
    }
  std::sort(keys.begin(), keys.end(), [](const EdgeKey& x, const EdgeKey& y) {
    return x.key != y.key ? x.key < y.key : (x.face != y.face ? x.face < y.face : x.corner < y.corner);
  });
  bool need_cover = options.force_tufted_cover;
  for (std::size_t i = 0; i < keys.size() && !need_cover;) {
    std::size_t j = i;
    while (j < keys.size() && keys[j].key == keys[i].key) ++j;
    if (j - i != 2) need_cover = true;  // a boundary (1 face) or non-manifold (≥ 3) edge
    if (j - i == 2 && mesh.F(keys[i].face, keys[i].corner) == mesh.F(keys[i + 1].face, keys[i + 1].corner))
      need_cover = true;  // two faces run along the edge in the same direction
    if (mesh.F(keys[i].face, keys[i].corner) == mesh.F(keys[i].face, (keys[i].corner + 1) % 3))
      need_cover = true;  // a face with a repeated vertex: only the cover glues it consistently
    i = j;
  }

  IntrinsicTriangulation T;
  T.num_vertices = nv;
  T.boundary_vertex.assign(static_cast<std::size_t>(nv), 0);
  for (std::size_t i = 0; i < keys.size();) {
    std::size_t j = i;
    while (j < keys.size() && keys[j].key == keys[i].key) ++j;
    if (j - i == 1)
      T.boundary_vertex[static_cast<std::size_t>(keys[i].key >> 32)] = T.boundary_vertex[static_cast<std::size_t>(keys[i].key & 0xffffffffu)] = 1;
    i = j;
  }
  T.tufted = need_cover;
  const int nt = need_cover ? 2 * nf : nf;
  T.face_weight = need_cover ? 0.5 : 1.0;
  T.faces.resize(static_cast<std::size_t>(nt));
  T.twin.assign(static_cast<std::size_t>(3 * nt), -1);
  T.length.resize(static_cast<std::size_t>(3 * nt));
  for (int f = 0; f < nf; ++f) {
    T.faces[static_cast<std::size_t>(f)] = {mesh.F(f, 0), mesh.F(f, 1), mesh.F(f, 2)};
    if (need_cover) T.faces[static_cast<std::size_t>(nf + f)] = {mesh.F(f, 0), mesh.F(f, 2), mesh.F(f, 1)};
  }
  // Input halfedge (f, c) of the front face, and its reverse on the back face F+f.
  auto front = [](int f, int c) { return 3 * f + c; };
  auto back = [nf](int f, int c) { return 3 * (nf + f) + (2 - c); };

  double total = 0;
  for (int f = 0; f < nf; ++f)
    for (int c = 0; c < 3; ++c) {
      const double l = (mesh.V.row(mesh.F(f, (c + 1) % 3)) - mesh.V.row(mesh.F(f, c))).norm();
      if (!std::isfinite(l))
        throw Error(ErrorKind::InvalidMesh, "intrinsic Laplacian: face " + std::to_string(f) + " has an edge of non-finite length");
      T.length[static_cast<std::size_t>(front(f, c))] = l;
      if (need_cover) T.length[static_cast<std::size_t>(back(f, c))] = l;
      total += l;
    }
  const double mean_edge = total / (3.0 * nf);
  if (!(mean_edge > 0) || !std::isfinite(mean_edge))
    throw Error(ErrorKind::InvalidMesh, "intrinsic Laplacian: the mesh has no extent (every edge has length 0)");

  // 2. Gluing.
  for (std::size_t i = 0; i < keys.size();) {
    std::size_t j = i;
    while (j < keys.size() && keys[j].key == keys[i].key) ++j;
    const std::size_t k = j - i;
    if (!need_cover) {
      if (k == 2) {
        const int h0 = front(keys[i].face, keys[i].corner), h1 = front(keys[i + 1].face, keys[i + 1].corner);
        T.twin[static_cast<std::size_t>(h0)] = h1;
        T.twin[static_cast<std::size_t>(h1)] = h0;
      }
      i = j;
      continue;
    }
    // Tufted cover: sort the faces by their angle about the edge a→b (a the smaller id) and
    // glue, in each gap between angular neighbours, the two sides that face the gap. A face
    // holding a→b faces increasing angles with its front, one holding b→a with its back.
    const int a = static_cast<int>(keys[i].key >> 32), b = static_cast<int>(keys[i].key & 0xffffffffu);
    const Eigen::Vector3d pa = mesh.V.row(a).transpose(), pb = mesh.V.row(b).transpose();
    Eigen::Vector3d d = pb - pa;
    const double dn = d.norm();
    d = dn > 0 ? Eigen::Vector3d(d / dn) : Eigen::Vector3d::UnitX();
    struct Side {
      double angle;
      int face, corner;
      bool forward;  // the face holds a→b
    };
    std::vector<Side> sides;
    Eigen::Vector3d u = Eigen::Vector3d::Zero();
    for (std::size_t q = i; q < j; ++q) {
      const int f = keys[q].face, c = keys[q].corner;
      const Eigen::Vector3d pc = mesh.V.row(mesh.F(f, (c + 2) % 3)).transpose();
      Eigen::Vector3d w = pc - pa;
      w -= w.dot(d) * d;
      if (u.squaredNorm() == 0 && w.squaredNorm() > 0) u = w.normalized();
      sides.push_back({0.0, f, c, mesh.F(f, c) == a});
    }
    if (u.squaredNorm() == 0) u = d.unitOrthogonal();
    const Eigen::Vector3d v = d.cross(u);
    for (std::size_t q = 0; q < sides.size(); ++q) {
      const int f = sides[q].face, c = sides[q].corner;
      const Eigen::Vector3d pc = mesh.V.row(mesh.F(f, (c + 2) % 3)).transpose();
      const Eigen::Vector3d w = pc - pa;
      sides[q].angle = std::atan2(w.dot(v), w.dot(u));
    }
    std::stable_sort(sides.begin(), sides.end(), [](const Side& x, const Side& y) { return x.angle < y.angle; });
    for (std::size_t q = 0; q < k; ++q) {
      const Side& s0 = sides[q];
      const Side& s1 = sides[(q + 1) % k];
      const int up = s0.forward ? front(s0.face, s0.corner) : back(s0.face, s0.corner);    // runs a→b
      const int down = s1.forward ? back(s1.face, s1.corner) : front(s1.face, s1.corner);  // runs b→a
      T.twin[static_cast<std::size_t>(up)] = down;
      T.twin[static_cast<std::size_t>(down)] = up;
    }
    i = j;
  }

  // 3. Mollification (Sharp & Crane 2020 §4.5): ε = max over corners of δ − (l_j + l_k − l_i).
  if (options.mollify > 0) {
    const double delta = options.mollify * mean_edge;
    double eps = 0;
    for (int f = 0; f < nt; ++f) {
      const std::size_t h = static_cast<std::size_t>(3 * f);
      const double l0 = T.length[h], l1 = T.length[h + 1], l2 = T.length[h + 2];
      eps = std::max({eps, delta - (l1 + l2 - l0), delta - (l2 + l0 - l1), delta - (l0 + l1 - l2)});
    }
    if (eps > 0) {
      for (double& l : T.length) l += eps;
      T.mollified_by = eps;
    }
  }
  for (int f = 0; f < nt; ++f) {
    const std::size_t h = static_cast<std::size_t>(3 * f);
    if (!triangle_ok(T.length[h], T.length[h + 1], T.length[h + 2]))
      throw Error(ErrorKind::InvalidMesh, "intrinsic Laplacian: face " + std::to_string(f % nf) +
                                              " is degenerate (zero area; mollification is off)");
  }

  // 4. Flip to Delaunay (Bobenko & Springborn 2007, Algorithm "flip"): a queue of edges;
  // an edge with cot α + cot β < 0 is flipped and its four outer edges are queued again.
  auto is_delaunay = [&](int h) {
    const int t = T.twin[static_cast<std::size_t>(h)];
    if (t < 0) return true;
    const double s = T.opposite_cotan(h) + T.opposite_cotan(t);
    return s >= -1e-12;
  };
  std::vector<char> queued(T.twin.size(), 0);
  std::deque<int> queue;
  for (int h = 0; h < 3 * nt; ++h) {
    const int t = T.twin[static_cast<std::size_t>(h)];
    if (t >= 0 && h < t) {
      queue.push_back(h);
      queued[static_cast<std::size_t>(h)] = queued[static_cast<std::size_t>(t)] = 1;
    }
  }
  const long long max_flips = static_cast<long long>(options.max_flips_per_edge) * (3LL * nt / 2 + 1);
  auto push = [&](int h) {
    const int t = T.twin[static_cast<std::size_t>(h)];
    if (t < 0 || queued[static_cast<std::size_t>(h)]) return;
    queued[static_cast<std::size_t>(h)] = queued[static_cast<std::size_t>(t)] = 1;
    queue.push_back(h);
  };
  for (int pass = 0;; ++pass) {
  if (T.flips >= max_flips) break;
  if (queue.empty()) {
    // The queue flags follow halfedge slots, which flips reuse: rescan once in a while so
    // that no non-Delaunay edge is missed (a few passes at most; usually none is found).
    if (pass > 4) break;
    for (int h = 0; h < 3 * nt; ++h) {
      const int t = T.twin[static_cast<std::size_t>(h)];
      if (t >= 0 && h < t && h / 3 != t / 3 && !is_delaunay(h)) queue.push_back(h);
    }
    if (queue.empty()) break;
  }
  while (!queue.empty()) {
    const int h = queue.front();
    queue.pop_front();
    const int t = T.twin[static_cast<std::size_t>(h)];
    queued[static_cast<std::size_t>(h)] = 0;
    if (t >= 0) queued[static_cast<std::size_t>(t)] = 0;
    if (t < 0 || is_delaunay(h)) continue;
    const int f0 = h / 3, f1 = t / 3;
    if (f0 == f1) continue;  // an edge glued to its own face cannot be flipped
    if (T.flips >= max_flips) break;
    // f0 = (a, b, c) with h = a→b, f1 = (b, a, d) with t = b→a.
    const int h1 = next_he(h), h2 = prev_he(h), t1 = next_he(t), t2 = prev_he(t);
    const int va = T.faces[static_cast<std::size_t>(f0)][static_cast<std::size_t>(h % 3)];
    const int vb = T.faces[static_cast<std::size_t>(f0)][static_cast<std::size_t>(h1 % 3)];
    const int vc = T.faces[static_cast<std::size_t>(f0)][static_cast<std::size_t>(h2 % 3)];
    const int vd = T.faces[static_cast<std::size_t>(f1)][static_cast<std::size_t>(t2 % 3)];
    const double lab = T.length[static_cast<std::size_t>(h)];
    const double lbc = T.length[static_cast<std::size_t>(h1)], lca = T.length[static_cast<std::size_t>(h2)];
    const double lad = T.length[static_cast<std::size_t>(t1)], ldb = T.length[static_cast<std::size_t>(t2)];
    // Lay the diamond out: a = (0,0), b = (lab,0), c above (left of a→b), d below.
    const Eigen::Vector2d pc = apex(lab, lca, lbc);
    Eigen::Vector2d pd = apex(lab, lad, ldb);
    pd.y() = -pd.y();
    const double lcd = (pc - pd).norm();
    if (!(triangle_ok(lcd, lca, lad) && triangle_ok(lcd, ldb, lbc))) continue;  // not flippable numerically
    // New f0 = (d, c, a): d→c, c→a (old h2), a→d (old t1); new f1 = (c, d, b): c→d, d→b (old t2), b→c (old h1).
    const int outer_old[4] = {h2, t1, t2, h1};
    const int outer_new[4] = {3 * f0 + 1, 3 * f0 + 2, 3 * f1 + 1, 3 * f1 + 2};
    const double outer_len[4] = {lca, lad, ldb, lbc};
    int outer_twin[4];
    for (int q = 0; q < 4; ++q) {
      int x = T.twin[static_cast<std::size_t>(outer_old[q])];
      for (int r = 0; r < 4; ++r)
        if (x == outer_old[r]) {
          x = outer_new[r];
          break;
        }
      outer_twin[q] = x;
    }
    T.faces[static_cast<std::size_t>(f0)] = {vd, vc, va};
    T.faces[static_cast<std::size_t>(f1)] = {vc, vd, vb};
    const int n0 = 3 * f0, n1 = 3 * f1;
    T.twin[static_cast<std::size_t>(n0)] = n1;
    T.twin[static_cast<std::size_t>(n1)] = n0;
    T.length[static_cast<std::size_t>(n0)] = T.length[static_cast<std::size_t>(n1)] = lcd;
    for (int q = 0; q < 4; ++q) {
      const int hn = outer_new[q];
      T.length[static_cast<std::size_t>(hn)] = outer_len[q];
      T.twin[static_cast<std::size_t>(hn)] = outer_twin[q];
      if (outer_twin[q] >= 0) T.twin[static_cast<std::size_t>(outer_twin[q])] = hn;
    }
    // The queue flags moved with the halfedges: recompute for the six touched halfedges.
    for (int hn : {n0, n0 + 1, n0 + 2, n1, n1 + 1, n1 + 2}) queued[static_cast<std::size_t>(hn)] = 0;
    T.flips++;
    for (int q = 0; q < 4; ++q) push(outer_new[q]);
  }
  }
  // Whatever the guard left (queued or not) is counted.
  for (int h = 0; h < 3 * nt; ++h) {
    const int t = T.twin[static_cast<std::size_t>(h)];
    if (t >= 0 && h < t && !is_delaunay(h) && h / 3 != t / 3) T.non_delaunay++;
  }
  T.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return T;
}

Laplacian intrinsic_laplacian(const IntrinsicTriangulation& T) {
  const auto t0 = std::chrono::steady_clock::now();
  const int n = T.num_vertices, nt = T.num_faces();
  Laplacian L;
  L.info.kind = LaplacianKind::Intrinsic;
  L.info.flips = T.flips;
  L.info.tufted = T.tufted;
  L.info.mollified_by = T.mollified_by;
  L.W = Eigen::VectorXd::Zero(n);
  std::vector<Eigen::Triplet<double>> tc;
  tc.reserve(static_cast<std::size_t>(nt) * 12);
  const double fw = T.face_weight;
  for (int f = 0; f < nt; ++f) {
    const double area = T.face_area(f);
    if (!(area > 0) || !std::isfinite(area)) {
      L.zero_area_faces++;
      continue;
    }
    for (int c = 0; c < 3; ++c) {
      const int h = 3 * f + c;
      const int i = T.faces[static_cast<std::size_t>(f)][static_cast<std::size_t>(c)];
      const int j = T.faces[static_cast<std::size_t>(f)][static_cast<std::size_t>((c + 1) % 3)];
      L.W[i] += fw * area / 3.0;  // Eq. 2.19 on the intrinsic faces
      if (i == j) continue;       // a loop edge: its weight cancels on the diagonal
      double cot = T.opposite_cotan(h);
      if (!std::isfinite(cot)) throw Error(ErrorKind::InvalidMesh, "intrinsic Laplacian: a non-finite cotangent");
      const double w = 0.5 * fw * cot;
      tc.emplace_back(i, j, -w);
      tc.emplace_back(j, i, -w);
      tc.emplace_back(i, i, w);
      tc.emplace_back(j, j, w);
    }
  }
  if (L.zero_area_faces == static_cast<std::size_t>(nt))
    throw Error(ErrorKind::InvalidMesh, "intrinsic Laplacian: every face has zero area");
  L.C.resize(n, n);
  L.C.setFromTriplets(tc.begin(), tc.end());
  L.C.makeCompressed();
  L.info.seconds = T.seconds + std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return L;
}

}  // namespace meshmatch
