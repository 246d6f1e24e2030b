// simplify_mesh (core/include/meshmatch/mesh/mesh_simplify.h): a subset of the input's vertices, topology (genus,
// boundary loops, manifoldness, orientation) kept, every input vertex assigned to a nearby
// kept vertex; and the matcher on shapes above MatchOptions::max_vertices.
#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include <meshmatch/util/error.h>
#include <meshmatch/matcher/matcher.h>
#include <meshmatch/mesh/mesh_report.h>
#include <meshmatch/mesh/mesh_simplify.h>
#include "shapes.h"

using namespace meshmatch;

namespace {
// The checks every simplification must pass.
void check_subset(const Mesh& in, const SimplifyResult& r) {
  REQUIRE(r.to_input.size() == static_cast<std::size_t>(r.mesh.V.rows()));
  REQUIRE(r.from_input.size() == static_cast<std::size_t>(in.V.rows()));
  CHECK(std::is_sorted(r.to_input.begin(), r.to_input.end()));
  for (std::size_t k = 0; k < r.to_input.size(); ++k) {
    REQUIRE(r.mesh.V.row(static_cast<Eigen::Index>(k)) == in.V.row(r.to_input[k]));  // same positions
    REQUIRE(r.from_input[static_cast<std::size_t>(r.to_input[k])] == static_cast<int>(k));
  }
  for (int k : r.from_input) REQUIRE((k >= 0 && k < r.mesh.V.rows()));
  const MeshReport a = mesh_report(in), b = mesh_report(r.mesh);
  CHECK(b.euler_characteristic == a.euler_characteristic);
  CHECK(b.boundary_loops == a.boundary_loops);
  CHECK(b.components == 1);
  CHECK(b.non_manifold_edges == 0);
  CHECK(b.non_manifold_vertices == 0);
  CHECK(b.inconsistent_edges == 0);
  CHECK(b.degenerate_faces == 0);
  CHECK(b.unreferenced_vertices == 0);
  CHECK(std::abs(b.area / a.area - 1) < 0.05);
  // Each input vertex lies near its kept vertex: within 3 mean edge lengths of the result.
  double worst = 0;
  for (Eigen::Index i = 0; i < in.V.rows(); ++i)
    worst = std::max(worst, (in.V.row(i) - r.mesh.V.row(r.from_input[static_cast<std::size_t>(i)])).norm());
  CHECK(worst < 3 * b.mean_edge_length);
}
}  // namespace

TEST_CASE("simplify_mesh: a sphere to a fifth of its vertices stays a closed, outward, genus-0 surface", "[simplify]") {
  const Mesh m = test::icosphere(4);  // 2562 vertices
  const SimplifyResult r = simplify_mesh(m, 500);
  CHECK(r.simplified);
  CHECK(r.mesh.V.rows() <= 500);
  CHECK(r.mesh.V.rows() >= 450);
  check_subset(m, r);
  // Every face still faces outward (the icosphere is wound outward).
  for (Eigen::Index f = 0; f < r.mesh.F.rows(); ++f) {
    const Eigen::RowVector3d a = r.mesh.V.row(r.mesh.F(f, 0)), b = r.mesh.V.row(r.mesh.F(f, 1)), c = r.mesh.V.row(r.mesh.F(f, 2));
    REQUIRE((b - a).cross(c - a).dot((a + b + c) / 3) > 0);
  }
  // All vertices on the unit sphere: the shape is the sphere's (area 4π within 5 %).
  CHECK(std::abs(mesh_report(r.mesh).area / (4 * M_PI) - 1) < 0.05);
}

