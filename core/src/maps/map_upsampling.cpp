#include <meshmatch/maps/map_upsampling.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>

#include <meshmatch/util/error.h>
#include <meshmatch/util/parallel.h>

namespace meshmatch {

namespace {

// Compressed rows: row r is items[start[r] .. start[r + 1]).
struct Csr {
  std::vector<int> start, items;
  int begin(int r) const { return start[static_cast<std::size_t>(r)]; }
  int end(int r) const { return start[static_cast<std::size_t>(r) + 1]; }
};

template <class Pairs>
Csr csr(int rows, const Pairs& pairs) {  // pairs: (row, item)
  Csr c;
  c.start.assign(static_cast<std::size_t>(rows) + 1, 0);
  for (const auto& [r, i] : pairs) ++c.start[static_cast<std::size_t>(r) + 1];
  for (int r = 0; r < rows; ++r) c.start[static_cast<std::size_t>(r) + 1] += c.start[static_cast<std::size_t>(r)];
  c.items.resize(pairs.size());
  std::vector<int> fill(c.start.begin(), c.start.end() - 1);
  for (const auto& [r, i] : pairs) c.items[static_cast<std::size_t>(fill[static_cast<std::size_t>(r)]++)] = i;
  return c;
}

// The point of triangle (a, b, c) closest to p, as barycentric weights (Voronoi regions of the
// vertices, edges and face, in that order).
std::array<double, 3> closest_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                          const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return {1, 0, 0};
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return {0, 1, 0};
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const double v = d1 / (d1 - d3);
    return {1 - v, v, 0};
  }
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return {0, 0, 1};
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const double w = d2 / (d2 - d6);
    return {1 - w, 0, w};
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return {0, 1 - w, w};
  }
  const double den = va + vb + vc;
  if (!(den > 0)) return {1, 0, 0};  // degenerate triangle
  const double v = vb / den, w = vc / den;
  return {1 - v - w, v, w};
}

void check_cells(const std::vector<int>& cell, Eigen::Index full, const Mesh& coarse, const char* what) {
  if (static_cast<Eigen::Index>(cell.size()) != full)
    throw Error(ErrorKind::Usage, std::string("upsample_map: the ") + what + " cells have " + std::to_string(cell.size()) + " entries for " +
                                      std::to_string(full) + " vertices");
  for (int k : cell)
    if (k < 0 || k >= coarse.V.rows()) throw Error(ErrorKind::Usage, std::string("upsample_map: a ") + what + " cell index is out of range");
  for (Eigen::Index f = 0; f < coarse.F.rows(); ++f)
    for (int c = 0; c < 3; ++c)
      if (coarse.F(f, c) < 0 || coarse.F(f, c) >= coarse.V.rows())
        throw Error(ErrorKind::Usage, std::string("upsample_map: a face of the simplified ") + what + " indexes no vertex");
}

}  // namespace

