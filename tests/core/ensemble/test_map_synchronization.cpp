// Map synchronization (core/include/meshmatch/ensemble/map_synchronization.h): on six
// ellipsoids of one connectivity (the true maps: the identity), a map flipped on a cap and a
// map scrambled at random vertices are repaired by the others, the correct maps stay correct;
// the same result on one and two threads; rounds 0 returns the maps as given; typed errors;
// part types and layouts keep out compositions through shapes that lack a vertex's part (which
// would outvote the right maps there).
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <random>

#include <meshmatch/ensemble/ensemble.h>
#include <meshmatch/ensemble/map_synchronization.h>
#include <meshmatch/util/error.h>

#include "../shapes.h"

using namespace meshmatch;

namespace {

using Maps = std::vector<std::vector<std::vector<SurfacePoint>>>;

SurfacePoint at(const Mesh& M, int v) {
  for (Eigen::Index f = 0; f < M.F.rows(); ++f)
    for (int c = 0; c < 3; ++c)
      if (M.F(f, c) == v) {
        SurfacePoint p;
        p.face = static_cast<int>(f);
        for (int k = 0; k < 3; ++k) p.b[k] = k == c ? 1.0 : 0.0;
        return p;
      }
  return {};
}

int corner(const Mesh& M, const SurfacePoint& p) {
  int c = 0;
  for (int k = 1; k < 3; ++k)
    if (p.b[k] > p.b[c]) c = k;
  return M.F(p.face, c);
}

// The fraction of a's vertices that map to themselves.
double identity_fraction(const Mesh& M, const std::vector<SurfacePoint>& m) {
  int ok = 0;
  for (std::size_t v = 0; v < m.size(); ++v) ok += corner(M, m[v]) == static_cast<int>(v);
  return static_cast<double>(ok) / static_cast<double>(m.size());
}

struct Fixture {
  std::vector<Mesh> inputs;
  Maps maps;
  Fixture() {
    const Mesh base = test::icosphere(3);
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> axis(0.6, 1.4);
    for (int i = 0; i < 6; ++i) {
      Mesh m = base;
      const Eigen::RowVector3d s(1.3 * axis(rng), axis(rng), 0.7 * axis(rng));
      for (Eigen::Index v = 0; v < m.V.rows(); ++v) m.V.row(v) = m.V.row(v).cwiseProduct(s);
      inputs.push_back(m);
    }
    inputs = unit_area_inputs(inputs);
    const int n = static_cast<int>(inputs.size()), nv = static_cast<int>(base.V.rows());
    maps.assign(static_cast<std::size_t>(n), std::vector<std::vector<SurfacePoint>>(static_cast<std::size_t>(n)));
    for (int a = 0; a < n; ++a)
      for (int b = 0; b < n; ++b)
        if (a != b)
          for (int v = 0; v < nv; ++v) maps[a][b].push_back(at(inputs[b], v));
    // 0 → 1 flipped on the cap x > 0.4 (each vertex to its mirror image x → −x)
    for (int v = 0; v < nv; ++v) {
      const Eigen::RowVector3d p = base.V.row(v);
      if (p.x() <= 0.4) continue;
      int mirror = 0;
      double best = 1e9;
      for (int u = 0; u < nv; ++u) {
        const double d = (base.V.row(u) - Eigen::RowVector3d(-p.x(), p.y(), p.z())).norm();
        if (d < best) best = d, mirror = u;
      }
      maps[0][1][static_cast<std::size_t>(v)] = at(inputs[1], mirror);
    }
    // 2 → 3 sent to random vertices at a tenth of the vertices
    std::uniform_int_distribution<int> any(0, nv - 1);
    for (int v = 0; v < nv; ++v)
      if (any(rng) < nv / 10) maps[2][3][static_cast<std::size_t>(v)] = at(inputs[3], any(rng));
  }
};

}  // namespace

