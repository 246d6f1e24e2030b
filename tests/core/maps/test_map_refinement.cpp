// Precise maps: the refine stage (core/include/meshmatch/maps/map_refinement.h), the exact point-source and
// radius-limited geodesics it is evaluated with, and vertex-to-point map files.
#include <catch2/catch.hpp>

#include "skip.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <numeric>
#include <random>

#include <meshmatch/util/error.h>
#include <meshmatch/geodesic/exact_geodesic.h>
#include <meshmatch/maps/map_evaluation.h>
#include <meshmatch/maps/map_refinement.h>
#include <meshmatch/matcher/matcher.h>
#include <meshmatch/io/mesh_io.h>
#include <meshmatch/mesh/mesh_report.h>
#include "shapes.h"
#include <meshmatch/spectral/spectral_shape.h>

using namespace meshmatch;
using namespace meshmatch::test;

namespace {

Mesh unit(const Mesh& m) {
  Mesh u = m;
  u.V *= 1.0 / std::sqrt(mesh_report(m).area);
  return u;
}

// An ellipsoid with three different axes: its reflections x → −x, y → −y, z → −z are isometries.
Mesh ellipsoid(int levels) {
  Mesh m = icosphere(levels);
  m.V.col(0) *= 1.0;
  m.V.col(1) *= 0.75;
  m.V.col(2) *= 0.55;
  return m;
}

// The vertex at the mirror image (x → −x) of each vertex (the icosphere's vertex set is symmetric).
std::vector<int> mirror_map(const Mesh& m) {
  std::vector<int> out(static_cast<std::size_t>(m.V.rows()));
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) {
    Eigen::RowVector3d p = m.V.row(i);
    p.x() = -p.x();
    Eigen::Index best = 0;
    (m.V.rowwise() - p).rowwise().squaredNorm().minCoeff(&best);
    out[static_cast<std::size_t>(i)] = static_cast<int>(best);
  }
  return out;
}

std::vector<std::vector<int>> one_rings(const Mesh& m) {
  std::vector<std::vector<int>> r(static_cast<std::size_t>(m.V.rows()));
  for (Eigen::Index f = 0; f < m.F.rows(); ++f)
    for (int c = 0; c < 3; ++c) r[static_cast<std::size_t>(m.F(f, c))].push_back(m.F(f, (c + 1) % 3));
  return r;
}
}  // namespace

TEST_CASE("exact geodesics: a point source on a plane gives straight-line distances", "[exact_geodesic][refine]") {
  const Mesh plane = rectangle(2.0, 1.0, 24, 12);
  const ExactGeodesicSolver solver(plane);
  SurfacePoint p;
  p.face = 137;
  p.b[0] = 0.2, p.b[1] = 0.5, p.b[2] = 0.3;
  Eigen::RowVector3d x = Eigen::RowVector3d::Zero();
  for (int k = 0; k < 3; ++k) x += p.b[k] * plane.V.row(plane.F(p.face, k));
  const Eigen::VectorXd d = solver.distances_from_point(p);
  double worst = 0;
  for (Eigen::Index v = 0; v < plane.V.rows(); ++v) worst = std::max(worst, std::abs(d[v] - (plane.V.row(v) - x).norm()));
  CHECK(worst < 1e-9);
  // A point at a corner is that vertex's field.
  SurfacePoint c;
  c.face = 137;
  c.b[0] = 0, c.b[1] = 1, c.b[2] = 0;
  const Eigen::VectorXd dc = solver.distances_from_point(c), dv = solver.distances({plane.F(137, 1)});
  CHECK((dc - dv).cwiseAbs().maxCoeff() < 1e-12);
}

