#include <meshmatch/geodesic/geodesic_trilateration.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <numeric>
#include <string>

#include <meshmatch/util/error.h>
#include <meshmatch/util/parallel.h>

#include "../util/kd_nearest.h"

namespace meshmatch {

namespace {

using RowMat = detail::KdRowMatrix;
using KDTree = detail::KdTree;

// The rows of F restricted to the columns `use`; +inf (a vertex its anchor cannot reach) becomes
// `far`, on both shapes alike, so unreachable parts stay apart from reachable ones.
template <class M>
RowMat columns(const M& F, const std::vector<int>& use, double far, double c) {
  RowMat E(F.rows(), static_cast<Eigen::Index>(use.size()));
  for (Eigen::Index v = 0; v < F.rows(); ++v)
    for (std::size_t i = 0; i < use.size(); ++i) {
      const double x = static_cast<double>(F(v, use[i]));
      const double d = std::isfinite(x) ? x : far;
      E(v, static_cast<Eigen::Index>(i)) = c > 0 ? c * std::log1p(d / c) : d;
    }
  return E;
}

template <class M>
double largest_finite(const M& F) {
  double m = 0;
  for (Eigen::Index r = 0; r < F.rows(); ++r)
    for (Eigen::Index c = 0; c < F.cols(); ++c) {
      const double x = static_cast<double>(F(r, c));
      if (std::isfinite(x)) m = std::max(m, x);
    }
  return m;
}

// For each query row: the nearest data row, unless the current one (`current`, may be empty)
// is within `tolerance` RMS per column of it. The current row seeds the search (kd_nearest.h:
// the same answer, except that of rows at exactly the current one's distance it is kept; the
// current map is mostly right, so most of the tree is pruned at once).
std::vector<int> nearest_rows(const RowMat& data, const RowMat& queries, const std::vector<int>& current, double tolerance) {
  KDTree tree(static_cast<std::size_t>(data.cols()), std::cref(data), detail::kd_leaf_size);
  std::vector<int> out(static_cast<std::size_t>(queries.rows()));
  const double dims = static_cast<double>(std::max<Eigen::Index>(1, data.cols()));
  parallel_for(static_cast<int>(queries.rows()), 0, [&](int q) {
    double dist = 0;  // squared
    const int c = current.empty() ? -1 : current[static_cast<std::size_t>(q)];
    int pick = static_cast<int>(detail::kd_nearest(tree, queries.row(q).data(), c, &dist));
    if (c >= 0 && tolerance > 0) {
      const double now = std::sqrt((data.row(c) - queries.row(q)).squaredNorm() / dims);
      if (now <= std::sqrt(std::max(0.0, dist) / dims) + tolerance) pick = c;
    }
    out[static_cast<std::size_t>(q)] = pick;
  });
  return out;
}

}  // namespace

int TrilaterationFieldCache::find(int v, double radius) const {
  int best = -1;
  double bd = radius;
  for (std::size_t k = 0; k < fields.size(); ++k) {
    if (v < 0 || v >= fields[k].size()) continue;
    const double d = sources[k] == v ? 0.0 : fields[k][v];
    if (d <= bd) bd = d, best = static_cast<int>(k);
  }
  return best;
}

void TrilaterationFieldCache::add(int source, const Eigen::VectorXd& field) {
  const std::size_t b = static_cast<std::size_t>(field.size()) * sizeof(double);
  if (bytes() + b > max_bytes) return;
  sources.push_back(source);
  fields.push_back(field);
}

std::size_t TrilaterationFieldCache::bytes() const {
  std::size_t b = 0;
  for (const Eigen::VectorXd& f : fields) b += static_cast<std::size_t>(f.size()) * sizeof(double);
  return b;
}

TrilaterationResult trilaterate_map(const Eigen::Ref<const RowMatrixXf>& source_fields, const std::vector<int>& anchors,
                                    const GeodesicFieldSolver& target, const std::vector<int>& source_to_target,
                                    const TrilaterationOptions& options, const std::vector<int>& target_to_source) {
  const Eigen::Index ns = source_fields.rows();
  const int K = static_cast<int>(source_fields.cols());
  const int nt = target.num_vertices();
  if (static_cast<int>(anchors.size()) != K)
    throw Error(ErrorKind::Usage, "trilateration: " + std::to_string(anchors.size()) + " anchors for " + std::to_string(K) + " fields");
  if (K < 3) throw Error(ErrorKind::Usage, "trilateration needs at least 3 anchors");
  if (static_cast<Eigen::Index>(source_to_target.size()) != ns)
    throw Error(ErrorKind::Usage, "trilateration: the map has " + std::to_string(source_to_target.size()) + " entries for " +
                                      std::to_string(ns) + " source vertices");
  for (int a : anchors)
    if (a < 0 || a >= ns) throw Error(ErrorKind::Usage, "trilateration: anchor " + std::to_string(a) + " is out of range");
  for (int t : source_to_target)
    if (t < 0 || t >= nt) throw Error(ErrorKind::Usage, "trilateration: map entry " + std::to_string(t) + " is out of range");
  if (!target_to_source.empty()) {
    if (static_cast<int>(target_to_source.size()) != nt)
      throw Error(ErrorKind::Usage, "trilateration: the inverse map has " + std::to_string(target_to_source.size()) + " entries for " +
                                        std::to_string(nt) + " target vertices");
    for (int t : target_to_source)
      if (t < 0 || t >= ns) throw Error(ErrorKind::Usage, "trilateration: inverse map entry " + std::to_string(t) + " is out of range");
  }
  if (!(options.keep_tolerance >= 0)) throw Error(ErrorKind::Usage, "trilateration: keep_tolerance must be ≥ 0");
  if (!(options.keep_fraction > 0 && options.keep_fraction <= 1)) throw Error(ErrorKind::Usage, "trilateration: keep_fraction must lie in (0, 1]");
  if (!(options.distance_scale >= 0)) throw Error(ErrorKind::Usage, "trilateration: distance_scale must be ≥ 0");
  if (!(options.reuse_radius >= 0)) throw Error(ErrorKind::Usage, "trilateration: reuse_radius must be ≥ 0");
  if (options.iterations < 1) throw Error(ErrorKind::Usage, "trilateration: at least one iteration");

  const int keep = std::min(K, std::max(3, static_cast<int>(std::lround(options.keep_fraction * K))));
  TrilaterationResult res;
  res.source_to_target = source_to_target;
  RowMat Es, Et;
  Eigen::MatrixXd Ft;  // #Vt × K: target fields from the anchors' images
  std::vector<int> images(static_cast<std::size_t>(K), -1);
  for (int it = 0; it < options.iterations; ++it) {
    // New images; the fields of those that moved (more than reuse_radius) are recomputed.
    std::vector<int> redo;
    for (int i = 0; i < K; ++i) {
      const int b = res.source_to_target[static_cast<std::size_t>(anchors[static_cast<std::size_t>(i)])];
      int& cur = images[static_cast<std::size_t>(i)];
      if (cur >= 0 && b != cur && Ft(b, i) <= options.reuse_radius) continue;  // close enough: keep
      if (cur != b) {
        cur = b;
        redo.push_back(i);
      }
    }
    if (it > 0 && redo.empty()) break;  // a fixed point: nothing would change
    // In batches of 8 fields, so that a large mesh's transient memory stays small (the WASM
    // heap's high-water mark is what counts).
    if (Ft.size() == 0) Ft.resize(nt, K);
    std::size_t fresh_count = redo.size();
    if (options.cache) {
      std::vector<int> rest;
      for (int i : redo) {
        const int k = options.cache->find(images[static_cast<std::size_t>(i)], options.reuse_radius);
        if (k < 0) {
          rest.push_back(i);
          continue;
        }
        Ft.col(i) = options.cache->fields[static_cast<std::size_t>(k)];
        ++options.cache->hits;
      }
      redo.swap(rest);
      fresh_count = redo.size();
    }
    for (std::size_t from = 0; from < redo.size(); from += 8) {
      std::vector<int> sources;
      for (std::size_t j = from; j < std::min(redo.size(), from + 8); ++j) sources.push_back(images[static_cast<std::size_t>(redo[j])]);
      const auto tf = std::chrono::steady_clock::now();
      const Eigen::MatrixXd fresh = target.fields(sources);
      res.field_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - tf).count();
      for (std::size_t j = 0; j < sources.size(); ++j) {
        Ft.col(redo[from + j]) = fresh.col(static_cast<Eigen::Index>(j));
        if (options.cache) options.cache->add(sources[j], fresh.col(static_cast<Eigen::Index>(j)));
      }
      const double done = (static_cast<double>(it) + static_cast<double>(from + sources.size()) / static_cast<double>(redo.size())) /
                          static_cast<double>(options.iterations);
      if (options.progress && !options.progress(done)) throw Error(ErrorKind::Cancelled, "trilateration cancelled");
    }
    res.fields_computed += static_cast<int>(fresh_count);
    const double far = 2 * std::max({largest_finite(source_fields), largest_finite(Ft), 1e-12});
    auto fin = [far](double x) { return std::isfinite(x) ? x : far; };
    // Consistency of each anchor with the others: mean |d_S(a_i, a_j) − d_T(b_i, b_j)|.
    res.anchor_distortion.assign(static_cast<std::size_t>(K), 0.0);
    for (int i = 0; i < K; ++i) {
      double sum = 0;
      for (int j = 0; j < K; ++j)
        sum += std::abs(fin(static_cast<double>(source_fields(anchors[static_cast<std::size_t>(j)], i))) - fin(Ft(images[static_cast<std::size_t>(j)], i)));
      res.anchor_distortion[static_cast<std::size_t>(i)] = sum / K;
    }
    std::vector<int> order(static_cast<std::size_t>(K));
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
      return res.anchor_distortion[static_cast<std::size_t>(a)] < res.anchor_distortion[static_cast<std::size_t>(b)];
    });
    res.anchors_used.assign(order.begin(), order.begin() + keep);
    std::sort(res.anchors_used.begin(), res.anchors_used.end());
    Es.resize(0, 0);  // (the previous iteration's, before the new ones are built)
    Et.resize(0, 0);
    Es = columns(source_fields, res.anchors_used, far, options.distance_scale);
    Et = columns(Ft, res.anchors_used, far, options.distance_scale);
    res.source_to_target = nearest_rows(Et, Es, res.source_to_target, options.keep_tolerance);
  }
  res.target_to_source = nearest_rows(Es, Et, target_to_source, options.keep_tolerance);
  return res;
}

}  // namespace meshmatch