TEST_CASE("simplify_mesh: a torus keeps its genus, an open rectangle its boundary and corners", "[simplify]") {
  const Mesh t = test::torus(1.0, 0.35, 60, 30);  // 1800 vertices
  const SimplifyResult rt = simplify_mesh(t, 400);
  CHECK(rt.mesh.V.rows() <= 400);
  check_subset(t, rt);
  CHECK(mesh_report(rt.mesh).genus == 1);

  const Mesh p = test::rectangle(2.0, 1.0, 40, 20);  // 41 × 21 vertices, flat
  const SimplifyResult rp = simplify_mesh(p, 200);
  CHECK(rp.mesh.V.rows() <= 200);
  check_subset(p, rp);
  // The corners are kept (removing one would cut the rectangle's outline).
  const double xs[2] = {p.V.col(0).minCoeff(), p.V.col(0).maxCoeff()}, ys[2] = {p.V.col(1).minCoeff(), p.V.col(1).maxCoeff()};
  for (double x : xs)
    for (double y : ys) {
      bool found = false;
      for (Eigen::Index k = 0; k < rp.mesh.V.rows(); ++k) found |= rp.mesh.V(k, 0) == x && rp.mesh.V(k, 1) == y;
      CHECK(found);
    }
  CHECK(std::abs(mesh_report(rp.mesh).area - 2.0) < 1e-9);  // flat: the area is exact
}

namespace {
// 1-to-4 midpoint subdivision: every new vertex lies on a flat pair of faces, where all the
// quadric errors tie, the setting in which plain quadric collapses leave slivers.
Mesh midpoint_subdivided(const Mesh& m) {
  std::map<std::pair<int, int>, int> mid;
  std::vector<Eigen::RowVector3d> V;
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) V.push_back(m.V.row(i));
  std::vector<Eigen::RowVector3i> F;
  auto at = [&](int a, int b) {
    const auto k = std::make_pair(std::min(a, b), std::max(a, b));
    const auto it = mid.find(k);
    if (it != mid.end()) return it->second;
    V.push_back((V[static_cast<std::size_t>(a)] + V[static_cast<std::size_t>(b)]) / 2);
    return mid[k] = static_cast<int>(V.size()) - 1;
  };
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    const int a = m.F(f, 0), b = m.F(f, 1), c = m.F(f, 2), ab = at(a, b), bc = at(b, c), ca = at(c, a);
    F.insert(F.end(), {{a, ab, ca}, {ab, b, bc}, {ca, bc, c}, {ab, bc, ca}});
  }
  return test::from_lists(V, F);
}
double min_quality(const Mesh& m) {  // min over faces of 2·area / (longest edge)²
  double q = 1;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    const Eigen::Vector3d a = m.V.row(m.F(f, 0)), b = m.V.row(m.F(f, 1)), c = m.V.row(m.F(f, 2));
    q = std::min(q, (b - a).cross(c - a).norm() / std::max({(b - a).squaredNorm(), (c - a).squaredNorm(), (c - b).squaredNorm()}));
  }
  return q;
}
}  // namespace

// A midpoint-subdivided TOSCA cat (111k vertices) simplified to 50k kept an angle of 3e-5°, and
// the matcher's cotan spectrum failed ("not positive definite"); the quality guard prevents it.
TEST_CASE("simplify_mesh: no slivers below SimplifyOptions::min_quality on a midpoint-subdivided torus", "[simplify]") {
  Mesh t = test::torus(1, 0.3, 12, 6);
  for (int i = 0; i < 4; ++i) t = midpoint_subdivided(t);
  REQUIRE(t.V.rows() == 18432);
  const double q_in = min_quality(t);
  const SimplifyResult r = simplify_mesh(t, 4608);
  check_subset(t, r);
  CHECK(r.mesh.V.rows() == 4608);
  CHECK(min_quality(r.mesh) >= std::min(SimplifyOptions{}.min_quality, q_in));
  SimplifyOptions off;
  off.min_quality = 0;  // without the guard this input does get a worse triangle
  CHECK(min_quality(simplify_mesh(t, 4608, off).mesh) < SimplifyOptions{}.min_quality);
}

TEST_CASE("simplify_mesh: at or below the target nothing changes; bad targets are usage errors", "[simplify]") {
  const Mesh m = test::icosphere(2);
  const SimplifyResult r = simplify_mesh(m, static_cast<int>(m.V.rows()));
  CHECK_FALSE(r.simplified);
  CHECK(r.mesh.V == m.V);
  CHECK(r.mesh.F == m.F);
  CHECK_THROWS_AS(simplify_mesh(m, 3), Error);
}

