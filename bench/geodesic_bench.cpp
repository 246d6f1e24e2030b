// Geodesic benchmark (thesis ch. 3, Fig. 3.8), native.
//
//   meshmatch_bench_geodesic [--quick] [--timings-only] [--out DIR] [--data DIR]
//
// --timings-only skips part 1 (for bench/geodesic_wasm_bench.mjs, which compares part 2 with
// the WebAssembly engine).
//
// 1. Fig. 3.8: on three meshes, 1100 landmarks by farthest-point sampling; the last 100 are
//    the test points, the first N (16 … 1000) the landmark sets. For every N and field kind
//    (exact, heat) we print the mean over all pairs of test points of e_min = d − d_min,
//    e_max = d_max − d, the relative e_min/d, and the mean distance to the closest landmark,
//    against exact geodesics, plus the log–log slopes; a markdown table and an SVG plot go
//    to DIR (default bench/out).
// 2. Timings on the ~28k-vertex TOSCA cat: heat factorization, one heat field, one exact
//    field, batches on 1 and 2 threads, the exact solver's strict (heap) against its bucketed
//    event order (also on the 5k cat), and bound queries per second with 128 landmarks.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <random>
#include <string>
#include <sys/stat.h>
#include <vector>

#include <meshmatch/geodesic/geodesic_bounds.h>
#include <meshmatch/geodesic/exact_geodesic.h>
#include <meshmatch/geodesic/geodesic_distance.h>
#include <meshmatch/io/mesh_io.h>

using namespace meshmatch;
using clk = std::chrono::steady_clock;

static double since(clk::time_point t) { return std::chrono::duration<double>(clk::now() - t).count(); }

struct Row {
  std::string mesh, field;
  int landmarks;
  double e_min, e_max, rel_min, closest;
};

static double slope(const std::vector<double>& x, const std::vector<double>& y) {
  double mx = 0, my = 0;
  for (std::size_t i = 0; i < x.size(); ++i) mx += std::log(x[i]), my += std::log(y[i]);
  mx /= x.size();
  my /= y.size();
  double num = 0, den = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    num += (std::log(x[i]) - mx) * (std::log(y[i]) - my);
    den += (std::log(x[i]) - mx) * (std::log(x[i]) - mx);
  }
  return num / den;
}

static void write_svg(const std::string& path, const std::vector<Row>& rows, const std::vector<std::string>& meshes) {
  // One panel per mesh, log–log: e_min, e_max, e_min/d, closest landmark (exact fields solid, heat dashed).
  const int W = 360, H = 300, pad = 48;
  std::ofstream o(path);
  o << "<svg xmlns='http://www.w3.org/2000/svg' width='" << W * meshes.size() << "' height='" << H + 30
    << "' font-family='sans-serif' font-size='11'>\n<rect width='100%' height='100%' fill='white'/>\n";
  const char* colors[4] = {"#1f77b4", "#d62728", "#2ca02c", "#7f7f7f"};
  const char* names[4] = {"e_min", "e_max", "e_min/d", "closest landmark"};
  for (std::size_t mi = 0; mi < meshes.size(); ++mi) {
    const int x0 = static_cast<int>(mi) * W;
    double lo = 1e30, hi = -1e30;
    for (const Row& r : rows)
      if (r.mesh == meshes[mi])
        for (double v : {r.e_min, r.e_max, r.rel_min, r.closest})
          if (v > 0) lo = std::min(lo, v), hi = std::max(hi, v);
    const double ly0 = std::log10(lo) - 0.1, ly1 = std::log10(hi) + 0.1, lx0 = std::log10(16.0) - 0.05, lx1 = std::log10(1000.0) + 0.05;
    auto X = [&](double n) { return x0 + pad + (std::log10(n) - lx0) / (lx1 - lx0) * (W - pad - 10); };
    auto Y = [&](double v) { return 10 + (ly1 - std::log10(v)) / (ly1 - ly0) * (H - pad - 10); };
    o << "<text x='" << x0 + W / 2 << "' y='" << H + 20 << "' text-anchor='middle'>" << meshes[mi] << " (landmarks, log)</text>\n";
    o << "<rect x='" << x0 + pad << "' y='10' width='" << W - pad - 10 << "' height='" << H - pad - 10 << "' fill='none' stroke='#999'/>\n";
    for (int e = static_cast<int>(std::floor(ly0)); e <= static_cast<int>(std::ceil(ly1)); ++e)
      if (e >= ly0 && e <= ly1)
        o << "<text x='" << x0 + pad - 4 << "' y='" << Y(std::pow(10.0, e)) + 4 << "' text-anchor='end'>1e" << e << "</text>\n";
    for (int n : {16, 64, 256, 1000}) o << "<text x='" << X(n) << "' y='" << H - pad + 14 << "' text-anchor='middle'>" << n << "</text>\n";
    for (int field = 0; field < 2; ++field)
      for (int s = 0; s < 4; ++s) {
        if (s == 3 && field == 1) continue;
        o << "<polyline fill='none' stroke='" << colors[s] << "' stroke-width='1.6'" << (field ? " stroke-dasharray='4 3'" : "") << " points='";
        for (const Row& r : rows)
          if (r.mesh == meshes[mi] && r.field == (field ? "heat" : "exact")) {
            const double v = s == 0 ? r.e_min : s == 1 ? r.e_max : s == 2 ? r.rel_min : r.closest;
            if (v > 0) o << X(r.landmarks) << "," << Y(v) << " ";
          }
        o << "'/>\n";
      }
    if (mi == 0)
      for (int s = 0; s < 4; ++s)
        o << "<text x='" << x0 + pad + 8 << "' y='" << 24 + 13 * s << "' fill='" << colors[s] << "'>" << names[s]
          << (s < 3 ? " (solid exact, dashed heat)" : "") << "</text>\n";
  }
  o << "</svg>\n";
}

