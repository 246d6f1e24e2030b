#include <meshmatch/mesh/point_cloud_mesh.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <nanoflann.hpp>
#include <queue>
#include <string>
#include <tuple>
#include <cstdint>
#include <limits>
#include <vector>

#include <meshmatch/util/error.h>
#include <meshmatch/util/union_find.h>

namespace meshmatch {

namespace {

struct Vote {
  std::array<int, 3> key;      // sorted corners
  std::array<int, 3> ordered;  // (i, a, b), counter-clockwise about n_i
};

double cross2(const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}

// Andrew's monotone chain: indices into pts of the convex hull, counter-clockwise, without
// collinear points.
std::vector<int> convex_hull(const std::vector<Eigen::Vector2d>& pts) {
  std::vector<int> order(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) order[i] = static_cast<int>(i);
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    return pts[a].x() < pts[b].x() || (pts[a].x() == pts[b].x() && pts[a].y() < pts[b].y());
  });
  if (order.size() < 3) return order;
  std::vector<int> h(2 * order.size());
  std::size_t k = 0;
  for (int i : order) {
    while (k >= 2 && cross2(pts[h[k - 2]], pts[h[k - 1]], pts[i]) <= 0) --k;
    h[k++] = i;
  }
  for (std::size_t j = order.size() - 1, t = k + 1; j-- > 0;) {
    const int i = order[j];
    while (k >= t && cross2(pts[h[k - 2]], pts[h[k - 1]], pts[i]) <= 0) --k;
    h[k++] = i;
  }
  h.resize(k - 1);
  return h;
}

}  // namespace

PointCloudMeshResult point_cloud_mesh(const Vertices& P, const PointCloudMeshOptions& o) { return point_cloud_mesh(P, Vertices(), o); }

