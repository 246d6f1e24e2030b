// point_cloud_mesh (local tangent-plane Delaunay umbrellas) and surface_sampling: analytic
// sphere and plane values, orientation, vertex order, typed errors.
#include <catch2/catch.hpp>
#include <cmath>

#include <meshmatch/util/error.h>
#include <meshmatch/geodesic/geodesic_distance.h>
#include <meshmatch/operators/laplacian.h>
#include <meshmatch/mesh/mesh_report.h>
#include <meshmatch/mesh/point_cloud_mesh.h>
#include "shapes.h"
#include <meshmatch/spectral/spectrum.h>
#include <meshmatch/mesh/surface_sampling.h>

using namespace meshmatch;
using meshmatch::test::icosphere;
using meshmatch::test::rectangle;

namespace {
double signed_volume(const Mesh& m) {
  double v = 0;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f)
    v += m.V.row(m.F(f, 0)).dot(m.V.row(m.F(f, 1)).cross(m.V.row(m.F(f, 2)))) / 6;
  return v;
}
// n points uniform on the unit sphere (samples of a fine icosphere, projected).
Vertices sphere_points(int n, std::uint64_t seed) {
  Vertices p = sample_surface(icosphere(4), n, seed).points;
  p.rowwise().normalize();
  return p;
}
}  // namespace

TEST_CASE("surface samples are deterministic, lie in their faces and are spread by area", "[pointcloud]") {
  const Mesh m = rectangle(2, 1, 8, 4);  // [0,2]×[0,1] in z = 0
  const SurfaceSamples a = sample_surface(m, 4000, 5), b = sample_surface(m, 4000, 5), c = sample_surface(m, 4000, 6);
  CHECK(a.points == b.points);
  CHECK(a.points != c.points);
  int left = 0;
  for (int i = 0; i < 4000; ++i) {
    CHECK(std::abs(a.points(i, 2)) < 1e-12);
    const int f = a.face[static_cast<std::size_t>(i)];
    bool corner = false;
    for (int k = 0; k < 3; ++k) corner |= m.F(f, k) == a.nearest[static_cast<std::size_t>(i)];
    CHECK(corner);
    left += a.points(i, 0) < 1.0;
  }
  // Half the area is left of x = 1: binomial(4000, 1/2) has σ ≈ 32.
  CHECK(std::abs(left - 2000) < 160);
  CHECK_THROWS_AS(sample_surface(m, 0), Error);
}

TEST_CASE("point cloud mesh of a sampled unit sphere: area, volume, orientation, spectrum", "[pointcloud]") {
  const Vertices p = sphere_points(3000, 2);
  const PointCloudMeshResult r = point_cloud_mesh(p);
  CHECK(r.mesh.V == p);  // the points themselves, in order
  const MeshReport rep = mesh_report(r.mesh);
  CHECK(rep.unreferenced_vertices == 0);
  CHECK(rep.components == 1);
  // A closed triangulation of n points has 2n − 4 triangles; a few small holes may stay open.
  CHECK(r.mesh.F.rows() > 0.97 * (2 * 3000 - 4));
  CHECK(r.mesh.F.rows() <= 2 * 3000 - 4 + 20);
  CHECK(rep.boundary_edges < 0.01 * rep.edges);
  CHECK(rep.inconsistent_edges == 0);
  // Chords: the inscribed polyhedron's area and volume fall short of 4π and 4π/3 by O(h²).
  CHECK(rep.area == Approx(4 * M_PI).epsilon(0.03));
  CHECK(signed_volume(r.mesh) == Approx(4 * M_PI / 3).epsilon(0.04));  // > 0: outward
  // Spectrum of the unit sphere: l(l + 1) with multiplicity 2l + 1.
  SpectrumOptions so;
  so.k = 9;
  const SpectrumResult s = laplacian_spectrum(cotan_laplacian(r.mesh), so);
  REQUIRE(s.components == 1);
  CHECK(std::abs(s.eigenvalues[0]) < 1e-8);
  for (int i = 1; i <= 3; ++i) CHECK(s.eigenvalues[i] == Approx(2.0).epsilon(0.05));
  for (int i = 4; i <= 8; ++i) CHECK(s.eigenvalues[i] == Approx(6.0).epsilon(0.05));
}

