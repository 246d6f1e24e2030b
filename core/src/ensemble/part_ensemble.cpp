#include <meshmatch/ensemble/part_ensemble.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <tuple>

#include <meshmatch/ensemble/ensemble.h>
#include <meshmatch/ensemble/surface_projection.h>
#include <meshmatch/util/error.h>
#include <meshmatch/util/parallel.h>

namespace meshmatch {

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }
constexpr double kPi = 3.14159265358979323846;

Eigen::MatrixXd positions_on(const Mesh& M, const std::vector<SurfacePoint>& pts) {
  Eigen::MatrixXd X(static_cast<Eigen::Index>(pts.size()), 3);
  for (std::size_t j = 0; j < pts.size(); ++j) {
    const SurfacePoint& p = pts[j];
    Eigen::Vector3d x = Eigen::Vector3d::Zero();
    for (int c = 0; c < 3; ++c) x += p.b[c] * M.V.row(M.F(p.face, c)).transpose();
    X.row(static_cast<Eigen::Index>(j)) = x.transpose();
  }
  return X;
}

// Closest point of the polyline through rows `loop` of X (closed) to q: the parameter k + f
// and the squared distance.
template <class Matrix>
double closest_on_loop(const Matrix& X, const std::vector<int>& loop, const Eigen::Vector3d& q, double& param) {
  double best = std::numeric_limits<double>::infinity();
  param = 0;
  const std::size_t L = loop.size();
  for (std::size_t k = 0; k < L; ++k) {
    const Eigen::Vector3d a = X.row(loop[k]).transpose(), b = X.row(loop[(k + 1) % L]).transpose();
    const Eigen::Vector3d ab = b - a;
    const double l2 = ab.squaredNorm();
    const double f = l2 > 0 ? std::clamp((q - a).dot(ab) / l2, 0.0, 1.0) : 0.0;
    const double d = (a + f * ab - q).squaredNorm();
    if (d < best) best = d, param = static_cast<double>(k) + f;
  }
  return best;
}

template <class Matrix>
Eigen::Vector3d at_param(const Matrix& X, const std::vector<int>& loop, double t) {
  const std::size_t L = loop.size();
  double k = std::floor(t);
  const double f = t - k;
  const std::size_t a = static_cast<std::size_t>(static_cast<long>(k) % static_cast<long>(L) + static_cast<long>(L)) % L;
  return (1 - f) * X.row(loop[a]).transpose() + f * X.row(loop[(a + 1) % L]).transpose();
}

double loop_diameter(const Eigen::MatrixXd& X, const std::vector<int>& loop) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (int v : loop) c += X.row(v).transpose();
  c /= static_cast<double>(loop.size());
  double r = 0;
  for (int v : loop) r += (X.row(v).transpose() - c).norm();
  return 2 * r / static_cast<double>(loop.size());
}

// The largest extent of a point set (its bounding box diagonal).
double part_diameter(const Eigen::MatrixXd& X) {
  return X.rows() ? (X.colwise().maxCoeff() - X.colwise().minCoeff()).norm() : 0.0;
}

double mean_edge_length(const Mesh& M) {
  double s = 0;
  for (Eigen::Index f = 0; f < M.F.rows(); ++f)
    for (int c = 0; c < 3; ++c) s += (M.V.row(M.F(f, c)) - M.V.row(M.F(f, (c + 1) % 3))).norm();
  return M.F.rows() ? s / (3.0 * static_cast<double>(M.F.rows())) : 1.0;
}

SurfacePoint vertex_point(const Mesh& M, int v, const std::vector<int>& face_of) {
  SurfacePoint p;
  p.face = face_of[static_cast<std::size_t>(v)];
  for (int c = 0; c < 3; ++c) p.b[c] = M.F(p.face, c) == v ? 1.0 : 0.0;
  return p;
}

std::vector<int> first_faces(const Mesh& M) {
  std::vector<int> face_of(static_cast<std::size_t>(M.V.rows()), -1);
  for (Eigen::Index f = 0; f < M.F.rows(); ++f)
    for (int c = 0; c < 3; ++c)
      if (face_of[static_cast<std::size_t>(M.F(f, c))] < 0) face_of[static_cast<std::size_t>(M.F(f, c))] = static_cast<int>(f);
  return face_of;
}

ShapeModel single_model(const Eigen::MatrixXd& X, const Eigen::VectorXd& w) {
  ShapeModel m;
  m.mean = X;
  m.aligned = {X};
  m.rotation = {Eigen::Matrix3d::Identity()};
  m.translation = {Eigen::Vector3d::Zero()};
  m.weights = w;
  m.sigma = Eigen::VectorXd();
  m.eigenvalues = Eigen::VectorXd();
  m.coefficients = Eigen::MatrixXd(1, 0);
  return m;
}


// The matcher's map of the urshape's vertices restricted to the type's piece on input i (a point
// off the piece goes to its closest point on the piece).
std::vector<SurfacePoint> restricted_map(const Mesh& Mi, const PartInstance& Pi, const std::vector<SurfacePoint>& all,
                                         const std::vector<int>& urshape_vertices, const std::vector<int>& labels, int type) {
  const SurfaceProjector on_piece(Pi.mesh);
  std::vector<SurfacePoint> pts;
  for (int v : urshape_vertices) {
    SurfacePoint p = all[static_cast<std::size_t>(v)];
    if (labels[static_cast<std::size_t>(p.face)] != type) {
      Eigen::Vector3d x = Eigen::Vector3d::Zero();
      for (int c = 0; c < 3; ++c) x += p.b[c] * Mi.V.row(Mi.F(p.face, c)).transpose();
      const SurfacePoint q = on_piece.project_global(x);
      p.face = Pi.faces[static_cast<std::size_t>(q.face)];
      for (int c = 0; c < 3; ++c) p.b[c] = q.b[c];
    }
    pts.push_back(p);
  }
  return pts;
}

// The piece's loops in input coordinates, and each loop's centroid.
std::vector<Eigen::Vector3d> loop_centroids(const PartInstance& P, const Mesh& M) {
  std::vector<Eigen::Vector3d> c;
  for (const auto& l : P.loops) {
    Eigen::Vector3d s = Eigen::Vector3d::Zero();
    for (int v : l) s += M.V.row(P.vertices[static_cast<std::size_t>(v)]).transpose();
    c.push_back(s / static_cast<double>(l.size()));
  }
  return c;
}

