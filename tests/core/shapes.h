// Test shapes with known analytic properties.
#pragma once

#include <Eigen/Geometry>
#include <cmath>
#include <map>
#include <random>
#include <utility>
#include <vector>

#include <meshmatch/matcher/matcher.h>
#include <meshmatch/mesh/mesh.h>

namespace meshmatch::test {

inline Mesh from_lists(const std::vector<Eigen::RowVector3d>& v, const std::vector<Eigen::RowVector3i>& f) {
  Mesh m;
  m.V.resize(static_cast<Eigen::Index>(v.size()), 3);
  m.F.resize(static_cast<Eigen::Index>(f.size()), 3);
  for (std::size_t i = 0; i < v.size(); ++i) m.V.row(static_cast<Eigen::Index>(i)) = v[i];
  for (std::size_t i = 0; i < f.size(); ++i) m.F.row(static_cast<Eigen::Index>(i)) = f[i];
  return m;
}

// Unit sphere: icosahedron subdivided `levels` times, vertices projected to radius 1.
// 10·4^levels + 2 vertices.
inline Mesh icosphere(int levels) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Eigen::RowVector3d> v = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                                       {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  std::vector<Eigen::RowVector3i> f = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                       {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                       {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                       {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (auto& p : v) p.normalize();
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back((v[static_cast<std::size_t>(a)] + v[static_cast<std::size_t>(b)]).normalized());
      return mid[key] = static_cast<int>(v.size()) - 1;
    };
    std::vector<Eigen::RowVector3i> g;
    for (const auto& tri : f) {
      const int a = midpoint(tri[0], tri[1]), b = midpoint(tri[1], tri[2]), c = midpoint(tri[2], tri[0]);
      g.push_back({tri[0], a, c});
      g.push_back({tri[1], b, a});
      g.push_back({tri[2], c, b});
      g.push_back({a, b, c});
    }
    f = g;
  }
  return from_lists(v, f);
}

// Rectangle [0,a]×[0,b] in the z = 0 plane, nx×ny cells, each cut along alternating
// diagonals. Open boundary: the cotan Laplacian has natural (Neumann) conditions.
inline Mesh rectangle(double a, double b, int nx, int ny) {
  std::vector<Eigen::RowVector3d> v;
  std::vector<Eigen::RowVector3i> f;
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) v.push_back({a * i / nx, b * j / ny, 0.0});
  auto id = [&](int i, int j) { return j * (nx + 1) + i; };
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      if ((i + j) % 2 == 0) {
        f.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
        f.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
      } else {
        f.push_back({id(i, j), id(i + 1, j), id(i, j + 1)});
        f.push_back({id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)});
      }
    }
  return from_lists(v, f);
}

// Torus with radii R > r, n × m quads split in two triangles.
inline Mesh torus(double R, double r, int n, int m) {
  std::vector<Eigen::RowVector3d> v;
  std::vector<Eigen::RowVector3i> f;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < m; ++j) {
      const double u = 2 * M_PI * i / n, w = 2 * M_PI * j / m;
      v.push_back({(R + r * std::cos(w)) * std::cos(u), (R + r * std::cos(w)) * std::sin(u), r * std::sin(w)});
    }
  auto id = [&](int i, int j) { return (i % n) * m + (j % m); };
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < m; ++j) {
      f.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      f.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  return from_lists(v, f);
}

// The unit square [0,1]² (z = 0) as rows of vertices d = 1/nx apart, every other row shifted
// by d/2, the rows h = d/ratio apart, zipped into triangles: with ratio > 2 every interior
// triangle is a cap with an obtuse angle (2·atan(ratio/2): 152° at ratio 8), the cotan weights
// of the row edges are negative, and the mesh is far from Delaunay. Exact geodesics are the
// Euclidean distances (the square is convex).
inline Mesh sliver_square(int nx, double ratio) {
  const double d = 1.0 / nx, h = d / ratio;
  const int ny = static_cast<int>(std::lround(1.0 / h));
  std::vector<Eigen::RowVector3d> v;
  std::vector<Eigen::RowVector3i> f;
  std::vector<std::vector<int>> rows(static_cast<std::size_t>(ny) + 1);
  for (int j = 0; j <= ny; ++j) {
    const double y = static_cast<double>(j) / ny;
    auto& row = rows[static_cast<std::size_t>(j)];
    if (j % 2) {
      row.push_back(static_cast<int>(v.size()));
      v.push_back({0.0, y, 0.0});
      for (int i = 0; i < nx; ++i) row.push_back(static_cast<int>(v.size())), v.push_back({(i + 0.5) * d, y, 0.0});
      row.push_back(static_cast<int>(v.size()));
      v.push_back({1.0, y, 0.0});
    } else {
      for (int i = 0; i <= nx; ++i) row.push_back(static_cast<int>(v.size())), v.push_back({i * d, y, 0.0});
    }
  }
  for (int j = 0; j < ny; ++j) {
    const auto &a = rows[static_cast<std::size_t>(j)], &b = rows[static_cast<std::size_t>(j) + 1];
    std::size_t i = 0, k = 0;
    while (i + 1 < a.size() || k + 1 < b.size()) {
      if (k + 1 == b.size() || (i + 1 < a.size() && v[static_cast<std::size_t>(a[i + 1])].x() <= v[static_cast<std::size_t>(b[k + 1])].x())) {
        f.push_back({a[i], a[i + 1], b[k]});
        ++i;
      } else {
        f.push_back({a[i], b[k + 1], b[k]});
        ++k;
      }
    }
  }
  return from_lists(v, f);
}

