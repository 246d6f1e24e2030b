// Readers and writers: the same shape in all five formats gives the same mesh, report
// and spectrum; seams are welded; polygons triangulated; glTF transforms applied.
#include <catch2/catch.hpp>
#include <cstring>
#include <fstream>
#include <string>

#include <meshmatch/util/error.h>
#include <meshmatch/io/mesh_io.h>
#include <meshmatch/mesh/mesh_report.h>
#include <meshmatch/spectral/spectrum.h>
#include <meshmatch/mesh/weld.h>
#include "shapes.h"

using namespace meshmatch;

namespace {
Mesh roundtrip(const Mesh& m, MeshFormat f) {
  const auto bytes = write_mesh(m, f);
  return read_mesh(bytes.data(), bytes.size(), f);
}
Mesh parse(const std::string& text, MeshFormat f, MeshReadStats* st = nullptr) {
  return read_mesh(reinterpret_cast<const std::uint8_t*>(text.data()), text.size(), f, {}, st);
}
}  // namespace

TEST_CASE("round trip through all five formats: identical mesh, report and spectrum", "[io]") {
  const Mesh m = test::float_exact(test::icosphere(3));
  const MeshReport r0 = mesh_report(m);
  SpectrumOptions so;
  so.k = 10;
  // The dense solver (642 vertices are above its default threshold): what is compared is the
  // formats' round trip, so the spectrum must not add the Lanczos solver's tolerance to OBJ's
  // last-bit differences.
  so.dense_threshold = 1000;
  const SpectrumResult s0 = mesh_spectrum(m, so);
  for (MeshFormat f : {MeshFormat::Off, MeshFormat::Ply, MeshFormat::Obj, MeshFormat::Gltf, MeshFormat::Glb}) {
    INFO("format " << format_name(f));
    const Mesh back = roundtrip(m, f);
    REQUIRE(back.V.rows() == m.V.rows());
    REQUIRE(back.F.rows() == m.F.rows());
    // tinyobjloader parses numbers with its own routine, which is not correctly rounded:
    // OBJ coordinates may differ from the written ones in the last bit.
    const double tol = f == MeshFormat::Obj ? 1e-15 : 0.0;
    CHECK((back.V - m.V).cwiseAbs().maxCoeff() <= tol);
    CHECK(back.F == m.F);
    const MeshReport r = mesh_report(back);
    CHECK(r.vertices == r0.vertices);
    CHECK(r.faces == r0.faces);
    CHECK(r.components == r0.components);
    CHECK(r.euler_characteristic == r0.euler_characteristic);
    CHECK(std::abs(r.area - r0.area) <= tol * r0.area);
    CHECK((mesh_spectrum(back, so).eigenvalues - s0.eigenvalues).cwiseAbs().maxCoeff() <= 1e3 * tol);
  }
  for (PlyEncoding e : {PlyEncoding::Ascii, PlyEncoding::BinaryLittleEndian, PlyEncoding::BinaryBigEndian}) {
    const auto bytes = write_ply(m, e);
    const Mesh back = read_mesh(bytes.data(), bytes.size(), MeshFormat::Ply);
    CHECK(back.V == m.V);
    CHECK(back.F == m.F);
  }
}

TEST_CASE("glTF split at seams is welded back into one manifold", "[io]") {
  // Flat-shaded export: every triangle has its own three vertices.
  const Mesh m = test::float_exact(test::icosphere(2));
  Mesh split;
  split.V.resize(m.F.rows() * 3, 3);
  split.F.resize(m.F.rows(), 3);
  for (Eigen::Index f = 0; f < m.F.rows(); ++f)
    for (int c = 0; c < 3; ++c) {
      split.V.row(3 * f + c) = m.V.row(m.F(f, c));
      split.F(f, c) = static_cast<int>(3 * f + c);
    }
  for (MeshFormat f : {MeshFormat::Glb, MeshFormat::Obj}) {
    const auto bytes = write_mesh(split, f);
    MeshReadStats st;
    const Mesh back = read_mesh(bytes.data(), bytes.size(), f, {}, &st);
    CHECK(back.V.rows() == m.V.rows());
    CHECK(st.welded_vertices == static_cast<std::size_t>(split.V.rows() - m.V.rows()));
    const MeshReport r = mesh_report(back);
    CHECK(r.components == 1);
    CHECK(r.euler_characteristic == 2);
    CHECK(r.manifold);
    CHECK(r.boundary_edges == 0);
  }
  // OFF keeps the file's vertices unless asked.
  const auto off = write_off(split);
  CHECK(read_mesh(off.data(), off.size(), MeshFormat::Off).V.rows() == split.V.rows());
  MeshReadOptions always;
  always.weld = WeldMode::Always;
  CHECK(read_mesh(off.data(), off.size(), MeshFormat::Off, always).V.rows() == m.V.rows());
}

