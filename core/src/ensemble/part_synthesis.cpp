#include <meshmatch/ensemble/part_synthesis.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <set>
#include <string>

#include <Eigen/SVD>
#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>

#include <meshmatch/ensemble/shape_model.h>
#include <meshmatch/util/error.h>

namespace meshmatch {

PartShapeSpace part_shape_space(const PartEnsemble& E) {
  PartShapeSpace S;
  S.scale = E.scale.empty() ? 1.0 : E.scale[static_cast<std::size_t>(E.hub)];
  S.docks = E.docks;
  S.types.resize(E.types.size());
  const int n = static_cast<int>(E.scale.size());
  S.input_types.assign(static_cast<std::size_t>(n), {});
  S.coefficients.assign(static_cast<std::size_t>(n), {});
  S.input_docks = E.layouts;
  for (const PartTypeModel& T : E.types) {
    PartTypeSpace& P = S.types[static_cast<std::size_t>(T.type)];
    P.type = T.type;
    if (T.shapes.empty()) continue;
    P.mean.V = T.model.mean;
    P.mean.F = T.urshape.F;
    P.modes = T.model.modes;
    for (Eigen::Index k = 0; k < T.model.sigma.size(); ++k) P.sigma.push_back(T.model.sigma[k]);
    P.weights = T.model.weights;
    P.sites = T.sites;
  }
  for (int i = 0; i < n; ++i)
    for (const PartTypeModel& T : E.types) {
      const auto it = std::find(T.shapes.begin(), T.shapes.end(), i);
      if (it == T.shapes.end()) continue;
      S.input_types[static_cast<std::size_t>(i)].push_back(T.type);
      const Eigen::Index k = it - T.shapes.begin();
      std::vector<double> c;
      for (Eigen::Index d = 0; d < T.model.sigma.size(); ++d)
        c.push_back(T.model.sigma[d] > 0 ? T.model.coefficients(k, d) / T.model.sigma[d] : 0.0);
      S.coefficients[static_cast<std::size_t>(i)].push_back(c);
    }
  return S;
}

Assembly input_assembly(const PartShapeSpace& S, int input) {
  if (input < 0 || input >= static_cast<int>(S.input_types.size())) throw Error(ErrorKind::Usage, "layout: input " + std::to_string(input) + " is not in the model");
  Assembly A;
  const auto& types = S.input_types[static_cast<std::size_t>(input)];
  for (std::size_t k = 0; k < types.size(); ++k) A.parts.push_back({types[k], S.coefficients[static_cast<std::size_t>(input)][k]});
  auto part_of = [&](int t) { return static_cast<int>(std::find(types.begin(), types.end(), t) - types.begin()); };
  for (const auto& d : S.input_docks[static_cast<std::size_t>(input)]) A.docks.push_back({part_of(d[0]), d[1], part_of(d[2]), d[3]});
  return A;
}

Eigen::VectorXd model_coefficients(const ShapeModel& M, const Eigen::MatrixXd& X) {
  if (X.rows() != M.mean.rows()) throw Error(ErrorKind::Usage, "model coefficients: the point set does not fit the model");
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
  weighted_rigid_fit(X, M.mean, M.weights, R, t);
  const Eigen::MatrixXd Y = ((X * R.transpose()).rowwise() + t.transpose()) - M.mean;
  Eigen::VectorXd c(static_cast<Eigen::Index>(M.modes.size()));
  for (std::size_t k = 0; k < M.modes.size(); ++k) {
    const double proj = (Y.cwiseProduct(M.modes[k]).rowwise().sum().array() * M.weights.array()).sum();
    c[static_cast<Eigen::Index>(k)] = M.sigma[static_cast<Eigen::Index>(k)] > 0 ? proj / M.sigma[static_cast<Eigen::Index>(k)] : 0.0;
  }
  return c;
}

namespace {

using SpMat = Eigen::SparseMatrix<double>;

struct Edge {
  int i, j;
  double w;
};

// Cotan weights ω_ij = ½ (cot α + cot β) of the mean part, clamped to ≥ 1e-3.
std::vector<Edge> cotan_edges(const Mesh& M) {
  std::map<std::pair<int, int>, double> w;
  for (Eigen::Index f = 0; f < M.F.rows(); ++f)
    for (int c = 0; c < 3; ++c) {
      const int a = M.F(f, c), b = M.F(f, (c + 1) % 3), o = M.F(f, (c + 2) % 3);
      const Eigen::Vector3d u = (M.V.row(a) - M.V.row(o)).transpose(), v = (M.V.row(b) - M.V.row(o)).transpose();
      const double cr = u.cross(v).norm();
      const double cot = cr > 0 ? u.dot(v) / cr : 0.0;
      w[{std::min(a, b), std::max(a, b)}] += 0.5 * cot;
    }
  std::vector<Edge> e;
  for (const auto& kv : w) e.push_back({kv.first.first, kv.first.second, std::max(kv.second, 1e-3)});
  return e;
}

}  // namespace

SynthesisResult synthesize_assembly(const PartShapeSpace& S, const Assembly& A, const SynthesisOptions& o) {
  const int np = static_cast<int>(A.parts.size());
  if (np < 1) throw Error(ErrorKind::Usage, "synthesis: the layout has no parts");
  if (o.iterations < 1) throw Error(ErrorKind::Usage, "synthesis: iterations ≥ 1");
  std::vector<int> offset(static_cast<std::size_t>(np) + 1, 0);
  std::vector<Eigen::MatrixXd> Y(static_cast<std::size_t>(np));
  for (int p = 0; p < np; ++p) {
    const int t = A.parts[static_cast<std::size_t>(p)].type;
    if (t < 0 || t >= static_cast<int>(S.types.size()) || S.types[static_cast<std::size_t>(t)].mean.V.rows() == 0)
      throw Error(ErrorKind::Usage, "synthesis: part " + std::to_string(p) + " has type " + std::to_string(t) + ", which the model does not have");
    const PartTypeSpace& T = S.types[static_cast<std::size_t>(t)];
    const auto& prm = A.parts[static_cast<std::size_t>(p)].params;
    if (prm.size() > T.modes.size())
      throw Error(ErrorKind::Usage, "synthesis: part " + std::to_string(p) + " (type " + std::to_string(t) + ") has " + std::to_string(prm.size()) +
                                        " parameters, its model " + std::to_string(T.modes.size()) + " modes");
    Eigen::MatrixXd y = T.mean.V;
    for (std::size_t k = 0; k < prm.size(); ++k) {
      if (!std::isfinite(prm[k])) throw Error(ErrorKind::Usage, "synthesis: a parameter is not finite");
      y += (prm[k] * T.sigma[k]) * T.modes[k];
    }
    Y[static_cast<std::size_t>(p)] = y;
    offset[static_cast<std::size_t>(p) + 1] = offset[static_cast<std::size_t>(p)] + static_cast<int>(y.rows());
  }
  const int N = offset.back();
  // Docks: each vertex of b's site becomes a combination of a's loop vertices.
  std::vector<std::vector<std::pair<int, double>>> expr(static_cast<std::size_t>(N));
  std::vector<char> elim(static_cast<std::size_t>(N), 0);
  for (int v = 0; v < N; ++v) expr[static_cast<std::size_t>(v)] = {{v, 1.0}};
  std::set<std::pair<int, int>> used_sites;
  SynthesisResult R;
  struct Docked {
    const PartDock* rule;
    bool same;  // the rule's side a is the assembly dock's part_a
    AssemblyDock d;
  };
  std::vector<Docked> docked;
  for (const AssemblyDock& d : A.docks) {
    if (d.part_a < 0 || d.part_a >= np || d.part_b < 0 || d.part_b >= np || d.part_a == d.part_b)
      throw Error(ErrorKind::Usage, "synthesis: a dock refers to a part that is not in the layout");
    const int ta = A.parts[static_cast<std::size_t>(d.part_a)].type, tb = A.parts[static_cast<std::size_t>(d.part_b)].type;
    const PartTypeSpace& TA = S.types[static_cast<std::size_t>(ta)];
    const PartTypeSpace& TB = S.types[static_cast<std::size_t>(tb)];
    if (d.site_a < 0 || d.site_a >= static_cast<int>(TA.sites.size()) || d.site_b < 0 || d.site_b >= static_cast<int>(TB.sites.size()))
      throw Error(ErrorKind::Usage, "synthesis: a dock names a site its part type does not have");
    for (const auto& ps : {std::make_pair(d.part_a, d.site_a), std::make_pair(d.part_b, d.site_b)})
      if (!used_sites.insert(ps).second)
        throw Error(ErrorKind::Usage, "synthesis: site " + std::to_string(ps.second) + " of part " + std::to_string(ps.first) + " is docked twice");
    const PartDock* rule = nullptr;
    bool same = true;
    for (const PartDock& r : S.docks) {
      if (r.type_a == ta && r.site_a == d.site_a && r.type_b == tb && r.site_b == d.site_b) rule = &r, same = true;
      else if (r.type_a == tb && r.site_a == d.site_b && r.type_b == ta && r.site_b == d.site_a) rule = &r, same = false;
      if (rule) break;
    }
    if (!rule) {
      std::string allowed;
      for (const PartDock& r : S.docks)
        if ((r.type_a == ta && r.site_a == d.site_a) || (r.type_b == ta && r.site_b == d.site_a)) {
          const bool a = r.type_a == ta && r.site_a == d.site_a;
          allowed += (allowed.empty() ? "" : ", ") + std::string("type ") + std::to_string(a ? r.type_b : r.type_a) + " site " + std::to_string(a ? r.site_b : r.site_a);
        }
      throw Error(ErrorKind::Usage, "synthesis: site " + std::to_string(d.site_a) + " of type " + std::to_string(ta) + " never docks site " +
                                        std::to_string(d.site_b) + " of type " + std::to_string(tb) + " in the collection (it docks: " +
                                        (allowed.empty() ? "nothing" : allowed) + ")");
    }
    docked.push_back({rule, same, d});
    // b's loop vertices on a's loop
    const std::vector<int>& la = TA.sites[static_cast<std::size_t>(d.site_a)].vertices;
    const std::vector<int>& lb = TB.sites[static_cast<std::size_t>(d.site_b)].vertices;
    const std::vector<double>& par = same ? rule->b_on_a : rule->a_on_b;
    const int oa = offset[static_cast<std::size_t>(d.part_a)], ob = offset[static_cast<std::size_t>(d.part_b)];
    for (std::size_t k = 0; k < lb.size(); ++k) {
      const int x = ob + lb[k];
      if (elim[static_cast<std::size_t>(x)]) continue;
      const double t = par[k];
      const std::size_t L = la.size();
      const std::size_t k0 = static_cast<std::size_t>(std::floor(t)) % L;
      double f = t - std::floor(t);
      std::vector<std::pair<int, double>> e;
      if (f < 1e-6) e = {{oa + la[k0], 1.0}};
      else if (f > 1 - 1e-6) e = {{oa + la[(k0 + 1) % L], 1.0}};
      else e = {{oa + la[k0], 1 - f}, {oa + la[(k0 + 1) % L], f}};
      bool self = false;
      for (const auto& g : e) self |= g.first == x;
      if (self) continue;
      expr[static_cast<std::size_t>(x)] = e;
      elim[static_cast<std::size_t>(x)] = 1;
    }
  }
  // resolve chains (a vertex on two seams), breaking cycles by freeing the vertex
  std::vector<std::vector<std::pair<int, double>>> res(static_cast<std::size_t>(N));
  std::function<std::vector<std::pair<int, double>>(int, int)> resolve = [&](int x, int depth) -> std::vector<std::pair<int, double>> {
    if (!elim[static_cast<std::size_t>(x)]) return {{x, 1.0}};
    if (depth > 8) {
      elim[static_cast<std::size_t>(x)] = 0;
      return {{x, 1.0}};
    }
    std::map<int, double> acc;
    for (const auto& g : expr[static_cast<std::size_t>(x)])
      for (const auto& h : resolve(g.first, depth + 1)) acc[h.first] += g.second * h.second;
    return {acc.begin(), acc.end()};
  };
  for (int x = 0; x < N; ++x) res[static_cast<std::size_t>(x)] = resolve(x, 0);
  std::vector<int> free_index(static_cast<std::size_t>(N), -1);
  int nf = 0;
  for (int x = 0; x < N; ++x)
    if (!elim[static_cast<std::size_t>(x)]) free_index[static_cast<std::size_t>(x)] = nf++;
  for (int x = 0; x < N; ++x)
    for (const auto& g : res[static_cast<std::size_t>(x)])
      if (free_index[static_cast<std::size_t>(g.first)] < 0) {  // freed while resolving: re-resolve
        res[static_cast<std::size_t>(x)] = resolve(x, 0);
        break;
      }
  std::vector<Eigen::Triplet<double>> pt;
  for (int x = 0; x < N; ++x)
    for (const auto& g : res[static_cast<std::size_t>(x)]) pt.emplace_back(x, free_index[static_cast<std::size_t>(g.first)], g.second);
  SpMat P(N, nf);
  P.setFromTriplets(pt.begin(), pt.end());

  // The energy's matrix: L (ω-weighted graph Laplacian over all parts), a tiny pull to the
  // model instances as the gauge (translation), the handles.
  std::vector<std::vector<Edge>> edges(static_cast<std::size_t>(np));
  std::vector<Eigen::Triplet<double>> lt;
  double wsum = 0;
  long ecount = 0;
  for (int p = 0; p < np; ++p) {
    const PartTypeSpace& T = S.types[static_cast<std::size_t>(A.parts[static_cast<std::size_t>(p)].type)];
    edges[static_cast<std::size_t>(p)] = cotan_edges(T.mean);
    const int off = offset[static_cast<std::size_t>(p)];
    for (const Edge& e : edges[static_cast<std::size_t>(p)]) {
      lt.emplace_back(off + e.i, off + e.i, e.w);
      lt.emplace_back(off + e.j, off + e.j, e.w);
      lt.emplace_back(off + e.i, off + e.j, -e.w);
      lt.emplace_back(off + e.j, off + e.i, -e.w);
      wsum += e.w;
      ++ecount;
    }
  }
  const double wmean = ecount ? wsum / static_cast<double>(ecount) : 1.0;
  // Blending toward the pair geometry near each seam (Fig. 4.6c): an edge of part p in the band
  // of one of its docks takes the pair model's edge vector with weight g = exp(−d²/σ_bdr²) (d:
  // the edge midpoint's distance to the site on p's mean) and p's own with 1 − Σ g (g's
  // normalized where bands overlap). The weights per edge sum to ω, so the system matrix is the same.
  struct PairEdge {
    int part, edge, ri, rj;  // the part, its edge, the edge's endpoints' rows in the pair model
    double g;
  };
  struct PairTerm {
    const PartDock* rule;
    std::vector<int> rows;        // global vertex of each pair-model row
    std::vector<PairEdge> edges;
    Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
    Eigen::MatrixXd y;            // the pair instance
  };
  std::vector<PairTerm> pairs;
  std::vector<std::vector<double>> own(static_cast<std::size_t>(np));  // per part edge: its own factor
  for (int p = 0; p < np; ++p) own[static_cast<std::size_t>(p)].assign(edges[static_cast<std::size_t>(p)].size(), 1.0);
  if (o.blend) {
    std::vector<std::vector<double>> gsum(static_cast<std::size_t>(np));
    for (int p = 0; p < np; ++p) gsum[static_cast<std::size_t>(p)].assign(edges[static_cast<std::size_t>(p)].size(), 0.0);
    for (const Docked& dk : docked) {
      const PartDock& r = *dk.rule;
      if (r.band_a.empty() || r.band_b.empty() || r.pair.mean.rows() != static_cast<Eigen::Index>(r.band_a.size() + r.band_b.size())) continue;
      PairTerm t;
      t.rule = &r;
      t.y = r.pair.mean;
      const int pa = dk.same ? dk.d.part_a : dk.d.part_b, pb = dk.same ? dk.d.part_b : dk.d.part_a;
      auto side = [&](int part, int site, const std::vector<int>& band, double sigma, int row0) {
        const PartTypeSpace& T = S.types[static_cast<std::size_t>(A.parts[static_cast<std::size_t>(part)].type)];
        const int off = offset[static_cast<std::size_t>(part)];
        std::vector<int> row(static_cast<std::size_t>(T.mean.V.rows()), -1);
        for (std::size_t k = 0; k < band.size(); ++k) {
          row[static_cast<std::size_t>(band[k])] = row0 + static_cast<int>(k);
          t.rows.push_back(off + band[k]);
        }
        // distance of each band vertex to the site on the mean
        const auto& loop = T.sites[static_cast<std::size_t>(site)].vertices;
        std::vector<double> dist(static_cast<std::size_t>(T.mean.V.rows()), 0.0);
        for (int v : band) {
          double best = std::numeric_limits<double>::infinity();
          for (std::size_t k = 0; k < loop.size(); ++k) {
            const Eigen::Vector3d a = T.mean.V.row(loop[k]).transpose(), b = T.mean.V.row(loop[(k + 1) % loop.size()]).transpose();
            const Eigen::Vector3d q = T.mean.V.row(v).transpose();
            const double l2 = (b - a).squaredNorm();
            const double f = l2 > 0 ? std::clamp((q - a).dot(b - a) / l2, 0.0, 1.0) : 0.0;
            best = std::min(best, (a + f * (b - a) - q).norm());
          }
          dist[static_cast<std::size_t>(v)] = best;
        }
        const auto& E = edges[static_cast<std::size_t>(part)];
        for (std::size_t e = 0; e < E.size(); ++e) {
          const int ri = row[static_cast<std::size_t>(E[e].i)], rj = row[static_cast<std::size_t>(E[e].j)];
          if (ri < 0 || rj < 0) continue;
          const double dm = 0.5 * (dist[static_cast<std::size_t>(E[e].i)] + dist[static_cast<std::size_t>(E[e].j)]);
          const double g = std::exp(-dm * dm / (sigma * sigma));
          t.edges.push_back({part, static_cast<int>(e), ri, rj, g});
          gsum[static_cast<std::size_t>(part)][e] += g;
        }
      };
      side(pa, r.site_a, r.band_a, r.sigma_a, 0);
      side(pb, r.site_b, r.band_b, r.sigma_b, static_cast<int>(r.band_a.size()));
      pairs.push_back(std::move(t));
    }
    for (PairTerm& t : pairs)
      for (PairEdge& e : t.edges) e.g /= std::max(1.0, gsum[static_cast<std::size_t>(e.part)][static_cast<std::size_t>(e.edge)]);
    for (int p = 0; p < np; ++p)
      for (std::size_t e = 0; e < own[static_cast<std::size_t>(p)].size(); ++e)
        own[static_cast<std::size_t>(p)][e] = 1.0 - std::min(1.0, gsum[static_cast<std::size_t>(p)][e]);
  }
  R.blended_docks = static_cast<int>(pairs.size());
  const double eps = 1e-8 * wmean;
  Eigen::MatrixXd init(N, 3);
  for (int p = 0; p < np; ++p) init.middleRows(offset[static_cast<std::size_t>(p)], Y[static_cast<std::size_t>(p)].rows()) = Y[static_cast<std::size_t>(p)];
  Eigen::MatrixXd c = eps * init;
  for (int x = 0; x < N; ++x) lt.emplace_back(x, x, eps);
  const double hw = o.handle_weight * wmean;
  for (const SynthesisHandle& h : o.handles) {
    if (h.part < 0 || h.part >= np || h.vertex < 0 || h.vertex >= Y[static_cast<std::size_t>(h.part)].rows() || !h.position.allFinite())
      throw Error(ErrorKind::Usage, "synthesis: a handle names a vertex that is not in the layout, or its position is not finite");
    const int x = offset[static_cast<std::size_t>(h.part)] + h.vertex;
    lt.emplace_back(x, x, hw);
    c.row(x) += hw * h.position.transpose();
  }
  SpMat L(N, N);
  L.setFromTriplets(lt.begin(), lt.end());
  const SpMat Afree = P.transpose() * L * P;
  Eigen::SimplicialLDLT<SpMat> solver(Afree);
  if (solver.info() != Eigen::Success) throw Error(ErrorKind::Numerical, "synthesis: the assembly's system could not be factorized");
  std::vector<Eigen::Matrix3d> Rot(static_cast<std::size_t>(np), Eigen::Matrix3d::Identity());
  Eigen::MatrixXd V = init;
  double last = std::numeric_limits<double>::infinity();
  bool with_pairs = false;  // from the second iteration on (the pair instances need a first solve)
  auto energy = [&](const Eigen::MatrixXd& X) {
    double e = 0;
    for (int p = 0; p < np; ++p) {
      const int off = offset[static_cast<std::size_t>(p)];
      const Eigen::MatrixXd& y = Y[static_cast<std::size_t>(p)];
      const auto& E = edges[static_cast<std::size_t>(p)];
      for (std::size_t k = 0; k < E.size(); ++k) {
        const Edge& ed = E[k];
        const double f = with_pairs ? own[static_cast<std::size_t>(p)][k] : 1.0;
        e += f * ed.w * ((X.row(off + ed.i) - X.row(off + ed.j)).transpose() - Rot[static_cast<std::size_t>(p)] * (y.row(ed.i) - y.row(ed.j)).transpose()).squaredNorm();
      }
    }
    if (with_pairs)
      for (const PairTerm& t : pairs)
        for (const PairEdge& pe : t.edges) {
          const Edge& ed = edges[static_cast<std::size_t>(pe.part)][static_cast<std::size_t>(pe.edge)];
          const int off = offset[static_cast<std::size_t>(pe.part)];
          e += pe.g * ed.w * ((X.row(off + ed.i) - X.row(off + ed.j)).transpose() - t.R * (t.y.row(pe.ri) - t.y.row(pe.rj)).transpose()).squaredNorm();
        }
    return e;
  };
  for (int it = 0; it < o.iterations; ++it) {
    Eigen::MatrixXd b = c;
    for (int p = 0; p < np; ++p) {
      const int off = offset[static_cast<std::size_t>(p)];
      const Eigen::MatrixXd& y = Y[static_cast<std::size_t>(p)];
      const auto& E = edges[static_cast<std::size_t>(p)];
      for (std::size_t k = 0; k < E.size(); ++k) {
        const Edge& e = E[k];
        const double f = with_pairs ? own[static_cast<std::size_t>(p)][k] : 1.0;
        const Eigen::RowVector3d d = (Rot[static_cast<std::size_t>(p)] * (y.row(e.i) - y.row(e.j)).transpose()).transpose() * (f * e.w);
        b.row(off + e.i) += d;
        b.row(off + e.j) -= d;
      }
    }
    if (with_pairs)
      for (const PairTerm& t : pairs)
        for (const PairEdge& pe : t.edges) {
          const Edge& e = edges[static_cast<std::size_t>(pe.part)][static_cast<std::size_t>(pe.edge)];
          const int off = offset[static_cast<std::size_t>(pe.part)];
          const Eigen::RowVector3d d = (t.R * (t.y.row(pe.ri) - t.y.row(pe.rj)).transpose()).transpose() * (pe.g * e.w);
          b.row(off + e.i) += d;
          b.row(off + e.j) -= d;
        }
    const Eigen::MatrixXd bf = P.transpose() * b;
    Eigen::MatrixXd yf(nf, 3);
    for (int k = 0; k < 3; ++k) yf.col(k) = solver.solve(bf.col(k));
    V = P * yf;
    R.iterations = it + 1;
    // rotation fits: argmin Σ ω |(v_i − v_j) − R (y_i − y_j)|²
    for (int p = 0; p < np; ++p) {
      const int off = offset[static_cast<std::size_t>(p)];
      const Eigen::MatrixXd& y = Y[static_cast<std::size_t>(p)];
      Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
      for (const Edge& e : edges[static_cast<std::size_t>(p)])
        C += e.w * (V.row(off + e.i) - V.row(off + e.j)).transpose() * (y.row(e.i) - y.row(e.j));
      Eigen::JacobiSVD<Eigen::Matrix3d> svd(C, Eigen::ComputeFullU | Eigen::ComputeFullV);
      Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
      if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) D(2, 2) = -1;
      Rot[static_cast<std::size_t>(p)] = svd.matrixU() * D * svd.matrixV().transpose();
    }
    // the pair instances: each pair model fitted to the current seam region (its coefficients,
    // clamped to ±3σ), and its rotation
    for (PairTerm& t : pairs) {
      Eigen::MatrixXd Vk(static_cast<Eigen::Index>(t.rows.size()), 3);
      for (std::size_t k = 0; k < t.rows.size(); ++k) Vk.row(static_cast<Eigen::Index>(k)) = V.row(t.rows[k]);
      const ShapeModel& M = t.rule->pair;
      Eigen::VectorXd lam = M.modes.empty() ? Eigen::VectorXd() : model_coefficients(M, Vk);
      for (Eigen::Index k = 0; k < lam.size(); ++k) lam[k] = std::clamp(lam[k], -3.0, 3.0) * M.sigma[k];
      t.y = lam.size() ? model_instance(M, lam) : M.mean;
      Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
      for (const PairEdge& pe : t.edges) {
        const Edge& e = edges[static_cast<std::size_t>(pe.part)][static_cast<std::size_t>(pe.edge)];
        const int off = offset[static_cast<std::size_t>(pe.part)];
        C += pe.g * e.w * (V.row(off + e.i) - V.row(off + e.j)).transpose() * (t.y.row(pe.ri) - t.y.row(pe.rj));
      }
      Eigen::JacobiSVD<Eigen::Matrix3d> svd(C, Eigen::ComputeFullU | Eigen::ComputeFullV);
      Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
      if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) D(2, 2) = -1;
      t.R = svd.matrixU() * D * svd.matrixV().transpose();
    }
    const bool first = !with_pairs && !pairs.empty();
    with_pairs = !pairs.empty();
    const double e = energy(V);
    if (!first && std::abs(last - e) <= 1e-12 * std::max(1.0, e)) {
      last = e;
      break;
    }
    last = e;
  }
  R.energy = energy(V);
  // Output: shared seam vertices welded, T-junction vertices kept (on the other loop).
  std::vector<int> out_index(static_cast<std::size_t>(N), -1);
  std::vector<int> rep(static_cast<std::size_t>(N));
  for (int x = 0; x < N; ++x) {
    rep[static_cast<std::size_t>(x)] = x;
    const auto& r = res[static_cast<std::size_t>(x)];
    if (elim[static_cast<std::size_t>(x)]) {
      if (r.size() == 1 && std::abs(r[0].second - 1) < 1e-12) {
        rep[static_cast<std::size_t>(x)] = r[0].first;  // the free vertex it is
        ++R.welded;
      } else {
        ++R.t_junctions;
      }
    }
  }
  int nv = 0;
  std::vector<int> part_of(static_cast<std::size_t>(N), 0);
  for (int p = 0; p < np; ++p)
    for (int x = offset[static_cast<std::size_t>(p)]; x < offset[static_cast<std::size_t>(p) + 1]; ++x) part_of[static_cast<std::size_t>(x)] = p;
  for (int x = 0; x < N; ++x)
    if (rep[static_cast<std::size_t>(x)] == x) {
      out_index[static_cast<std::size_t>(x)] = nv++;
      R.vertex_part.push_back(part_of[static_cast<std::size_t>(x)]);
    }
  R.mesh.V.resize(nv, 3);
  for (int x = 0; x < N; ++x)
    if (rep[static_cast<std::size_t>(x)] == x) R.mesh.V.row(out_index[static_cast<std::size_t>(x)]) = V.row(x) * S.scale;
  long nfaces = 0;
  for (int p = 0; p < np; ++p) nfaces += S.types[static_cast<std::size_t>(A.parts[static_cast<std::size_t>(p)].type)].mean.F.rows();
  R.mesh.F.resize(nfaces, 3);
  long fi = 0;
  for (int p = 0; p < np; ++p) {
    const PartTypeSpace& T = S.types[static_cast<std::size_t>(A.parts[static_cast<std::size_t>(p)].type)];
    for (Eigen::Index f = 0; f < T.mean.F.rows(); ++f, ++fi) {
      for (int k = 0; k < 3; ++k) R.mesh.F(fi, k) = out_index[static_cast<std::size_t>(rep[static_cast<std::size_t>(offset[static_cast<std::size_t>(p)] + T.mean.F(f, k))])];
      R.face_part.push_back(p);
      R.face_type.push_back(T.type);
    }
  }
  return R;
}

}  // namespace meshmatch