// Does the map send every docking site of the urshape to the piece's loop bordering the same
// type (the part graph)? A site's loop is the piece loop nearest to its points.
bool graph_consistent(const Mesh& Mi, const PartInstance& Pi, const PartTypeModel& T, const std::vector<SurfacePoint>& pts) {
  const Eigen::MatrixXd X = positions_on(Mi, pts);
  const std::vector<Eigen::Vector3d> cen = loop_centroids(Pi, Mi);
  for (const PartSite& s : T.sites) {
    if (s.neighbour < 0) continue;
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (int u : s.vertices) c += X.row(u).transpose();
    c /= static_cast<double>(s.vertices.size());
    int best = -1;
    double bd = std::numeric_limits<double>::infinity();
    for (std::size_t l = 0; l < cen.size(); ++l) {
      const double d = (cen[l] - c).squaredNorm();
      if (d < bd) bd = d, best = static_cast<int>(l);
    }
    if (best < 0) return false;
    const int got = Pi.loop_neighbour[static_cast<std::size_t>(best)];
    const bool has = std::find(Pi.loop_neighbour.begin(), Pi.loop_neighbour.end(), s.neighbour) != Pi.loop_neighbour.end();
    // a site whose neighbour type this piece lacks (another part docks there: a swap) must land
    // at a loop whose neighbour the urshape lacks
    bool source_has_got = false;
    for (const PartSite& t : T.sites) source_has_got |= t.neighbour == got;
    if (has ? got != s.neighbour : source_has_got) return false;
  }
  return true;
}

// A similarity of the source piece onto piece Pi from the part graph — each site's loop
// centroid onto the centroid of Pi's loop bordering the same type, the area centroids onto each
// other, scale √(area ratio) — refined by 10 rounds of ICP (closest points on Pi, rotation and
// translation), then every urshape vertex's closest point on Pi.
std::vector<SurfacePoint> rigid_initialization(const PartInstance& Src, const Mesh& Ms, const PartInstance& Pi, const Mesh& Mi,
                                               const PartTypeModel& T) {
  const double scale = std::sqrt(std::max(surface_area(Pi.mesh), 1e-300) / std::max(surface_area(Src.mesh), 1e-300));
  auto area_centroid = [](const Mesh& M) {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    double a = 0;
    for (Eigen::Index f = 0; f < M.F.rows(); ++f) {
      const Eigen::Vector3d p = M.V.row(M.F(f, 0)), q = M.V.row(M.F(f, 1)), r = M.V.row(M.F(f, 2));
      const double w = 0.5 * (q - p).cross(r - p).norm();
      c += w * (p + q + r) / 3;
      a += w;
    }
    return a > 0 ? Eigen::Vector3d(c / a) : Eigen::Vector3d::Zero();
  };
  std::vector<Eigen::Vector3d> A{area_centroid(Src.mesh)}, B{area_centroid(Pi.mesh)};
  const std::vector<Eigen::Vector3d> cs = loop_centroids(Src, Ms), ci = loop_centroids(Pi, Mi);
  std::vector<char> used_s(Src.loops.size(), 0), used_l(Pi.loops.size(), 0);
  for (std::size_t s = 0; s < Src.loops.size(); ++s)
    for (std::size_t l = 0; l < Pi.loops.size(); ++l)
      if (!used_l[l] && Pi.loop_neighbour[l] == Src.loop_neighbour[s]) {
        A.push_back(cs[s]);
        B.push_back(ci[l]);
        used_s[s] = used_l[l] = 1;
        break;
      }
  {  // one site left on each side (a swapped part docks there): they correspond
    int ls = -1, ll = -1, ns = 0, nl = 0;
    for (std::size_t s = 0; s < used_s.size(); ++s)
      if (!used_s[s]) ls = static_cast<int>(s), ++ns;
    for (std::size_t l = 0; l < used_l.size(); ++l)
      if (!used_l[l]) ll = static_cast<int>(l), ++nl;
    if (ns == 1 && nl == 1) {
      A.push_back(cs[static_cast<std::size_t>(ls)]);
      B.push_back(ci[static_cast<std::size_t>(ll)]);
    }
  }
  Eigen::MatrixXd XA(static_cast<Eigen::Index>(A.size()), 3), XB(static_cast<Eigen::Index>(B.size()), 3);
  for (std::size_t k = 0; k < A.size(); ++k) XA.row(static_cast<Eigen::Index>(k)) = scale * A[k].transpose(), XB.row(static_cast<Eigen::Index>(k)) = B[k].transpose();
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  const Eigen::VectorXd wa = Eigen::VectorXd::Constant(XA.rows(), 1.0 / static_cast<double>(XA.rows()));
  if (XA.rows() >= 2) weighted_rigid_fit(XA, XB, wa, R, t);
  else t = XB.row(0).transpose() - XA.row(0).transpose();
  Eigen::MatrixXd U = T.urshape.V * scale;
  const SurfaceProjector on_piece(Pi.mesh);
  const Eigen::VectorXd w = urshape_weights(T.urshape);
  std::vector<SurfacePoint> q(static_cast<std::size_t>(U.rows()));
  for (int round = 0; round <= 10; ++round) {
    const Eigen::MatrixXd Y = (U * R.transpose()).rowwise() + t.transpose();
    Eigen::MatrixXd C(U.rows(), 3);
    for (Eigen::Index j = 0; j < U.rows(); ++j) {
      q[static_cast<std::size_t>(j)] = on_piece.project_global(Y.row(j).transpose());
      C.row(j) = on_piece.position(q[static_cast<std::size_t>(j)]).transpose();
    }
    if (round == 10) break;
    weighted_rigid_fit(U, C, w, R, t);
  }
  std::vector<SurfacePoint> pts;
  for (const SurfacePoint& p : q) {
    SurfacePoint g = p;
    g.face = Pi.faces[static_cast<std::size_t>(p.face)];
    pts.push_back(g);
  }
  return pts;
}

}  // namespace

Eigen::MatrixXd part_positions(const PartEnsemble& E, const std::vector<Mesh>& unit, int type, int k) {
  const PartTypeModel& T = E.types[static_cast<std::size_t>(type)];
  return positions_on(unit[static_cast<std::size_t>(T.shapes[static_cast<std::size_t>(k)])], T.points[static_cast<std::size_t>(k)]);
}

