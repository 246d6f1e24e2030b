#include <meshmatch/ensemble/map_synchronization.h>

#include <cmath>
#include <limits>

#include <algorithm>
#include <memory>
#include <string>
#include <utility>

#include <Eigen/Core>

#include <meshmatch/ensemble/surface_projection.h>
#include <meshmatch/mesh/vertex_rings.h>
#include <meshmatch/util/error.h>
#include <meshmatch/util/parallel.h>

namespace meshmatch {

namespace {

Eigen::Vector3d position(const Mesh& M, const SurfacePoint& p) {
  return p.b[0] * M.V.row(M.F(p.face, 0)).transpose() + p.b[1] * M.V.row(M.F(p.face, 1)).transpose() +
         p.b[2] * M.V.row(M.F(p.face, 2)).transpose();
}

// The face's corner of largest barycentric weight (the first on ties).
int corner(const Mesh& M, const SurfacePoint& p) {
  int c = 0;
  for (int k = 1; k < 3; ++k)
    if (p.b[k] > p.b[c]) c = k;
  return M.F(p.face, c);
}

}  // namespace

MapSynchronizationResult synchronize_maps(const std::vector<Mesh>& inputs, std::vector<std::vector<std::vector<SurfacePoint>>> maps,
                                          const MapSynchronizationOptions& o) {
  const int n = static_cast<int>(inputs.size());
  if (n < 3) throw Error(ErrorKind::Usage, "map synchronization needs at least 3 inputs (got " + std::to_string(n) + ")");
  if (!(o.keep_direct_within >= 0) || !std::isfinite(o.keep_direct_within))
    throw Error(ErrorKind::Usage, "map synchronization: keep_direct_within must be a finite distance ≥ 0");
  if (o.rounds < 0 || o.smoothing < 0) throw Error(ErrorKind::Usage, "map synchronization: rounds and smoothing must be ≥ 0");
  if (static_cast<int>(maps.size()) != n) throw Error(ErrorKind::Usage, "map synchronization: one row of maps per input is needed");
  for (int a = 0; a < n; ++a) {
    if (static_cast<int>(maps[static_cast<std::size_t>(a)].size()) != n)
      throw Error(ErrorKind::Usage, "map synchronization: input " + std::to_string(a + 1) + " needs a map to every input");
    for (int b = 0; b < n; ++b) {
      if (a == b) continue;
      const auto& m = maps[static_cast<std::size_t>(a)][static_cast<std::size_t>(b)];
      if (m.empty()) continue;  // not matched
      if (static_cast<Eigen::Index>(m.size()) != inputs[static_cast<std::size_t>(a)].V.rows())
        throw Error(ErrorKind::Usage, "map synchronization: the map from input " + std::to_string(a + 1) + " to input " +
                                          std::to_string(b + 1) + " has " + std::to_string(m.size()) + " entries for " +
                                          std::to_string(inputs[static_cast<std::size_t>(a)].V.rows()) + " vertices");
      for (const SurfacePoint& p : m)
        if (p.face < 0 || p.face >= inputs[static_cast<std::size_t>(b)].F.rows())
          throw Error(ErrorKind::Usage, "map synchronization: the map from input " + std::to_string(a + 1) + " to input " +
                                            std::to_string(b + 1) + " refers to a face out of range");
    }
  }
  // MapSynchronizationOptions::vertex_types: which types each input has
  const bool typed = !o.vertex_types.empty();
  std::vector<std::vector<char>> has_type(static_cast<std::size_t>(n));
  if (typed) {
    if (static_cast<int>(o.vertex_types.size()) != n) throw Error(ErrorKind::Usage, "map synchronization: vertex_types needs one list per input");
    for (int i = 0; i < n; ++i) {
      const auto& t = o.vertex_types[static_cast<std::size_t>(i)];
      if (static_cast<Eigen::Index>(t.size()) != inputs[static_cast<std::size_t>(i)].V.rows())
        throw Error(ErrorKind::Usage, "map synchronization: vertex_types of input " + std::to_string(i + 1) + " has " + std::to_string(t.size()) +
                                          " entries for " + std::to_string(inputs[static_cast<std::size_t>(i)].V.rows()) + " vertices");
      for (int x : t) {
        if (x < -1 || x > 1'000'000) throw Error(ErrorKind::Usage, "map synchronization: vertex type " + std::to_string(x) + " out of range");
        if (x < 0) continue;
        auto& h = has_type[static_cast<std::size_t>(i)];
        if (static_cast<int>(h.size()) <= x) h.resize(static_cast<std::size_t>(x) + 1, 0);
        h[static_cast<std::size_t>(x)] = 1;
      }
    }
  }
  if (!o.input_layouts.empty()) {
    if (static_cast<int>(o.input_layouts.size()) != n) throw Error(ErrorKind::Usage, "map synchronization: input_layouts needs one entry per input");
    for (int l : o.input_layouts)
      if (l < 0) throw Error(ErrorKind::Usage, "map synchronization: a layout must be ≥ 0 (got " + std::to_string(l) + ")");
  }
  auto crosses_no_more = [&](int a, int i, int b) {
    if (o.input_layouts.empty()) return true;
    const int la = o.input_layouts[static_cast<std::size_t>(a)], lb = o.input_layouts[static_cast<std::size_t>(b)],
              li = o.input_layouts[static_cast<std::size_t>(i)];
    return la == lb ? li == la : (li == la || li == lb);
  };
  MapSynchronizationResult res;
  res.maps = std::move(maps);
  std::vector<VertexRings> rings;
  for (const Mesh& m : inputs) rings.emplace_back(m);
  std::vector<std::pair<int, int>> pairs;
  auto has = [&](int a, int b) { return !res.maps[static_cast<std::size_t>(a)][static_cast<std::size_t>(b)].empty(); };
  for (int a = 0; a < n; ++a)
    for (int b = 0; b < n; ++b)
      if (a != b && has(a, b)) pairs.push_back({a, b});
  for (int round = 0; round < o.rounds; ++round) {
    const auto& cur = res.maps;
    auto next = cur;
    std::vector<long long> changed(pairs.size(), 0);
    // In blocks of pairs, so that progress and cancellation come from the calling thread often
    // (an N = 20 round is ~400 pairs).
    const int P = static_cast<int>(pairs.size()), block = 8;
    for (int first = 0; first < P; first += block) {
      const int count = std::min(block, P - first);
      parallel_for(count, o.threads, [&](int kk) {
        const int k = first + kk;
        const int a = pairs[static_cast<std::size_t>(k)].first, b = pairs[static_cast<std::size_t>(k)].second;
        const Mesh& A = inputs[static_cast<std::size_t>(a)];
        const Mesh& B = inputs[static_cast<std::size_t>(b)];
        const int m = static_cast<int>(A.V.rows());
        // Candidates: 0 the direct map, then through each other input i.
        std::vector<int> via;
        for (int i = 0; i < n; ++i)
          if (i != a && i != b && has(a, i) && has(i, b) && crosses_no_more(a, i, b)) via.push_back(i);
        const int C = 1 + static_cast<int>(via.size());
        // The candidate as a surface point of b (through i: the image of v's largest corner on i)…
        auto candidate = [&](int c, int v) -> const SurfacePoint& {
          if (c == 0) return cur[static_cast<std::size_t>(a)][static_cast<std::size_t>(b)][static_cast<std::size_t>(v)];
          const int i = via[static_cast<std::size_t>(c - 1)];
          const int u = corner(inputs[static_cast<std::size_t>(i)], cur[static_cast<std::size_t>(a)][static_cast<std::size_t>(i)][static_cast<std::size_t>(v)]);
          return cur[static_cast<std::size_t>(i)][static_cast<std::size_t>(b)][static_cast<std::size_t>(u)];
        };
        // … and its position (through i, interpolated: the images of the three corners of v's
        // face on i, blended by v's barycentric coordinates there).
        auto point = [&](int c, int v) -> Eigen::Vector3d {
          if (c == 0 || !o.interpolate) return position(B, candidate(c, v));
          const int i = via[static_cast<std::size_t>(c - 1)];
          const Mesh& I = inputs[static_cast<std::size_t>(i)];
          const SurfacePoint& p = cur[static_cast<std::size_t>(a)][static_cast<std::size_t>(i)][static_cast<std::size_t>(v)];
          const auto& ib = cur[static_cast<std::size_t>(i)][static_cast<std::size_t>(b)];
          Eigen::Vector3d y = Eigen::Vector3d::Zero();
          for (int k = 0; k < 3; ++k) y += p.b[k] * position(B, ib[static_cast<std::size_t>(I.F(p.face, k))]);
          return y;
        };
        // (vertex_types: a candidate through an input that lacks v's type takes no part: its cost
        // is ∞, so it is never chosen, and it is not in the others' sums; the ∞ spreads to v's
        // neighbours by the smoothing below, which keeps them from it too)
        auto eligible = [&](int c, int v) {
          if (!typed || c == 0) return true;
          const int t = o.vertex_types[static_cast<std::size_t>(a)][static_cast<std::size_t>(v)];
          if (t < 0) return true;
          const auto& h = has_type[static_cast<std::size_t>(via[static_cast<std::size_t>(c - 1)])];
          return t < static_cast<int>(h.size()) && h[static_cast<std::size_t>(t)] != 0;
        };
        Eigen::MatrixXd cost(C, m);  // column v: each candidate's summed distance to the others
        std::vector<Eigen::Vector3d> x(static_cast<std::size_t>(C));
        std::vector<char> in(static_cast<std::size_t>(C), 1);
        for (int v = 0; v < m; ++v) {
          for (int c = 0; c < C; ++c)
            if ((in[static_cast<std::size_t>(c)] = eligible(c, v) ? 1 : 0)) x[static_cast<std::size_t>(c)] = point(c, v);
          for (int c = 0; c < C; ++c) {
            if (!in[static_cast<std::size_t>(c)]) {
              cost(c, v) = std::numeric_limits<double>::infinity();
              continue;
            }
            double s = 0;
            for (int e = 0; e < C; ++e)
              if (in[static_cast<std::size_t>(e)]) s += (x[static_cast<std::size_t>(c)] - x[static_cast<std::size_t>(e)]).norm();
            cost(c, v) = s;
          }
        }
        const VertexRings& R = rings[static_cast<std::size_t>(a)];
        Eigen::MatrixXd smooth(C, m);
        for (int it = 0; it < o.smoothing; ++it) {
          for (int v = 0; v < m; ++v) {  // the mean over the closed one-ring (v, then its neighbours)
            smooth.col(v) = cost.col(v);
            for (int j = R.start[static_cast<std::size_t>(v)]; j < R.start[static_cast<std::size_t>(v) + 1]; ++j)
              smooth.col(v) += cost.col(R.next[static_cast<std::size_t>(j)]);
            smooth.col(v) /= static_cast<double>(1 + R.degree(v));
          }
          cost.swap(smooth);
        }
        auto& out = next[static_cast<std::size_t>(a)][static_cast<std::size_t>(b)];
        std::unique_ptr<SurfaceProjector> on_b;
        if (o.interpolate) on_b = std::make_unique<SurfaceProjector>(B);
        for (int v = 0; v < m; ++v) {
          int best = 0;
          for (int c = 1; c < C; ++c)
            if (cost(c, v) < cost(best, v)) best = c;
          if (best != 0 && o.keep_direct_within > 0 && (point(best, v) - point(0, v)).norm() <= o.keep_direct_within) best = 0;
          if (best != 0) {
            out[static_cast<std::size_t>(v)] = candidate(best, v);
            // the blend lies off the surface (inside a face's chord): its closest point on b,
            // searched from the snapped candidate's face
            if (on_b) out[static_cast<std::size_t>(v)] = on_b->project(out[static_cast<std::size_t>(v)], point(best, v), 1, 4);
            ++changed[static_cast<std::size_t>(k)];
          }
        }
      });
      if (o.progress && !o.progress((round + static_cast<double>(first + count) / P) / o.rounds))
        throw Error(ErrorKind::Cancelled, "map synchronization cancelled");
    }
    long long total = 0, entries = 0;
    for (std::size_t k = 0; k < pairs.size(); ++k) {
      total += changed[k];
      entries += inputs[static_cast<std::size_t>(pairs[k].first)].V.rows();
    }
    res.changed.push_back(entries > 0 ? static_cast<double>(total) / static_cast<double>(entries) : 0.0);
    res.maps.swap(next);
  }
  return res;
}

}  // namespace meshmatch
