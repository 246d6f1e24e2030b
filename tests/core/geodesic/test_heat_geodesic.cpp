// Heat-method distances against exact polyhedral geodesics.
#include <catch2/catch.hpp>

#include "skip.h"
#include <fstream>

#include <meshmatch/geodesic/exact_geodesic.h>
#include <meshmatch/geodesic/heat_geodesic.h>
#include <meshmatch/io/mesh_io.h>
#include "shapes.h"

using namespace meshmatch;

namespace {
double mean_relative_error(const Eigen::VectorXd& heat, const Eigen::VectorXd& exact) {
  double s = 0;
  int n = 0;
  for (Eigen::Index i = 0; i < exact.size(); ++i)
    if (exact[i] > 1e-12) {
      s += std::abs(heat[i] - exact[i]) / exact[i];
      ++n;
    }
  return s / n;
}
}  // namespace

TEST_CASE("heat method approximates exact geodesics (sphere, flat patch with boundary)", "[geodesic][heat]") {
  {
    const Mesh m = test::icosphere(4);
    HeatGeodesicSolver heat(m);
    const Eigen::VectorXd h = heat.distances({0}), e = exact_geodesic_distance(m, {0});
    const double err = mean_relative_error(h, e);
    INFO("sphere mean relative error " << err);
    CHECK(err < 0.02);
    CHECK(h[0] < 1e-3);
    CHECK(h.minCoeff() == 0.0);
  }
  {
    const Mesh m = test::rectangle(1, 1, 40, 40);  // boundary: Neumann/Dirichlet average
    HeatGeodesicSolver heat(m);
    CHECK(heat.has_boundary());
    const int src = 20 * 41 + 20;
    const Eigen::VectorXd h = heat.distances({src}), e = exact_geodesic_distance(m, {src});
    const double err = mean_relative_error(h, e);
    INFO("square mean relative error " << err);
    CHECK(err < 0.03);
    // Without the boundary average the error is worse (the reason for it).
    HeatGeodesicOptions o;
    o.boundary_average = false;
    const double err_neumann = mean_relative_error(HeatGeodesicSolver(m, o).distances({src}), e);
    INFO("Neumann only " << err_neumann);
    CHECK(err < err_neumann);
  }
}

TEST_CASE("heat method: multi-source and disconnected components", "[geodesic][heat]") {
  const Mesh s = test::icosphere(3);
  const Mesh m = test::disjoint_union(s, s, {3, 0, 0});
  HeatGeodesicSolver heat(m);
  const Eigen::VectorXd d = heat.distances({0});
  for (Eigen::Index i = s.V.rows(); i < m.V.rows(); ++i) CHECK(std::isinf(d[i]));
  CHECK(d.head(s.V.rows()).allFinite());
  const Eigen::VectorXd both = heat.distances({0, static_cast<int>(s.V.rows())});
  CHECK(both.allFinite());
}

TEST_CASE("heat method on real meshes is within a stated error of exact", "[geodesic][heat][shared]") {
  const std::string dir = std::string(MESHMATCH_SHARED_DATA);
  MESHMATCH_SKIP_IF(!std::ifstream(dir + "/README.md"), "../shared/data not present: skipped");
  // Mean relative error over all vertices, worst of three sources; t = h² (default).
  // Measured: wolf 1.9 %, FAUST 2.1 %, SHREC'07 fourleg 0.9 %.
  for (const char* name : {"/tosca_hires/wolf0.off", "/faust_reg_6890/tr_reg_000.off", "/shrec07_watertight/381.off"}) {
    const Mesh m = read_mesh_file(dir + name);
    HeatGeodesicSolver heat(m);
    ExactGeodesicSolver exact(m);
    double worst = 0;
    for (int src : {0, 1234, 2000}) worst = std::max(worst, mean_relative_error(heat.distances({src}), exact.distances({src})));
    INFO(name << ": worst mean relative error over 3 sources " << worst);
    CHECK(worst < 0.04);
  }
  // Adaptive remeshes (TOSCA 5k, LRVD), on the mesh's own cotan operator: t = (mean edge)² is
  // too short for the coarse regions. The Auto spacing notices it (eikonal residual of a probe
  // field) and uses the 90th percentile edge instead.
  const Mesh cat = read_mesh_file(dir + "/tosca_5k_bcicp/cat0.off");
  ExactGeodesicSolver exact(cat);
  const Eigen::VectorXd e = exact.distances({0});
  HeatGeodesicOptions mean_rule, auto_rule;
  mean_rule.spacing = HeatSpacing::MeanEdge;
  mean_rule.laplacian.kind = auto_rule.laplacian.kind = LaplacianKind::Cotan;
  const HeatGeodesicSolver bad(cat, mean_rule), good(cat, auto_rule);
  const Eigen::VectorXd hb = bad.distances({0}), hg = good.distances({0});
  const double err_mean = mean_relative_error(hb, e), err_auto = mean_relative_error(hg, e);
  INFO("TOSCA 5k cat: mean-edge rule " << err_mean << " (residual " << bad.eikonal_residual(hb) << "), auto " << err_auto
                                       << " (residual " << good.eikonal_residual(hg) << ")");
  CHECK(good.spacing() == HeatSpacing::Percentile90Edge);
  CHECK(err_mean > 0.15);
  CHECK(err_auto < 0.05);
  CHECK(good.eikonal_residual(hg) < bad.eikonal_residual(hb));
  // The default, intrinsic Delaunay operator needs no such rule: Crane et al.'s t = h² (h: the
  // mean intrinsic edge) is within 2 % (measured 1.6 %), better than the cotan Auto rule.
  const HeatGeodesicSolver intrinsic(cat);
  const double err_intrinsic = mean_relative_error(intrinsic.distances({0}), e);
  INFO("intrinsic " << err_intrinsic);
  CHECK(intrinsic.spacing() == HeatSpacing::MeanEdge);
  CHECK(intrinsic.laplacian().flips > 1000);
  CHECK(err_intrinsic < 0.02);
  CHECK(err_intrinsic < err_auto);
}