namespace {

// The docks read off the current points: for each type's site, on each shape, the other type's
// site its points lie next to.
std::vector<PartDock> find_docks(const std::vector<PartTypeModel>& types, const std::vector<std::vector<Eigen::MatrixXd>>& X, int n) {
  std::map<std::array<int, 4>, PartDock> found;
  for (int i = 0; i < n; ++i) {
    for (const PartTypeModel& P : types) {
      const auto ip = std::find(P.shapes.begin(), P.shapes.end(), i);
      if (ip == P.shapes.end()) continue;
      const Eigen::MatrixXd& XP = X[static_cast<std::size_t>(P.type)][static_cast<std::size_t>(ip - P.shapes.begin())];
      for (std::size_t s = 0; s < P.sites.size(); ++s) {
        if (P.sites[s].neighbour < 0) continue;
        const double diam = loop_diameter(XP, P.sites[s].vertices);
        double best = std::numeric_limits<double>::infinity();
        int bq = -1, bt = -1;
        for (const PartTypeModel& Q : types) {
          if (Q.type == P.type) continue;
          const auto iq = std::find(Q.shapes.begin(), Q.shapes.end(), i);
          if (iq == Q.shapes.end()) continue;
          const Eigen::MatrixXd& XQ = X[static_cast<std::size_t>(Q.type)][static_cast<std::size_t>(iq - Q.shapes.begin())];
          for (std::size_t t = 0; t < Q.sites.size(); ++t) {
            double d = 0, par = 0;
            for (int v : P.sites[s].vertices) d += std::sqrt(closest_on_loop(XQ, Q.sites[t].vertices, XP.row(v).transpose(), par));
            d /= static_cast<double>(P.sites[s].vertices.size());
            if (d < best) best = d, bq = Q.type, bt = static_cast<int>(t);
          }
        }
        if (bq < 0 || !(best < 0.25 * diam)) continue;
        std::array<int, 4> key{P.type, static_cast<int>(s), bq, bt};
        if (std::make_pair(bq, bt) < std::make_pair(P.type, static_cast<int>(s))) key = {bq, bt, P.type, static_cast<int>(s)};
        PartDock& D = found[key];
        D.type_a = key[0], D.site_a = key[1], D.type_b = key[2], D.site_b = key[3];
        if (std::find(D.shapes.begin(), D.shapes.end(), i) == D.shapes.end()) D.shapes.push_back(i);
      }
    }
  }
  // partner parameters: circular means over the shapes of the closest-point parameters
  std::vector<PartDock> out;
  for (auto& kv : found) {
    PartDock D = kv.second;
    std::sort(D.shapes.begin(), D.shapes.end());
    auto partner = [&](int ta, int sa, int tb, int sb) {
      const PartTypeModel& A = types[static_cast<std::size_t>(ta)];
      const PartTypeModel& B = types[static_cast<std::size_t>(tb)];
      const auto& la = A.sites[static_cast<std::size_t>(sa)].vertices;
      const auto& lb = B.sites[static_cast<std::size_t>(sb)].vertices;
      const double L = static_cast<double>(lb.size());
      std::vector<double> c(la.size(), 0.0), s(la.size(), 0.0);
      for (int i : D.shapes) {
        const Eigen::MatrixXd& XA = X[static_cast<std::size_t>(ta)][static_cast<std::size_t>(std::find(A.shapes.begin(), A.shapes.end(), i) - A.shapes.begin())];
        const Eigen::MatrixXd& XB = X[static_cast<std::size_t>(tb)][static_cast<std::size_t>(std::find(B.shapes.begin(), B.shapes.end(), i) - B.shapes.begin())];
        for (std::size_t k = 0; k < la.size(); ++k) {
          double par = 0;
          closest_on_loop(XB, lb, XA.row(la[k]).transpose(), par);
          c[k] += std::cos(2 * kPi * par / L);
          s[k] += std::sin(2 * kPi * par / L);
        }
      }
      std::vector<double> r(la.size());
      for (std::size_t k = 0; k < la.size(); ++k) {
        double a = std::atan2(s[k], c[k]);
        if (a < 0) a += 2 * kPi;
        r[k] = std::min(a / (2 * kPi) * L, std::nextafter(L, 0.0));
      }
      return r;
    };
    // Types cut from one input whose sites are the same vertices there share them exactly
    // (Fig. 4.6a); else the circular means of the closest-point parameters.
    auto shared = [&](int ta, int sa, int tb, int sb, std::vector<double>& r) {
      const PartTypeModel& A = types[static_cast<std::size_t>(ta)];
      const PartTypeModel& B = types[static_cast<std::size_t>(tb)];
      if (A.source != B.source) return false;
      const auto& la = A.sites[static_cast<std::size_t>(sa)].vertices;
      const auto& lb = B.sites[static_cast<std::size_t>(sb)].vertices;
      std::map<int, int> at;
      for (std::size_t k = 0; k < lb.size(); ++k) at[B.urshape_vertices[static_cast<std::size_t>(lb[k])]] = static_cast<int>(k);
      r.clear();
      for (int u : la) {
        const auto it = at.find(A.urshape_vertices[static_cast<std::size_t>(u)]);
        if (it == at.end()) return false;
        r.push_back(it->second);
      }
      return true;
    };
    if (!shared(D.type_a, D.site_a, D.type_b, D.site_b, D.a_on_b) || !shared(D.type_b, D.site_b, D.type_a, D.site_a, D.b_on_a)) {
      D.a_on_b = partner(D.type_a, D.site_a, D.type_b, D.site_b);
      D.b_on_a = partner(D.type_b, D.site_b, D.type_a, D.site_a);
    }
    out.push_back(std::move(D));
  }
  return out;
}

// Every vertex of input a placed on the nearest of a's deformed urshapes: its type (−1: none)
// and its point there. Ties (a shared boundary) go to the type of the vertex's first face in
// the optimized segmentation.
struct Placement {
  std::vector<int> type;
  std::vector<SurfacePoint> at;
};

Placement place_on_types(const PartEnsemble& E, const std::vector<Mesh>& unit, int a) {
  const Mesh& A = unit[static_cast<std::size_t>(a)];
  std::vector<int> types_a;
  std::vector<Mesh> def;
  for (const PartTypeModel& T : E.types) {
    const auto it = std::find(T.shapes.begin(), T.shapes.end(), a);
    if (it == T.shapes.end()) continue;
    types_a.push_back(T.type);
    Mesh Dm;
    Dm.V = positions_on(A, T.points[static_cast<std::size_t>(it - T.shapes.begin())]);
    Dm.F = T.urshape.F;
    def.push_back(std::move(Dm));
  }
  std::vector<SurfaceProjector> on_a;
  on_a.reserve(def.size());
  for (const Mesh& Dm : def) on_a.emplace_back(Dm);
  const std::vector<int> face_of = first_faces(A);
  Placement P;
  P.type.assign(static_cast<std::size_t>(A.V.rows()), -1);
  P.at.assign(static_cast<std::size_t>(A.V.rows()), SurfacePoint{});
  for (Eigen::Index v = 0; v < A.V.rows(); ++v) {
    const int fv = face_of[static_cast<std::size_t>(v)];
    const int want = fv >= 0 ? E.labels[static_cast<std::size_t>(a)][static_cast<std::size_t>(fv)] : -1;
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < on_a.size(); ++k) {
      const SurfacePoint p = on_a[k].project_global(A.V.row(v).transpose());
      double d = (on_a[k].position(p) - A.V.row(v).transpose()).squaredNorm();
      if (types_a[k] == want) d -= 1e-12;
      if (d < best) best = d, P.type[static_cast<std::size_t>(v)] = types_a[k], P.at[static_cast<std::size_t>(v)] = p;
    }
  }
  return P;
}

