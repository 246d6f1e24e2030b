// Mesh report: topology of shapes whose answers are known.
#include <catch2/catch.hpp>

#include "skip.h"
#include <fstream>

#include <meshmatch/io/mesh_io.h>
#include <meshmatch/mesh/mesh_report.h>
#include <meshmatch/spectral/spectrum.h>
#include "shapes.h"

using namespace meshmatch;

TEST_CASE("sphere, torus, disk and two spheres", "[report]") {
  const MeshReport s = mesh_report(test::icosphere(3));
  CHECK(s.vertices == 642);
  CHECK(s.faces == 1280);
  CHECK(s.edges == 1920);
  CHECK(s.euler_characteristic == 2);
  CHECK(s.genus == 0);
  CHECK(s.components == 1);
  CHECK(s.boundary_loops == 0);
  CHECK(s.manifold);
  CHECK(s.inconsistent_edges == 0);
  CHECK(s.area == Approx(4 * M_PI).epsilon(0.01));

  const MeshReport t = mesh_report(test::torus(2, 0.5, 24, 10));
  CHECK(t.euler_characteristic == 0);
  CHECK(t.genus == 1);
  CHECK(t.area == Approx(4 * M_PI * M_PI * 2 * 0.5).epsilon(0.03));

  const MeshReport d = mesh_report(test::rectangle(2, 1, 6, 3));
  CHECK(d.boundary_loops == 1);
  CHECK(d.boundary_edges == 18);
  CHECK(d.euler_characteristic == 1);
  CHECK(d.genus == 0);
  CHECK(d.area == Approx(2.0));

  const MeshReport two = mesh_report(test::disjoint_union(test::icosphere(1), test::torus(2, 0.5, 12, 6), {5, 0, 0}));
  CHECK(two.components == 2);
  CHECK(two.euler_characteristic == 2);
  CHECK(two.genus == 1);
}

TEST_CASE("non-manifold edges and vertices, degenerate and unreferenced", "[report]") {
  // Three triangles on one edge (0,1): a non-manifold edge.
  const Mesh fin = test::from_lists({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}},
                                    {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}});
  const MeshReport a = mesh_report(fin);
  CHECK(a.non_manifold_edges == 1);
  CHECK_FALSE(a.manifold);
  CHECK(a.genus == -1);
  // Two triangles touching at one vertex (a bow tie): one non-manifold vertex.
  const Mesh bow = test::from_lists({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {-1, 0, 0}, {-1, -1, 0}}, {{0, 1, 2}, {0, 3, 4}});
  const MeshReport b = mesh_report(bow);
  CHECK(b.non_manifold_vertices == 1);
  CHECK(b.non_manifold_edges == 0);
  CHECK(b.components == 1);
  // A degenerate (collinear) triangle, a repeated index and an unreferenced vertex.
  const Mesh deg = test::from_lists({{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {0, 1, 0}, {9, 9, 9}}, {{0, 1, 2}, {0, 1, 3}, {0, 0, 3}});
  const MeshReport c = mesh_report(deg);
  CHECK(c.degenerate_faces == 2);
  CHECK(c.unreferenced_vertices == 1);
  // Two faces with the same orientation on their shared edge.
  const Mesh flip = test::from_lists({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}}, {{0, 1, 2}, {1, 2, 3}});
  CHECK(mesh_report(flip).inconsistent_edges == 1);
}

TEST_CASE("real meshes from ../shared/data", "[report][shared]") {
  const std::string dir = MESHMATCH_SHARED_DATA;
  MESHMATCH_SKIP_IF(!std::ifstream(dir + "/README.md"), "../shared/data not present: skipped");
  // Counts from shared/data/README.md.
  const Mesh cat = read_mesh_file(dir + "/tosca_hires/cat0.off");
  const MeshReport r = mesh_report(cat);
  CHECK(r.vertices == 27894);
  CHECK(r.components == 1);
  CHECK(r.manifold);
  const Mesh faust = read_mesh_file(dir + "/faust_reg_6890/tr_reg_003.ply");  // binary PLY
  const Mesh faust_off = read_mesh_file(dir + "/faust_reg_6890/tr_reg_000.off");
  CHECK(faust.V.rows() == 6890);
  CHECK(faust.F.rows() == 13776);
  CHECK(faust.F == faust_off.F);  // identical face lists across FAUST registrations (README)
  const MeshReport f = mesh_report(faust);
  CHECK(f.euler_characteristic == 2);
  CHECK(f.genus == 0);
  // Intrinsic spectra of two poses of one subject are close (near-isometry).
  SpectrumOptions o;
  o.k = 10;
  const SpectrumResult s0 = mesh_spectrum(faust_off, o);
  const SpectrumResult s1 = mesh_spectrum(read_mesh_file(dir + "/faust_reg_6890/tr_reg_004.off"), o);
  CHECK(std::abs(s0.eigenvalues[0]) < 1e-8);
  for (int i = 1; i < 10; ++i) CHECK(s1.eigenvalues[i] == Approx(s0.eigenvalues[i]).epsilon(0.15));
}
