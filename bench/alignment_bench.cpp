// Green's-alignment benchmark (thesis ch. 5, Fig. 5.8 and Fig. 5.12), native.
//
//   meshmatch_bench_alignment [--quick] [--timing-only] [--heat] [--laplacian intrinsic|cotan] [--out DIR] [--data DIR]
//
// --laplacian: the operator of the spectra (default cotan, as `meshmatch align`; bench/README
// "Robust operators" compares the two).
//
// --timing-only runs only the last part, the ~28k-vertex timing (for
// bench/alignment_wasm_bench.mjs, which compares it with the WebAssembly engine).
//
// Per dataset a few shape pairs; 3 and 6 point constraints chosen by farthest-point sampling
// (biharmonic metric) among the source's ground-truth points and mapped by the ground truth;
// Green vs delta embedding, α = 0 and 1, k ∈ {5, 10, 20, 40}. Error: geodesic distance on the
// target between mapped and true point / √area (Kim et al.), mean over (up to 300) ground-truth
// points not used as constraints; exact target geodesics (Chen–Han/ICH; the fields from the
// true points are computed once per pair for all its maps), or with --heat the heat method
// (≈1–2 % distance error, but locally up to 3× too short near extremities).
// Then Fig. 5.12 (TOSCA: HKS descriptors + 1 point) and the timing of a ~28k-vertex pair.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <deque>
#include <fstream>
#include <map>
#include <string>
#include <sys/stat.h>
#include <vector>

#include <meshmatch/spectral/green_alignment.h>
#include <meshmatch/maps/map_evaluation.h>
#include <meshmatch/io/mesh_io.h>
#include <meshmatch/spectral/shape_descriptors.h>

using namespace meshmatch;
using clk = std::chrono::steady_clock;

namespace {

LaplacianOptions lap = [] {  // --laplacian (default: cotan, the alignment's default)
  LaplacianOptions o;
  o.kind = LaplacianKind::Cotan;
  return o;
}();

struct Pair {
  std::string dataset, a, b;
  Correspondences gt;  // source vertex → target vertex
};

struct Loaded {
  Mesh mesh;
  SpectralShape spec;  // k = 40
};

SpectralShape truncate(const SpectralShape& s, int k) {
  SpectralShape t = s;
  t.lambda = s.lambda.head(k);
  t.phi = s.phi.leftCols(k);
  return t;
}

struct Cell {
  std::string dataset, embedding;
  double alpha;
  int constraints, k;
  double error_sum = 0;
  int count = 0;
};

}  // namespace

