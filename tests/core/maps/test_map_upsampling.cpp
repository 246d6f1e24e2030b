// upsample_map (core/include/meshmatch/maps/map_upsampling.h): a map between simplified copies carried to the full
// meshes by blending the images of the simplified triangle each vertex lies on; and the
// matcher's final maps on shapes above MatchOptions::max_vertices.
#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <set>

#include <meshmatch/util/error.h>
#include <meshmatch/maps/map_upsampling.h>
#include <meshmatch/matcher/matcher.h>
#include <meshmatch/mesh/mesh_report.h>
#include <meshmatch/mesh/mesh_simplify.h>
#include "shapes.h"

using namespace meshmatch;

namespace {
std::vector<int> iota_map(Eigen::Index n) {
  std::vector<int> m(static_cast<std::size_t>(n));
  std::iota(m.begin(), m.end(), 0);
  return m;
}
std::size_t distinct(const std::vector<int>& m) { return std::set<int>(m.begin(), m.end()).size(); }
}  // namespace

TEST_CASE("upsample_map: the identity between simplified copies of one sphere becomes the identity of the full sphere",
          "[upsampling]") {
  const Mesh full = test::icosphere(4);  // 2562 vertices
  const SimplifyResult sr = simplify_mesh(full, 400);
  REQUIRE(sr.simplified);
  const Eigen::Index n = full.V.rows();
  const std::vector<int> coarse_identity = iota_map(sr.mesh.V.rows());
  const MapUpsamplingResult r = upsample_map(full.V, sr.mesh, sr.from_input, coarse_identity, full.V, sr.mesh, sr.from_input);
  REQUIRE(r.map.size() == static_cast<std::size_t>(n));
  // Every vertex lies on the simplified surface where its own image does: it maps to itself
  // (up to the simplified triangles' sagitta, which can make a neighbour the nearer one).
  int fixed = 0;
  double worst = 0;
  for (Eigen::Index x = 0; x < n; ++x) {
    fixed += r.map[static_cast<std::size_t>(x)] == static_cast<int>(x);
    worst = std::max(worst, (full.V.row(r.map[static_cast<std::size_t>(x)]) - full.V.row(x)).norm());
  }
  const double edge = mesh_report(full).mean_edge_length;
  CHECK(fixed >= 0.99 * static_cast<double>(n));
  CHECK(worst < 1.5 * edge);
  CHECK(r.blended > static_cast<int>(n - sr.mesh.V.rows()) / 2);
  // The piecewise-constant map (each vertex takes its kept vertex's image) instead is off by
  // up to a few edges and hits only the kept vertices.
  double worst_pc = 0;
  std::vector<int> pc(static_cast<std::size_t>(n));
  for (Eigen::Index x = 0; x < n; ++x) {
    pc[static_cast<std::size_t>(x)] = sr.to_input[static_cast<std::size_t>(sr.from_input[static_cast<std::size_t>(x)])];
    worst_pc = std::max(worst_pc, (full.V.row(pc[static_cast<std::size_t>(x)]) - full.V.row(x)).norm());
  }
  CHECK(distinct(pc) == static_cast<std::size_t>(sr.mesh.V.rows()));
  CHECK(distinct(r.map) >= 0.99 * static_cast<double>(n));
  CHECK(worst_pc > 1.5 * edge);
}