TEST_CASE("map synchronization: wrong maps repaired by the collection, right ones kept", "[ensemble][sync]") {
  const Fixture fx;
  const Mesh& M = fx.inputs[0];
  REQUIRE(identity_fraction(M, fx.maps[0][1]) < 0.8);
  REQUIRE(identity_fraction(M, fx.maps[2][3]) < 0.95);
  MapSynchronizationOptions o;
  const MapSynchronizationResult r = synchronize_maps(fx.inputs, fx.maps, o);
  REQUIRE(r.changed.size() == 2);
  CHECK(identity_fraction(M, r.maps[0][1]) == 1.0);
  CHECK(identity_fraction(M, r.maps[2][3]) == 1.0);
  for (int a = 0; a < 6; ++a)
    for (int b = 0; b < 6; ++b)
      if (a != b) {
        INFO(a << " → " << b);
        CHECK(identity_fraction(M, r.maps[a][b]) == 1.0);
      }
  // Only the wrong entries changed: 0 → 1's cap and 2 → 3's scrambled vertices (about a
  // thirtieth of all entries in the first round, nothing left in the second).
  CHECK(r.changed[0] > 0.0);
  CHECK(r.changed[0] < 0.05);
  CHECK(r.changed[1] == 0.0);
  // Without smoothing a single round already repairs them here too.
  o.rounds = 1;
  o.smoothing = 0;
  const MapSynchronizationResult r1 = synchronize_maps(fx.inputs, fx.maps, o);
  CHECK(identity_fraction(M, r1.maps[0][1]) == 1.0);
  CHECK(identity_fraction(M, r1.maps[2][3]) == 1.0);
}

TEST_CASE("map synchronization: deterministic over threads, rounds 0 is the identity, typed errors", "[ensemble][sync]") {
  const Fixture fx;
  MapSynchronizationOptions o;
  o.threads = 1;
  const MapSynchronizationResult r1 = synchronize_maps(fx.inputs, fx.maps, o);
  o.threads = 2;
  const MapSynchronizationResult r2 = synchronize_maps(fx.inputs, fx.maps, o);
  for (int a = 0; a < 6; ++a)
    for (int b = 0; b < 6; ++b)
      for (std::size_t v = 0; v < r1.maps[a][b].size(); ++v) {
        REQUIRE(r1.maps[a][b][v].face == r2.maps[a][b][v].face);
        for (int k = 0; k < 3; ++k) REQUIRE(r1.maps[a][b][v].b[k] == r2.maps[a][b][v].b[k]);
      }
  o.rounds = 0;
  const MapSynchronizationResult r0 = synchronize_maps(fx.inputs, fx.maps, o);
  CHECK(r0.changed.empty());
  CHECK(identity_fraction(fx.inputs[0], r0.maps[0][1]) == identity_fraction(fx.inputs[0], fx.maps[0][1]));

  auto kind = [&](const std::vector<Mesh>& in, const Maps& m, const MapSynchronizationOptions& opt) {
    try {
      synchronize_maps(in, m, opt);
    } catch (const Error& e) {
      return e.kind();
    }
    return ErrorKind::TooLarge;  // (none thrown: not a kind these calls give)
  };
  const MapSynchronizationOptions d;
  const std::vector<Mesh> two(fx.inputs.begin(), fx.inputs.begin() + 2);
  CHECK(kind(two, Maps(2, std::vector<std::vector<SurfacePoint>>(2)), d) == ErrorKind::Usage);
  Maps short_map = fx.maps;
  short_map[3][4].pop_back();
  CHECK(kind(fx.inputs, short_map, d) == ErrorKind::Usage);
  Maps bad_face = fx.maps;
  bad_face[4][5][7].face = static_cast<int>(fx.inputs[5].F.rows());
  CHECK(kind(fx.inputs, bad_face, d) == ErrorKind::Usage);
  MapSynchronizationOptions neg;
  neg.rounds = -1;
  CHECK(kind(fx.inputs, fx.maps, neg) == ErrorKind::Usage);
  MapSynchronizationOptions keep;
  keep.keep_direct_within = -0.1;
  CHECK(kind(fx.inputs, fx.maps, keep) == ErrorKind::Usage);
  keep.keep_direct_within = std::nan("");
  CHECK(kind(fx.inputs, fx.maps, keep) == ErrorKind::Usage);
  // progress: ascending fractions up to 1 (30 pairs in blocks of 8: 4 per round); false cancels
  std::vector<double> seen;
  MapSynchronizationOptions p;
  p.progress = [&](double f) {
    seen.push_back(f);
    return true;
  };
  synchronize_maps(fx.inputs, fx.maps, p);
  REQUIRE(seen.size() == 8);
  CHECK(std::is_sorted(seen.begin(), seen.end()));
  CHECK(seen.back() == 1.0);
  int calls = 0;
  p.progress = [&](double) { return ++calls < 3; };
  CHECK(kind(fx.inputs, fx.maps, p) == ErrorKind::Cancelled);
  CHECK(calls == 3);
}

