#include <meshmatch/ensemble/ensemble.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <string>

#include <meshmatch/ensemble/surface_projection.h>
#include <meshmatch/matcher/match_batch.h>
#include <meshmatch/util/error.h>
#include <meshmatch/util/parallel.h>

namespace meshmatch {

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

Eigen::MatrixXd positions_of(const Mesh& M, const std::vector<SurfacePoint>& pts) {
  const SurfaceProjector P(M);
  Eigen::MatrixXd X(static_cast<Eigen::Index>(pts.size()), 3);
  for (std::size_t j = 0; j < pts.size(); ++j) X.row(static_cast<Eigen::Index>(j)) = P.position(pts[j]).transpose();
  return X;
}

SurfacePoint at_vertex(const Mesh& M, int v, const std::vector<int>& a_face_of) {
  SurfacePoint p;
  p.face = a_face_of[static_cast<std::size_t>(v)];
  for (int c = 0; c < 3; ++c) p.b[c] = M.F(p.face, c) == v ? 1.0 : 0.0;
  return p;
}

int nearest_corner(const Mesh& M, const SurfacePoint& p, const Eigen::Vector3d& x) {
  int best = M.F(p.face, 0);
  double d = std::numeric_limits<double>::infinity();
  for (int c = 0; c < 3; ++c) {
    const int v = M.F(p.face, c);
    const double e = (M.V.row(v).transpose() - x).squaredNorm();
    if (e < d) d = e, best = v;
  }
  return best;
}

}  // namespace

std::vector<Mesh> unit_area_inputs(const std::vector<Mesh>& inputs, std::vector<double>* scale) {
  std::vector<Mesh> out = inputs;
  if (scale) scale->clear();
  for (std::size_t i = 0; i < out.size(); ++i) {
    const double a = surface_area(inputs[i]);
    if (!(a > 0) || !std::isfinite(a)) throw Error(ErrorKind::InvalidMesh, "input " + std::to_string(i + 1) + " has no area");
    const double s = std::sqrt(a);
    out[i].V /= s;
    if (scale) scale->push_back(s);
  }
  return out;
}

namespace {

// Input a's vertices located on its deformed urshape (closest points: urshape faces and
// barycentric coordinates), the first half of every map from a.
std::vector<SurfacePoint> on_deformed_urshape(const EnsembleModel& model, const std::vector<Mesh>& unit, int a) {
  Mesh Da;
  Da.V = positions_of(unit[static_cast<std::size_t>(a)], model.points[static_cast<std::size_t>(a)]);
  Da.F = model.urshape.F;
  const SurfaceProjector on_a(Da);
  const Mesh& A = unit[static_cast<std::size_t>(a)];
  std::vector<SurfacePoint> u(static_cast<std::size_t>(A.V.rows()));
  for (Eigen::Index v = 0; v < A.V.rows(); ++v) u[static_cast<std::size_t>(v)] = on_a.project_global(A.V.row(v).transpose());
  return u;
}

// The second half: the same urshape faces and coordinates on b's deformed urshape, projected onto b.
void map_from_urshape(const EnsembleModel& model, const std::vector<Mesh>& unit, const std::vector<SurfacePoint>& u, int b,
                      std::vector<SurfacePoint>& points, std::vector<int>& vertices) {
  const Mesh& U = model.urshape;
  const Eigen::MatrixXd Xb = positions_of(unit[static_cast<std::size_t>(b)], model.points[static_cast<std::size_t>(b)]);
  const SurfaceProjector on_b(unit[static_cast<std::size_t>(b)]);
  const Mesh& B = unit[static_cast<std::size_t>(b)];
  points.assign(u.size(), SurfacePoint{});
  vertices.assign(u.size(), 0);
  for (std::size_t v = 0; v < u.size(); ++v) {
    Eigen::Vector3d x = Eigen::Vector3d::Zero();
    for (int c = 0; c < 3; ++c) x += u[v].b[c] * Xb.row(U.F(u[v].face, c)).transpose();
    const SurfacePoint p = on_b.project_global(x);
    points[v] = p;
    vertices[v] = nearest_corner(B, p, on_b.position(p));
  }
}

}  // namespace

void ensemble_map(const EnsembleModel& model, const std::vector<Mesh>& unit, int a, int b, std::vector<SurfacePoint>& points,
                  std::vector<int>& vertices) {
  map_from_urshape(model, unit, on_deformed_urshape(model, unit, a), b, points, vertices);
}

