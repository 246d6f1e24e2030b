// Orientation of a map by local Jacobian signs (core/include/meshmatch/maps/map_orientation.h): analytic cases
// (identity, rigid motion, reflection, the sphere's antipodal map), the winding correction, a
// jittered map, bad input, and a real scan with its mirror image.
#include <catch2/catch.hpp>

#include "skip.h"
#include <fstream>
#include <random>
#include <thread>

#include <meshmatch/util/error.h>
#include <meshmatch/maps/map_orientation.h>
#include <meshmatch/io/mesh_io.h>
#include "shapes.h"

using namespace meshmatch;

namespace {
// x → −x with every face reversed: the mirror image, still wound the same way (outward).
Mesh mirrored(Mesh m) {
  m.V.col(0) *= -1;
  m.F.col(1).swap(m.F.col(2));
  return m;
}
Mesh reversed_faces(Mesh m) {
  m.F.col(1).swap(m.F.col(2));
  return m;
}
}  // namespace

TEST_CASE("map orientation: identity and rigid motions preserve, reflections reverse", "[orientation]") {
  const Mesh torus = test::torus(2.0, 0.7, 64, 24);
  const std::vector<int> id = test::identity_map(torus);
  CHECK(map_orientation(torus, torus, id).score == Approx(1.0));
  Mesh moved = torus;
  const Eigen::Matrix3d R = Eigen::AngleAxisd(1.1, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  moved.V = (moved.V * R.transpose() * 3.0).rowwise() + Eigen::RowVector3d(5, -2, 1);
  CHECK(map_orientation(torus, moved, id).score == Approx(1.0));
  const MapOrientationResult mirror = map_orientation(torus, mirrored(torus), id);
  CHECK(mirror.score == Approx(-1.0));
  CHECK(mirror.preserving + mirror.reversing > 200);  // most samples vote
  CHECK(mirror.winding == 1);
}

TEST_CASE("map orientation: the sphere's antipodal map reverses orientation", "[orientation]") {
  const Mesh s = test::icosphere(4);
  std::vector<int> antipodal(static_cast<std::size_t>(s.V.rows()));
  for (Eigen::Index i = 0; i < s.V.rows(); ++i) {
    Eigen::Index j = 0;
    (s.V.rowwise() + s.V.row(i)).rowwise().squaredNorm().minCoeff(&j);  // nearest to −x_i
    antipodal[static_cast<std::size_t>(i)] = static_cast<int>(j);
  }
  CHECK(map_orientation(s, s, antipodal).score == Approx(-1.0));
}

TEST_CASE("map orientation: relative to each mesh's winding", "[orientation]") {
  const Mesh s = test::icosphere(3);
  const Mesh inward = reversed_faces(s);
  CHECK(mesh_winding(s) == 1);
  CHECK(mesh_winding(inward) == -1);
  const MapOrientationResult r = map_orientation(s, inward, test::identity_map(s));
  CHECK(r.winding == -1);
  CHECK(r.score == Approx(1.0));
  CHECK(map_orientation(inward, inward, test::identity_map(s)).score == Approx(1.0));
}

TEST_CASE("map orientation: robust to per-vertex jitter of a dense map", "[orientation]") {
  // Each vertex sent to a random vertex of its 1-ring (or itself), like a nearest-neighbour
  // map's jitter: the disk-scale vote still sees an orientation-preserving map.
  const Mesh torus = test::torus(2.0, 0.7, 96, 32);
  std::vector<std::vector<int>> ring(static_cast<std::size_t>(torus.V.rows()));
  for (Eigen::Index f = 0; f < torus.F.rows(); ++f)
    for (int k = 0; k < 3; ++k) ring[static_cast<std::size_t>(torus.F(f, k))].push_back(torus.F(f, (k + 1) % 3));
  std::mt19937 rng(7);
  std::vector<int> jitter = test::identity_map(torus);
  for (std::size_t i = 0; i < jitter.size(); ++i) {
    const std::size_t pick = std::uniform_int_distribution<std::size_t>(0, ring[i].size())(rng);
    if (pick < ring[i].size()) jitter[i] = ring[i][pick];
  }
  CHECK(map_orientation(torus, torus, jitter).score > 0.9);
  CHECK(map_orientation(torus, mirrored(torus), jitter).score < -0.9);
}

TEST_CASE("map orientation: a scorer reused for many maps, from two threads, gives map_orientation's results", "[orientation]") {
  // A torus mapped to itself by the identity on one side and the reflection z → −z on the
  // other, with a quarter of the vertices sent a few ids along: preserving, reversing and
  // skipped disks all occur. The numbers are those of the implementation before the scorer
  // (per-vertex adjacency lists, a std::priority_queue and an unordered_set per disk).
  const Mesh torus = test::torus(2.0, 0.7, 96, 32);
  std::mt19937 rng(11);
  std::vector<int> m = test::identity_map(torus);
  for (Eigen::Index i = 0; i < torus.V.rows(); ++i) {
    if (torus.V(i, 1) <= 0.5) continue;
    Eigen::RowVector3d q = torus.V.row(i);
    q[2] = -q[2];
    Eigen::Index j = 0;
    (torus.V.rowwise() - q).rowwise().squaredNorm().minCoeff(&j);
    m[static_cast<std::size_t>(i)] = static_cast<int>(j);
  }
  for (std::size_t i = 0; i < m.size(); ++i)
    if (rng() % 4 == 0) m[i] = static_cast<int>((i + 1 + rng() % 3) % m.size());
  const MapOrientationResult r = map_orientation(torus, torus, m);
  CHECK(r.preserving == 172);
  CHECK(r.reversing == 63);
  CHECK(r.skipped == 65);
  CHECK(r.score == 0.46382978723404256);
  // Reused: the identity, the mixed map, the mirror, again the mixed map, each the same as a
  // fresh call; and from two threads at once.
  const MapOrientationScorer scorer(torus, torus);
  const std::vector<std::vector<int>> maps = {test::identity_map(torus), m, test::identity_map(torus), m};
  for (const auto& map : maps) {
    const MapOrientationResult a = scorer.score(map), b = map_orientation(torus, torus, map);
    CHECK(a.score == b.score);
    CHECK(a.preserving == b.preserving);
    CHECK(a.reversing == b.reversing);
    CHECK(a.skipped == b.skipped);
  }
  MapOrientationResult t1, t2;
  std::thread other([&]() { t1 = scorer.score(m); });
  t2 = scorer.score(m);
  other.join();
  CHECK(t1.score == r.score);
  CHECK(t2.score == r.score);
  CHECK(t1.skipped == r.skipped);
  CHECK_THROWS_AS(scorer.score(std::vector<int>(3, 0)), Error);
}

TEST_CASE("map orientation: bad input and point clouds", "[orientation]") {
  const Mesh s = test::icosphere(2);
  CHECK_THROWS_AS(map_orientation(s, s, std::vector<int>(3, 0)), Error);
  std::vector<int> bad = test::identity_map(s);
  bad[5] = static_cast<int>(s.V.rows());
  CHECK_THROWS_AS(map_orientation(s, s, bad), Error);
  Mesh cloud = s;
  cloud.F.resize(0, 3);
  const MapOrientationResult r = map_orientation(cloud, cloud, test::identity_map(s));
  CHECK(r.score == 0.0);
  CHECK(r.preserving + r.reversing == 0);
}

TEST_CASE("map orientation: a SCAPE scan and its mirror image", "[orientation][shared]") {
  const std::string a = std::string(MESHMATCH_SHARED_DATA) + "/scape/mesh000.off", b = std::string(MESHMATCH_SHARED_DATA) + "/scape/mesh001.off";
  MESHMATCH_SKIP_IF(!std::ifstream(a).good() || !std::ifstream(b).good(), "../shared/data/scape not found: skipped");
  const Mesh s = read_mesh_file(a), t = read_mesh_file(b);  // same connectivity: identity is the truth
  CHECK(map_orientation(s, t, test::identity_map(s)).score > 0.95);
  CHECK(map_orientation(s, mirrored(t), test::identity_map(s)).score < -0.95);
}