namespace {

// The point of the rectangle [0, 1]² (z = 0) at (x, y): its face and barycentric coordinates.
SurfacePoint locate(const Mesh& M, double x, double y) {
  for (Eigen::Index f = 0; f < M.F.rows(); ++f) {
    const Eigen::Vector2d a = M.V.row(M.F(f, 0)).head<2>(), b = M.V.row(M.F(f, 1)).head<2>(), c = M.V.row(M.F(f, 2)).head<2>();
    Eigen::Matrix2d T;
    T << b - a, c - a;
    const Eigen::Vector2d l = T.inverse() * (Eigen::Vector2d(x, y) - a);
    if (l.x() >= -1e-12 && l.y() >= -1e-12 && l.x() + l.y() <= 1 + 1e-12) {
      SurfacePoint p;
      p.face = static_cast<int>(f);
      p.b[0] = 1 - l.x() - l.y();
      p.b[1] = l.x();
      p.b[2] = l.y();
      return p;
    }
  }
  return {};
}

Eigen::Vector3d position_of(const Mesh& M, const SurfacePoint& p) {
  return p.b[0] * M.V.row(M.F(p.face, 0)).transpose() + p.b[1] * M.V.row(M.F(p.face, 1)).transpose() +
         p.b[2] * M.V.row(M.F(p.face, 2)).transpose();
}

}  // namespace

TEST_CASE("map synchronization: compositions interpolated, so affine maps compose exactly", "[ensemble][sync]") {
  // Four copies of the unit square (20 × 20 cells, edge 0.05); the true map a → b moves every
  // point by t_b − t_a (not a vertex-to-vertex map: the images lie inside faces). 0 → 1 is wrong
  // everywhere (0.2 too far in x); the two compositions through 2 and 3 agree, so they win.
  const Mesh sq = test::rectangle(1, 1, 20, 20);
  const std::vector<Mesh> in(4, sq);
  const std::vector<Eigen::Vector2d> t = {{0, 0}, {0.013, 0.021}, {0.031, 0.007}, {0.017, 0.029}};
  Maps maps(4, std::vector<std::vector<SurfacePoint>>(4));
  for (int a = 0; a < 4; ++a)
    for (int b = 0; b < 4; ++b)
      if (a != b)
        for (Eigen::Index v = 0; v < sq.V.rows(); ++v) {
          Eigen::Vector2d q = sq.V.row(v).head<2>().transpose() + t[b] - t[a];
          if (a == 0 && b == 1) q.x() += 0.2;
          q = q.cwiseMax(0.0).cwiseMin(1.0);
          maps[a][b].push_back(locate(sq, q.x(), q.y()));
        }
  auto worst = [&](const MapSynchronizationResult& r) {  // over the vertices well inside
    double e = 0;
    for (Eigen::Index v = 0; v < sq.V.rows(); ++v) {
      const Eigen::Vector3d p = sq.V.row(v);
      if (p.x() < 0.2 || p.x() > 0.6 || p.y() < 0.2 || p.y() > 0.6) continue;
      const Eigen::Vector3d want(p.x() + t[1].x(), p.y() + t[1].y(), 0.0);
      e = std::max(e, (position_of(sq, r.maps[0][1][static_cast<std::size_t>(v)]) - want).norm());
    }
    return e;
  };
  MapSynchronizationOptions o;
  o.rounds = 1;
  const MapSynchronizationResult r = synchronize_maps(in, maps, o);
  CHECK(worst(r) < 1e-12);
  // Snapped to a corner, the composition errs by up to half a cell's diagonal: 0.035 here.
  o.interpolate = false;
  const double snapped = worst(synchronize_maps(in, maps, o));
  CHECK(snapped > 0.01);
  CHECK(snapped < 0.04);
}

TEST_CASE("map synchronization: a sparse graph (missing maps) — the compositions through inputs matched to both ends", "[ensemble][sync]") {
  // The hub 0 to every input, the others in a ring (1-2-3-4-5-1): 0 → 1 (flipped on a cap) has
  // the compositions through 2 and 5, which agree, and is repaired; the missing maps stay
  // missing; a pair with a single composition keeps its map (two candidates tie).
  Fixture fx;
  Maps sparse = fx.maps;
  auto linked = [](int a, int b) {
    if (a == 0 || b == 0) return true;
    const int d = ((b - a) % 5 + 5) % 5;
    return d == 1 || d == 4;
  };
  for (int a = 0; a < 6; ++a)
    for (int b = 0; b < 6; ++b)
      if (a != b && !linked(a, b)) sparse[a][b].clear();
  const MapSynchronizationResult r = synchronize_maps(fx.inputs, sparse, MapSynchronizationOptions{});
  const Mesh& M = fx.inputs[0];
  CHECK(identity_fraction(M, r.maps[0][1]) == 1.0);
  for (int a = 0; a < 6; ++a)
    for (int b = 0; b < 6; ++b) {
      if (a == b) continue;
      INFO(a << " → " << b);
      CHECK(r.maps[a][b].empty() == !linked(a, b));
      if (linked(a, b) && !(a == 2 && b == 3)) CHECK(identity_fraction(M, r.maps[a][b]) == 1.0);
    }
  // 2 → 3: its compositions are through 0 only (2 → 0 → 3; 2 → 1 → 3 and 2 → 4 → 3 miss a map):
  // two candidates, a tie, so the direct map stays, scrambled as given.
  CHECK(identity_fraction(M, r.maps[2][3]) == identity_fraction(M, fx.maps[2][3]));
  // a map that is there must still fit
  sparse[1][2].pop_back();
  CHECK_THROWS_AS(synchronize_maps(fx.inputs, sparse, MapSynchronizationOptions{}), Error);
}

