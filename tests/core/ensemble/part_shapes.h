// Synthetic part assemblies for the part-based shape space tests (thesis §4.4): surfaces of
// revolution about z made of typed parts with known, linear variation,
//   type 0 body: a tube of radius rb and length Lb (two boundary loops; modes: rb, Lb),
//   type 1 arm:  on top, tapering from rb to 0.5 over its first fifth, length La, then a
//                hemispherical cap of radius 0.5 (a disc; modes: rb, La),
//   type 2 leg:  at the bottom, the same shape with its own length Ll (modes: rb, Ll), or
//   type 3 cap:  at the bottom, a hemisphere of radius rb (mode: rb),
// so the collection has two layouts (body + arm + leg, body + arm + cap) and the bottom site of
// the body docks either a leg or a cap. Each shape is meshed differently (its own ring and
// sector counts and angular phase). Every point has part coordinates (type, θ, t), t ∈ [0, 1]
// along the part, which give the true correspondence.
#pragma once

#include <cmath>
#include <random>
#include <vector>

#include <meshmatch/ensemble/surface_projection.h>
#include <meshmatch/mesh/mesh.h>

namespace meshmatch::test {

struct PartParams {
  double rb = 1, Lb = 2.5, La = 2, Ll = 1.5;
  bool leg = true;  // else a cap
};

struct PartShape {
  Mesh mesh;
  std::vector<int> labels;  // per face
  PartParams p;
  int sectors = 24;
  double phase = 0;
};

constexpr double kPartPi = 3.14159265358979323846;
constexpr double kArmRadius = 0.5;

// The point of part `type` at (θ, t) of a shape with parameters p (z up, body from 0 to Lb).
inline Eigen::Vector3d part_point(const PartParams& p, int type, double th, double t) {
  auto ring = [&](double r, double z) { return Eigen::Vector3d(r * std::cos(th), r * std::sin(th), z); };
  auto limb = [&](double L, double z0, double dir) {
    // the first 0.8 of t: the tube with its taper (first fifth of it), the rest: the cap
    if (t <= 0.8) {
      const double s = t / 0.8;
      const double r = s < 0.2 ? p.rb + (kArmRadius - p.rb) * (s / 0.2) : kArmRadius;
      return ring(r, z0 + dir * L * s);
    }
    const double phi = (t - 0.8) / 0.2 * kPartPi / 2;
    return ring(kArmRadius * std::cos(phi), z0 + dir * (L + kArmRadius * std::sin(phi)));
  };
  switch (type) {
    case 0: return ring(p.rb, p.Lb * t);
    case 1: return limb(p.La, p.Lb, 1);
    case 2: return limb(p.Ll, 0, -1);
    default: {
      const double phi = t * kPartPi / 2;
      return ring(p.rb * std::cos(phi), -p.rb * std::sin(phi));
    }
  }
}

// Rings along each part (t from the part's start at the body to its end), sectors around.
inline PartShape part_shape(const PartParams& p, int sectors, int rings_per_unit, double phase) {
  PartShape S;
  S.p = p;
  S.sectors = sectors;
  S.phase = phase;
  // ring list from the bottom pole to the top pole: (type, t) of each ring; a pole closes each end
  struct Ring { int type; double t; };
  std::vector<Ring> rings;
  const int bottom = p.leg ? 2 : 3;
  const double Lbottom = p.leg ? p.Ll + kArmRadius : p.rb * kPartPi / 2;
  const int nb = std::max(4, static_cast<int>(std::lround(Lbottom * rings_per_unit)));
  for (int k = nb; k >= 1; --k) rings.push_back({bottom, static_cast<double>(k) / nb});  // k = nb: the pole
  const int nbody = std::max(3, static_cast<int>(std::lround(p.Lb * rings_per_unit)));
  for (int k = 0; k <= nbody; ++k) rings.push_back({0, static_cast<double>(k) / nbody});
  const int na = std::max(4, static_cast<int>(std::lround((p.La + kArmRadius) * rings_per_unit)));
  for (int k = 1; k <= na; ++k) rings.push_back({1, static_cast<double>(k) / na});
  // vertices: a pole for the first and last ring, else `sectors`
  std::vector<Eigen::RowVector3d> V;
  std::vector<int> start;
  for (std::size_t r = 0; r < rings.size(); ++r) {
    start.push_back(static_cast<int>(V.size()));
    const bool pole = r == 0 || r + 1 == rings.size();
    if (pole) {
      V.push_back(part_point(p, rings[r].type, 0, 1.0).transpose());
      continue;
    }
    for (int s = 0; s < sectors; ++s) V.push_back(part_point(p, rings[r].type, phase + 2 * kPartPi * s / sectors, rings[r].t).transpose());
  }
  std::vector<Eigen::RowVector3i> F;
  // a band's type: the part both rings belong to (the body's end rings are shared seams)
  auto band_type = [&](std::size_t r) {
    const Ring& a = rings[r];
    const Ring& b = rings[r + 1];
    if (a.type == b.type) return a.type;
    return a.type == 0 ? b.type : a.type;
  };
  for (std::size_t r = 0; r + 1 < rings.size(); ++r) {
    const int ty = band_type(r);
    const bool first_pole = r == 0, last_pole = r + 2 == rings.size();
    for (int s = 0; s < sectors; ++s) {
      const int s1 = (s + 1) % sectors;
      if (first_pole) {
        F.push_back({start[0], start[1] + s1, start[1] + s});
        S.labels.push_back(ty);
      } else if (last_pole) {
        F.push_back({start[r] + s, start[r] + s1, start[r + 1]});
        S.labels.push_back(ty);
      } else {
        const int a = start[r] + s, b = start[r] + s1, c = start[r + 1] + s, d = start[r + 1] + s1;
        F.push_back({a, b, d});
        F.push_back({a, d, c});
        S.labels.push_back(ty);
        S.labels.push_back(ty);
      }
    }
  }
  S.mesh.V.resize(static_cast<Eigen::Index>(V.size()), 3);
  for (std::size_t i = 0; i < V.size(); ++i) S.mesh.V.row(static_cast<Eigen::Index>(i)) = V[i];
  S.mesh.F.resize(static_cast<Eigen::Index>(F.size()), 3);
  for (std::size_t i = 0; i < F.size(); ++i) S.mesh.F.row(static_cast<Eigen::Index>(i)) = F[i];
  return S;
}

// The part coordinates (type, θ, t) of vertex v of S (by construction of part_shape).
inline void part_coordinates(const PartShape& S, int v, int& type, double& th, double& t) {
  // recover from the position: the nearest (type, t) on the profile at the vertex's angle
  const Eigen::Vector3d x = S.mesh.V.row(v).transpose();
  th = std::atan2(x.y(), x.x());
  double best = 1e300;
  for (int ty : {0, 1, S.p.leg ? 2 : 3})
    for (int k = 0; k <= 2000; ++k) {
      const double tt = k / 2000.0;
      const double d = (part_point(S.p, ty, th, tt) - x).squaredNorm();
      if (d < best) best = d, type = ty, t = tt;
    }
}

// A collection: n shapes, the first half with legs, random parameters, each meshed its own way.
inline std::vector<PartShape> part_collection(int n, unsigned seed, int rings_per_unit = 5) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(0, 1);
  std::vector<PartShape> out;
  for (int i = 0; i < n; ++i) {
    PartParams p;
    p.rb = 0.8 + 0.4 * U(rng);
    p.Lb = 2.0 + 1.0 * U(rng);
    p.La = 1.5 + 1.5 * U(rng);
    p.Ll = 1.0 + 1.0 * U(rng);
    p.leg = i < (n + 1) / 2;
    const int sectors = 20 + static_cast<int>(U(rng) * 8);
    out.push_back(part_shape(p, sectors, rings_per_unit + static_cast<int>(U(rng) * 2), U(rng)));
  }
  return out;
}

// Source vertices of a as points on b by their part coordinates, (θ, t) → (θ + slide·sin(πt), t):
// slide = 0 is the truth. A vertex whose type b lacks (leg ↔ cap) goes to b's bottom pole.
inline std::vector<SurfacePoint> part_map(const PartShape& a, const PartShape& b, double slide) {
  const SurfaceProjector on_b(b.mesh);
  std::vector<SurfacePoint> out;
  for (Eigen::Index v = 0; v < a.mesh.V.rows(); ++v) {
    int ty = 0;
    double th = 0, t = 0;
    part_coordinates(a, static_cast<int>(v), ty, th, t);
    if ((ty == 2 && !b.p.leg) || (ty == 3 && b.p.leg)) ty = b.p.leg ? 2 : 3, t = 1;
    const double th2 = th + slide * std::sin(kPartPi * t);
    out.push_back(on_b.project_global(part_point(b.p, ty, th2, t)));
  }
  return out;
}

}  // namespace meshmatch::test