TEST_CASE("exact geodesics: a radius-limited field is exact inside its radius", "[exact_geodesic][refine]") {
  const Mesh s = icosphere(3);
  const ExactGeodesicSolver solver(s);
  const Eigen::VectorXd full = solver.distances({5});
  const double r = 0.8;
  ExactGeodesicStats sf, sl;
  (void)solver.distances({5}, &sf);
  const Eigen::VectorXd local = solver.distances({5}, r, &sl);
  int inside = 0;
  for (Eigen::Index v = 0; v < s.V.rows(); ++v) {
    if (full[v] <= r) {
      ++inside;
      CHECK(std::abs(local[v] - full[v]) < 1e-12);
    } else {
      CHECK(local[v] >= full[v] - 1e-12);  // +inf or an upper bound beyond the radius
    }
  }
  CHECK(inside > 20);
  CHECK(sl.windows_propagated < sf.windows_propagated / 2);  // it did only the disk's work
  // On a sphere of radius 1 the geodesic distance is the angle between the points.
  for (Eigen::Index v = 0; v < s.V.rows(); v += 37) CHECK(std::abs(full[v] - std::acos(std::clamp(s.V.row(v).dot(s.V.row(5)), -1.0, 1.0))) < 0.02);
}

TEST_CASE("map evaluation: the local exact errors equal the whole-field ones", "[map_evaluation][refine]") {
  const Mesh s = icosphere(3);
  std::vector<int> map(static_cast<std::size_t>(s.V.rows()));
  std::mt19937 rng(3);
  for (int& y : map) y = static_cast<int>(rng() % s.V.rows());  // far-off images too
  const Correspondences gt = identity_correspondences(static_cast<int>(s.V.rows()), static_cast<int>(s.V.rows()));
  MapEvaluationOptions local, whole;
  whole.local = false;
  const MapEvaluation a = evaluate_map(s, map, gt, local), b = evaluate_map(s, map, gt, whole);
  REQUIRE(a.errors.size() == b.errors.size());
  for (std::size_t i = 0; i < a.errors.size(); ++i) CHECK(std::abs(a.errors[i] - b.errors[i]) < 1e-9);
  // A vertex map and the same map as points evaluate alike.
  const MapEvaluation p = evaluate_point_map(s, vertex_points(s, map), gt, local);
  CHECK(std::abs(p.mean - a.mean) < 1e-12);
}

TEST_CASE("point map files: written atomically, read back, malformed lines refused", "[map_evaluation][refine]") {
  const Mesh s = icosphere(1);
  std::vector<SurfacePoint> pts(3);
  pts[1].face = 7, pts[1].b[0] = 0.25, pts[1].b[1] = 0.25, pts[1].b[2] = 0.5;
  pts[2].face = 79, pts[2].b[0] = 0, pts[2].b[1] = 1, pts[2].b[2] = 0;
  const std::string path = "refine_points_test.txt";
  write_point_map(path, pts);
  const std::vector<SurfacePoint> back = read_point_map(path, 3, s);
  REQUIRE(back.size() == 3);
  CHECK(back[1].face == 7);
  CHECK(back[1].b[2] == Approx(0.5));
  CHECK(nearest_vertices(s, back)[2] == s.F(79, 1));
  auto refused = [&](const std::string& text) {
    std::ofstream(path) << text;
    try {
      (void)read_point_map(path, 1, s);
    } catch (const Error& e) {
      return e.kind() == ErrorKind::Parse;
    }
    return false;
  };
  CHECK(refused("80 1 0 0\n"));           // face out of range
  CHECK(refused("3 0.5 0.5\n"));          // too few columns
  CHECK(refused("3 0.5 0.6 0.1\n"));      // sum ≠ 1
  CHECK(refused("3 nan 0.5 0.5\n"));      // not finite
  CHECK(refused("3 -0.5 1.0 0.5\n"));     // negative
  CHECK(refused("3 1 0 0\n4 1 0 0\n"));   // one line too many
  std::remove(path.c_str());
}