TEST_CASE("point cloud mesh of a flat, jittered grid: the Delaunay triangulation, no overlaps", "[pointcloud]") {
  // 30 × 20 points of spacing 1 in z = 0, jittered by ±0.2 (a generic Delaunay triangulation).
  const int nx = 30, ny = 20;
  Vertices p(nx * ny, 3);
  std::uint64_t s = 12345;
  auto jitter = [&]() {
    s = s * 6364136223846793005ULL + 1442695040888963407ULL;
    return (static_cast<double>(s >> 11) / 9007199254740992.0 - 0.5) * 0.4;
  };
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) p.row(j * nx + i) << i + jitter(), j + jitter(), 0;
  const PointCloudMeshResult r = point_cloud_mesh(p);
  const MeshReport rep = mesh_report(r.mesh);
  CHECK(rep.components == 1);
  CHECK(rep.inconsistent_edges == 0);
  CHECK(rep.non_manifold_edges == 0);
  // Overlapping triangles would add area beyond the convex hull (≤ (nx − 1 + 0.4)(ny − 1 + 0.4));
  // a disk-like planar triangulation of the interior covers at least the inner grid.
  CHECK(rep.area <= (nx - 1 + 0.4) * (ny - 1 + 0.4));
  CHECK(rep.area >= (nx - 1 - 0.4) * (ny - 1 - 0.4));
  CHECK(rep.boundary_loops == 1);
  // Every triangle is wound counter-clockwise about +z (the normals were turned up).
  for (Eigen::Index f = 0; f < r.mesh.F.rows(); ++f) {
    const Eigen::RowVector3d a = p.row(r.mesh.F(f, 0)), b = p.row(r.mesh.F(f, 1)), c = p.row(r.mesh.F(f, 2));
    CHECK((b - a).cross(c - a)(2) > 0);
  }
}

TEST_CASE("point cloud mesh of two distant spheres keeps two components", "[pointcloud]") {
  Vertices a = sphere_points(800, 3), b = sphere_points(800, 4);
  b.col(0).array() += 10;
  Vertices p(1600, 3);
  p << a, b;
  const PointCloudMeshResult r = point_cloud_mesh(p);
  CHECK(r.bridges == 0);
  CHECK(mesh_report(r.mesh).components == 2);
}