TEST_CASE("map synchronization: keep_direct_within keeps a direct image that is off by less, repairs one off by more", "[ensemble][sync]") {
  const Fixture fx;
  const Mesh& M = fx.inputs[0];
  const int nv = static_cast<int>(M.V.rows());
  // 0 → 1 shifted by one vertex along a ring edge everywhere (a near miss: every other map and
  // so every composition is the identity), and flipped on the cap as before
  Maps m = fx.maps;
  std::vector<int> next(static_cast<std::size_t>(nv), -1);
  for (Eigen::Index f = 0; f < M.F.rows(); ++f)
    if (next[static_cast<std::size_t>(M.F(f, 0))] < 0) next[static_cast<std::size_t>(M.F(f, 0))] = M.F(f, 1);
  double shift = 0;
  int shifted = 0;
  for (int v = 0; v < nv; ++v) {
    if (corner(fx.inputs[1], m[0][1][static_cast<std::size_t>(v)]) != v || next[static_cast<std::size_t>(v)] < 0) continue;  // (the flipped cap stays flipped)
    const int u = next[static_cast<std::size_t>(v)];
    m[0][1][static_cast<std::size_t>(v)] = at(fx.inputs[1], u);
    shift = std::max(shift, (fx.inputs[1].V.row(u) - fx.inputs[1].V.row(v)).norm());
    ++shifted;
  }
  REQUIRE(shifted > nv / 2);
  auto far_off = [&](const std::vector<SurfacePoint>& r, int b = 1) {
    int wrong = 0;  // images farther than the shift from the truth (the flipped cap)
    const Mesh& B = fx.inputs[static_cast<std::size_t>(b)];
    for (int v = 0; v < nv; ++v) {
      const SurfacePoint& p = r[static_cast<std::size_t>(v)];
      Eigen::RowVector3d x = Eigen::RowVector3d::Zero();
      for (int k = 0; k < 3; ++k) x += p.b[k] * B.V.row(B.F(p.face, k));
      wrong += (x - B.V.row(v)).norm() > 1.5 * shift;
    }
    return wrong;
  };
  REQUIRE(far_off(m[0][1]) > 0);
  MapSynchronizationOptions o;
  o.rounds = 1;
  // 0 (the earlier rule): the compositions win everywhere they differ, the shift included
  const MapSynchronizationResult r0 = synchronize_maps(fx.inputs, m, o);
  CHECK(identity_fraction(M, r0.maps[0][1]) == 1.0);
  // beyond the shift: the shifted images are kept, the flipped cap (far off) still repaired
  o.keep_direct_within = 1.01 * shift;
  const MapSynchronizationResult r1 = synchronize_maps(fx.inputs, m, o);
  CHECK(far_off(r1.maps[0][1]) == 0);
  int kept = 0;
  for (int v = 0; v < nv; ++v) kept += corner(fx.inputs[1], r1.maps[0][1][static_cast<std::size_t>(v)]) == corner(fx.inputs[1], m[0][1][static_cast<std::size_t>(v)]);
  CHECK(kept >= shifted);
  CHECK(identity_fraction(M, r1.maps[0][1]) < 0.5);
  // 2 → 3's scrambled vertices: repaired where the random vertex is far, kept where it is
  // within the keep distance (a few)
  CHECK(far_off(r1.maps[2][3], 3) == 0);
  CHECK(identity_fraction(M, r1.maps[2][3]) > 0.99);
}