std::vector<std::pair<int, int>> ensemble_match_pairs(int n, const EnsembleBuildOptions& o) {
  std::vector<std::pair<int, int>> pairs;
  if (o.hub == -1) {
    for (int a = 0; a < n; ++a)
      for (int b = a + 1; b < n; ++b) pairs.push_back({a, b});
    return pairs;
  }
  for (int j = 0; j < n; ++j)
    if (j != o.hub) pairs.push_back({o.hub, j});
  if (o.sync_neighbours <= 0 || o.synchronize.rounds <= 0) return pairs;  // (the ring serves the synchronization only)
  // the others in a ring (input order without the hub), each to its K/2 next ones
  std::vector<int> others;
  for (int j = 0; j < n; ++j)
    if (j != o.hub) others.push_back(j);
  const int r = static_cast<int>(others.size());
  for (int x = 0; x < r; ++x)
    for (int y = x + 1; y < r; ++y)
      if (std::min(y - x, r - (y - x)) <= o.sync_neighbours / 2) pairs.push_back({others[static_cast<std::size_t>(x)], others[static_cast<std::size_t>(y)]});
  return pairs;
}

namespace {

// A pair of the ring: a fixed hub, and neither end the hub.
bool ring_pair(const EnsembleBuildOptions& o, int a, int b) { return o.hub >= 0 && a != o.hub && b != o.hub; }

MatchOptions ring_match_options(const EnsembleBuildOptions& o, MatchOptions mo) {
  if (o.ring_max_vertices > 0 && (mo.max_vertices <= 0 || mo.max_vertices > o.ring_max_vertices)) mo.max_vertices = o.ring_max_vertices;
  return mo;
}

}  // namespace

MatchOptions ensemble_pair_match_options(const EnsembleBuildOptions& o, const MatchOptions& match, int a, int b) {
  return ring_pair(o, a, b) ? ring_match_options(o, match) : match;
}

std::array<std::vector<std::shared_ptr<const PreparedShape>>, 2> prepare_ensemble_inputs(
    const std::vector<Mesh>& inputs, const std::vector<std::pair<int, int>>& pairs, const std::function<bool(std::size_t)>& is_ring,
    const EnsembleBuildOptions& o, const MatchOptions& match, bool both_ends, const std::function<bool(double)>& progress) {
  const std::size_t n = inputs.size();
  std::array<std::vector<int>, 2> uses = {std::vector<int>(n, 0), std::vector<int>(n, 0)};
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    std::vector<int>& u = uses[is_ring(k) ? 1 : 0];
    ++u[static_cast<std::size_t>(pairs[k].first)];
    if (both_ends) ++u[static_cast<std::size_t>(pairs[k].second)];
  }
  std::array<std::vector<std::shared_ptr<const PreparedShape>>, 2> prepared = {std::vector<std::shared_ptr<const PreparedShape>>(n),
                                                                               std::vector<std::shared_ptr<const PreparedShape>>(n)};
  for (int r = 0; r < 2; ++r) {
    const MatchOptions po = r == 0 ? match : ring_match_options(o, match);
    for (std::size_t i = 0; i < n; ++i) {
      if (uses[static_cast<std::size_t>(r)][i] < 2) continue;
      try {
        prepared[static_cast<std::size_t>(r)][i] = std::make_shared<const PreparedShape>(inputs[i], po, progress);
      } catch (const Error& e) {
        if (e.kind() == ErrorKind::Cancelled) throw;
        throw Error(e.kind(), "input " + std::to_string(i + 1) + ": " + e.what());
      }
    }
  }
  return prepared;
}

MapSynchronizationOptions ensemble_synchronization_options(const EnsembleBuildOptions& o) {
  MapSynchronizationOptions so = o.synchronize;
  if (o.hub >= 0 && o.sync_neighbours > 0 && o.ring_max_vertices > 0) {
    const double edge = std::sqrt(4.0 / (std::sqrt(3.0) * 2.0 * static_cast<double>(o.ring_max_vertices)));
    so.keep_direct_within = std::max(so.keep_direct_within, 2.0 * edge);
  }
  return so;
}

