// Heat geodesics on the two operators (core/include/meshmatch/operators/laplacian.h: cotan, intrinsic), against exact
// polyhedral distances, side by side with CGAL's Heat_method_3 on its intrinsic Delaunay
// triangulation when the bench is built with CGAL (Debian libcgal-dev; the core never uses it).
//
//   meshmatch_bench_heat_operator [--data DIR] [--sources N] [--quick] [MESH...]
//
// Per mesh: N sources (vertex ⌊k·#V/N⌋, k = 0…N−1); per source the exact field (window
// propagation) and one heat field per method. Error: mean relative error |d − d*|/d* over the
// vertices with d* > 5 % of the field's maximum (the measure), averaged over the
// sources. Time: mean seconds of one field after the solver is built (factorizations done),
// and the set-up seconds (triangulation, flips, factorizations). Prints a markdown table,
// then the ratio of our intrinsic error to CGAL's per mesh and the worst ratio.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include <meshmatch/geodesic/exact_geodesic.h>
#include <meshmatch/geodesic/heat_geodesic.h>
#include <meshmatch/operators/intrinsic_triangulation.h>
#include <meshmatch/io/mesh_io.h>

#ifdef MESHMATCH_BENCH_CGAL
#include <CGAL/Heat_method_3/Surface_mesh_geodesic_distances_3.h>
#include <CGAL/Simple_cartesian.h>
#include <CGAL/Surface_mesh.h>
#endif

using namespace meshmatch;
using clk = std::chrono::steady_clock;

static double since(clk::time_point t) { return std::chrono::duration<double>(clk::now() - t).count(); }

static double rel_error(const Eigen::VectorXd& d, const Eigen::VectorXd& exact) {
  double mx = 0;
  for (Eigen::Index i = 0; i < exact.size(); ++i)
    if (std::isfinite(exact[i])) mx = std::max(mx, exact[i]);
  double s = 0;
  long n = 0;
  for (Eigen::Index i = 0; i < exact.size(); ++i)
    if (std::isfinite(exact[i]) && exact[i] > 0.05 * mx) {
      s += std::isfinite(d[i]) ? std::abs(d[i] - exact[i]) / exact[i] : 1.0;
      ++n;
    }
  return n ? s / n : 0.0;
}

struct Method {
  std::string name;
  double error = 0, setup = 0, per_field = 0;
  bool ok = true;
};

