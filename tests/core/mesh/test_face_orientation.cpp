// orient_faces (core/include/meshmatch/mesh/face_orientation.h): faces wound against their neighbours are turned, the
// orientation of the larger part of each component's area is kept, and the matcher gives a
// mesh with scrambled windings exactly the map of the consistently wound one.
#include <catch2/catch.hpp>
#include <cmath>
#include <string>

#include <meshmatch/util/error.h>
#include <meshmatch/mesh/face_orientation.h>
#include <meshmatch/maps/map_orientation.h>
#include <meshmatch/matcher/matcher.h>
#include "shapes.h"

using namespace meshmatch;

namespace {
Mesh with_flipped(Mesh m, int every, int phase = 0) {
  for (Eigen::Index f = 0; f < m.F.rows(); ++f)
    if (f % every == phase) std::swap(m.F(f, 1), m.F(f, 2));
  return m;
}
bool same_faces(const Faces& a, const Faces& b) { return a.rows() == b.rows() && (a.array() == b.array()).all(); }
Faces reversed(Faces f) {
  f.col(1).swap(f.col(2));
  return f;
}
// A Möbius strip: n quads round a circle of radius 1, the band turned half a turn.
Mesh moebius(int n) {
  std::vector<Eigen::RowVector3d> v;
  std::vector<Eigen::RowVector3i> f;
  for (int i = 0; i < n; ++i) {
    const double u = 2 * M_PI * i / n;
    for (double w : {-0.2, 0.2})
      v.emplace_back((1 + w * std::cos(u / 2)) * std::cos(u), (1 + w * std::cos(u / 2)) * std::sin(u), w * std::sin(u / 2));
  }
  for (int i = 0; i < n; ++i) {
    const int a = 2 * i, b = 2 * i + 1;
    const int c = i + 1 < n ? 2 * (i + 1) : 1, d = i + 1 < n ? 2 * (i + 1) + 1 : 0;  // the twist
    f.emplace_back(a, b, c);
    f.emplace_back(c, b, d);
  }
  return test::from_lists(v, f);
}
}  // namespace

TEST_CASE("orient_faces: consistent meshes come back unchanged", "[face_orientation]") {
  for (const Mesh& m : {test::icosphere(2), test::torus(1.0, 0.3, 24, 12), test::rectangle(2.0, 1.0, 6, 4)}) {
    const FaceOrientationResult r = orient_faces(m);
    CHECK(r.flipped == 0);
    CHECK(r.conflicts == 0);
    CHECK(r.orientable);
    CHECK(same_faces(r.faces, m.F));
  }
  // Inward-wound is consistent too: kept as it is.
  Mesh in = test::icosphere(2);
  in.F = reversed(in.F);
  CHECK(orient_faces(in).flipped == 0);
}

TEST_CASE("orient_faces: every third face flipped is turned back, the majority's winding is kept", "[face_orientation]") {
  const Mesh m = test::icosphere(3);  // 1280 faces
  const Mesh scrambled = with_flipped(m, 3);
  const FaceOrientationResult r = orient_faces(scrambled);
  CHECK(r.flipped == static_cast<std::size_t>((m.F.rows() + 2) / 3));
  CHECK(r.orientable);
  CHECK(same_faces(r.faces, m.F));
  // Two faces of every three flipped: the flipped ones are the majority, so the whole sphere
  // ends up wound inward, consistently; only the third left alone is turned.
  const Mesh mostly = with_flipped(with_flipped(m, 3, 0), 3, 1);
  const FaceOrientationResult r2 = orient_faces(mostly);
  CHECK(r2.flipped == static_cast<std::size_t>(m.F.rows() / 3));
  CHECK(same_faces(r2.faces, reversed(m.F)));
  Mesh out = m;
  out.F = r2.faces;
  CHECK(mesh_winding(out) == -1);
}

TEST_CASE("orient_faces: components are oriented separately; a Möbius strip is reported, not looped on", "[face_orientation]") {
  const Mesh a = test::icosphere(1);  // 80 faces
  Mesh b = a;
  b.F = reversed(b.F);  // consistently inward: left alone
  Mesh u = test::disjoint_union(with_flipped(a, 10), b, Eigen::RowVector3d(3, 0, 0));
  const FaceOrientationResult r = orient_faces(u);
  CHECK(r.flipped == 8);
  CHECK(same_faces(r.faces.topRows(a.F.rows()), a.F));
  CHECK(same_faces(r.faces.bottomRows(b.F.rows()), (b.F.array() + static_cast<int>(a.V.rows())).matrix()));

  const Mesh strip = moebius(16);
  const FaceOrientationResult s = orient_faces(strip);
  CHECK_FALSE(s.orientable);
  CHECK(s.conflicts == 1);  // one edge must disagree, wherever the propagation ends

  // A non-manifold edge (three faces) joins nothing; a degenerate face keeps its winding.
  Mesh nm = test::from_lists({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}},
                             {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}, {2, 2, 3}});
  const FaceOrientationResult t = orient_faces(nm);
  CHECK(t.flipped == 0);
  CHECK(t.conflicts == 0);
  CHECK(t.faces.row(3) == nm.F.row(3));
}

TEST_CASE("matcher: a source with scrambled windings gives the consistently wound source's map", "[face_orientation][matcher]") {
  const auto [S, T] = test::ellipsoid_pair();
  const Mesh S2 = with_flipped(S, 3);
  const MatchResult& a = test::ellipsoid_plain_match();
  const MatchResult b = Matcher(S2, T, test::ellipsoid_match_options()).run();
  CHECK(a.source_faces_reoriented == 0);
  CHECK(b.source_faces_reoriented == static_cast<int>((S.F.rows() + 2) / 3));
  CHECK(b.target_faces_reoriented == 0);
  CHECK(b.chosen == a.chosen);
  CHECK(b.source_to_target == a.source_to_target);
  CHECK(b.target_to_source == a.target_to_source);
}

TEST_CASE("matcher: meshes smaller than the eigenbasis are an invalid_mesh error, not a usage error", "[face_orientation][matcher]") {
  const Mesh tet = test::from_lists({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}}, {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}});
  MatchOptions mo;
  mo.threads = 1;
  try {
    Matcher(test::icosphere(2), tet, mo).run();
    FAIL("no error");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::InvalidMesh);
    CHECK(std::string(e.what()).find("the target mesh is too small to match: 4 vertices, at least 20") != std::string::npos);
  }
}

TEST_CASE("matcher: coordinates near the ends of the double range are scaled before the area is taken", "[face_orientation][matcher]") {
  // The area of a mesh with coordinates ~1e200 overflows (and ~1e-300 underflows), which
  // used to be a "has no area" error.
  const auto [S, T] = test::ellipsoid_pair();
  const MatchResult& a = test::ellipsoid_plain_match();
  for (double scale : {1e200, 1e-300}) {
    Mesh S2 = S;
    S2.V *= scale;
    const MatchResult b = Matcher(S2, T, test::ellipsoid_match_options()).run();
    CHECK(b.chosen == a.chosen);
    std::size_t same = 0;
    for (std::size_t i = 0; i < a.source_to_target.size(); ++i) same += a.source_to_target[i] == b.source_to_target[i];
    CHECK(same >= a.source_to_target.size() * 99 / 100);
  }
}