int main(int argc, char** argv) {
  bool quick = false, timing_only = false, heat = false;
  std::string out = "bench/out", data = "../shared/data";
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--quick")) quick = true;
    else if (!std::strcmp(argv[i], "--timing-only")) timing_only = true;
    else if (!std::strcmp(argv[i], "--heat")) heat = true;
    else if (!std::strcmp(argv[i], "--laplacian") && i + 1 < argc) lap.kind = laplacian_kind_from_name(argv[++i]);
    else if (!std::strcmp(argv[i], "--out") && i + 1 < argc) out = argv[++i];
    else if (!std::strcmp(argv[i], "--data") && i + 1 < argc) data = argv[++i];
  }
  if (!timing_only) {
    mkdir(out.c_str(), 0755);
    std::vector<Pair> pairs;
    auto vts_pair = [&](const std::string& ds, const std::string& dir, const std::string& a, const std::string& b, int base) {
      Pair p{ds, dir + a + ".off", dir + b + ".off", {}};
      const Mesh ma = read_mesh_file(data + p.a), mb = read_mesh_file(data + p.b);
      p.gt = correspondences_from_ids(read_vertex_ids(data + dir + "corres/" + a + ".vts", static_cast<int>(ma.V.rows()), base),
                                      read_vertex_ids(data + dir + "corres/" + b + ".vts", static_cast<int>(mb.V.rows()), base));
      pairs.push_back(p);
    };
    auto same_pair = [&](const std::string& ds, const std::string& a, const std::string& b) {
      Pair p{ds, a, b, {}};
      const Mesh ma = read_mesh_file(data + a);
      p.gt = identity_correspondences(static_cast<int>(ma.V.rows()), static_cast<int>(ma.V.rows()));
      pairs.push_back(p);
    };
    vts_pair("SHREC07 fourleg", "/shrec07_watertight/", "381", "382", 0);
    vts_pair("SHREC07 fourleg", "/shrec07_watertight/", "383", "385", 0);
    vts_pair("SHREC07 bird", "/shrec07_watertight/", "241", "242", 0);
    vts_pair("SHREC07 bird", "/shrec07_watertight/", "243", "246", 0);
    same_pair("FAUST", "/faust_reg_6890/tr_reg_000.off", "/faust_reg_6890/tr_reg_012.off");
    same_pair("FAUST", "/faust_reg_6890/tr_reg_004.off", "/faust_reg_6890/tr_reg_024.off");
    same_pair("SCAPE", "/scape/mesh000.off", "/scape/mesh003.off");
    same_pair("SCAPE", "/scape/mesh001.off", "/scape/mesh005.off");
    vts_pair("TOSCA", "/tosca_5k_bcicp/", "cat0", "cat2", 1);
    vts_pair("TOSCA", "/tosca_5k_bcicp/", "michael0", "michael2", 1);
    vts_pair("TOSCA", "/tosca_5k_bcicp/", "horse0", "horse5", 1);
    if (quick) pairs = {pairs[0], pairs[4], pairs[8]};

    const std::vector<int> ks = quick ? std::vector<int>{10, 20} : std::vector<int>{5, 10, 20, 40};
    std::map<std::string, Loaded> cache;
    auto load = [&](const std::string& rel) -> const Loaded& {
      auto it = cache.find(rel);
      if (it != cache.end()) return it->second;
      Loaded l;
      l.mesh = read_mesh_file(data + rel);
      l.spec = spectral_shape(l.mesh, 40, {}, lap);
      return cache.emplace(rel, std::move(l)).first->second;
    };
    std::deque<Cell> cells;  // (a deque: references stay valid as cells are added)
    auto cell = [&](const std::string& ds, const char* emb, double alpha, int c, int k) -> Cell& {
      for (Cell& x : cells)
        if (x.dataset == ds && x.embedding == emb && x.alpha == alpha && x.constraints == c && x.k == k) return x;
      cells.push_back({ds, emb, alpha, c, k});
      return cells.back();
    };
    MapEvaluationOptions eo;
    eo.method = heat ? FieldMethod::Heat : FieldMethod::Exact;
    eo.max_pairs = 300;
    std::printf("== Fig. 5.8: mean normalized geodesic error (%s geodesics on the target)\n", heat ? "heat-method" : "exact");
    const auto tstart = clk::now();
    for (const Pair& p : pairs) {
      const Loaded &A = load(p.a), &B = load(p.b);
      // Constraints: FPS (biharmonic) among the ground-truth source points.
      std::vector<int> gt_src;
      for (const auto& c : p.gt) gt_src.push_back(c.first);
      const Eigen::MatrixXd E = point_embedding(A.spec, EmbeddingKind::Green);
      Eigen::MatrixXd Egt(static_cast<Eigen::Index>(gt_src.size()), E.cols());
      for (std::size_t i = 0; i < gt_src.size(); ++i) Egt.row(static_cast<Eigen::Index>(i)) = E.row(gt_src[i]);
      const std::vector<int> order = farthest_point_samples(Egt, 6, 5);
      // All maps of this pair, evaluated at once (one set of target fields).
      std::vector<std::vector<int>> maps;
      std::vector<Correspondences> evals;
      std::vector<Cell*> of;
      for (int nc : {3, 6}) {
        std::vector<std::pair<int, int>> C;
        std::vector<char> used(p.gt.size(), 0);
        for (int j = 0; j < nc; ++j) {
          C.push_back(p.gt[static_cast<std::size_t>(order[static_cast<std::size_t>(j)])]);
          used[static_cast<std::size_t>(order[static_cast<std::size_t>(j)])] = 1;
        }
        Correspondences eval;
        for (std::size_t i = 0; i < p.gt.size(); ++i)
          if (!used[i]) eval.push_back(p.gt[i]);
        for (int k : ks) {
          const SpectralShape M = truncate(A.spec, k), N = truncate(B.spec, k);
          for (const char* emb : {"green", "delta"})
            for (double alpha : {0.0, 1.0}) {
              AlignmentOptions o;
              o.embedding = !std::strcmp(emb, "green") ? EmbeddingKind::Green : EmbeddingKind::Delta;
              o.alpha = alpha;
              maps.push_back(align_green(M, N, C, {}, o).source_to_target);
              evals.push_back(eval);
              of.push_back(&cell(p.dataset, emb, alpha, nc, k));
            }
        }
      }
      const std::vector<MapEvaluation> ev = evaluate_maps(B.mesh, maps, evals, eo);
      for (std::size_t i = 0; i < ev.size(); ++i) {
        of[i]->error_sum += ev[i].mean;
        of[i]->count++;
      }
      std::printf("  %s %s → %s done (%.0f s)\n", p.dataset.c_str(), p.a.c_str(), p.b.c_str(),
                  std::chrono::duration<double>(clk::now() - tstart).count());
      std::fflush(stdout);
    }
    std::vector<std::string> datasets;
    for (const Cell& c : cells)
      if (std::find(datasets.begin(), datasets.end(), c.dataset) == datasets.end()) datasets.push_back(c.dataset);
    std::string md = "| dataset | constraints | embedding | α |";
    for (int k : ks) md += " k=" + std::to_string(k) + " |";
    md += "\n|---|---|---|---|";
    for (std::size_t i = 0; i < ks.size(); ++i) md += "---|";
    md += "\n";
    char buf[64];
    for (const std::string& ds : datasets)
      for (int nc : {3, 6})
        for (const char* emb : {"green", "delta"})
          for (double alpha : {0.0, 1.0}) {
            md += "| " + ds + " | " + std::to_string(nc) + " | " + emb + " | " + (alpha > 0 ? "1" : "0") + " |";
            for (int k : ks) {
              const Cell& c = cell(ds, emb, alpha, nc, k);
              std::snprintf(buf, sizeof buf, " %.4f |", c.error_sum / std::max(1, c.count));
              md += buf;
            }
            md += "\n";
          }
    std::printf("\n%s", md.c_str());
    std::printf("\nGreen vs delta at k = 20, 6 constraints, α = 0:\n");
    for (const std::string& ds : datasets) {
      const Cell& g = cell(ds, "green", 0.0, 6, 20);
      const Cell& d = cell(ds, "delta", 0.0, 6, 20);
      const double eg = g.error_sum / std::max(1, g.count), ed = d.error_sum / std::max(1, d.count);
      std::printf("  %-18s green %.4f  delta %.4f  %s\n", ds.c_str(), eg, ed, eg < ed ? "green better" : "DELTA BETTER");
    }
    {
      std::ofstream f(out + "/alignment_fig5_8.md");
      f << md;
    }
    // SVG: per dataset, error vs k, 6 constraints; green solid, delta dashed; α=0 blue, α=1 red.
    {
      const int W = 300, H = 240, pad = 40;
      std::ofstream s(out + "/alignment_fig5_8.svg");
      s << "<svg xmlns='http://www.w3.org/2000/svg' width='" << W * datasets.size() << "' height='" << H + 30
        << "' font-family='sans-serif' font-size='11'><rect width='100%' height='100%' fill='white'/>\n";
      for (std::size_t di = 0; di < datasets.size(); ++di) {
        const int x0 = static_cast<int>(di) * W;
        double hi = 0;
        for (const Cell& c : cells)
          if (c.dataset == datasets[di] && c.constraints == 6) hi = std::max(hi, c.error_sum / std::max(1, c.count));
        hi = std::max(hi, 1e-3) * 1.1;
        auto X = [&](int k) { return x0 + pad + (std::log(k) - std::log(ks.front())) / (std::log(ks.back()) - std::log(ks.front()) + 1e-9) * (W - pad - 10); };
        auto Y = [&](double v) { return 10 + (1 - v / hi) * (H - pad - 10); };
        s << "<rect x='" << x0 + pad << "' y='10' width='" << W - pad - 10 << "' height='" << H - pad - 10 << "' fill='none' stroke='#999'/>\n";
        s << "<text x='" << x0 + W / 2 << "' y='" << H + 18 << "' text-anchor='middle'>" << datasets[di] << " (6 constraints; k)</text>\n";
        for (int k : ks) s << "<text x='" << X(k) << "' y='" << H - pad + 14 << "' text-anchor='middle'>" << k << "</text>\n";
        s << "<text x='" << x0 + pad - 3 << "' y='14' text-anchor='end'>" << static_cast<float>(hi) << "</text>\n";
        for (const char* emb : {"green", "delta"})
          for (double alpha : {0.0, 1.0}) {
            s << "<polyline fill='none' stroke='" << (alpha > 0 ? "#d62728" : "#1f77b4") << "' stroke-width='1.6'"
              << (!std::strcmp(emb, "delta") ? " stroke-dasharray='4 3'" : "") << " points='";
            for (int k : ks) {
              const Cell& c = cell(datasets[di], emb, alpha, 6, k);
              s << X(k) << "," << Y(c.error_sum / std::max(1, c.count)) << " ";
            }
            s << "'/>\n";
          }
      }
      s << "<text x='10' y='" << H + 28 << "'>solid: Green, dashed: delta; blue α=0, red α=1</text></svg>\n";
    }
    std::printf("wrote %s/alignment_fig5_8.md and .svg\n", out.c_str());

    // Fig. 5.12: TOSCA, heat kernel signatures + 1 point constraint.
    std::printf("\n== Fig. 5.12: TOSCA, HKS (16 times) + 1 point, k = 20, α = 0\n");
    for (const Pair& p : pairs) {
      if (p.dataset != "TOSCA") continue;
      const Loaded &A = load(p.a), &B = load(p.b);
      const SpectralShape M = truncate(A.spec, 20), N = truncate(B.spec, 20);
      const Eigen::MatrixXd Hs = heat_kernel_signatures(M), Ht = heat_kernel_signatures(N);
      std::vector<FunctionalConstraint> D;
      for (Eigen::Index c = 0; c < Hs.cols(); ++c) D.push_back({Hs.col(c), Ht.col(c)});
      const std::vector<std::pair<int, int>> C = {p.gt[0]};
      for (const char* emb : {"green", "delta"}) {
        AlignmentOptions o;
        o.embedding = !std::strcmp(emb, "green") ? EmbeddingKind::Green : EmbeddingKind::Delta;
        const AlignmentResult r = align_green(M, N, C, D, o);
        const MapEvaluation e = evaluate_map(B.mesh, r.source_to_target, p.gt, eo);
        std::printf("  %s → %s  %-5s mean %.4f  under 0.25: %.1f %%\n", p.a.c_str(), p.b.c_str(), emb, e.mean, 100 * e.fraction_below_025);
      }
    }
  }

  // Timing: two ~28k-vertex meshes, k = 20, 20 iterations, after the spectra.
  std::printf("\n== Timing (TOSCA cat0 → cat1, 27894 vertices each, k = 20, 20 iterations, 200 samples)\n");
  const Mesh c0 = read_mesh_file(data + "/tosca_hires/cat0.off"), c1 = read_mesh_file(data + "/tosca_hires/cat1.off");
  auto t0 = clk::now();
  const SpectralShape S0 = spectral_shape(c0, 20, {}, lap), S1 = spectral_shape(c1, 20, {}, lap);
  const double t_spec = std::chrono::duration<double>(clk::now() - t0).count();
  std::vector<std::pair<int, int>> C6;
  for (int v : {0, 5000, 10000, 15000, 20000, 25000}) C6.emplace_back(v, v);
  double best = 1e9;
  for (int rep = 0; rep < 3; ++rep) best = std::min(best, align_green(S0, S1, C6, {}).seconds);
  std::printf("spectra (k=20, both) %.2f s; alignment best of 3: %.3f s\n", t_spec, best);
  // The matcher aligns one pair many times (a verification per hypothesis, a few solves per
  // finalist). Baseline: align_green per solve (embeddings, samples and target tree each
  // time, both dense maps). Against it: one GreenAligner, then solves with both maps, with
  // the forward map only (a verification) and with none (a solve followed by a refinement).
  const int solves = 6;
  auto time_it = [&](auto&& f) {
    double b = 1e9;
    for (int rep = 0; rep < 2; ++rep) {
      const auto t1 = clk::now();
      f();
      b = std::min(b, std::chrono::duration<double>(clk::now() - t1).count());
    }
    return b;
  };
  AlignmentOptions ob;
  const double t_free = time_it([&] {
    for (int i = 0; i < solves; ++i) align_green(S0, S1, C6, {}, ob);
  });
  const auto tp = clk::now();
  const GreenAligner aligner(S0, S1, ob);
  const double t_prep = std::chrono::duration<double>(clk::now() - tp).count();
  double t_maps[3];
  const AlignmentOptions::Maps kinds[3] = {AlignmentOptions::Maps::Both, AlignmentOptions::Maps::SourceToTarget, AlignmentOptions::Maps::None};
  for (int m = 0; m < 3; ++m) {
    AlignmentOptions o = ob;
    o.maps = kinds[m];
    t_maps[m] = time_it([&] {
      for (int i = 0; i < solves; ++i) aligner.solve(C6, {}, o);
    });
  }
  std::printf("%d alignments: align_green each %.2f s; GreenAligner prepared once %.2f s + solves with both maps %.2f s "
              "(ratio %.2f), forward map only %.2f s (%.2f), no dense map %.2f s (%.2f)\n",
              solves, t_free, t_prep, t_maps[0], (t_prep + t_maps[0]) / t_free, t_maps[1], (t_prep + t_maps[1]) / t_free, t_maps[2],
              (t_prep + t_maps[2]) / t_free);
  return 0;
}