EnsembleModel build_ensemble(const std::vector<Mesh>& inputs, const EnsembleBuildOptions& o,
                             const std::vector<std::vector<SurfacePoint>>* given) {
  const int n = static_cast<int>(inputs.size());
  if (n < 3) throw Error(ErrorKind::Usage, "an ensemble needs at least 3 meshes (got " + std::to_string(n) + ")");
  if (o.hub < -1 || o.hub >= n) throw Error(ErrorKind::Usage, "hub " + std::to_string(o.hub) + " is not an input (0 … " + std::to_string(n - 1) + ")");
  if (o.sync_neighbours < 0) throw Error(ErrorKind::Usage, "sync_neighbours must be ≥ 0 (got " + std::to_string(o.sync_neighbours) + ")");
  if (o.ring_max_vertices < 0) throw Error(ErrorKind::Usage, "ring_max_vertices must be ≥ 0 (got " + std::to_string(o.ring_max_vertices) + ")");
  auto stage = [&](const char* s, double f) {
    if (o.progress && !o.progress(s, f)) throw Error(ErrorKind::Cancelled, "ensemble cancelled");
  };
  EnsembleModel E;
  const std::vector<Mesh> unit = unit_area_inputs(inputs, &E.scale);

  // 1. initial points
  auto t0 = Clock::now();
  std::vector<std::vector<SurfacePoint>> init(static_cast<std::size_t>(n));
  if (given) {
    if (static_cast<int>(given->size()) != n) throw Error(ErrorKind::Usage, "one given map per input is needed");
    E.hub = 0;
    for (int j = 1; j < n; ++j) {
      const auto& g = (*given)[static_cast<std::size_t>(j)];
      if (static_cast<Eigen::Index>(g.size()) != inputs[0].V.rows())
        throw Error(ErrorKind::Usage, "the given map to input " + std::to_string(j + 1) + " has " + std::to_string(g.size()) +
                                          " entries, input 1 has " + std::to_string(inputs[0].V.rows()) + " vertices");
      for (const SurfacePoint& p : g)
        if (p.face < 0 || p.face >= inputs[static_cast<std::size_t>(j)].F.rows())
          throw Error(ErrorKind::Usage, "the given map to input " + std::to_string(j + 1) + " refers to a face out of range");
      init[static_cast<std::size_t>(j)] = g;
    }
  } else {
    // hub → j (or all pairs for hub = −1), side by side on the threads (match_batch.h: each
    // match the same on one thread as on several, so the same maps)
    const std::vector<std::pair<int, int>> pairs = ensemble_match_pairs(n, o);
    E.matches = static_cast<int>(pairs.size());
    std::vector<std::vector<std::vector<SurfacePoint>>> pts(static_cast<std::size_t>(n), std::vector<std::vector<SurfacePoint>>(static_cast<std::size_t>(n)));
    std::vector<double> ca(pairs.size(), 0.0), cb(pairs.size(), 0.0);  // per pair: each side's mean cycle error (hub = −1)
    // An input in two or more matches (the hub; with hub −1 or sync_neighbours every input) is
    // prepared once (landmark fields, spectra: matcher.h PreparedShape), and each of its matches
    // copies it, as source or target: the same maps. They are held until the matches are done
    // (a few MB per 5k shape, ~2.5 KB per vertex).
    // The ring's matches (ring_max_vertices) prepare their own, simplified copies: per input
    // one prepared shape for the hub's options ([0]) and one for the ring's ([1]).
    auto ring = [&](std::size_t k) { return o.ring_max_vertices > 0 && ring_pair(o, pairs[k].first, pairs[k].second); };
    const auto prepared = prepare_ensemble_inputs(inputs, pairs, ring, o, o.match, true, [&](double) { return !o.progress || o.progress("match", 0.0); });
    auto match = [&](std::size_t k, const MatchOptions& batch_options) {
      const int a = pairs[k].first, b = pairs[k].second;
      const MatchOptions mo = ensemble_pair_match_options(o, batch_options, a, b);
      const auto& pr = prepared[ring(k) ? 1 : 0];
      Matcher M(inputs[static_cast<std::size_t>(a)], inputs[static_cast<std::size_t>(b)], mo, pr[static_cast<std::size_t>(a)],
                pr[static_cast<std::size_t>(b)]);
      const MatchResult& r = M.run();
      pts[static_cast<std::size_t>(a)][static_cast<std::size_t>(b)] = r.source_to_target_points;
      pts[static_cast<std::size_t>(b)][static_cast<std::size_t>(a)] = r.target_to_source_points;
      if (o.hub == -1) {
        const Mesh& A = unit[static_cast<std::size_t>(a)];
        const Mesh& B = unit[static_cast<std::size_t>(b)];
        double sa = 0, sb = 0;
        for (Eigen::Index v = 0; v < A.V.rows(); ++v)
          sa += (A.V.row(v) - A.V.row(r.target_to_source[static_cast<std::size_t>(r.source_to_target[static_cast<std::size_t>(v)])])).norm();
        for (Eigen::Index w = 0; w < B.V.rows(); ++w)
          sb += (B.V.row(w) - B.V.row(r.source_to_target[static_cast<std::size_t>(r.target_to_source[static_cast<std::size_t>(w)])])).norm();
        ca[k] = sa / static_cast<double>(A.V.rows()) / (n - 1);
        cb[k] = sb / static_cast<double>(B.V.rows()) / (n - 1);
      }
    };
    auto size_of = [&](std::size_t k) {
      return static_cast<long long>(std::max(inputs[static_cast<std::size_t>(pairs[k].first)].V.rows(), inputs[static_cast<std::size_t>(pairs[k].second)].V.rows()));
    };
    E.concurrent_matches = run_match_batch(pairs.size(), o.match, match, size_of,
                                           [&](double f) { return !o.progress || o.progress("match", f); }, o.matches);
    if (o.hub == -1) {
      std::vector<double> cycle(static_cast<std::size_t>(n), 0.0);
      for (std::size_t k = 0; k < pairs.size(); ++k) {  // in pair order, as one after the other
        cycle[static_cast<std::size_t>(pairs[k].first)] += ca[k];
        cycle[static_cast<std::size_t>(pairs[k].second)] += cb[k];
      }
      E.hub = static_cast<int>(std::min_element(cycle.begin(), cycle.end()) - cycle.begin());
    } else {
      E.hub = o.hub;
    }
    if (o.synchronize.rounds > 0 && (o.hub == -1 || o.sync_neighbours > 0)) {
      // Every pair (or the sparser graph) is matched: the maps made consistent over the
      // collection first (map_synchronization.h; hub −1 is chosen by the matcher's own maps above).
      MapSynchronizationOptions so = ensemble_synchronization_options(o);
      so.progress = [&](double f) { return !o.progress || o.progress("synchronize", f); };
      MapSynchronizationResult sr = synchronize_maps(unit, std::move(pts), so);
      pts.swap(sr.maps);
      E.synchronization_changed = sr.changed;
    }
    for (int j = 0; j < n; ++j)
      if (j != E.hub) init[static_cast<std::size_t>(j)] = pts[static_cast<std::size_t>(E.hub)][static_cast<std::size_t>(j)];
  }
  // the hub's own points: its vertices
  {
    const Mesh& H = inputs[static_cast<std::size_t>(E.hub)];
    std::vector<int> face_of(static_cast<std::size_t>(H.V.rows()), -1);
    for (Eigen::Index f = 0; f < H.F.rows(); ++f)
      for (int c = 0; c < 3; ++c)
        if (face_of[static_cast<std::size_t>(H.F(f, c))] < 0) face_of[static_cast<std::size_t>(H.F(f, c))] = static_cast<int>(f);
    for (int v : face_of)
      if (v < 0) throw Error(ErrorKind::InvalidMesh, "input " + std::to_string(E.hub + 1) + " (the hub) has a vertex in no face");
    std::vector<SurfacePoint>& h = init[static_cast<std::size_t>(E.hub)];
    h.clear();
    for (Eigen::Index v = 0; v < H.V.rows(); ++v) h.push_back(at_vertex(H, static_cast<int>(v), face_of));
  }
  E.urshape = unit[static_cast<std::size_t>(E.hub)];
  E.initial_points = init;
  E.seconds_match = since(t0);

  // 2. optimization
  t0 = Clock::now();
  const Eigen::VectorXd w = urshape_weights(E.urshape);
  if (o.optimize) {
    EnsembleOptions eo = o.optimization;
    eo.progress = [&](double f) { return !o.progress || o.progress("optimize", f); };
    E.optimization = optimize_ensemble(unit, E.urshape, init, w, eo);
    E.points = E.optimization.points;
  } else {
    E.points = init;
  }
  E.seconds_optimize = since(t0);

  // 3. models
  t0 = Clock::now();
  stage("model", 0);
  std::vector<Eigen::MatrixXd> X0, X1;
  for (int i = 0; i < n; ++i) {
    X0.push_back(positions_of(unit[static_cast<std::size_t>(i)], E.initial_points[static_cast<std::size_t>(i)]));
    X1.push_back(positions_of(unit[static_cast<std::size_t>(i)], E.points[static_cast<std::size_t>(i)]));
  }
  E.initial = build_shape_model(X0, w, o.model);
  stage("model", 0.5);
  E.model = build_shape_model(X1, w, o.model);
  E.seconds_model = since(t0);

  // 4. maps from input 0
  t0 = Clock::now();
  E.maps.resize(static_cast<std::size_t>(n));
  E.map_points.resize(static_cast<std::size_t>(n));
  stage("maps", 0);
  {
    // input 0's vertices on its deformed urshape once for all the maps, then the maps on the threads
    const std::vector<SurfacePoint> u = on_deformed_urshape(E, unit, 0);
    parallel_for(n, o.optimization.threads, [&](int j) {
      map_from_urshape(E, unit, u, j, E.map_points[static_cast<std::size_t>(j)], E.maps[static_cast<std::size_t>(j)]);
    });
  }
  E.seconds_maps = since(t0);
  return E;
}

}  // namespace meshmatch
