#include <meshmatch/matcher/shape_qap.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>

#include <meshmatch/util/error.h>
#include <meshmatch/qap/lap.h>

namespace meshmatch {

std::vector<int> shape_feature_points(const GeodesicBounds& B, const FeaturePointOptions& o) {
  const int n = B.num_vertices(), k = B.num_landmarks();
  if (o.count < 1) throw Error(ErrorKind::Usage, "at least one feature point is needed");
  if (o.count > n) throw Error(ErrorKind::Usage, "more feature points than vertices");
  Eigen::VectorXd agd(n);
  double diameter = 0;
  for (int v = 0; v < n; ++v) {
    const float* r = B.row(v);
    double s = 0;
    for (int j = 0; j < k; ++j) {
      s += r[j];
      diameter = std::max(diameter, static_cast<double>(r[j]));
    }
    agd[v] = s / k;
  }
  const double radius = o.neighbourhood * diameter;
  // Candidates in order of decreasing AGD (maxima) / increasing (minima); a candidate is kept
  // if no already-visited vertex within the radius is more extreme, i.e. greedy
  // non-maximum suppression, which selects exactly the neighbourhood extrema.
  std::vector<int> order(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) order[static_cast<std::size_t>(i)] = i;
  std::vector<int> out;
  auto suppress = [&](bool maxima) {
    std::sort(order.begin(), order.end(), [&](int a, int b) { return maxima ? agd[a] > agd[b] : agd[a] < agd[b]; });
    std::vector<int> kept;
    std::vector<char> blocked(static_cast<std::size_t>(n), 0);
    for (int v : order) {
      if (blocked[static_cast<std::size_t>(v)]) continue;
      kept.push_back(v);
      for (int u = 0; u < n; ++u)
        if (!blocked[static_cast<std::size_t>(u)] && B.lower(v, u) < radius) blocked[static_cast<std::size_t>(u)] = 1;
      if (static_cast<int>(kept.size()) >= o.count) break;
    }
    return kept;
  };
  for (int v : suppress(true)) out.push_back(v);
  if (o.minima)
    for (int v : suppress(false))
      if (static_cast<int>(out.size()) < o.count && std::find(out.begin(), out.end(), v) == out.end()) out.push_back(v);
  if (static_cast<int>(out.size()) > o.count) out.resize(static_cast<std::size_t>(o.count));
  if (!o.fill) return out;
  // Fill by farthest points (d_min).
  std::vector<double> nearest(static_cast<std::size_t>(n), std::numeric_limits<double>::infinity());
  for (int v : out)
    for (int u = 0; u < n; ++u) nearest[static_cast<std::size_t>(u)] = std::min(nearest[static_cast<std::size_t>(u)], static_cast<double>(B.lower(v, u)));
  while (static_cast<int>(out.size()) < o.count) {
    const int v = static_cast<int>(std::max_element(nearest.begin(), nearest.end()) - nearest.begin());
    out.push_back(v);
    for (int u = 0; u < n; ++u) nearest[static_cast<std::size_t>(u)] = std::min(nearest[static_cast<std::size_t>(u)], static_cast<double>(B.lower(v, u)));
  }
  return out;
}

Eigen::MatrixXd point_distances(const GeodesicFieldSolver& solver, const std::vector<int>& pts) {
  const Eigen::MatrixXd F = solver.fields(pts);
  const Eigen::Index m = static_cast<Eigen::Index>(pts.size());
  Eigen::MatrixXd D(m, m);
  for (Eigen::Index i = 0; i < m; ++i)
    for (Eigen::Index j = 0; j < m; ++j) D(i, j) = 0.5 * (F(pts[static_cast<std::size_t>(j)], i) + F(pts[static_cast<std::size_t>(i)], j));
  D.diagonal().setZero();
  return D;
}

Eigen::MatrixXd point_distances(const GeodesicBounds& B, const std::vector<int>& pts) {
  Eigen::MatrixXf lo, up;
  B.all_pairs(pts, lo, up);
  return lo.cast<double>();
}

double nearest_neighbour_scale(const Eigen::MatrixXd& D) {
  const Eigen::Index m = D.rows();
  if (m < 2) return 1.0;
  double s = 0;
  for (Eigen::Index i = 0; i < m; ++i) {
    double best = std::numeric_limits<double>::infinity();
    for (Eigen::Index j = 0; j < m; ++j)
      if (j != i) best = std::min(best, D(i, j));
    s += best;
  }
  return s / static_cast<double>(m);
}

QapProblem isometry_qap(const Eigen::MatrixXd& Ds, const Eigen::MatrixXd& Dt, double sigma) {
  const int n = static_cast<int>(Ds.rows());
  if (Ds.cols() != n || Dt.rows() != n || Dt.cols() != n) throw Error(ErrorKind::Usage, "isometry QAP: both point sets need the same size");
  if (!Ds.allFinite() || !Dt.allFinite())
    throw Error(ErrorKind::InvalidMesh, "isometry QAP: some points have no finite geodesic distance between them (a mesh of several connected components?)");
  if (sigma <= 0) sigma = 0.5 * (nearest_neighbour_scale(Ds) + nearest_neighbour_scale(Dt));
  if (!(sigma > 0)) throw Error(ErrorKind::InvalidMesh, "isometry QAP: the points coincide (σ = 0)");
  Eigen::MatrixXd K(n * n, n * n);
  for (int p = 0; p < n; ++p)
    for (int q = 0; q < n; ++q)
      for (int r = 0; r < n; ++r)
        for (int s = 0; s < n; ++s) {
          const double e = Ds(p, r) - Dt(q, s);
          K(p * n + q, r * n + s) = 1.0 - std::exp(-e * e / (sigma * sigma));  // Eq. 6.24 as a distortion
        }
  return qap_from_lifted(K);
}

PmfResult product_manifold_filter(const Eigen::MatrixXd& Ds, const Eigen::MatrixXd& Dt,
                                  const std::vector<std::pair<int, int>>& seeds, const PmfOptions& o) {
  const int n = static_cast<int>(Ds.rows());
  if (Ds.cols() != n || Dt.rows() != n || Dt.cols() != n) throw Error(ErrorKind::Usage, "PMF: both sample sets need the same size");
  if (seeds.empty()) throw Error(ErrorKind::Usage, "PMF needs at least one seed correspondence");
  const double sigma_end = o.sigma > 0 ? o.sigma : 0.5 * (nearest_neighbour_scale(Ds) + nearest_neighbour_scale(Dt));
  const double sigma_start = std::max(sigma_end, o.sigma_start_fraction * std::max(Ds.maxCoeff(), Dt.maxCoeff()));
  double sigma = sigma_start, r = 0;
  auto a = [&](int p, int q, int rr, int s) {  // A^PMF_{pq,rs}
    const double d = Ds(p, rr), e = Dt(q, s);
    if ((d < r && e > 2 * r) || (e < r && d > 2 * r)) return 0.0;
    return -std::exp(-(d * d + e * e) / (sigma * sigma));
  };
  PmfResult res;
  std::vector<std::pair<int, int>> X = seeds;
  std::vector<int> prev;
  Eigen::MatrixXd C(n, n);
  for (int it = 0; it < o.max_iterations; ++it) {
    const int steps = std::max(1, o.anneal_steps);
    sigma = it >= steps ? sigma_end : sigma_start * std::pow(sigma_end / sigma_start, static_cast<double>(it) / steps);
    r = o.locality > 0 ? o.locality : 2.0 * sigma;
    // (PMF-LP): C_pq = Σ_{(r,s) ∈ X_i} A_{pq,rs}; the next assignment is the LAP of C.
    for (int p = 0; p < n; ++p)
      for (int q = 0; q < n; ++q) {
        double c = 0;
        for (const auto& [rr, s] : X) c += a(p, q, rr, s);
        C(p, q) = c;
      }
    const LapResult lap = solve_lap(C);
    res.match = lap.row_to_col;
    res.iterations = it + 1;
    double energy = 0;
    for (int p = 0; p < n; ++p)
      for (int q = 0; q < n; ++q) energy += 0.5 * a(p, res.match[static_cast<std::size_t>(p)], q, res.match[static_cast<std::size_t>(q)]);
    res.energy.push_back(energy);
    if (res.match == prev && it >= steps) {  // stationary at the final kernel (Theorem 23)
      res.converged = true;
      break;
    }
    prev = res.match;
    X.clear();
    for (int p = 0; p < n; ++p) X.emplace_back(p, res.match[static_cast<std::size_t>(p)]);
  }
  return res;
}

}  // namespace meshmatch