TEST_CASE("refinement: an exact map (a mesh to a permuted copy of itself) stays exact", "[refine]") {
  const Mesh S = unit(icosphere(3));
  const Eigen::Index n = S.V.rows();
  std::vector<int> perm(static_cast<std::size_t>(n));
  std::iota(perm.begin(), perm.end(), 0);
  std::shuffle(perm.begin(), perm.end(), std::mt19937(11));  // T vertex perm[i] = S vertex i
  Mesh T = S;
  for (Eigen::Index i = 0; i < n; ++i) T.V.row(perm[static_cast<std::size_t>(i)]) = S.V.row(i);
  for (Eigen::Index f = 0; f < S.F.rows(); ++f)
    for (int c = 0; c < 3; ++c) T.F(f, c) = perm[static_cast<std::size_t>(S.F(f, c))];
  std::vector<int> inv(static_cast<std::size_t>(n));
  for (Eigen::Index i = 0; i < n; ++i) inv[static_cast<std::size_t>(perm[static_cast<std::size_t>(i)])] = static_cast<int>(i);
  // k_end = 64 = 8²: the sphere's eigenspaces l = 0 … 7 complete (multiplicities 2l + 1), so
  // both truncated bases span the same functions and C is exactly the permutation's.
  MapRefinementOptions o;
  o.k_end = 64;
  const SpectralShape ss = spectral_shape(S, o.k_end), ts = spectral_shape(T, o.k_end);
  const MapRefinementResult r = refine_maps(S, ss, T, ts, perm, inv, o);
  CHECK(r.source_to_target == perm);
  CHECK(r.target_to_source == inv);
  CHECK(r.moved == 0);
  CHECK(r.k_final == 64);
  REQUIRE(r.source_to_target_points.size() == static_cast<std::size_t>(n));
  CHECK(nearest_vertices(T, r.source_to_target_points) == perm);
  double off = 0;  // the points sit on the vertices
  for (const SurfacePoint& p : r.source_to_target_points) off = std::max(off, 1.0 - *std::max_element(p.b, p.b + 3));
  CHECK(off < 1e-4);
}

TEST_CASE("refinement: a noisy symmetric flip becomes a precise flip, never a left/right mixture", "[refine]") {
  const Mesh S = unit(ellipsoid(3));
  const Eigen::Index n = S.V.rows();
  const std::vector<int> mirror = mirror_map(S);
  const auto rings = one_rings(S);
  // Every image moved to a random neighbour: a flip that is right but imprecise (≈ one edge).
  std::mt19937 rng(5);
  auto noisy = [&](const std::vector<int>& m) {
    std::vector<int> out(m);
    for (int& y : out) {
      const auto& r = rings[static_cast<std::size_t>(y)];
      y = r[rng() % r.size()];
    }
    return out;
  };
  const std::vector<int> f0 = noisy(mirror), g0 = noisy(mirror);
  MapRefinementOptions o;
  o.k_end = 60;
  const SpectralShape ss = spectral_shape(S, o.k_end);
  const MapRefinementResult r = refine_maps(S, ss, S, ss, f0, g0, o);
  const ExactGeodesicSolver geo(S);
  std::mt19937 pick(9);
  double before = 0, after = 0;
  int mixed = 0, checked = 0;
  for (int t = 0; t < 60; ++t) {
    const int x = static_cast<int>(pick() % n);
    const Eigen::VectorXd d = geo.distances({mirror[static_cast<std::size_t>(x)]});
    before += d[f0[static_cast<std::size_t>(x)]];
    after += d[r.source_to_target[static_cast<std::size_t>(x)]];
    // Nearer the identity image than the mirror image: the map went back to the other side.
    const Eigen::VectorXd di = geo.distances({x});
    mixed += di[r.source_to_target[static_cast<std::size_t>(x)]] < d[r.source_to_target[static_cast<std::size_t>(x)]];
    ++checked;
  }
  CHECK(mixed == 0);
  CHECK(after < 0.5 * before);
}