TEST_CASE("upsample_map: a rotation of the sphere carries over; across a seam of the map a vertex keeps its kept vertex's image",
          "[upsampling]") {
  const Mesh full = test::icosphere(4);
  const SimplifyResult sr = simplify_mesh(full, 400);
  const Mesh& coarse = sr.mesh;
  const Eigen::Index nc = coarse.V.rows();
  // The coarse map: the upper half (z > 0.2) turned by 90° about z (each coarse vertex to the
  // coarse vertex nearest to its turned position), the rest fixed: a seam along z = 0.2.
  auto nearest_coarse = [&](const Eigen::RowVector3d& p) {
    Eigen::Index best = 0;
    (coarse.V.rowwise() - p).rowwise().squaredNorm().minCoeff(&best);
    return static_cast<int>(best);
  };
  std::vector<int> cmap(static_cast<std::size_t>(nc));
  for (Eigen::Index k = 0; k < nc; ++k) {
    const Eigen::RowVector3d p = coarse.V.row(k);
    cmap[static_cast<std::size_t>(k)] = p.z() > 0.2 ? nearest_coarse(Eigen::RowVector3d(-p.y(), p.x(), p.z())) : static_cast<int>(k);
  }
  const double edge = mesh_report(coarse).mean_edge_length;
  auto turned = [](const Eigen::RowVector3d& p) { return Eigen::RowVector3d(-p.y(), p.x(), p.z()); };
  // Near the seam a vertex's image must lie near its position or its turned position, never
  // between the two (a blend across the seam); elsewhere, near the right one.
  auto check = [&](const std::vector<int>& map, double& upper_error, int& seam, int& seam_between) {
    int upper = 0;
    upper_error = 0;
    seam = seam_between = 0;
    for (Eigen::Index x = 0; x < full.V.rows(); ++x) {
      const Eigen::RowVector3d p = full.V.row(x);
      const Eigen::RowVector3d img = full.V.row(map[static_cast<std::size_t>(x)]);
      if (p.z() > 0.35) {
        ++upper;
        upper_error += (img - turned(p)).norm();
      }
      if (std::abs(p.z() - 0.2) < 0.05) {
        ++seam;
        seam_between += std::min((img - p).norm(), (img - turned(p)).norm()) > 2 * edge;
      }
    }
    if (upper > 0) upper_error /= upper;
  };
  MapUpsamplingOptions opt;  // max_spread 3
  const MapUpsamplingResult r = upsample_map(full.V, coarse, sr.from_input, cmap, full.V, coarse, sr.from_input, opt);
  // The piecewise-constant map: each vertex takes its kept vertex's image.
  std::vector<int> pc(static_cast<std::size_t>(full.V.rows()));
  for (Eigen::Index x = 0; x < full.V.rows(); ++x)
    pc[static_cast<std::size_t>(x)] = sr.to_input[static_cast<std::size_t>(cmap[static_cast<std::size_t>(sr.from_input[static_cast<std::size_t>(x)])])];
  double err = 0, err_pc = 0;
  int seam = 0, between = 0, seam_pc = 0, between_pc = 0;
  check(r.map, err, seam, between);
  check(pc, err_pc, seam_pc, between_pc);
  WARN("turned half: mean error " << err << " blended, " << err_pc << " piecewise constant (coarse edge " << edge << "); seam vertices " << seam);
  CHECK(err < 0.7 * err_pc);
  REQUIRE(seam > 50);
  CHECK(between == 0);
  CHECK(between_pc == 0);
  // Without the guard the seam's triangles blend the two halves' images: points in between.
  opt.max_spread = 1e9;
  const MapUpsamplingResult rb = upsample_map(full.V, coarse, sr.from_input, cmap, full.V, coarse, sr.from_input, opt);
  check(rb.map, err, seam, between);
  CHECK(between > 5);
  // max_spread 0 blends nothing: every vertex takes its kept vertex's image.
  opt.max_spread = 0;
  const MapUpsamplingResult r0 = upsample_map(full.V, coarse, sr.from_input, cmap, full.V, coarse, sr.from_input, opt);
  int same = 0;
  for (Eigen::Index x = 0; x < full.V.rows(); ++x)
    same += r0.map[static_cast<std::size_t>(x)] == sr.to_input[static_cast<std::size_t>(cmap[static_cast<std::size_t>(sr.from_input[static_cast<std::size_t>(x)])])];
  CHECK(same == full.V.rows());
  CHECK(r0.blended == 0);
}

TEST_CASE("upsample_map: inconsistent sizes and indices are usage errors", "[upsampling]") {
  const Mesh full = test::icosphere(3);
  const SimplifyResult sr = simplify_mesh(full, 100);
  const std::vector<int> id = iota_map(sr.mesh.V.rows());
  std::vector<int> short_cells(sr.from_input.begin(), sr.from_input.end() - 1);
  CHECK_THROWS_AS(upsample_map(full.V, sr.mesh, short_cells, id, full.V, sr.mesh, sr.from_input), Error);
  std::vector<int> bad_map = id;
  bad_map[3] = static_cast<int>(sr.mesh.V.rows());
  CHECK_THROWS_AS(upsample_map(full.V, sr.mesh, sr.from_input, bad_map, full.V, sr.mesh, sr.from_input), Error);
  std::vector<int> bad_cells = sr.from_input;
  bad_cells[0] = -1;
  CHECK_THROWS_AS(upsample_map(full.V, sr.mesh, sr.from_input, id, full.V, sr.mesh, bad_cells), Error);
  // A simplified target vertex no full vertex belongs to.
  std::vector<int> orphan = sr.from_input;
  for (int& k : orphan)
    if (k == 5) k = 6;
  CHECK_THROWS_AS(upsample_map(full.V, sr.mesh, sr.from_input, id, full.V, sr.mesh, orphan), Error);
  MapUpsamplingOptions neg;
  neg.max_spread = -1;
  CHECK_THROWS_AS(upsample_map(full.V, sr.mesh, sr.from_input, id, full.V, sr.mesh, sr.from_input, neg), Error);
}