TEST_CASE("OFF variants: comments, counts on the keyword line, polygons, colours", "[io]") {
  MeshReadStats st;
  const Mesh m = parse("# a comment\nCOFF 5 2 0\n0 0 0 255 0 0 255\n1 0 0 1 1 1 1\n1 1 0 0 0 0 1\n0 1 0 0 0 0 1\n"
                       "0.5 2 0 0 0 0 1\n4 0 1 2 3 200 10 10\n3 3 2 4\n",
                       MeshFormat::Off, &st);
  CHECK(m.V.rows() == 5);
  CHECK(m.F.rows() == 3);  // quad → 2 triangles
  CHECK(st.polygons_triangulated == 1);
  CHECK(mesh_report(m).area == Approx(1.5));
}

TEST_CASE("OBJ: negative indices, v/vt/vn faces, groups", "[io]") {
  const Mesh m = parse("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\ng a\nf 1/1/1 2/1/1 3/1/1\nf -4 -2 -1\n", MeshFormat::Obj);
  CHECK(m.V.rows() == 4);
  CHECK(m.F.rows() == 2);
  CHECK(mesh_report(m).area == Approx(1.0));
}

TEST_CASE("PLY with extra properties and elements is read", "[io]") {
  const std::string ply =
      "ply\nformat ascii 1.0\ncomment x\nelement vertex 3\nproperty float nx\nproperty double x\nproperty double y\n"
      "property double z\nproperty uchar red\nelement face 1\nproperty uchar flags\nproperty list uchar uint vertex_index\n"
      "element edge 1\nproperty int a\nproperty int b\nend_header\n9 0 0 0 1\n9 2 0 0 1\n9 0 2 0 1\n7 3 0 1 2\n0 1\n";
  const Mesh m = parse(ply, MeshFormat::Ply);
  CHECK(m.V.rows() == 3);
  CHECK(m.F.rows() == 1);
  CHECK(mesh_report(m).area == Approx(2.0));
}

// An element without properties holds no data, whatever its count: skipped at once. Reading
// it row by row (2^64 - 1 empty rows) was the 10 s timeout scripts/fuzz.sh found (issue 34).
TEST_CASE("PLY: an element without properties and a count of 2^64 - 1 is skipped", "[io][malformed]") {
  for (const char* format : {"ascii", "binary_little_endian"}) {
    const std::string head = std::string("ply\nformat ") + format +
                             " 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                             "element nothing 18446744073709551615\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
    std::string body;
    if (std::string(format) == "ascii") {
      body = "0 0 0\n2 0 0\n0 2 0\n3 0 1 2\n";
    } else {
      const float v[9] = {0, 0, 0, 2, 0, 0, 0, 2, 0};
      body.append(reinterpret_cast<const char*>(v), sizeof v);
      const std::int32_t f[3] = {0, 1, 2};
      body.push_back(3);
      body.append(reinterpret_cast<const char*>(f), sizeof f);
    }
    const Mesh m = parse(head + body, MeshFormat::Ply);
    CHECK(m.F.rows() == 1);
    CHECK(mesh_report(m).area == Approx(2.0));
  }
}