// The placed vertices carried to input b: the same urshape point on b's deformed urshape,
// projected onto b (face −1 / vertex −1 where b lacks the type).
void map_placement(const PartEnsemble& E, const std::vector<Mesh>& unit, const Placement& P, int b, std::vector<SurfacePoint>& points,
                   std::vector<int>& vertices) {
  const Mesh& B = unit[static_cast<std::size_t>(b)];
  std::vector<Eigen::MatrixXd> XB(E.types.size());
  for (const PartTypeModel& T : E.types) {
    const auto it = std::find(T.shapes.begin(), T.shapes.end(), b);
    if (it != T.shapes.end()) XB[static_cast<std::size_t>(T.type)] = positions_on(B, T.points[static_cast<std::size_t>(it - T.shapes.begin())]);
  }
  const SurfaceProjector on_b(B);
  points.assign(P.type.size(), SurfacePoint{-1, {1, 0, 0}});
  vertices.assign(P.type.size(), -1);
  for (std::size_t v = 0; v < P.type.size(); ++v) {
    const int type = P.type[v];
    if (type < 0 || XB[static_cast<std::size_t>(type)].rows() == 0) continue;  // the type is absent on b
    const PartTypeModel& T = E.types[static_cast<std::size_t>(type)];
    const SurfacePoint& u = P.at[v];
    Eigen::Vector3d x = Eigen::Vector3d::Zero();
    for (int c = 0; c < 3; ++c) x += u.b[c] * XB[static_cast<std::size_t>(type)].row(T.urshape.F(u.face, c)).transpose();
    const SurfacePoint p = on_b.project_global(x);
    points[v] = p;
    int nearest = B.F(p.face, 0);
    double bd = std::numeric_limits<double>::infinity();
    const Eigen::Vector3d px = on_b.position(p);
    for (int c = 0; c < 3; ++c) {
      const double d = (B.V.row(B.F(p.face, c)).transpose() - px).squaredNorm();
      if (d < bd) bd = d, nearest = B.F(p.face, c);
    }
    vertices[v] = nearest;
  }
}


// The synchronization's part rules (map_synchronization.h): compositions only through inputs
// that have the vertex's part type (vertex_types: a vertex takes the type most of its faces
// have, the lowest on ties) and never more often across layouts than the direct map
// (input_layouts: inputs with the same set of part types share a layout).
void part_synchronization_rules(const std::vector<Mesh>& inputs, const std::vector<PartDecomposition>& D, MapSynchronizationOptions& so) {
  const std::size_t n = inputs.size();
  std::vector<std::vector<char>> layouts;
  so.input_layouts.clear();
  so.vertex_types.assign(n, {});
  for (std::size_t i = 0; i < n; ++i) {
    std::vector<char> present;
    for (int t : D[i].part_of_type) present.push_back(t >= 0 ? 1 : 0);
    while (!present.empty() && !present.back()) present.pop_back();
    const auto it = std::find(layouts.begin(), layouts.end(), present);
    so.input_layouts.push_back(static_cast<int>(it - layouts.begin()));
    if (it == layouts.end()) layouts.push_back(present);

    const Mesh& M = inputs[i];
    const std::size_t types = D[i].part_of_type.size();
    std::vector<int> count(static_cast<std::size_t>(M.V.rows()) * types, 0);  // [vertex · types + type]
    for (Eigen::Index f = 0; f < M.F.rows(); ++f)
      for (int c = 0; c < 3; ++c) ++count[static_cast<std::size_t>(M.F(f, c)) * types + static_cast<std::size_t>(D[i].labels[static_cast<std::size_t>(f)])];
    std::vector<int>& vt = so.vertex_types[i];
    vt.assign(static_cast<std::size_t>(M.V.rows()), -1);  // (a vertex in no face: any)
    for (std::size_t v = 0; v < vt.size(); ++v) {
      const int* c = count.data() + v * types;
      const std::size_t best = static_cast<std::size_t>(std::max_element(c, c + types) - c);  // (the first maximum)
      if (types > 0 && c[best] > 0) vt[v] = static_cast<int>(best);
    }
  }
}

}  // namespace