TEST_CASE("point cloud mesh with given normals keeps two close sheets apart", "[pointcloud]") {
  // A pancake: the unit sphere flattened to half-thickness 0.02. Its 2000 samples are ~0.056
  // apart, more than the 0.04 between the two sides, so positions alone cannot tell the sides
  // apart; the samples' normals (of their triangles, outward) can. The geodesic between the
  // centres of the two sides runs around the rim: 2 (twice the radius) plus a little.
  Mesh pancake = icosphere(4);
  pancake.V.col(2) *= 0.02;
  const SurfaceSamples s = sample_surface(pancake, 2000, 7);
  auto nearest = [&](double side) {  // the sample on that side nearest to the axis
    int best = -1;
    for (int i = 0; i < 2000; ++i)
      if (s.points(i, 2) * side > 0 && (best < 0 || s.points.row(i).head<2>().norm() < s.points.row(best).head<2>().norm())) best = i;
    return best;
  };
  const int top = nearest(1), bottom = nearest(-1);
  GeodesicFieldOptions go;
  go.method = FieldMethod::Exact;
  auto across = [&](const Mesh& m) { return GeodesicFieldSolver(m, go).field({top})[bottom]; };
  const PointCloudMeshResult with = point_cloud_mesh(s.points, s.normals);
  const PointCloudMeshResult without = point_cloud_mesh(s.points);
  const double d_with = across(with.mesh), d_without = across(without.mesh);
  INFO("top-bottom geodesic with normals " << d_with << ", estimated normals " << d_without);
  CHECK(d_with > 1.9);  // (measured 2.03)
  CHECK(d_with < 2.2);
  CHECK(d_without < 1.0);  // (why given normals matter: the estimated ones join the sides)
  const MeshReport rw = mesh_report(with.mesh);
  INFO("area " << rw.area << ", volume " << signed_volume(with.mesh) << ", boundary edges " << rw.boundary_edges);
  CHECK(rw.components == 1);
  CHECK(rw.inconsistent_edges == 0);
  // The flattened spheroid (semi-axes 1, 1, 0.02): area 2π(1 + (1 − e²) atanh(e) / e), volume
  // 4π/3 · 0.02. The rim, thinner than the sample spacing, is cut off in places (measured: area
  // 0.93, volume 0.79 of these; the estimated normals' mesh is not a pancake at all).
  const double e = std::sqrt(1 - 0.02 * 0.02), area = 2 * M_PI * (1 + (1 - e * e) * std::atanh(e) / e);
  CHECK(rw.area == Approx(area).epsilon(0.1));
  CHECK(signed_volume(with.mesh) > 0.65 * 4 * M_PI / 3 * 0.02);
  CHECK(signed_volume(with.mesh) < 1.05 * 4 * M_PI / 3 * 0.02);
}

TEST_CASE("point cloud mesh: typed errors for bad clouds and options", "[pointcloud]") {
  auto kind_of = [](auto&& f) -> int {  // the kind thrown, −1 if none
    try {
      f();
    } catch (const Error& e) {
      return static_cast<int>(e.kind());
    }
    return -1;
  };
  const int invalid = static_cast<int>(ErrorKind::InvalidMesh), usage = static_cast<int>(ErrorKind::Usage);
  const Vertices ok = sphere_points(200, 1);
  Vertices few = ok.topRows(8);
  CHECK(kind_of([&] { point_cloud_mesh(few); }) == invalid);
  Vertices nan = ok;
  nan(17, 1) = std::nan("");
  CHECK(kind_of([&] { point_cloud_mesh(nan); }) == invalid);
  Vertices same = Vertices::Constant(50, 3, 1.5);
  CHECK(kind_of([&] { point_cloud_mesh(same); }) == invalid);
  Vertices line(50, 3);
  for (int i = 0; i < 50; ++i) line.row(i) << i, 2 * i, 3 * i;
  CHECK(kind_of([&] { point_cloud_mesh(line); }) == invalid);
  PointCloudMeshOptions o;
  o.neighbours = 3;
  CHECK(kind_of([&] { point_cloud_mesh(ok, o); }) == usage);
  o = {};
  o.min_votes = 4;
  CHECK(kind_of([&] { point_cloud_mesh(ok, o); }) == usage);
  o = {};
  o.max_tilt_degrees = 0;
  CHECK(kind_of([&] { point_cloud_mesh(ok, o); }) == usage);
  o = {};
  o.max_normal_angle_degrees = 0;
  CHECK(kind_of([&] { point_cloud_mesh(ok, o); }) == usage);
  // Normals: one per point, finite and non-zero.
  Vertices normals = ok;
  CHECK(point_cloud_mesh(ok, normals).mesh.F.rows() > 0);
  CHECK(kind_of([&] { point_cloud_mesh(ok, Vertices(normals.topRows(199))); }) == usage);
  normals.row(5).setZero();
  CHECK(kind_of([&] { point_cloud_mesh(ok, normals); }) == invalid);
  normals.row(5) << 0, std::nan(""), 1;
  CHECK(kind_of([&] { point_cloud_mesh(ok, normals); }) == invalid);
}