TEST_CASE("glTF node transforms are applied to every primitive", "[io]") {
  // Two nodes instancing one triangle mesh: one translated, one scaled by 2 and mirrored.
  const Mesh tri = test::from_lists({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {{0, 1, 2}});
  const auto one = write_gltf(tri, false);
  std::string js(one.begin(), one.end());
  const auto pos = js.find("\"nodes\":[{\"mesh\":0}]");
  REQUIRE(pos != std::string::npos);
  js.replace(pos, std::strlen("\"nodes\":[{\"mesh\":0}]"),
             "\"nodes\":[{\"children\":[1,2]},{\"mesh\":0,\"translation\":[10,0,0]},{\"mesh\":0,\"scale\":[-2,2,2]}]");
  const auto s = js.find("\"scenes\":[{\"nodes\":[0]}]");
  REQUIRE(s != std::string::npos);
  MeshReadOptions o;
  o.weld = WeldMode::Never;
  const Mesh m = read_mesh(reinterpret_cast<const std::uint8_t*>(js.data()), js.size(), MeshFormat::Gltf, o);
  REQUIRE(m.V.rows() == 6);
  CHECK(m.V(1, 0) == 11.0);
  CHECK(m.V(4, 0) == -2.0);
  CHECK(mesh_report(m).area == Approx(0.5 + 2.0));
  // The mirrored copy keeps an outward (consistent) orientation: its winding is flipped.
  const Eigen::RowVector3d n0 = (m.V.row(m.F(0, 1)) - m.V.row(m.F(0, 0))).cross(m.V.row(m.F(0, 2)) - m.V.row(m.F(0, 0)));
  const Eigen::RowVector3d n1 = (m.V.row(m.F(1, 1)) - m.V.row(m.F(1, 0))).cross(m.V.row(m.F(1, 2)) - m.V.row(m.F(1, 0)));
  CHECK(n0[2] > 0);
  CHECK(n1[2] > 0);
}

TEST_CASE("format names and extensions", "[io]") {
  CHECK(format_from_name("a/b/C.GLB") == MeshFormat::Glb);
  CHECK(format_from_name("x.tar.off") == MeshFormat::Off);
  CHECK(format_from_name("ply") == MeshFormat::Ply);
  CHECK_THROWS_AS(format_from_name("mesh.stl"), Error);
}

TEST_CASE("point clouds: normals from .xyz columns 4-6 and PLY nx/ny/nz, kept only when all usable", "[io][pointcloud]") {
  MeshReadOptions ro;
  ro.allow_points = true;
  auto read = [&](const std::string& text, MeshFormat f) {
    return read_mesh(reinterpret_cast<const std::uint8_t*>(text.data()), text.size(), f, ro);
  };
  const Mesh plain = read("0 0 0\n1 0 0\n0 1 0 # a comment\n", MeshFormat::Xyz);
  CHECK(plain.V.rows() == 3);
  CHECK(plain.N.rows() == 0);
  const Mesh with = read("# x y z nx ny nz\n0 0 0 0 0 1\n1 0 0 0 0 2\n0 1 0 0.5 0 -1\n", MeshFormat::Xyz);
  REQUIRE(with.N.rows() == 3);
  CHECK(with.N.row(1) == Eigen::RowVector3d(0, 0, 2));  // (as read; point_cloud_mesh normalizes)
  CHECK(with.N.row(2) == Eigen::RowVector3d(0.5, 0, -1));
  CHECK(read("0 0 0 0 0 1\n1 0 0\n0 1 0 0 0 1\n", MeshFormat::Xyz).N.rows() == 0);        // not on every line
  CHECK(read("0 0 0 0 0 1\n1 0 0 0 0 0\n0 1 0 0 0 1\n", MeshFormat::Xyz).N.rows() == 0);  // a zero normal
  CHECK(read("0 0 0 0 0 1\n1 0 0 nan 0 1\n0 1 0 0 0 1\n", MeshFormat::Xyz).N.rows() == 0);
  const std::string ply_points =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "property float nx\nproperty float ny\nproperty float nz\nend_header\n0 0 0 0 0 1\n1 0 0 0 1 0\n0 1 0 1 0 0\n";
  const Mesh ply = read(ply_points, MeshFormat::Ply);
  REQUIRE(ply.N.rows() == 3);
  CHECK(ply.N.row(1) == Eigen::RowVector3d(0, 1, 0));
  CHECK(ply.V.row(2) == Eigen::RowVector3d(0, 1, 0));
  // A mesh with normals: they are not kept (the engine derives everything from the faces).
  const std::string ply_mesh =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "property float nx\nproperty float ny\nproperty float nz\nelement face 1\nproperty list uchar int vertex_indices\n"
      "end_header\n0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0 0 0 1\n3 0 1 2\n";
  const Mesh tri = read(ply_mesh, MeshFormat::Ply);
  CHECK(tri.F.rows() == 1);
  CHECK(tri.N.rows() == 0);
}

TEST_CASE("weld_vertices: coordinates spanning the whole double range (cell indices clamped)", "[io]") {
  // hi − lo overflows to infinity here; the grid cell of every vertex used to be an
  // out-of-range double → int64 cast (found by a mutation fuzzer under UBSan).
  Mesh m;
  m.V.resize(6, 3);
  m.V << -1e308, 0, 0,  1e308, 0, 0,  0, 1e308, 0,  -1e308, 0, 0,  0, 0, 1,  0, 0, 1;
  m.F.resize(2, 3);
  m.F << 0, 1, 2,  3, 4, 2;
  const WeldResult w = weld_vertices(m);
  REQUIRE(w.mesh.V.rows() == 4);  // vertex 3 = vertex 0, vertex 5 = vertex 4; the rest distinct
  CHECK(w.merged == 2);
  CHECK(w.old_to_new == std::vector<int>{0, 1, 2, 0, 3, 3});
  CHECK(w.mesh.F.rows() == 2);
}