TEST_CASE("refinement: bad input is refused with a usage error", "[refine]") {
  const Mesh S = unit(icosphere(2));
  const SpectralShape ss = spectral_shape(S, 30);
  std::vector<int> id(static_cast<std::size_t>(S.V.rows()));
  std::iota(id.begin(), id.end(), 0);
  std::vector<int> bad = id;
  bad[3] = static_cast<int>(S.V.rows());
  CHECK_THROWS_AS(refine_maps(S, ss, S, ss, bad, id), Error);
  CHECK_THROWS_AS(refine_maps(S, ss, S, ss, std::vector<int>(5, 0), id), Error);
  MapRefinementOptions o;
  o.k_step = 0;
  CHECK_THROWS_AS(refine_maps(S, ss, S, ss, id, id, o), Error);
  // Cancelled from the progress callback.
  MapRefinementOptions c;
  c.k_end = 30;
  c.progress = [](double) { return false; };
  try {
    (void)refine_maps(S, ss, S, ss, id, id, c);
    FAIL("not cancelled");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::Cancelled);
  }
}

TEST_CASE("refinement: the refine stage lowers the ground-truth error on a FAUST pair", "[refine][matcher][shared]") {
  const std::string dir = std::string(MESHMATCH_SHARED_DATA) + "/faust_5k_bcicp/";
  MESHMATCH_REQUIRE_FILE(dir + "tr_reg_000.off");
  const Mesh S = read_mesh_file(dir + "tr_reg_000.off"), T = read_mesh_file(dir + "tr_reg_011.off");
  const Correspondences gt = correspondences_from_ids(read_vertex_ids(dir + "corres/tr_reg_000.vts", static_cast<int>(S.V.rows())),
                                                      read_vertex_ids(dir + "corres/tr_reg_011.vts", static_cast<int>(T.V.rows())));
  MatchOptions off;
  off.refine = false;
  Matcher m0(S, T, off);
  const MatchResult r0 = m0.run();
  CHECK(r0.refinement.method == "none");
  CHECK(std::isnan(r0.refinement.error_proxy_after));
  // Without refinement the points are the vertex images.
  CHECK(nearest_vertices(T, r0.source_to_target_points) == r0.source_to_target);
  std::vector<int> stages;
  MatchOptions on;
  on.progress = [&](MatchStage s, double) {
    if (stages.empty() || stages.back() != static_cast<int>(s)) stages.push_back(static_cast<int>(s));
    return true;
  };
  Matcher m1(S, T, on);
  const MatchResult r1 = m1.run();
  CHECK(r1.refinement.method == "spectral-upsampling");
  CHECK(r1.refinement.k == 150);
  CHECK(r1.seconds[static_cast<int>(MatchStage::Refine)] > 0);
  CHECK(stages.back() == static_cast<int>(MatchStage::Refine));
  CHECK(r1.chosen == r0.chosen);  // the same hypothesis, made precise
  CHECK(r1.refinement.error_proxy_after < r1.refinement.error_proxy_before);
  MapEvaluationOptions eo;
  eo.max_pairs = 1000;
  const MapEvaluation before = evaluate_map(T, r0.source_to_target, gt, eo);
  const MapEvaluation after = evaluate_map(T, r1.source_to_target, gt, eo);
  const MapEvaluation points = evaluate_point_map(T, r1.source_to_target_points, gt, eo);
  // Measured: 0.0384 → 0.0168 (vertices), 0.0169 (points); fraction under 0.25 1.0 both.
  CHECK(after.mean < 0.7 * before.mean);
  CHECK(points.mean < 0.7 * before.mean);
  CHECK(after.fraction_below_025 >= before.fraction_below_025);
  REQUIRE(r1.target_to_source_points.size() == static_cast<std::size_t>(T.V.rows()));
  for (const SurfacePoint& p : r1.source_to_target_points) {
    REQUIRE(p.face >= 0);
    REQUIRE(p.face < T.F.rows());
    REQUIRE(std::abs(p.b[0] + p.b[1] + p.b[2] - 1.0) < 1e-5);
  }
}