MapUpsamplingResult upsample_map(const Vertices& source_full, const Mesh& source_coarse, const std::vector<int>& source_cell,
                                 const std::vector<int>& coarse_map, const Vertices& target_full, const Mesh& target_coarse,
                                 const std::vector<int>& target_cell, const MapUpsamplingOptions& options) {
  check_cells(source_cell, source_full.rows(), source_coarse, "source");
  check_cells(target_cell, target_full.rows(), target_coarse, "target");
  if (static_cast<Eigen::Index>(coarse_map.size()) != source_coarse.V.rows())
    throw Error(ErrorKind::Usage, "upsample_map: the coarse map has " + std::to_string(coarse_map.size()) + " entries for " +
                                      std::to_string(source_coarse.V.rows()) + " simplified source vertices");
  for (int y : coarse_map)
    if (y < 0 || y >= target_coarse.V.rows()) throw Error(ErrorKind::Usage, "upsample_map: a coarse map entry is out of range");
  if (!(options.max_spread >= 0)) throw Error(ErrorKind::Usage, "upsample_map: max_spread must be ≥ 0");

  const int ncs = static_cast<int>(source_coarse.V.rows()), nct = static_cast<int>(target_coarse.V.rows());
  // Source: the coarse triangles around each coarse vertex. Target: each coarse vertex's
  // neighbours (itself first) and the full vertices that belong to it.
  std::vector<std::pair<int, int>> vf, nb, members;
  for (Eigen::Index f = 0; f < source_coarse.F.rows(); ++f)
    for (int c = 0; c < 3; ++c) vf.emplace_back(source_coarse.F(f, c), static_cast<int>(f));
  for (int v = 0; v < nct; ++v) nb.emplace_back(v, v);
  double edge_sum = 0;
  for (Eigen::Index f = 0; f < target_coarse.F.rows(); ++f)
    for (int c = 0; c < 3; ++c) {
      const int a = target_coarse.F(f, c), b = target_coarse.F(f, (c + 1) % 3);
      nb.emplace_back(a, b);  // (each edge twice over its two faces: duplicates only repeat candidates)
      edge_sum += (target_coarse.V.row(a) - target_coarse.V.row(b)).norm();
    }
  for (Eigen::Index x = 0; x < target_full.rows(); ++x) members.emplace_back(target_cell[static_cast<std::size_t>(x)], static_cast<int>(x));
  const Csr faces_of = csr(ncs, vf), around = csr(nct, nb), cell = csr(nct, members);
  for (int y = 0; y < nct; ++y)
    if (cell.begin(y) == cell.end(y)) throw Error(ErrorKind::Usage, "upsample_map: a simplified target vertex has no full vertex");
  const double mean_edge = target_coarse.F.rows() > 0 ? edge_sum / (3.0 * static_cast<double>(target_coarse.F.rows())) : 0.0;
  const double spread_limit = options.max_spread * mean_edge;

  // The full target vertex nearest to p among the cells of `ys` (and their neighbours' cells
  // when `ring`).
  auto nearest = [&](const Eigen::Vector3d& p, const int* ys, int count, bool ring) {
    int best = -1;
    double bd = std::numeric_limits<double>::infinity();
    for (int i = 0; i < count; ++i) {
      const int lo = ring ? around.begin(ys[i]) : 0, hi = ring ? around.end(ys[i]) : 1;
      for (int j = lo; j < hi; ++j) {
        const int y = ring ? around.items[static_cast<std::size_t>(j)] : ys[i];
        for (int m = cell.begin(y); m < cell.end(y); ++m) {
          const int x = cell.items[static_cast<std::size_t>(m)];
          const double d = (target_full.row(x).transpose() - p).squaredNorm();
          if (d < bd || (d == bd && x < best)) bd = d, best = x;
        }
      }
    }
    return best;
  };

  MapUpsamplingResult res;
  res.map.assign(static_cast<std::size_t>(source_full.rows()), -1);
  std::vector<char> blended(static_cast<std::size_t>(source_full.rows()), 0);
  const int n = static_cast<int>(source_full.rows()), chunk = 1024;
  parallel_for((n + chunk - 1) / chunk, options.threads, [&](int c) {
    for (int x = c * chunk; x < std::min(n, (c + 1) * chunk); ++x) {
      const int k = source_cell[static_cast<std::size_t>(x)];
      const Eigen::Vector3d p = source_full.row(x).transpose();
      // The closest point of the coarse triangles around k.
      std::array<double, 3> w{1, 0, 0};
      std::array<int, 3> corner{k, k, k};
      double bd = std::numeric_limits<double>::infinity();
      for (int j = faces_of.begin(k); j < faces_of.end(k); ++j) {
        const int f = faces_of.items[static_cast<std::size_t>(j)];
        const int a = source_coarse.F(f, 0), b = source_coarse.F(f, 1), cc = source_coarse.F(f, 2);
        const std::array<double, 3> bw = closest_on_triangle(p, source_coarse.V.row(a).transpose(), source_coarse.V.row(b).transpose(),
                                                             source_coarse.V.row(cc).transpose());
        const Eigen::Vector3d q = bw[0] * source_coarse.V.row(a).transpose() + bw[1] * source_coarse.V.row(b).transpose() +
                                  bw[2] * source_coarse.V.row(cc).transpose();
        const double d = (q - p).squaredNorm();
        if (d < bd) bd = d, w = bw, corner = {a, b, cc};
      }
      std::array<int, 3> ys{};
      int used = 0;
      Eigen::Vector3d P = Eigen::Vector3d::Zero();
      double spread = 0;
      for (int i = 0; i < 3; ++i) {
        if (!(w[static_cast<std::size_t>(i)] > 1e-9)) continue;
        const int y = coarse_map[static_cast<std::size_t>(corner[static_cast<std::size_t>(i)])];
        for (int j = 0; j < used; ++j) spread = std::max(spread, (target_coarse.V.row(y) - target_coarse.V.row(ys[static_cast<std::size_t>(j)])).norm());
        ys[static_cast<std::size_t>(used++)] = y;
        P += w[static_cast<std::size_t>(i)] * target_coarse.V.row(y).transpose();
      }
      if (used == 0 || spread > spread_limit) {  // a seam (or nothing to blend): the kept vertex's image
        const int y = coarse_map[static_cast<std::size_t>(k)];
        res.map[static_cast<std::size_t>(x)] = nearest(target_coarse.V.row(y).transpose(), &y, 1, false);
        continue;
      }
      double wsum = 0;
      for (int i = 0; i < 3; ++i)
        if (w[static_cast<std::size_t>(i)] > 1e-9) wsum += w[static_cast<std::size_t>(i)];
      P /= wsum;
      res.map[static_cast<std::size_t>(x)] = nearest(P, ys.data(), used, true);
      blended[static_cast<std::size_t>(x)] = spread > 0;
    }
  });
  for (char b : blended) res.blended += b;
  return res;
}

}  // namespace meshmatch
