// Test shapes with known analytic properties.
#pragma once

#include <Eigen/Geometry>
#include <cmath>
#include <map>
#include <random>
#include <utility>
#include <vector>

#include "matcher.h"
#include "mesh.h"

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