namespace meshmatch {

IsometryQamResult isometry_qam(const Eigen::MatrixXd& Ds, const Eigen::MatrixXd& Dt, const IsometryQamOptions& o) {
  const int n = static_cast<int>(Ds.rows()), m = static_cast<int>(Dt.rows());
  if (Ds.cols() != n || Dt.cols() != m) throw Error(ErrorKind::Usage, "isometry QAM: distance matrices must be square");
  if (o.pairs < 2 || o.pairs > std::min(n, m)) throw Error(ErrorKind::Usage, "isometry QAM: need 2 ≤ pairs ≤ min(#source, #target) points");
  if (o.k_best < 1) throw Error(ErrorKind::Usage, "isometry QAM: k_best must be at least 1");
  IsometryQamResult res;
  res.sigma = o.sigma > 0 ? o.sigma : 0.5 * (nearest_neighbour_scale(Ds) + nearest_neighbour_scale(Dt));
  if (!(res.sigma > 0)) throw Error(ErrorKind::InvalidMesh, "isometry QAM: the points coincide (σ = 0)");
  const double inv_s2 = 1.0 / (res.sigma * res.sigma);
  const int k = o.pairs;
  // Pair term of (p,q) with (r,s), counted twice (t≠u and u≠t), precomputed: index ((p*m+q)*n+r)*m+s.
  std::vector<double> term(static_cast<std::size_t>(n) * m * n * m);
  for (int p = 0; p < n; ++p)
    for (int q = 0; q < m; ++q)
      for (int r = 0; r < n; ++r)
        for (int s = 0; s < m; ++s) {
          const double e = Ds(p, r) - Dt(q, s);
          term[((static_cast<std::size_t>(p) * m + q) * n + r) * m + s] = 2.0 * (1.0 - std::exp(-e * e * inv_s2));
        }
  std::vector<IsometryQamMatching>& best = res.best;  // kept sorted, ≤ k_best
  auto worst = [&]() { return static_cast<int>(best.size()) < o.k_best ? std::numeric_limits<double>::infinity() : best.back().cost; };
  std::vector<std::pair<int, int>> cur;
  std::vector<char> used(static_cast<std::size_t>(m), 0);
  bool aborted = false;
  double pruned_min = std::numeric_limits<double>::infinity();  // smallest bound of a subtree cut by the budget
  // Look-ahead bound: every pair still to come, (j, q') with j ≥ i, adds at least its terms
  // with the pairs chosen so far, A_{j q'} = Σ_{(r,s) ∈ cur} term(j, q', r, s) (the terms among
  // the pairs to come are ≥ 0 and left out). So a node's leaves cost at least its cost plus
  // the sum of the (k − |cur|) smallest min_{q' free} A_{j q'} over j ≥ i; the node is cut
  // when that exceeds the k-th best cost found. A per depth: acc[|cur|], n × m, row j.
  // The cut only removes subtrees without a leaf among the k_best, so the matchings found are
  // those of the search without it (their costs are summed as before); far fewer nodes are
  // visited (SHREC'07 241 → 245: see bench/README.md).
  std::vector<std::vector<double>> acc(static_cast<std::size_t>(k) + 1, std::vector<double>(static_cast<std::size_t>(n) * m, 0.0));
  std::vector<double> h(static_cast<std::size_t>(n));
  // Depth-first: source point i is matched to a free target or skipped.
  std::function<void(int, double)> dfs = [&](int i, double cost) {
    if (aborted) { pruned_min = std::min(pruned_min, cost); return; }
    if (++res.nodes > o.max_nodes) { aborted = true; pruned_min = std::min(pruned_min, cost); return; }
    const int have = static_cast<int>(cur.size());
    if (o.look_ahead && have > 0 && have < k && static_cast<int>(best.size()) >= o.k_best) {
      const std::vector<double>& A = acc[static_cast<std::size_t>(have)];
      const int rows = n - i, need = k - have;
      for (int j = i; j < n; ++j) {
        double lo = std::numeric_limits<double>::infinity();
        const double* a = A.data() + static_cast<std::size_t>(j) * m;
        for (int q = 0; q < m; ++q)
          if (!used[static_cast<std::size_t>(q)] && a[q] < lo) lo = a[q];
        h[static_cast<std::size_t>(j - i)] = lo;
      }
      if (need < rows) std::nth_element(h.begin(), h.begin() + need, h.begin() + rows);
      double bound = cost;
      for (int u = 0; u < std::min(need, rows); ++u) bound += h[static_cast<std::size_t>(u)];
      // (a relative margin: the bound sums the terms in another order than a leaf's cost)
      if (bound > worst() * (1 + 1e-12) + 1e-300) return;
    }
    if (have == k) {
      const bool improves = best.empty() || cost < best.front().cost;
      IsometryQamMatching mt{cur, cost};
      auto it = std::upper_bound(best.begin(), best.end(), cost, [](double c, const IsometryQamMatching& x) { return c < x.cost; });
      best.insert(it, std::move(mt));
      if (static_cast<int>(best.size()) > o.k_best) best.pop_back();
      if (improves && o.on_improve && !o.on_improve(res.nodes, cost)) throw Error(ErrorKind::Cancelled, "feature matching cancelled");
      return;
    }
    if (n - i < k - have) return;  // not enough source points left
    // Children ordered by their cost (best first) so good matchings are found early.
    std::vector<std::pair<double, int>> kids;
    for (int q = 0; q < m; ++q) {
      if (used[static_cast<std::size_t>(q)]) continue;
      double c = cost;
      for (const auto& [r, s] : cur) c += term[((static_cast<std::size_t>(i) * m + q) * n + r) * m + s];
      if (c < worst()) kids.emplace_back(c, q);
    }
    std::sort(kids.begin(), kids.end());
    for (const auto& [c, q] : kids) {
      if (!(c < worst())) break;
      used[static_cast<std::size_t>(q)] = 1;
      cur.emplace_back(i, q);
      if (o.look_ahead && have + 1 < k) {  // A of the child: add the terms with (i, q) for the rows j > i
        const std::vector<double>& A = acc[static_cast<std::size_t>(have)];
        std::vector<double>& A1 = acc[static_cast<std::size_t>(have) + 1];
        for (int j = i + 1; j < n; ++j)
          for (int q2 = 0; q2 < m; ++q2) {
            const std::size_t at = static_cast<std::size_t>(j) * m + q2;
            A1[at] = A[at] + term[((static_cast<std::size_t>(j) * m + q2) * n + i) * m + q];
          }
      }
      dfs(i + 1, c);
      cur.pop_back();
      used[static_cast<std::size_t>(q)] = 0;
    }
    if (n - i - 1 >= k - have) dfs(i + 1, cost);  // skip source point i
  };
  dfs(0, 0.0);
  res.complete = !aborted;
  res.lower_bound = best.empty() ? pruned_min : (aborted ? std::min(best[0].cost, pruned_min) : best[0].cost);
  return res;
}

}  // namespace meshmatch