int main(int argc, char** argv) {
  std::string data = "../shared/data";
  int nsrc = 5;
  bool quick = false;
  HeatSpacing spacing = HeatSpacing::Auto;
  double time_scale = 1.0;
  std::vector<std::string> meshes;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--data" && i + 1 < argc) data = argv[++i];
    else if (a == "--sources" && i + 1 < argc) nsrc = std::max(1, std::atoi(argv[++i]));
    else if (a == "--quick") quick = true;
    else if (a == "--time-scale" && i + 1 < argc) time_scale = std::atof(argv[++i]);
    else if (a == "--spacing" && i + 1 < argc) {
      const std::string v = argv[++i];
      spacing = v == "mean" ? HeatSpacing::MeanEdge : v == "p90" ? HeatSpacing::Percentile90Edge : HeatSpacing::Auto;
    }
    else meshes.push_back(a);
  }
  if (meshes.empty()) {
    meshes = {"tosca_5k_bcicp/cat0.off",       "tosca_5k_bcicp/centaur0.off", "tosca_5k_bcicp/horse0.off",
              "tosca_5k_bcicp/michael0.off",   "tosca_5k_bcicp/victoria0.off", "tosca_5k_bcicp/wolf0.off",
              "tosca_noniso_5k_bcicp/8_man_01.off", "tosca_noniso_5k_bcicp/8_gorilla_01.off",
              "faust_5k_bcicp/tr_reg_000.off", "faust_5k_bcicp/tr_reg_041.off", "faust_reg_6890/tr_reg_000.off",
              "scape/mesh000.off",            "scape/mesh004.off",            "shrec07_watertight/241.off", "shrec07_watertight/248.off",
              "shrec07_watertight/381.off",   "shrec07_watertight/384.off",   "tosca_hires/wolf0.off",        "tosca_hires/centaur0.off",
              "tosca_hires/horse0.off",       "tosca_hires/cat0.off",         "tosca_hires/michael0.off"};
    if (quick) meshes.resize(4);
    for (auto& m : meshes) m = data + "/" + m;
  }
  std::printf("| mesh | #V | obtuse > 120° | flips | cotan | intrinsic | CGAL iDT | intrinsic / CGAL | field s: cotan | intrinsic | CGAL | set-up s: intrinsic | CGAL |\n");
  std::printf("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  double worst = 0;
  std::string worst_mesh;
  for (const std::string& path : meshes) {
    Mesh m;
    try {
      m = read_mesh_file(path);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "skip %s: %s\n", path.c_str(), e.what());
      continue;
    }
    const int n = static_cast<int>(m.V.rows());
    std::vector<int> sources;
    for (int k = 0; k < nsrc; ++k) sources.push_back(static_cast<int>(static_cast<long long>(k) * n / nsrc));
    long obtuse = 0;
    for (Eigen::Index f = 0; f < m.F.rows(); ++f)
      for (int c = 0; c < 3; ++c) {
        const Eigen::RowVector3d u = m.V.row(m.F(f, (c + 1) % 3)) - m.V.row(m.F(f, c)), v = m.V.row(m.F(f, (c + 2) % 3)) - m.V.row(m.F(f, c));
        if (std::atan2(u.cross(v).norm(), u.dot(v)) > 2.0 * M_PI / 3.0) ++obtuse;
      }
    const ExactGeodesicSolver exact(m);
    std::vector<Eigen::VectorXd> truth;
    for (int s : sources) truth.push_back(exact.distances({s}));

    std::vector<Method> methods;
    long long flips = 0;
    for (LaplacianKind kind : {LaplacianKind::Cotan, LaplacianKind::Intrinsic}) {
      Method me;
      me.name = laplacian_kind_name(kind);
      HeatGeodesicOptions o;
      o.laplacian.kind = kind;
      o.spacing = spacing;
      o.time_scale = time_scale;
      const auto t0 = clk::now();
      const HeatGeodesicSolver heat(m, o);
      me.setup = since(t0);
      if (kind == LaplacianKind::Intrinsic) flips = heat.laplacian().flips;
      for (std::size_t q = 0; q < sources.size(); ++q) {
        const auto t1 = clk::now();
        const Eigen::VectorXd d = heat.distances({sources[q]});
        me.per_field += since(t1);
        me.error += rel_error(d, truth[q]);
      }
      me.error /= static_cast<double>(sources.size());
      me.per_field /= static_cast<double>(sources.size());
      methods.push_back(me);
    }
    Method cg;
    cg.name = "cgal";
#ifdef MESHMATCH_BENCH_CGAL
    {
      using Kernel = CGAL::Simple_cartesian<double>;
      using SM = CGAL::Surface_mesh<Kernel::Point_3>;
      using VD = boost::graph_traits<SM>::vertex_descriptor;
      using HM = CGAL::Heat_method_3::Surface_mesh_geodesic_distances_3<SM, CGAL::Heat_method_3::Intrinsic_Delaunay>;
      // CGAL's Surface_mesh takes no non-manifold vertex (a bowtie, as in SCAPE): each extra
      // fan of faces around such a vertex gets its own copy of it (same position); distances
      // are read at the input vertex's first copy.
      std::vector<int> corner_vertex(static_cast<std::size_t>(3 * m.F.rows()));
      std::vector<Eigen::RowVector3d> pos;
      for (int i = 0; i < n; ++i) pos.push_back(m.V.row(i));
      {
        std::vector<std::vector<int>> corners(static_cast<std::size_t>(n));
        for (Eigen::Index f = 0; f < m.F.rows(); ++f)
          for (int c = 0; c < 3; ++c) corners[static_cast<std::size_t>(m.F(f, c))].push_back(static_cast<int>(3 * f + c));
        for (int v = 0; v < n; ++v) {
          const auto& cs = corners[static_cast<std::size_t>(v)];
          std::vector<int> fan(cs.size(), -1);
          int fans = 0;
          for (std::size_t a = 0; a < cs.size(); ++a) {
            if (fan[a] >= 0) continue;
            std::vector<std::size_t> stack{a};
            fan[a] = fans;
            while (!stack.empty()) {  // faces around v sharing an edge at v are one fan
              const std::size_t q = stack.back();
              stack.pop_back();
              const int f = cs[q] / 3, c = cs[q] % 3;
              const int n1 = m.F(f, (c + 1) % 3), n2 = m.F(f, (c + 2) % 3);
              for (std::size_t b = 0; b < cs.size(); ++b) {
                if (fan[b] >= 0) continue;
                const int g = cs[b] / 3, d = cs[b] % 3;
                const int m1 = m.F(g, (d + 1) % 3), m2 = m.F(g, (d + 2) % 3);
                if (m1 == n1 || m1 == n2 || m2 == n1 || m2 == n2) fan[b] = fans, stack.push_back(b);
              }
            }
            ++fans;
          }
          std::vector<int> copy(static_cast<std::size_t>(fans), v);
          for (int k = 1; k < fans; ++k) copy[static_cast<std::size_t>(k)] = static_cast<int>(pos.size()), pos.push_back(m.V.row(v));
          for (std::size_t a = 0; a < cs.size(); ++a) corner_vertex[static_cast<std::size_t>(cs[a])] = copy[static_cast<std::size_t>(fan[a])];
        }
      }
      SM sm;
      std::vector<VD> vd;
      for (const auto& p : pos) vd.push_back(sm.add_vertex(Kernel::Point_3(p.x(), p.y(), p.z())));
      if (pos.size() > static_cast<std::size_t>(n))
        std::fprintf(stderr, "%s: %zu non-manifold vertex copies for CGAL\n", path.c_str(), pos.size() - static_cast<std::size_t>(n));
      long failed = 0;
      for (Eigen::Index f = 0; f < m.F.rows(); ++f)
        if (sm.add_face(vd[static_cast<std::size_t>(corner_vertex[static_cast<std::size_t>(3 * f)])],
                        vd[static_cast<std::size_t>(corner_vertex[static_cast<std::size_t>(3 * f + 1)])],
                        vd[static_cast<std::size_t>(corner_vertex[static_cast<std::size_t>(3 * f + 2)])]) == SM::null_face())
          ++failed;
      if (failed) {
        cg.ok = false;
        std::fprintf(stderr, "%s: CGAL's Surface_mesh refused %ld faces\n", path.c_str(), failed);
      } else {
        auto dist = sm.add_property_map<VD, double>("v:dist", 0).first;
        const auto t0 = clk::now();
        HM hm(sm);
        cg.setup = since(t0);
        for (std::size_t q = 0; q < sources.size(); ++q) {
          const auto t1 = clk::now();
          hm.clear_sources();
          hm.add_source(vd[static_cast<std::size_t>(sources[q])]);
          hm.estimate_geodesic_distances(dist);
          cg.per_field += since(t1);
          Eigen::VectorXd d(n);
          for (int i = 0; i < n; ++i) d[i] = get(dist, vd[static_cast<std::size_t>(i)]);
          cg.error += rel_error(d, truth[q]);
        }
        cg.error /= static_cast<double>(sources.size());
        cg.per_field /= static_cast<double>(sources.size());
      }
    }
#else
    cg.ok = false;
#endif
    std::string name = path.substr(path.rfind('/', path.rfind('/') - 1) + 1);
    char ratio[32] = "n/a", cge[32] = "n/a", cgt[32] = "n/a", cgs[32] = "n/a";
    if (cg.ok) {
      const double r = methods[1].error / cg.error;
      std::snprintf(ratio, sizeof ratio, "%.2f", r);
      std::snprintf(cge, sizeof cge, "%.2f %%", 100 * cg.error);
      std::snprintf(cgt, sizeof cgt, "%.4f", cg.per_field);
      std::snprintf(cgs, sizeof cgs, "%.3f", cg.setup);
      if (r > worst) worst = r, worst_mesh = name;
    }
    std::printf("| %s | %d | %.1f %% | %lld | %.2f %% | %.2f %% | %s | %s | %.4f | %.4f | %s | %.3f | %s |\n", name.c_str(), n,
                100.0 * obtuse / static_cast<double>(m.F.rows()), flips, 100 * methods[0].error, 100 * methods[1].error, cge, ratio,
                methods[0].per_field, methods[1].per_field, cgt, methods[1].setup, cgs);
    std::fflush(stdout);
  }
  if (!worst_mesh.empty()) std::printf("\nworst intrinsic / CGAL error ratio: %.3f (%s)\n", worst, worst_mesh.c_str());
#ifndef MESHMATCH_BENCH_CGAL
  std::printf("\n(built without CGAL: install libcgal-dev and re-run cmake for the CGAL column)\n");
#endif
  return 0;
}