TEST_CASE("matcher: shapes above max_vertices are matched as simplified copies, the map covers every vertex", "[simplify][matcher]") {
  Mesh S = test::icosphere(4);  // 2562 vertices
  S.V.col(1) *= 0.7;
  S.V.col(2) *= 0.5;
  Mesh T = S;
  T.V = (T.V * Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()).toRotationMatrix().transpose()) * 2.0;
  MatchOptions mo;
  mo.threads = 1;
  mo.k_best = 2;
  mo.max_vertices = 800;
  Matcher m(S, T, mo);
  const MatchResult r = m.run();
  const int n = static_cast<int>(S.V.rows());
  CHECK(r.source_simplified_from == n);
  CHECK(r.target_simplified_from == n);
  CHECK(r.source_vertices_matched <= 800);
  REQUIRE(r.source_to_target.size() == static_cast<std::size_t>(n));
  REQUIRE(r.target_to_source.size() == static_cast<std::size_t>(n));
  // T is S turned and scaled, so target vertex j sits where source vertex j does: the map must
  // be the identity up to one of the ellipsoid's symmetries (axis sign flips).
  auto error = [&](const std::vector<int>& map) {
    double best = 1e9;
    for (int s = 0; s < 8; ++s) {
      const Eigen::RowVector3d sign(s & 1 ? -1 : 1, s & 2 ? -1 : 1, s & 4 ? -1 : 1);
      double e = 0;
      for (int i = 0; i < n; ++i) e += (S.V.row(map[static_cast<std::size_t>(i)]) - S.V.row(i).cwiseProduct(sign)).norm();
      best = std::min(best, e / n);
    }
    return best;
  };
  const double best = error(r.source_to_target);
  CHECK(best < 0.05);  // (the semi-axes are 1, 0.7, 0.5)
  // The final maps are interpolated over the simplified copies (MatchOptions::upsample_maps):
  // closer to the identity, and onto more target vertices, than each removed vertex taking its
  // kept vertex's image.
  CHECK(r.source_upsampled > (n - r.source_vertices_matched) / 2);
  CHECK(r.target_upsampled > (n - r.target_vertices_matched) / 2);
  MatchOptions pc = mo;
  pc.upsample_maps = false;
  const MatchResult rp = Matcher(S, T, pc).run();
  CHECK(rp.source_upsampled == 0);
  const double best_pc = error(rp.source_to_target);
  auto distinct = [](const std::vector<int>& m) { return std::set<int>(m.begin(), m.end()).size(); };
  WARN("ellipsoid, mean position error: upsampled " << best << ", piecewise constant " << best_pc << "; target vertices hit "
                                                    << distinct(r.source_to_target) << " vs " << distinct(rp.source_to_target));
  CHECK(best < 0.8 * best_pc);
  CHECK(distinct(rp.source_to_target) <= 800);
  CHECK(distinct(r.source_to_target) > 1.5 * distinct(rp.source_to_target));
  // A constraint on a vertex that was simplified away acts on the vertex it went into.
  int removed = 0;
  while (std::count(r.source_features.begin(), r.source_features.end(), removed) ||
         std::find_if(r.sparse.begin(), r.sparse.end(), [&](const auto& p) { return p.first == removed; }) != r.sparse.end())
    ++removed;
  const MatchResult r2 = m.rerun(r.chosen, {{removed, 7}});
  CHECK(r2.source_to_target.size() == static_cast<std::size_t>(n));
  CHECK(r2.sparse.size() == r.sparse.size() + 1);
  // Off, and bad values.
  MatchOptions off = mo;
  off.max_vertices = 0;
  const MatchResult r0 = Matcher(S, T, off).run();
  CHECK(r0.source_simplified_from == 0);
  CHECK(r0.source_vertices_matched == n);
  MatchOptions bad = mo;
  bad.max_vertices = -1;
  CHECK_THROWS_AS(Matcher(S, T, bad), Error);
}