// A non-manifold "book": `pages` copies of sliver_square(nx, ratio), page p turned by
// 2πp/pages about the y axis, all sharing the edge x = 0 (the spine: an edge path whose edges
// have `pages` faces each). The Laplacian with Kirchhoff conditions at the spine (the limit of
// the FEM on it) has λ₁ = (π/2)², of multiplicity pages − 1, for pages ≥ 2.
inline Mesh book(int pages, int nx, double ratio) {
  const Mesh page = sliver_square(nx, ratio);
  std::vector<Eigen::RowVector3d> v;
  std::vector<Eigen::RowVector3i> f;
  std::map<long long, int> spine;  // y (rounded) → shared vertex
  for (int p = 0; p < pages; ++p) {
    const double a = 2 * M_PI * p / pages;
    std::vector<int> id(static_cast<std::size_t>(page.V.rows()));
    for (Eigen::Index i = 0; i < page.V.rows(); ++i) {
      const double x = page.V(i, 0), y = page.V(i, 1);
      if (x == 0.0) {
        const long long key = std::llround(y * 1e9);
        auto it = spine.find(key);
        if (it != spine.end()) {
          id[static_cast<std::size_t>(i)] = it->second;
          continue;
        }
        spine[key] = static_cast<int>(v.size());
      }
      id[static_cast<std::size_t>(i)] = static_cast<int>(v.size());
      v.push_back({x * std::cos(a), y, x * std::sin(a)});
    }
    for (Eigen::Index t = 0; t < page.F.rows(); ++t)
      f.push_back({id[static_cast<std::size_t>(page.F(t, 0))], id[static_cast<std::size_t>(page.F(t, 1))], id[static_cast<std::size_t>(page.F(t, 2))]});
  }
  return from_lists(v, f);
}

// Two meshes as one (disjoint vertex sets), the second translated.
inline Mesh disjoint_union(const Mesh& a, const Mesh& b, const Eigen::RowVector3d& shift) {
  Mesh m;
  m.V.resize(a.V.rows() + b.V.rows(), 3);
  m.V << a.V, (b.V.rowwise() + shift);
  m.F.resize(a.F.rows() + b.F.rows(), 3);
  m.F << a.F, (b.F.array() + static_cast<int>(a.V.rows())).matrix();
  return m;
}

// Every coordinate rounded to float32, so glTF (float32) stores the mesh exactly.
inline Mesh float_exact(Mesh m) {
  for (Eigen::Index i = 0; i < m.V.size(); ++i) m.V.data()[i] = static_cast<double>(static_cast<float>(m.V.data()[i]));
  return m;
}

// The identity vertex map of a mesh onto itself (or a copy with the same vertex order).
inline std::vector<int> identity_map(const Mesh& m) {
  std::vector<int> map(static_cast<std::size_t>(m.V.rows()));
  for (std::size_t i = 0; i < map.size(); ++i) map[i] = static_cast<int>(i);
  return map;
}

// The mesh with every vertex coordinate moved by Gaussian noise of deviation sigma (seeded):
// many saddles everywhere, the hard case for window propagation.
inline Mesh jittered(Mesh m, double sigma, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> N(0.0, sigma);
  for (Eigen::Index i = 0; i < m.V.rows(); ++i)
    for (int c = 0; c < 3; ++c) m.V(i, c) += N(rng);
  return m;
}

// An ellipsoid (semi-axes 1, 0.7, 0.5; 642 vertices) and a copy rotated 0.3 rad about z and
// scaled 2×, vertex for vertex: a small matcher pair with known ground truth.
inline std::pair<Mesh, Mesh> ellipsoid_pair() {
  Mesh S = icosphere(3);
  S.V.col(1) *= 0.7;
  S.V.col(2) *= 0.5;
  Mesh T = S;
  T.V = (T.V * Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()).toRotationMatrix().transpose()) * 2.0;
  return {S, T};
}

// The options of the matcher tests on that pair (one thread, the two best QAP solutions), and
// the plain pair's result under them, computed once for all the tests that compare with it.
inline MatchOptions ellipsoid_match_options() {
  MatchOptions mo;
  mo.threads = 1;
  mo.k_best = 2;
  return mo;
}
inline const MatchResult& ellipsoid_plain_match() {
  static const MatchResult r = [] {
    const auto [S, T] = ellipsoid_pair();
    Matcher m(S, T, ellipsoid_match_options());
    return m.run();
  }();
  return r;
}

}  // namespace meshmatch::test