PartEnsemble build_part_ensemble(const std::vector<Mesh>& inputs, const std::vector<std::vector<int>>& labels,
                                 const PartEnsembleOptions& o) {
  const int n = static_cast<int>(inputs.size());
  if (n < 3) throw Error(ErrorKind::Usage, "an ensemble needs at least 3 meshes (got " + std::to_string(n) + ")");
  if (static_cast<int>(labels.size()) != n) throw Error(ErrorKind::Usage, "parts: one label list per input is needed");
  if (o.hub < 0 || o.hub >= n) throw Error(ErrorKind::Usage, "hub " + std::to_string(o.hub) + " is not an input (0 … " + std::to_string(n - 1) + ")");
  if (o.boundary_rounds < 0 || !(o.boundary_weight >= 0) || !(o.consistency_weight >= 0))
    throw Error(ErrorKind::Usage, "part ensemble options: boundary_rounds ≥ 0, weights ≥ 0");
  if (o.sync_neighbours < 0 || o.ring_max_vertices < 0 || o.synchronize.rounds < 0)
    throw Error(ErrorKind::Usage, "part ensemble options: sync_neighbours, ring_max_vertices and synchronize.rounds must be ≥ 0");
  if (!o.landmarks.empty()) {
    if (static_cast<int>(o.landmarks.size()) != n) throw Error(ErrorKind::Usage, "landmarks: one list per input is needed");
    for (int i = 0; i < n; ++i) {
      const auto& l = o.landmarks[static_cast<std::size_t>(i)];
      if (l.size() != o.landmarks[0].size())
        throw Error(ErrorKind::Usage, "landmarks: input " + std::to_string(i) + " has " + std::to_string(l.size()) + " landmarks, input 0 has " +
                                          std::to_string(o.landmarks[0].size()) + " (give −1 for one an input lacks)");
      for (int v : l)
        if (v < -1 || v >= inputs[static_cast<std::size_t>(i)].V.rows())
          throw Error(ErrorKind::Usage, "landmarks: input " + std::to_string(i) + " has landmark vertex " + std::to_string(v) + ", out of range");
    }
    if (!(o.landmark_weight >= 0)) throw Error(ErrorKind::Usage, "landmarks: the weight must be ≥ 0");
  }
  auto landmark_pairs = [&](int a, int b) {
    std::vector<std::pair<int, int>> p;
    if (o.landmarks.empty()) return p;
    for (std::size_t k = 0; k < o.landmarks[0].size(); ++k) {
      const int va = o.landmarks[static_cast<std::size_t>(a)][k], vb = o.landmarks[static_cast<std::size_t>(b)][k];
      if (va >= 0 && vb >= 0) p.push_back({va, vb});
    }
    return p;
  };
  auto stage = [&](const char* s, double f) {
    if (o.progress && !o.progress(s, f)) throw Error(ErrorKind::Cancelled, "ensemble cancelled");
  };
  PartEnsemble E;
  E.hub = o.hub;
  const std::vector<Mesh> unit = unit_area_inputs(inputs, &E.scale);

  // 1. decomposition
  std::vector<PartDecomposition> D;
  int K = 0;
  for (int i = 0; i < n; ++i) {
    try {
      D.push_back(decompose_parts(unit[static_cast<std::size_t>(i)], labels[static_cast<std::size_t>(i)], o.parts));
    } catch (const Error& e) {
      throw Error(e.kind(), "input " + std::to_string(i) + ": " + e.what());
    }
    E.labels_initial.push_back(D.back().labels);
    E.relabeled.push_back(D.back().relabeled_faces);
    K = std::max(K, static_cast<int>(D.back().part_of_type.size()));
  }
  auto piece = [&](int i, int t) -> const PartInstance* {
    const auto& pt = D[static_cast<std::size_t>(i)].part_of_type;
    if (t >= static_cast<int>(pt.size()) || pt[static_cast<std::size_t>(t)] < 0) return nullptr;
    return &D[static_cast<std::size_t>(i)].parts[static_cast<std::size_t>(pt[static_cast<std::size_t>(t)])];
  };
  E.types.resize(static_cast<std::size_t>(K));
  for (int t = 0; t < K; ++t) {
    PartTypeModel& T = E.types[static_cast<std::size_t>(t)];
    T.type = t;
    for (int i = 0; i < n; ++i)
      if (piece(i, t)) T.shapes.push_back(i);
    if (T.shapes.empty()) continue;
    T.source = piece(E.hub, t) ? E.hub : T.shapes.front();
    const PartInstance& S = *piece(T.source, t);
    T.urshape = S.mesh;
    T.urshape_vertices = S.vertices;
    for (std::size_t l = 0; l < S.loops.size(); ++l) T.sites.push_back({S.loops[l], S.loop_neighbour[l]});
    for (int i : T.shapes) {
      const PartInstance& Pi = *piece(i, t);
      if (Pi.loops.size() != S.loops.size() || Pi.euler != S.euler)
        throw Error(ErrorKind::Usage, "parts: type " + std::to_string(t) + " has " + std::to_string(Pi.loops.size()) + " boundary loops (Euler characteristic " +
                                          std::to_string(Pi.euler) + ") on input " + std::to_string(i) + " but " + std::to_string(S.loops.size()) + " (" +
                                          std::to_string(S.euler) + ") on input " + std::to_string(T.source) +
                                          ": every piece of a type needs the same topology");
    }
  }

  // 2. initial points
  auto t0 = Clock::now();
  std::map<std::pair<int, int>, std::vector<SurfacePoint>> matched;  // (source, input) → source vertices on input
  {
    std::vector<std::pair<int, int>> need;
    for (const PartTypeModel& T : E.types)
      for (int i : T.shapes)
        if (i != T.source && o.initialization == PartEnsembleOptions::Initialization::Matcher &&
            std::find(need.begin(), need.end(), std::make_pair(T.source, i)) == need.end())
          need.push_back({T.source, i});
    if (o.initial_map) {
      int done = 0;
      for (const auto& pr : need) {
        matched[pr] = o.initial_map(pr.first, pr.second);
        if (static_cast<Eigen::Index>(matched[pr].size()) != inputs[static_cast<std::size_t>(pr.first)].V.rows())
          throw Error(ErrorKind::Usage, "the given map from input " + std::to_string(pr.first) + " to input " + std::to_string(pr.second) +
                                            " is not one point per vertex of input " + std::to_string(pr.first));
        for (const SurfacePoint& p : matched[pr])
          if (p.face < 0 || p.face >= inputs[static_cast<std::size_t>(pr.second)].F.rows())
            throw Error(ErrorKind::Usage, "the given map to input " + std::to_string(pr.second) + " refers to a face out of range");
        stage("match", static_cast<double>(++done) / static_cast<double>(need.size()));
      }
    } else {
      // The ring (sync_neighbours): each input other than the hub also matched to its K/2 next
      // ones, on simplified copies, as build_ensemble does (ensemble.h), and every matched map
      // synchronized before the pieces take theirs. Only the types' sources' maps are used after.
      EnsembleBuildOptions ring;
      ring.hub = E.hub;
      ring.sync_neighbours = o.sync_neighbours;
      ring.ring_max_vertices = o.ring_max_vertices;
      ring.synchronize = o.synchronize;
      const bool sync = o.sync_neighbours > 0 && o.synchronize.rounds > 0 && o.initialization == PartEnsembleOptions::Initialization::Matcher;
      std::vector<std::pair<int, int>> pairs = need;
      if (sync)
        for (const auto& pr : ensemble_match_pairs(n, ring))
          if (pr.first != E.hub && pr.second != E.hub && std::find(pairs.begin(), pairs.end(), pr) == pairs.end() &&
              std::find(pairs.begin(), pairs.end(), std::make_pair(pr.second, pr.first)) == pairs.end())
            pairs.push_back(pr);
      E.matches = static_cast<int>(pairs.size());
      auto is_ring = [&](std::size_t k) { return k >= need.size(); };
      // side by side on the threads (match_batch.h: the same maps as one after the other)
      std::vector<std::vector<SurfacePoint>> out(pairs.size()), back(pairs.size());
      // An input of several matches is prepared once (the same maps, matcher.h PreparedShape): per
      // input one for the sources' options ([0]) and one for the ring's ([1]); without the ring
      // only sources are shared, as before.
      const auto prepared = prepare_ensemble_inputs(inputs, pairs, is_ring, ring, o.match, sync,
                                                    [&](double) { return !o.progress || o.progress("match", 0.0); });
      auto match = [&](std::size_t k, const MatchOptions& batch_options) {
        const auto& pr = pairs[k];
        const auto& pp = prepared[is_ring(k) ? 1 : 0];
        const MatchOptions mo = is_ring(k) ? ensemble_pair_match_options(ring, batch_options, pr.first, pr.second) : batch_options;
        Matcher M(inputs[static_cast<std::size_t>(pr.first)], inputs[static_cast<std::size_t>(pr.second)], mo, pp[static_cast<std::size_t>(pr.first)],
                  pp[static_cast<std::size_t>(pr.second)]);
        M.run();
        const std::vector<std::pair<int, int>> lp = landmark_pairs(pr.first, pr.second);
        if (!lp.empty()) M.rerun(M.result().chosen, lp);  // the landmarks as the matcher's added constraints
        out[k] = M.result().source_to_target_points;
        if (sync) back[k] = M.result().target_to_source_points;
      };
      auto size_of = [&](std::size_t k) {
        return static_cast<long long>(std::max(inputs[static_cast<std::size_t>(pairs[k].first)].V.rows(), inputs[static_cast<std::size_t>(pairs[k].second)].V.rows()));
      };
      E.concurrent_matches = run_match_batch(pairs.size(), o.match, match, size_of,
                                             [&](double f) { return !o.progress || o.progress("match", f); }, o.matches);
      if (sync) {
        std::vector<std::vector<std::vector<SurfacePoint>>> pts(static_cast<std::size_t>(n), std::vector<std::vector<SurfacePoint>>(static_cast<std::size_t>(n)));
        for (std::size_t k = 0; k < pairs.size(); ++k) {
          pts[static_cast<std::size_t>(pairs[k].first)][static_cast<std::size_t>(pairs[k].second)] = std::move(out[k]);
          pts[static_cast<std::size_t>(pairs[k].second)][static_cast<std::size_t>(pairs[k].first)] = std::move(back[k]);
        }
        MapSynchronizationOptions so = ensemble_synchronization_options(ring);
        so.progress = [&](double f) { return !o.progress || o.progress("synchronize", f); };
        part_synchronization_rules(inputs, D, so);
        MapSynchronizationResult sr = synchronize_maps(unit, std::move(pts), so);
        E.synchronization_changed = sr.changed;
        for (const auto& pr : need) matched[pr] = std::move(sr.maps[static_cast<std::size_t>(pr.first)][static_cast<std::size_t>(pr.second)]);
      } else {
        for (std::size_t k = 0; k < need.size(); ++k) matched[need[k]] = std::move(out[k]);
      }
    }
  }
  for (PartTypeModel& T : E.types) {
    if (T.shapes.empty()) continue;
    const PartInstance& Src = *piece(T.source, T.type);
    for (int i : T.shapes) {
      const Mesh& Mi = unit[static_cast<std::size_t>(i)];
      std::vector<SurfacePoint> pts;
      bool rigid = false;
      if (i == T.source) {
        const std::vector<int> face_of = first_faces(Mi);
        for (int v : T.urshape_vertices) pts.push_back(vertex_point(Mi, v, face_of));
      } else {
        const PartInstance& Pi = *piece(i, T.type);
        if (o.initialization == PartEnsembleOptions::Initialization::Matcher) {
          pts = restricted_map(Mi, Pi, matched.at({T.source, i}), T.urshape_vertices, D[static_cast<std::size_t>(i)].labels, T.type);
          rigid = !graph_consistent(Mi, Pi, T, pts);
        } else {
          rigid = true;
        }
        if (rigid) pts = rigid_initialization(Src, unit[static_cast<std::size_t>(T.source)], Pi, Mi, T);
      }
      T.initial_points.push_back(pts);
      T.rigid_initialized.push_back(rigid);
    }
    T.points = T.initial_points;
  }
  E.seconds_match = since(t0);

  // 3. optimization
  t0 = Clock::now();
  auto all_positions = [&]() {
    std::vector<std::vector<Eigen::MatrixXd>> X(static_cast<std::size_t>(K));
    for (const PartTypeModel& T : E.types)
      for (std::size_t k = 0; k < T.shapes.size(); ++k)
        X[static_cast<std::size_t>(T.type)].push_back(positions_on(unit[static_cast<std::size_t>(T.shapes[k])], T.points[k]));
    return X;
  };
  if (o.optimize && o.optimization.iterations > 0) {
    const int total = o.optimization.iterations;
    // rounds of: re-read the docks and their partner points, then every type's optimization with
    // E_B and the consistency anchors (E_B released in the second half with release_boundaries)
    const int rounds = std::max(1, std::min(o.boundary_rounds, total));
    std::vector<int> slices;
    for (int r = 0; r < rounds; ++r) slices.push_back(total / rounds + (r < total % rounds ? 1 : 0));
    int done = 0;
    const int all_its = [&] { int s = 0; for (int x : slices) s += x; return s; }();
    const std::thread::id caller = std::this_thread::get_id();
    std::atomic<bool> cancelled{false};
    for (std::size_t phase = 0; phase < slices.size(); ++phase) {
      const std::vector<std::vector<Eigen::MatrixXd>> X0 = all_positions();
      // the docks of the round's start: their partner points give the consistency anchors (also
      // in phase 1, where E_B alone would let docked loops slide along their curves independently)
      const std::vector<PartDock> docks = find_docks(E.types, X0, n);
      const bool released = o.release_boundaries && 2 * static_cast<int>(phase) >= rounds;
      std::vector<int> todo;
      for (const PartTypeModel& T : E.types)
        if (T.shapes.size() >= 2) todo.push_back(T.type);
      const double f0 = static_cast<double>(done) / all_its, f1 = static_cast<double>(done + slices[phase]) / all_its;
      parallel_for(static_cast<int>(todo.size()), o.threads, [&](int ti) {
        PartTypeModel& T = E.types[static_cast<std::size_t>(todo[static_cast<std::size_t>(ti)])];
        const int np = static_cast<int>(T.shapes.size());
        std::vector<Mesh> shapes;
        for (int i : T.shapes) shapes.push_back(unit[static_cast<std::size_t>(i)]);
        int nb = 0;
        for (const PartSite& s : T.sites) nb += static_cast<int>(s.vertices.size());
        const double ell = mean_edge_length(T.urshape);
        const double wb = o.boundary_weight / (std::max(nb, 1) * ell * ell), wc = o.consistency_weight / (std::max(nb, 1) * ell * ell);
        // the boundary loops of each shape's piece, in that input's vertex indices
        std::vector<std::vector<std::vector<int>>> piece_loops, open_loops;
        for (int i : T.shapes) {
          const PartInstance& Pi = *piece(i, T.type);
          std::vector<std::vector<int>> ls, os;
          for (std::size_t l = 0; l < Pi.loops.size(); ++l) {
            std::vector<int> g;
            for (int v : Pi.loops[l]) g.push_back(Pi.vertices[static_cast<std::size_t>(v)]);
            ls.push_back(g);
            if (Pi.loop_neighbour[l] < 0) os.push_back(g);
          }
          piece_loops.push_back(ls);
          open_loops.push_back(os);
        }
        EnsembleOptions eo = o.optimization;
        eo.iterations = slices[phase];
        const double q0 = static_cast<double>(done) / all_its, q1 = static_cast<double>(done + slices[phase]) / all_its;
        eo.delta_start = o.optimization.delta_start * std::pow(o.optimization.delta_end / o.optimization.delta_start, q0);
        eo.delta_end = o.optimization.delta_start * std::pow(o.optimization.delta_end / o.optimization.delta_start, std::max(q0, q1 - 1.0 / all_its));
        eo.fixed_shape = -1;
        eo.progress = [&](double f) {
          if (cancelled.load()) return false;
          if (std::this_thread::get_id() == caller && o.progress && !o.progress("optimize", f0 + (f1 - f0) * f)) {
            cancelled.store(true);
            return false;
          }
          return true;
        };
        // the landmarks on this type's source piece: (shape index, urshape vertex, target)
        std::vector<std::tuple<int, int, Eigen::Vector3d>> marks;
        if (!o.landmarks.empty() && o.landmark_weight > 0) {
          std::map<int, int> local;
          for (std::size_t u = 0; u < T.urshape_vertices.size(); ++u) local[T.urshape_vertices[u]] = static_cast<int>(u);
          for (int k = 0; k < np; ++k) {
            const int i = T.shapes[static_cast<std::size_t>(k)];
            for (const auto& pr : landmark_pairs(T.source, i)) {
              const auto it = local.find(pr.first);
              if (it != local.end()) marks.emplace_back(k, it->second, unit[static_cast<std::size_t>(i)].V.row(pr.second).transpose());
            }
          }
        }
        const double wl = o.landmark_weight / (ell * ell);
        eo.anchors = [&](const std::vector<Eigen::MatrixXd>& Xs, std::vector<std::vector<EnsembleAnchor>>& A) {
          for (const auto& mk : marks) A[static_cast<std::size_t>(std::get<0>(mk))].push_back({std::get<1>(mk), std::get<2>(mk), wl});
          for (int k = 0; k < np; ++k) {
            const Mesh& Mi = shapes[static_cast<std::size_t>(k)];
            auto to_boundary = [&](int u, const std::vector<std::vector<int>>& loops, double w) {
              double best = std::numeric_limits<double>::infinity();
              Eigen::Vector3d target = Xs[static_cast<std::size_t>(k)].row(u).transpose();
              for (const auto& l : loops) {
                double par = 0;
                const double d = closest_on_loop(Mi.V, l, Xs[static_cast<std::size_t>(k)].row(u).transpose(), par);
                if (d < best) best = d, target = at_param(Mi.V, l, par);
              }
              if (std::isfinite(best)) A[static_cast<std::size_t>(k)].push_back({u, target, w});
            };
            {
              const double wphase = released ? 0.0 : wb;
              if (wphase > 0)
                for (const PartSite& s : T.sites)
                  for (int u : s.vertices) to_boundary(u, piece_loops[static_cast<std::size_t>(k)], wphase);
            }
            const int i = T.shapes[static_cast<std::size_t>(k)];
            for (std::size_t si = 0; si < T.sites.size(); ++si) {
              const PartDock* dk = nullptr;
              bool a_side = true;
              for (const PartDock& d : docks) {
                if (std::find(d.shapes.begin(), d.shapes.end(), i) == d.shapes.end()) continue;
                if (d.type_a == T.type && d.site_a == static_cast<int>(si)) dk = &d, a_side = true;
                else if (d.type_b == T.type && d.site_b == static_cast<int>(si)) dk = &d, a_side = false;
                if (dk) break;
              }
              const auto& verts = T.sites[si].vertices;
              if (!dk) {  // an open boundary of the input (or not docked here): E_B to the input's open loops
                if (released && !open_loops[static_cast<std::size_t>(k)].empty())
                  for (int u : verts) to_boundary(u, open_loops[static_cast<std::size_t>(k)], wb);
                continue;
              }
              const int tq = a_side ? dk->type_b : dk->type_a, sq = a_side ? dk->site_b : dk->site_a;
              const PartTypeModel& Q = E.types[static_cast<std::size_t>(tq)];
              const Eigen::MatrixXd& XQ = X0[static_cast<std::size_t>(tq)][static_cast<std::size_t>(std::find(Q.shapes.begin(), Q.shapes.end(), i) - Q.shapes.begin())];
              const std::vector<double>& par = a_side ? dk->a_on_b : dk->b_on_a;
              for (std::size_t v = 0; v < verts.size(); ++v) {
                const Eigen::Vector3d mine = Xs[static_cast<std::size_t>(k)].row(verts[v]).transpose();
                const Eigen::Vector3d other = at_param(XQ, Q.sites[static_cast<std::size_t>(sq)].vertices, par[v]);
                A[static_cast<std::size_t>(k)].push_back({verts[v], 0.5 * (mine + other), wc});
              }
            }
          }
        };
        const EnsembleResult r = optimize_ensemble(shapes, T.urshape, T.points, urshape_weights(T.urshape), eo);
        T.points = r.points;
        T.energy.insert(T.energy.end(), r.energy.begin() + (T.energy.empty() ? 0 : 1), r.energy.end());
      });
      if (cancelled.load()) throw Error(ErrorKind::Cancelled, "ensemble cancelled");
      done += slices[phase];
      stage("optimize", static_cast<double>(done) / all_its);
    }
  }
  E.seconds_optimize = since(t0);

  // 4. docks, models, segmentation
  t0 = Clock::now();
  stage("model", 0);
  const std::vector<std::vector<Eigen::MatrixXd>> X = all_positions();
  E.docks = find_docks(E.types, X, n);
  E.layouts.assign(static_cast<std::size_t>(n), {});
  for (const PartDock& d : E.docks)
    for (int i : d.shapes) E.layouts[static_cast<std::size_t>(i)].push_back({d.type_a, d.site_a, d.type_b, d.site_b});
  // the pair geometry of every dock
  for (PartDock& d : E.docks) {
    auto band = [&](int t, int site, std::vector<int>& out, double& sigma) {
      const PartTypeModel& T = E.types[static_cast<std::size_t>(t)];
      const Eigen::MatrixXd U = T.urshape.V;
      sigma = std::max(part_diameter(U) / 3.0, 1e-12);
      const auto& loop = T.sites[static_cast<std::size_t>(site)].vertices;
      out.clear();
      for (Eigen::Index v = 0; v < U.rows(); ++v) {
        double par = 0;
        if (closest_on_loop(U, loop, U.row(v).transpose(), par) <= 4 * sigma * sigma) out.push_back(static_cast<int>(v));
      }
    };
    band(d.type_a, d.site_a, d.band_a, d.sigma_a);
    band(d.type_b, d.site_b, d.band_b, d.sigma_b);
    const PartTypeModel& A = E.types[static_cast<std::size_t>(d.type_a)];
    const PartTypeModel& B = E.types[static_cast<std::size_t>(d.type_b)];
    const Eigen::VectorXd wa = urshape_weights(A.urshape), wb = urshape_weights(B.urshape);
    const Eigen::Index rows = static_cast<Eigen::Index>(d.band_a.size() + d.band_b.size());
    Eigen::VectorXd w(rows);
    for (std::size_t k = 0; k < d.band_a.size(); ++k) w[static_cast<Eigen::Index>(k)] = wa[d.band_a[k]];
    for (std::size_t k = 0; k < d.band_b.size(); ++k) w[static_cast<Eigen::Index>(d.band_a.size() + k)] = wb[d.band_b[k]];
    w /= std::max(w.sum(), 1e-300);
    std::vector<Eigen::MatrixXd> P;
    for (int i : d.shapes) {
      const auto ka = std::find(A.shapes.begin(), A.shapes.end(), i) - A.shapes.begin();
      const auto kb = std::find(B.shapes.begin(), B.shapes.end(), i) - B.shapes.begin();
      const Eigen::MatrixXd& XA = X[static_cast<std::size_t>(d.type_a)][static_cast<std::size_t>(ka)];
      const Eigen::MatrixXd& XB = X[static_cast<std::size_t>(d.type_b)][static_cast<std::size_t>(kb)];
      Eigen::MatrixXd Y(rows, 3);
      for (std::size_t k = 0; k < d.band_a.size(); ++k) Y.row(static_cast<Eigen::Index>(k)) = XA.row(d.band_a[k]);
      for (std::size_t k = 0; k < d.band_b.size(); ++k) Y.row(static_cast<Eigen::Index>(d.band_a.size() + k)) = XB.row(d.band_b[k]);
      P.push_back(std::move(Y));
    }
    ShapeModelOptions mo = o.model;
    mo.measures = false;
    d.pair = P.size() >= 2 ? build_shape_model(P, w, mo) : single_model(P[0], w);
  }
  for (PartTypeModel& T : E.types) {
    if (T.shapes.empty()) continue;
    const Eigen::VectorXd w = urshape_weights(T.urshape);
    std::vector<Eigen::MatrixXd> X0;
    for (std::size_t k = 0; k < T.shapes.size(); ++k) X0.push_back(positions_on(unit[static_cast<std::size_t>(T.shapes[k])], T.initial_points[k]));
    const auto& X1 = X[static_cast<std::size_t>(T.type)];
    if (T.shapes.size() >= 2) {
      T.initial = build_shape_model(X0, w, o.model);
      T.model = build_shape_model(X1, w, o.model);
    } else {
      T.initial = single_model(X0[0], w);
      T.model = single_model(X1[0], w);
    }
  }
  // optimized segmentation: each face to the nearest deformed urshape
  E.labels.resize(static_cast<std::size_t>(n));
  parallel_for(n, o.threads, [&](int i) {
    const Mesh& Mi = unit[static_cast<std::size_t>(i)];
    std::vector<int> present;
    std::vector<Mesh> deformed;
    for (const PartTypeModel& T : E.types) {
      const auto it = std::find(T.shapes.begin(), T.shapes.end(), i);
      if (it == T.shapes.end()) continue;
      present.push_back(T.type);
      Mesh Dm;
      Dm.V = X[static_cast<std::size_t>(T.type)][static_cast<std::size_t>(it - T.shapes.begin())];
      Dm.F = T.urshape.F;
      deformed.push_back(std::move(Dm));
    }
    std::vector<SurfaceProjector> pj;
    pj.reserve(deformed.size());
    for (const Mesh& Dm : deformed) pj.emplace_back(Dm);
    std::vector<int> lab(static_cast<std::size_t>(Mi.F.rows()));
    for (Eigen::Index f = 0; f < Mi.F.rows(); ++f) {
      const Eigen::Vector3d c = (Mi.V.row(Mi.F(f, 0)) + Mi.V.row(Mi.F(f, 1)) + Mi.V.row(Mi.F(f, 2))).transpose() / 3.0;
      double best = std::numeric_limits<double>::infinity();
      int bt = E.labels_initial[static_cast<std::size_t>(i)][static_cast<std::size_t>(f)];
      for (std::size_t k = 0; k < pj.size(); ++k) {
        const SurfacePoint p = pj[k].project_global(c);
        const double d = (pj[k].position(p) - c).squaredNorm();
        if (d < best - 1e-18) best = d, bt = present[k];
      }
      lab[static_cast<std::size_t>(f)] = bt;
    }
    try {  // the same cleaning as the input's; if it cannot make one piece per type, the raw labels
      lab = decompose_parts(Mi, lab, o.parts).labels;
    } catch (const Error&) {
    }
    E.labels[static_cast<std::size_t>(i)] = std::move(lab);
  });
  E.seconds_model = since(t0);

  // 5. maps from input 0 through each type's urshape
  t0 = Clock::now();
  stage("maps", 0);
  E.maps.assign(static_cast<std::size_t>(n), {});
  E.map_points.assign(static_cast<std::size_t>(n), {});
  const Placement P0 = place_on_types(E, unit, 0);  // input 0's vertices placed once, carried to every input
  parallel_for(n, o.threads, [&](int j) {
    map_placement(E, unit, P0, j, E.map_points[static_cast<std::size_t>(j)], E.maps[static_cast<std::size_t>(j)]);
  });
  E.seconds_maps = since(t0);
  return E;
}

void part_ensemble_map(const PartEnsemble& E, const std::vector<Mesh>& unit, int a, int b, std::vector<SurfacePoint>& points,
                       std::vector<int>& vertices) {
  const int n = static_cast<int>(unit.size());
  if (a < 0 || a >= n || b < 0 || b >= n || static_cast<int>(E.labels.size()) != n)
    throw Error(ErrorKind::Usage, "part ensemble map: inputs " + std::to_string(a) + " → " + std::to_string(b) + " are not in the ensemble");
  map_placement(E, unit, place_on_types(E, unit, a), b, points, vertices);
}

}  // namespace meshmatch