PointCloudMeshResult point_cloud_mesh(const Vertices& P, const Vertices& given_normals, const PointCloudMeshOptions& o) {
  if (o.neighbours < 4 || o.neighbours > 64) throw Error(ErrorKind::Usage, "point cloud mesh: neighbours must be in [4, 64]");
  if (o.min_votes < 1 || o.min_votes > 3) throw Error(ErrorKind::Usage, "point cloud mesh: min_votes must be 1, 2 or 3");
  if (!(o.max_tilt_degrees > 0 && o.max_tilt_degrees <= 90)) throw Error(ErrorKind::Usage, "point cloud mesh: max_tilt_degrees must be in (0, 90]");
  if (!(o.max_normal_angle_degrees > 0 && o.max_normal_angle_degrees <= 180))
    throw Error(ErrorKind::Usage, "point cloud mesh: max_normal_angle_degrees must be in (0, 180]");
  const int n = static_cast<int>(P.rows());
  const int k = o.neighbours;
  if (n < k + 1) throw Error(ErrorKind::InvalidMesh, "a point cloud needs at least " + std::to_string(k + 1) + " points, got " + std::to_string(n));
  for (int i = 0; i < n; ++i)
    if (!P.row(i).allFinite()) throw Error(ErrorKind::InvalidMesh, "point " + std::to_string(i) + " has a non-finite coordinate");
  const double diag = (P.colwise().maxCoeff() - P.colwise().minCoeff()).norm();
  if (!(diag > 0)) throw Error(ErrorKind::InvalidMesh, "the point cloud has no extent (all points coincide)");
  const double tiny = 1e-9 * diag;

  // 1. Normals: the given ones (unit length; here), else PCA (below, from the neighbours).
  const bool given = given_normals.rows() > 0;
  if (given && given_normals.rows() != n)
    throw Error(ErrorKind::Usage, "point cloud mesh: " + std::to_string(given_normals.rows()) + " normals for " + std::to_string(n) + " points");
  std::vector<Eigen::Vector3d> normal(static_cast<std::size_t>(n));
  if (given)
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector3d g = given_normals.row(i).transpose();
      const double len = g.norm();
      if (!std::isfinite(len) || !(len > 0))
        throw Error(ErrorKind::InvalidMesh, "normal " + std::to_string(i) + " of the point cloud is zero or not finite");
      normal[static_cast<std::size_t>(i)] = g / len;
    }
  const double min_normal_dot = !given || o.max_normal_angle_degrees >= 180 ? -2.0 : std::cos(o.max_normal_angle_degrees * M_PI / 180.0);
  auto compatible = [&](int i, int q) { return normal[static_cast<std::size_t>(i)].dot(normal[static_cast<std::size_t>(q)]) >= min_normal_dot; };

  // k nearest neighbours (without the point itself). With given normals: the k nearest of
  // those whose normal is compatible (max_normal_angle_degrees) among the 4k nearest, then
  // the other ones: near a second sheet half of the plain k nearest can lie on it.
  using Tree = nanoflann::KDTreeEigenMatrixAdaptor<Vertices, 3, nanoflann::metric_L2, true>;
  Tree tree(3, std::cref(P), 10);
  std::vector<int> knn(static_cast<std::size_t>(n) * k);
  {
    const int wide = given && min_normal_dot > -2 ? std::min(n, 4 * k + 1) : k + 1;
    std::vector<Eigen::Index> idx(static_cast<std::size_t>(wide));
    std::vector<double> d2(static_cast<std::size_t>(wide));
    std::vector<int> rest;
    for (int i = 0; i < n; ++i) {
      tree.query(P.row(i).data(), static_cast<std::size_t>(wide), idx.data(), d2.data());
      int c = 0;
      rest.clear();
      for (std::size_t j = 0; j < idx.size(); ++j) {
        const int q = static_cast<int>(idx[j]);
        if (q == i) continue;
        if (compatible(i, q)) {
          if (c < k) knn[static_cast<std::size_t>(i) * k + c++] = q;
        } else {
          rest.push_back(q);
        }
      }
      for (std::size_t j = 0; j < rest.size() && c < k; ++j) knn[static_cast<std::size_t>(i) * k + c++] = rest[j];
      for (; c < k; ++c) knn[static_cast<std::size_t>(i) * k + c] = i;  // (only with duplicates of i)
    }
  }
  auto nb = [&](int i, int j) { return knn[static_cast<std::size_t>(i) * k + j]; };

  // PCA normals: the smallest principal axis of the point and its neighbours.
  for (int i = 0; i < n && !given; ++i) {
    Eigen::Vector3d mean = P.row(i).transpose();
    for (int j = 0; j < k; ++j) mean += P.row(nb(i, j)).transpose();
    mean /= k + 1;
    Eigen::Matrix3d cov = (P.row(i).transpose() - mean) * (P.row(i).transpose() - mean).transpose();
    for (int j = 0; j < k; ++j) {
      const Eigen::Vector3d d = P.row(nb(i, j)).transpose() - mean;
      cov += d * d.transpose();
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
    normal[static_cast<std::size_t>(i)] = es.eigenvectors().col(0);  // smallest eigenvalue
  }

  // Orientation: maximal spanning tree of the weights below on the symmetrized kNN graph (Prim),
  // seeded in every part at its highest point with the normal pointing up.
  std::vector<std::vector<int>> adj(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < k; ++j) {
      const int q = nb(i, j);
      if (q == i) continue;
      adj[static_cast<std::size_t>(i)].push_back(q);
      adj[static_cast<std::size_t>(q)].push_back(i);
    }
  PointCloudMeshResult result;
  {
    std::vector<char> done(static_cast<std::size_t>(n), 0);
    std::vector<int> part(static_cast<std::size_t>(n), -1);
    // Parts first (so each can be seeded at its highest point).
    int parts = 0;
    std::vector<int> stack;
    std::vector<int> seed;
    for (int s = 0; s < n; ++s) {
      if (part[static_cast<std::size_t>(s)] >= 0) continue;
      int top = s;
      part[static_cast<std::size_t>(s)] = parts;
      stack.push_back(s);
      while (!stack.empty()) {
        const int v = stack.back();
        stack.pop_back();
        if (P(v, 2) > P(top, 2)) top = v;
        for (int w : adj[static_cast<std::size_t>(v)])
          if (part[static_cast<std::size_t>(w)] < 0) part[static_cast<std::size_t>(w)] = parts, stack.push_back(w);
      }
      seed.push_back(top);
      ++parts;
    }
    result.normal_parts = parts;
    using Item = std::pair<double, std::pair<int, int>>;  // (weight, (from, to))
    // |n_a · n_b|, less where b lies across the surface from a rather than along it (the edge
    // off both tangent planes: the other side of a thin tail or finger, whose normals are as
    // parallel as a neighbour's but point the other way). Measured on 5000 samples of TOSCA
    // shapes, vertices whose mesh normal ends up on the wrong side: cat2 8.8 % → 6.0 %,
    // victoria1 18 % → 5.2 %, michael1 4.9 % → 3.4 % (|n_a · n_b| alone → this).
    auto weight = [&](int a, int b) {
      const Eigen::Vector3d& na = normal[static_cast<std::size_t>(a)];
      const Eigen::Vector3d& nb2 = normal[static_cast<std::size_t>(b)];
      const double w = std::abs(na.dot(nb2));
      const Eigen::Vector3d e = (P.row(b) - P.row(a)).transpose();
      const double len = e.norm();
      if (!(len > tiny)) return w;
      return w * (1 - std::max(std::abs(na.dot(e)), std::abs(nb2.dot(e))) / len);
    };
    std::priority_queue<Item> heap;
    for (int top : seed) {
      if (given) break;  // (given normals are oriented already: parts counted, nothing propagated)
      if (normal[static_cast<std::size_t>(top)].z() < 0) normal[static_cast<std::size_t>(top)] = -normal[static_cast<std::size_t>(top)];
      done[static_cast<std::size_t>(top)] = 1;
      for (int w : adj[static_cast<std::size_t>(top)])
        heap.push({weight(top, w), {top, w}});
      while (!heap.empty()) {
        const auto [from, to] = heap.top().second;
        heap.pop();
        if (done[static_cast<std::size_t>(to)]) continue;
        done[static_cast<std::size_t>(to)] = 1;
        if (normal[static_cast<std::size_t>(from)].dot(normal[static_cast<std::size_t>(to)]) < 0) normal[static_cast<std::size_t>(to)] = -normal[static_cast<std::size_t>(to)];
        for (int w : adj[static_cast<std::size_t>(to)])
          if (!done[static_cast<std::size_t>(w)])
            heap.push({weight(to, w), {to, w}});
      }
    }
  }

  // 2. Umbrellas: Delaunay neighbours of i in its tangent plane, via inversion and a hull.
  const double max_tilt = std::tan(o.max_tilt_degrees * M_PI / 180.0);
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<Vote> votes;
  votes.reserve(static_cast<std::size_t>(n) * 7);
  std::vector<Eigen::Vector2d> inv;
  std::vector<int> who;
  // Adds the umbrella triangles of point i (neighbours tilted by more than `tilt` left out);
  // returns how many.
  auto umbrella = [&](int i, double tilt, double normal_dot) {
    const Eigen::Vector3d ni = normal[static_cast<std::size_t>(i)];
    const Eigen::Vector3d u = ni.unitOrthogonal(), v = ni.cross(u);
    inv.clear();
    who.clear();
    for (int j = 0; j < k; ++j) {
      const int q = nb(i, j);
      const Eigen::Vector3d d = P.row(q).transpose() - P.row(i).transpose();
      const Eigen::Vector2d t(d.dot(u), d.dot(v));
      const double tl = t.norm();
      if (!(tl > tiny) || std::abs(d.dot(ni)) > tilt * tl) continue;
      if (ni.dot(normal[static_cast<std::size_t>(q)]) < normal_dot) continue;
      inv.push_back(t / (tl * tl));
      who.push_back(q);
    }
    if (inv.size() < 2) return 0;
    const std::vector<int> hull = convex_hull(inv);
    if (hull.size() < 2) return 0;
    const Eigen::Vector2d origin(0, 0);
    int added = 0;
    for (std::size_t h = 0; h < hull.size(); ++h) {
      const int a = hull[h], b = hull[(h + 1) % hull.size()];
      if (hull.size() == 2 && h == 1) break;
      // The origin on the inner (left) side of a → b: (i, a, b) is a Delaunay triangle.
      // (cross2(a', b', 0) = a' × b'; below 1e-9 of |a'||b'| the triangle is degenerate.)
      if (cross2(inv[static_cast<std::size_t>(a)], inv[static_cast<std::size_t>(b)], origin) <=
          1e-9 * inv[static_cast<std::size_t>(a)].norm() * inv[static_cast<std::size_t>(b)].norm())
        continue;
      const int A = who[static_cast<std::size_t>(a)], B = who[static_cast<std::size_t>(b)];
      if (A == B) continue;
      Vote vt;
      vt.ordered = {i, A, B};
      vt.key = vt.ordered;
      std::sort(vt.key.begin(), vt.key.end());
      votes.push_back(vt);
      ++added;
    }
    return added;
  };
  for (int i = 0; i < n; ++i)
    if (umbrella(i, max_tilt, min_normal_dot) == 0 && umbrella(i, inf, min_normal_dot) == 0) umbrella(i, inf, -2.0);  // (all left out: keep them)

  // 3. Votes per distinct triangle, then a greedy selection: most votes first (then the
  // shortest longest edge), a triangle being accepted when at each of its corners it covers an
  // angular sector (about that corner's normal) that is counter-clockwise, below π, and does not
  // overlap the sectors of the triangles accepted there before. This keeps the mesh an
  // embedded fan around every point where the umbrellas disagree.
  std::sort(votes.begin(), votes.end(), [](const Vote& x, const Vote& y) { return x.key < y.key; });
  struct Candidate {
    std::array<int, 3> ordered;
    int votes;
    double longest;
  };
  std::vector<Candidate> cand;
  for (std::size_t s = 0; s < votes.size();) {
    std::size_t e = s + 1;
    while (e < votes.size() && votes[e].key == votes[s].key) ++e;
    const int count = static_cast<int>(e - s);  // (a point votes at most once per triangle)
    ++result.candidate_triangles;
    if (count >= 3) ++result.votes3;
    const auto& t = votes[s].ordered;
    double longest = 0;
    for (int c = 0; c < 3; ++c) longest = std::max(longest, (P.row(t[c]) - P.row(t[(c + 1) % 3])).norm());
    if (count >= o.min_votes) cand.push_back({t, count, longest});
    s = e;
  }
  std::sort(cand.begin(), cand.end(), [](const Candidate& x, const Candidate& y) {
    return x.votes != y.votes ? x.votes > y.votes : x.longest < y.longest;
  });
  std::vector<Eigen::Vector3d> fu(static_cast<std::size_t>(n)), fv(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    fu[static_cast<std::size_t>(i)] = normal[static_cast<std::size_t>(i)].unitOrthogonal();
    fv[static_cast<std::size_t>(i)] = normal[static_cast<std::size_t>(i)].cross(fu[static_cast<std::size_t>(i)]);
  }
  auto angle = [&](int i, int j) {
    const Eigen::Vector3d d = P.row(j).transpose() - P.row(i).transpose();
    return std::atan2(d.dot(fv[static_cast<std::size_t>(i)]), d.dot(fu[static_cast<std::size_t>(i)]));
  };
  const double two_pi = 2 * M_PI, slack = 1e-6;
  std::vector<std::vector<std::pair<double, double>>> sectors(static_cast<std::size_t>(n));  // (start, width)
  auto overlaps = [&](int i, double start, double width) {
    for (const auto& [s2, w2] : sectors[static_cast<std::size_t>(i)]) {
      // Sectors [start, start + width] and [s2, s2 + w2] on the circle, less a little slack.
      double d = std::fmod(s2 - start + 2 * two_pi, two_pi);  // s2 relative to start
      if (d < width - slack) return true;
      double d2 = std::fmod(start - s2 + 2 * two_pi, two_pi);
      if (d2 < w2 - slack) return true;
    }
    return false;
  };
  std::vector<std::array<int, 3>> kept;
  for (const Candidate& c : cand) {
    double start[3], width[3];
    bool ok = true;
    for (int k3 = 0; k3 < 3 && ok; ++k3) {
      const int i = c.ordered[static_cast<std::size_t>(k3)], a = c.ordered[static_cast<std::size_t>((k3 + 1) % 3)],
                b = c.ordered[static_cast<std::size_t>((k3 + 2) % 3)];
      start[k3] = angle(i, a);
      width[k3] = std::fmod(angle(i, b) - start[k3] + 2 * two_pi, two_pi);
      ok = width[k3] > slack && width[k3] < M_PI && !overlaps(i, start[k3], width[k3]);
    }
    if (!ok) continue;
    for (int k3 = 0; k3 < 3; ++k3) sectors[static_cast<std::size_t>(c.ordered[static_cast<std::size_t>(k3)])].push_back({start[k3], width[k3]});
    kept.push_back(c.ordered);
  }
  // Small holes (boundary loops of at most max_hole_edges, where the umbrellas' triangles
  // disagreed) are closed by ear clipping, shortest new edge first; a new edge must not exist
  // already. Loops are traced along the reversed boundary half-edges, so the new triangles are
  // wound like their neighbours.
  if (o.max_hole_edges >= 3) {
    std::vector<std::pair<std::uint64_t, int>> half;  // (a·n + b, count) of directed edges a → b
    auto code = [n](int a, int b) { return static_cast<std::uint64_t>(a) * static_cast<std::uint64_t>(n) + static_cast<std::uint64_t>(b); };
    std::vector<std::uint64_t> edges;
    for (const auto& t : kept)
      for (int c = 0; c < 3; ++c) edges.push_back(code(t[c], t[(c + 1) % 3]));
    std::sort(edges.begin(), edges.end());
    auto has = [&](int a, int b) { return std::binary_search(edges.begin(), edges.end(), code(a, b)); };
    // Loop edges: b → a for every boundary half-edge a → b (no b → a in the mesh).
    std::vector<std::vector<int>> out(static_cast<std::size_t>(n));
    for (std::uint64_t e : edges) {
      const int a = static_cast<int>(e / static_cast<std::uint64_t>(n)), b = static_cast<int>(e % static_cast<std::uint64_t>(n));
      if (!has(b, a)) out[static_cast<std::size_t>(b)].push_back(a);
    }
    std::vector<std::uint64_t> added;  // undirected new edges (min·n + max), to keep them unique
    auto exists = [&](int a, int b) {
      return has(a, b) || has(b, a) || std::find(added.begin(), added.end(), code(std::min(a, b), std::max(a, b))) != added.end();
    };
    for (int s0 = 0; s0 < n; ++s0) {
      while (!out[static_cast<std::size_t>(s0)].empty()) {
        std::vector<int> loop{s0};
        int cur = out[static_cast<std::size_t>(s0)].back();
        out[static_cast<std::size_t>(s0)].pop_back();
        bool closed = false;
        while (static_cast<int>(loop.size()) <= o.max_hole_edges) {
          if (cur == s0) {
            closed = true;
            break;
          }
          if (out[static_cast<std::size_t>(cur)].empty() || std::find(loop.begin(), loop.end(), cur) != loop.end()) break;
          loop.push_back(cur);
          const int next = out[static_cast<std::size_t>(cur)].back();
          out[static_cast<std::size_t>(cur)].pop_back();
          cur = next;
        }
        if (!closed || loop.size() < 3) continue;
        ++result.holes;
        std::vector<std::array<int, 3>> ears;
        bool ok = true;
        while (loop.size() > 3 && ok) {
          int best = -1;
          double best_len = std::numeric_limits<double>::infinity();
          for (std::size_t i = 0; i < loop.size(); ++i) {
            const int a = loop[i], c = loop[(i + 2) % loop.size()];
            if (exists(a, c)) continue;
            const double len = (P.row(a) - P.row(c)).norm();
            if (len < best_len) best_len = len, best = static_cast<int>(i);
          }
          if (best < 0) {
            ok = false;
            break;
          }
          const std::size_t i = static_cast<std::size_t>(best);
          const int a = loop[i], b = loop[(i + 1) % loop.size()], c = loop[(i + 2) % loop.size()];
          ears.push_back({a, b, c});
          added.push_back(code(std::min(a, c), std::max(a, c)));
          loop.erase(loop.begin() + static_cast<std::ptrdiff_t>((i + 1) % loop.size()));
        }
        if (!ok) continue;
        ears.push_back({loop[0], loop[1], loop[2]});
        ++result.filled_holes;
        kept.insert(kept.end(), ears.begin(), ears.end());
      }
    }
  }

  // Points left without a triangle keep their own umbrella (each such triangle once; `votes`
  // is sorted by key, so repeats are adjacent).
  std::vector<char> covered(static_cast<std::size_t>(n), 0), filled(static_cast<std::size_t>(n), 0);
  for (const auto& t : kept)
    for (int c : t) covered[static_cast<std::size_t>(c)] = 1;
  const std::array<int, 3> none{-1, -1, -1};
  std::array<int, 3> last = none;
  for (const Vote& vt : votes) {
    const int owner = vt.ordered[0];
    if (covered[static_cast<std::size_t>(owner)]) continue;
    filled[static_cast<std::size_t>(owner)] = 1;
    if (vt.key == last) continue;
    last = vt.key;
    kept.push_back(vt.ordered);
  }
  for (char f : filled) result.filled_points += f;
  // Bridges: the umbrellas can leave a few points apart from the rest (a crack that no hole
  // filling closed). Each part that is not the largest is joined to another one by a triangle
  // at its shortest kNN edge (p, q) and p's mesh neighbour r nearest to q, wound about n_p.
  // (Parts with no kNN edge to the rest look among their points' 64 nearest; beyond that they
  // stay apart, and the matcher reports the components.)
  {
    detail::UnionFind uf(static_cast<std::size_t>(n));
    for (const auto& t : kept) uf.unite(static_cast<std::size_t>(t[0]), static_cast<std::size_t>(t[1])), uf.unite(static_cast<std::size_t>(t[1]), static_cast<std::size_t>(t[2]));
    for (int pass = 0; pass < 64; ++pass) {
      std::vector<int> size(static_cast<std::size_t>(n), 0);
      for (int i = 0; i < n; ++i) ++size[uf.find(static_cast<std::size_t>(i))];
      const int largest = static_cast<int>(std::max_element(size.begin(), size.end()) - size.begin());
      // Shortest kNN edge out of every smaller part: root → (distance, p, q).
      std::vector<std::tuple<double, int, int>> best(static_cast<std::size_t>(n), {std::numeric_limits<double>::infinity(), -1, -1});
      bool any = false;
      for (int p = 0; p < n; ++p) {
        const int root = static_cast<int>(uf.find(static_cast<std::size_t>(p)));
        if (root == largest) continue;
        for (int j = 0; j < k; ++j) {
          const int q = nb(p, j);
          if (static_cast<int>(uf.find(static_cast<std::size_t>(q))) == root) continue;
          const double d = (P.row(p) - P.row(q)).norm();
          if (d < std::get<0>(best[static_cast<std::size_t>(root)])) best[static_cast<std::size_t>(root)] = {d, p, q}, any = true;
        }
      }
      if (!any) {  // parts with no kNN edge out (sparse strips): search their 64 nearest points
        const std::size_t wide = static_cast<std::size_t>(std::min(n, 64));
        std::vector<Eigen::Index> idx(wide);
        std::vector<double> d2(wide);
        for (int p = 0; p < n; ++p) {
          const int root = static_cast<int>(uf.find(static_cast<std::size_t>(p)));
          if (root == largest) continue;
          tree.query(P.row(p).data(), wide, idx.data(), d2.data());
          for (std::size_t j = 0; j < wide; ++j) {
            const int q = static_cast<int>(idx[j]);
            if (static_cast<int>(uf.find(static_cast<std::size_t>(q))) == root) continue;
            const double d = std::sqrt(d2[j]);
            if (d < std::get<0>(best[static_cast<std::size_t>(root)])) best[static_cast<std::size_t>(root)] = {d, p, q}, any = true;
            break;
          }
        }
      }
      if (!any) break;
      std::vector<std::vector<int>> ring(static_cast<std::size_t>(n));
      for (const auto& t : kept)
        for (int c = 0; c < 3; ++c) ring[static_cast<std::size_t>(t[c])].push_back(t[(c + 1) % 3]), ring[static_cast<std::size_t>(t[c])].push_back(t[(c + 2) % 3]);
      bool bridged = false;
      for (int root = 0; root < n; ++root) {
        const auto [d, p, q] = best[static_cast<std::size_t>(root)];
        if (p < 0 || uf.find(static_cast<std::size_t>(p)) == uf.find(static_cast<std::size_t>(q))) continue;
        int r = -1;
        double rd = std::numeric_limits<double>::infinity();
        for (int c : ring[static_cast<std::size_t>(p)])
          if ((P.row(c) - P.row(q)).norm() < rd) rd = (P.row(c) - P.row(q)).norm(), r = c;
        if (r < 0) continue;
        std::array<int, 3> t{p, q, r};
        const Eigen::Vector3d nn = (P.row(q) - P.row(p)).transpose().cross((P.row(r) - P.row(p)).transpose());
        if (nn.dot(normal[static_cast<std::size_t>(p)]) < 0) std::swap(t[1], t[2]);
        kept.push_back(t);
        uf.unite(static_cast<std::size_t>(p), static_cast<std::size_t>(q));
        ++result.bridges;
        bridged = true;
      }
      if (!bridged) break;
    }
  }

  std::vector<char> used(static_cast<std::size_t>(n), 0);
  for (const auto& t : kept)
    for (int c : t) used[static_cast<std::size_t>(c)] = 1;
  for (int i = 0; i < n; ++i)
    if (!used[static_cast<std::size_t>(i)])
      throw Error(ErrorKind::InvalidMesh, "point " + std::to_string(i) +
                                              " gets no triangle: its nearest neighbours coincide with it or lie on a line through it");

  Mesh& M = result.mesh;
  M.V = P;
  M.F.resize(static_cast<Eigen::Index>(kept.size()), 3);
  double volume = 0;
  for (std::size_t f = 0; f < kept.size(); ++f) {
    for (int c = 0; c < 3; ++c) M.F(static_cast<Eigen::Index>(f), c) = kept[f][static_cast<std::size_t>(c)];
    const Eigen::Vector3d a = P.row(kept[f][0]).transpose(), b = P.row(kept[f][1]).transpose(), c = P.row(kept[f][2]).transpose();
    volume += a.dot(b.cross(c));
  }
  if (volume < 0) M.F.col(1).swap(M.F.col(2));
  return result;
}

}  // namespace meshmatch