TEST_CASE("map synchronization: part types keep compositions through shapes that lack the part out", "[ensemble][sync]") {
  // The cap x > 0.4 is part type 1, the rest type 0; inputs 3, 4, 5 are labelled as lacking the
  // cap (all of their vertices type 0), and the matches into them send the cap to its mirror
  // image, consistently (what a matcher does with a part the target lacks: it lands on something
  // alike). Composed through them, a cap vertex of 0 lands on the mirror on 1 three times, the
  // direct map and the one through 2 on itself twice: untyped, the three outvote the two.
  Fixture fx;
  const Mesh base = test::icosphere(3);
  const int n = 6, nv = static_cast<int>(base.V.rows());
  std::vector<int> mirror(static_cast<std::size_t>(nv));
  std::vector<std::vector<int>> types(static_cast<std::size_t>(n), std::vector<int>(static_cast<std::size_t>(nv), 0));
  for (int v = 0; v < nv; ++v) {
    const Eigen::RowVector3d p = base.V.row(v);
    double best = 1e9;
    for (int u = 0; u < nv; ++u) {
      const double d = (base.V.row(u) - Eigen::RowVector3d(-p.x(), p.y(), p.z())).norm();
      if (d < best) best = d, mirror[static_cast<std::size_t>(v)] = u;
    }
    if (p.x() > 0.4)
      for (int i = 0; i < 3; ++i) types[static_cast<std::size_t>(i)][static_cast<std::size_t>(v)] = 1;
  }
  Maps maps(static_cast<std::size_t>(n), std::vector<std::vector<SurfacePoint>>(static_cast<std::size_t>(n)));
  for (int a = 0; a < n; ++a)
    for (int b = 0; b < n; ++b)
      if (a != b)
        for (int v = 0; v < nv; ++v) {
          const bool cap = base.V(v, 0) > 0.4;
          maps[a][b].push_back(at(fx.inputs[b], cap && a < 3 && b >= 3 ? mirror[static_cast<std::size_t>(v)] : v));
        }
  const Mesh& M = fx.inputs[0];
  MapSynchronizationOptions o;
  const MapSynchronizationResult untyped = synchronize_maps(fx.inputs, maps, o);
  CHECK(identity_fraction(M, untyped.maps[0][1]) < 0.9);  // the cap outvoted
  o.vertex_types = types;
  const MapSynchronizationResult typed = synchronize_maps(fx.inputs, maps, o);
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b)
      if (a != b) {
        INFO(a << " → " << b);
        CHECK(identity_fraction(M, typed.maps[a][b]) == 1.0);
      }
  // type −1 is "any": all −1 is the untyped result
  o.vertex_types.assign(static_cast<std::size_t>(n), std::vector<int>(static_cast<std::size_t>(nv), -1));
  const MapSynchronizationResult any = synchronize_maps(fx.inputs, maps, o);
  for (int a = 0; a < n; ++a)
    for (int b = 0; b < n; ++b)
      if (a != b)
        for (int v = 0; v < nv; ++v) {
          const SurfacePoint& p = any.maps[a][b][static_cast<std::size_t>(v)];
          const SurfacePoint& q = untyped.maps[a][b][static_cast<std::size_t>(v)];
          REQUIRE(p.face == q.face);
          REQUIRE(p.b[0] == q.b[0]);
          REQUIRE(p.b[1] == q.b[1]);
        }
  // Layouts: 3, 4, 5 (without the cap) another layout than 0, 1, 2. Without types, 0 → 1 is
  // then composed through 2 alone (a composition through 3 would cross layouts twice, the direct
  // map never), and the cap stays right; 0 → 3 (one crossing) through 1, 2, 4 and 5.
  {
    MapSynchronizationOptions l;
    l.input_layouts = {0, 0, 0, 1, 1, 1};
    const MapSynchronizationResult r = synchronize_maps(fx.inputs, maps, l);
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b)
        if (a != b) {
          INFO("layouts: " << a << " → " << b);
          CHECK(identity_fraction(M, r.maps[a][b]) == 1.0);
        }
    l.input_layouts = {0, 0, 0, 1, 1};
    CHECK_THROWS_AS(synchronize_maps(fx.inputs, maps, l), Error);
    l.input_layouts = {0, 0, 0, 1, 1, -1};
    CHECK_THROWS_AS(synchronize_maps(fx.inputs, maps, l), Error);
  }
  // typed errors: a list per input, an entry per vertex
  o.vertex_types.pop_back();
  CHECK_THROWS_AS(synchronize_maps(fx.inputs, maps, o), Error);
  o.vertex_types = types;
  o.vertex_types[2].pop_back();
  CHECK_THROWS_AS(synchronize_maps(fx.inputs, maps, o), Error);
}