int main(int argc, char** argv) {
  bool quick = false, timings_only = false;
  std::string out = "bench/out", data = "../shared/data";
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--quick")) quick = true;
    else if (!std::strcmp(argv[i], "--timings-only")) timings_only = true;
    else if (!std::strcmp(argv[i], "--out") && i + 1 < argc) out = argv[++i];
    else if (!std::strcmp(argv[i], "--data") && i + 1 < argc) data = argv[++i];
  }
  if (!timings_only) {
    mkdir(out.c_str(), 0755);
    const std::vector<std::pair<std::string, std::string>> meshes = {
        {"wolf0 (TOSCA, 4344 v)", "/tosca_hires/wolf0.off"},
        {"tr_reg_000 (FAUST, 6890 v)", "/faust_reg_6890/tr_reg_000.off"},
        {"381 (SHREC'07 fourleg, 6938 v)", "/shrec07_watertight/381.off"}};
    const std::vector<int> counts = quick ? std::vector<int>{16, 64, 256} : std::vector<int>{16, 32, 64, 128, 256, 512, 1000};
    const int total = counts.back() + 100;
    std::vector<Row> rows;
    std::vector<std::string> names;
    std::printf("== Fig. 3.8: bound errors vs landmark count (mean over all pairs of 100 test points)\n");
    for (const auto& [name, rel] : meshes) {
      const Mesh m = read_mesh_file(data + rel);
      names.push_back(name);
      GeodesicFieldOptions ho, eo;
      eo.method = FieldMethod::Exact;
      const GeodesicFieldSolver heat(m, ho), exact(m, eo);
      // Landmarks by FPS on heat fields (sequential, fast); then exact fields for all of them
      // in parallel. The last 100 are the test points.
      LandmarkOptions lo;
      lo.count = total;
      lo.seed = 1;
      auto t0 = clk::now();
      const LandmarkBoundsResult fps = landmark_bounds(heat, lo);
      const double t_fps = since(t0);
      const std::vector<int>& L = fps.bounds.landmarks();
      t0 = clk::now();
      const Eigen::MatrixXd E = exact.fields(L);
      const double t_exact = since(t0);
      std::printf("%s: %d landmarks by FPS (heat) %.1f s, %d exact fields %.1f s\n", name.c_str(), total, t_fps, total, t_exact);
      t0 = clk::now();
      const Eigen::MatrixXd HF = heat.fields(L);
      std::printf("%s: %d heat fields %.1f s\n", name.c_str(), total, since(t0));
      const std::vector<int> tests(L.end() - 100, L.end());
      for (const char* field : {"exact", "heat"}) {
        for (int N : counts) {
          std::vector<int> sub(L.begin(), L.begin() + N);
          const GeodesicBounds B(sub, !std::strcmp(field, "exact") ? E.leftCols(N) : HF.leftCols(N));
          double emin = 0, emax = 0, rmin = 0, closest = 0;
          int pairs = 0;
          static int violations = 0;
          for (int a = 0; a < 100; ++a) {
            const int p = tests[static_cast<std::size_t>(a)];
            closest += E.row(p).head(N).minCoeff();  // exact distance to the nearest landmark
            for (int b = a + 1; b < 100; ++b) {
              const int q = tests[static_cast<std::size_t>(b)];
              const double truth = E(q, total - 100 + a);  // exact field of test point a
              const GeodesicBound g = B.bound(p, q);
              // With exact fields these are ≥ 0 (bounds bracket the truth); heat fields are not
              // a metric and may give bounds on the wrong side, so the magnitudes are averaged.
              emin += std::abs(truth - g.lower);
              emax += std::abs(g.upper - truth);
              rmin += std::abs(truth - g.lower) / truth;
              if (!std::strcmp(field, "exact") && (g.lower > truth * (1 + 1e-5) + 1e-6 || g.upper < truth * (1 - 1e-5) - 1e-6)) violations++;
              ++pairs;
            }
          }
          rows.push_back({name, field, N, emin / pairs, emax / pairs, rmin / pairs, closest / 100});
          if (violations) std::printf("WARNING: %d exact-field bounds did not bracket the truth\n", violations);
        }
      }
    }
    std::printf("\n| mesh | field | landmarks | mean abs e_min | mean abs e_max | mean abs e_min/d | closest landmark |\n|---|---|---|---|---|---|---|\n");
    for (const Row& r : rows)
      std::printf("| %s | %s | %d | %.4g | %.4g | %.4g | %.4g |\n", r.mesh.c_str(), r.field.c_str(), r.landmarks, r.e_min, r.e_max, r.rel_min, r.closest);
    std::printf("\nlog–log slopes over %d … %d landmarks (thesis: errors ~ O(1/n) for e_min/e_max, closest ~ O(1/sqrt n)):\n", counts.front(), counts.back());
    for (const std::string& mname : names)
      for (const char* field : {"exact", "heat"}) {
        std::vector<double> x, a, b, c, d;
        for (const Row& r : rows)
          if (r.mesh == mname && r.field == field) x.push_back(r.landmarks), a.push_back(r.e_min), b.push_back(r.e_max), c.push_back(std::abs(r.rel_min)), d.push_back(r.closest);
        std::printf("  %-32s %-5s e_min %.2f  e_max %.2f  e_min/d %.2f  closest %.2f\n", mname.c_str(), field, slope(x, a), slope(x, b), slope(x, c), slope(x, d));
      }
    {
      std::ofstream md(out + "/geodesic_fig3_8.md");
      md << "| mesh | field | landmarks | mean abs e_min | mean abs e_max | mean abs e_min/d | closest landmark |\n|---|---|---|---|---|---|---|\n";
      char buf[512];
      for (const Row& r : rows) {
        std::snprintf(buf, sizeof buf, "| %s | %s | %d | %.4g | %.4g | %.4g | %.4g |\n", r.mesh.c_str(), r.field.c_str(), r.landmarks, r.e_min, r.e_max, r.rel_min, r.closest);
        md << buf;
      }
    }
    write_svg(out + "/geodesic_fig3_8.svg", rows, names);
    std::printf("wrote %s/geodesic_fig3_8.md and .svg\n", out.c_str());
  }

  std::printf("\n== Timings (TOSCA cat0, 27894 vertices)\n");
  const Mesh cat = read_mesh_file(data + "/tosca_hires/cat0.off");
  auto t0 = clk::now();
  GeodesicFieldOptions h1;
  h1.threads = 1;
  const GeodesicFieldSolver heat1(cat, h1);
  const double t_factor = since(t0);
  std::vector<int> src;
  for (int i = 0; i < 32; ++i) src.push_back((i * 877) % static_cast<int>(cat.V.rows()));
  t0 = clk::now();
  for (int s : src) heat1.field({s});
  const double t_heat = since(t0) / src.size();
  t0 = clk::now();
  heat1.fields(src);
  const double t_b1 = since(t0);
  GeodesicFieldOptions h2 = h1;
  h2.threads = 2;
  const GeodesicFieldSolver heat2(cat, h2);
  t0 = clk::now();
  heat2.fields(src);
  const double t_b2 = since(t0);
  GeodesicFieldOptions e1;
  e1.method = FieldMethod::Exact;
  e1.threads = 1;
  const GeodesicFieldSolver ex1(cat, e1);
  std::vector<int> esrc(src.begin(), src.begin() + (quick ? 2 : 8));
  t0 = clk::now();
  ex1.fields(esrc);
  const double t_ex = since(t0) / esrc.size();
  GeodesicFieldOptions e2 = e1;
  e2.threads = 2;
  const GeodesicFieldSolver ex2(cat, e2);
  t0 = clk::now();
  ex2.fields(esrc);
  const double t_ex2 = since(t0);
  std::printf("heat: factorization %.3f s, one field %.2f ms; batch of %zu: 1 thread %.3f s, 2 threads %.3f s (speed-up %.2fx)\n",
              t_factor, 1e3 * t_heat, src.size(), t_b1, t_b2, t_b1 / t_b2);
  std::printf("exact: one field %.3f s; batch of %zu: 1 thread %.3f s, 2 threads %.3f s (speed-up %.2fx)\n", t_ex, esrc.size(),
              t_ex * esrc.size(), t_ex2, t_ex * esrc.size() / t_ex2);
  // The exact solver's event order (ExactGeodesicOptions::strict_order): the ICH binary heap
  // against distance buckets, one thread, the same sources on both, here and on a 5k remesh.
  {
    const Mesh cat5k = read_mesh_file(data + "/tosca_5k_bcicp/cat0.off");
    for (const Mesh* m : {&cat, &cat5k}) {
      ExactGeodesicOptions strict;
      strict.strict_order = true;
      const ExactGeodesicSolver heap(*m, strict), buckets(*m);
      std::vector<int> s;
      const int n = m == &cat ? (quick ? 2 : 6) : 20;
      for (int i = 0; i < n; ++i) s.push_back((i * 7919) % static_cast<int>(m->V.rows()));
      double th = 0, tb = 0, diff = 0;
      for (int v : s) {
        t0 = clk::now();
        const Eigen::VectorXd a = heap.distances({v});
        th += since(t0);
        t0 = clk::now();
        const Eigen::VectorXd b = buckets.distances({v});
        tb += since(t0);
        diff = std::max(diff, (a - b).cwiseAbs().maxCoeff());
      }
      std::printf("exact, %d vertices, one field: strict order (heap) %.1f ms, buckets %.1f ms (%.2fx faster), max difference %.1e\n",
                  static_cast<int>(m->V.rows()), 1e3 * th / n, 1e3 * tb / n, th / tb, diff);
    }
  }
  LandmarkOptions l128;
  l128.count = 128;
  const LandmarkBoundsResult r = landmark_bounds(heat1, l128);
  std::mt19937 rng(1);
  std::uniform_int_distribution<int> U(0, static_cast<int>(cat.V.rows()) - 1);
  const std::size_t Q = 1 << 22;
  std::vector<int> P(Q), Qv(Q), Ps(Q), Qs(Q);
  for (std::size_t i = 0; i < Q; ++i) P[i] = U(rng), Qv[i] = U(rng), Ps[i] = static_cast<int>(i % 1000), Qs[i] = static_cast<int>((i * 7) % 1000);
  std::vector<float> lo(Q), up(Q);
  t0 = clk::now();
  r.bounds.bound_pairs(P.data(), Qv.data(), Q, lo.data(), up.data());
  const double t_rand = since(t0);
  t0 = clk::now();
  r.bounds.bound_pairs(Ps.data(), Qs.data(), Q, lo.data(), up.data());
  const double t_res = since(t0);
  std::printf("bounds (128 landmarks, lower+upper per query): random pairs over the mesh %.3g queries/s; pairs within a 1000-point set %.3g queries/s; vs one heat field: %.0fx cheaper\n",
              Q / t_rand, Q / t_res, t_heat / (t_rand / Q));
  return 0;
}
