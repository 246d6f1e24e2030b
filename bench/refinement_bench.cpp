// The precise-maps benchmark (issue "precise dense maps"): the papers' protocol on every pair
// the shared data allow, before and after the refinement stage (core/include/meshmatch/maps/map_refinement.h).
//
//   meshmatch_bench_refinement [--pairs FILE] [--maps DIR] [--split tune|report|all] [--dataset NAME]
//       [--k-start K] [--k-end K] [--k-step S] [--final N] [--mu M] [--no-orthogonal] [--no-bijective] [--no-ring-seeds]
//       [--laplacian cotan|intrinsic] [--tolerance T] [--max-pairs N] [--out DIR] [--data DIR]
//
// Protocol (FAUST_r / SCAPE_r papers: Cao et al. 3DV 2024, Bastian et al. CVPR 2024): per pair
// the mean geodesic error over *all* ground-truth points (exact polyhedral geodesics,
// MapEvaluationOptions::local), divided by √area of the target, symmetric flips counted as
// errors, ×100; the fraction under 0.25 and the cumulative curve. --max-pairs N: N evenly
// spaced ground-truth points instead (faster; 0 = all, the default).
//
// Maps: the matcher with refinement off (MatchOptions::refine = false) gives the "before" maps;
// they are cached in --maps DIR (default bench/out/refinement_maps; <dir>_<a>_<b>.s2t/.t2s) so
// that the refinement's settings can be compared without re-running the matcher. "After" is
// refine_maps on the same unit-area shapes with the matcher's settings (spectra of k_end
// eigenpairs on MatchOptions::laplacian's operator), i.e. exactly what the matcher's refine
// stage computes; the vertex-to-point maps are evaluated too.
//
// Pairs: --pairs FILE (lines "DATASET DIR A B IDENTITY(true|false) GROUP"), default: every
// same-class pair of TOSCA 5k (26), SCAPE (21), 45 of the 190 FAUST 5k pairs and 22 SHREC'07
// pairs (fourleg and bird, sparse ground truth), in a fixed order. --split: "tune" = the 27 5k
// pairs the refinement's settings were chosen on (kTunedOn: the TOSCA and FAUST 5k pairs of
// meshmatch_bench_match, 23 Dec), "report" = all others (never looked at while tuning);
// default all, with both halves summarized.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <sys/stat.h>
#include <vector>

#include <meshmatch/maps/map_evaluation.h>
#include <meshmatch/maps/map_refinement.h>
#include <meshmatch/matcher/matcher.h>
#include <meshmatch/io/mesh_io.h>
#include <meshmatch/mesh/mesh_report.h>
#include <meshmatch/spectral/spectral_shape.h>

using namespace meshmatch;
using clk = std::chrono::steady_clock;

namespace {
struct Pair {
  std::string dataset, dir, a, b;
  bool identity = false;
  int index = 0;
};
bool exists(const std::string& p) { return std::ifstream(p).good(); }

// The pairs MapRefinementOptions' schedule was measured on (23 Dec): "dir a b".
const char* kTunedOn =
    "tosca_5k_bcicp cat0 cat1;tosca_5k_bcicp cat0 cat3;tosca_5k_bcicp centaur0 centaur1;tosca_5k_bcicp horse0 horse5;tosca_5k_bcicp wolf0 wolf1;tosca_5k_bcicp michael0 michael1;tosca_5k_bcicp victoria0 victoria1;faust_5k_bcicp tr_reg_000 tr_reg_011;faust_5k_bcicp tr_reg_020 tr_reg_032;tosca_5k_bcicp cat0 cat2;tosca_5k_bcicp centaur0 centaur2;tosca_5k_bcicp horse0 horse6;tosca_5k_bcicp michael0 michael2;tosca_5k_bcicp victoria0 victoria2;faust_5k_bcicp tr_reg_000 tr_reg_021;faust_5k_bcicp tr_reg_010 tr_reg_033;tosca_5k_bcicp cat0 cat4;tosca_5k_bcicp michael0 michael3;tosca_5k_bcicp cat1 cat2;tosca_5k_bcicp victoria1 victoria2;tosca_5k_bcicp centaur1 centaur2;faust_5k_bcicp tr_reg_001 tr_reg_042;faust_5k_bcicp tr_reg_003 tr_reg_023;tosca_5k_bcicp michael1 michael2;tosca_5k_bcicp michael2 michael3;tosca_5k_bcicp cat2 cat3;tosca_5k_bcicp horse5 horse6";
bool tuned_on(const Pair& p) {
  const std::string key = p.dir + " " + p.a + " " + p.b;
  const std::string all = std::string(";") + kTunedOn + ";";
  return all.find(";" + key + ";") != std::string::npos;
}

std::vector<Pair> default_pairs(const std::string& data) {
  std::vector<Pair> out;
  auto add = [&](const std::string& ds, const std::string& dir, const std::string& a, const std::string& b, bool id) {
    if (exists(data + "/" + dir + "/" + a + ".off") && exists(data + "/" + dir + "/" + b + ".off")) out.push_back({ds, dir, a, b, id, 0});
  };
  // FAUST 5k: 20 shapes (subjects 0–4, poses 0–3, in that order): the 45 pairs i < j with
  // j − i ∈ {1, 5, 9} (same subject other pose, and across subjects), of the 190.
  std::vector<std::string> faust;
  for (int s = 0; s < 5; ++s)
    for (int p = 0; p < 4; ++p) {
      char buf[16];
      std::snprintf(buf, sizeof buf, "tr_reg_%03d", 10 * s + p);
      faust.push_back(buf);
    }
  for (std::size_t i = 0; i < faust.size(); ++i)
    for (std::size_t j = i + 1; j < faust.size(); ++j)
      if (j - i == 1 || j - i == 5 || j - i == 9) add("FAUST", "faust_5k_bcicp", faust[i], faust[j], false);
  // TOSCA 5k: all same-class pairs.
  const std::vector<std::pair<std::string, int>> tosca = {{"cat", 5}, {"centaur", 3}, {"michael", 4}, {"victoria", 3}, {"wolf", 2}};
  for (const auto& [c, n] : tosca)
    for (int i = 0; i < n; ++i)
      for (int j = i + 1; j < n; ++j) add("TOSCA", "tosca_5k_bcicp", c + std::to_string(i), c + std::to_string(j), false);
  const std::vector<std::string> horse = {"horse0", "horse5", "horse6"};
  for (std::size_t i = 0; i < horse.size(); ++i)
    for (std::size_t j = i + 1; j < horse.size(); ++j) add("TOSCA", "tosca_5k_bcicp", horse[i], horse[j], false);
  // SCAPE: 7 poses, 21 pairs (common template).
  for (int i = 0; i < 7; ++i)
    for (int j = i + 1; j < 7; ++j) {
      char a[16], b[16];
      std::snprintf(a, sizeof a, "mesh%03d", i);
      std::snprintf(b, sizeof b, "mesh%03d", j);
      add("SCAPE", "scape", a, b, true);
    }
  // SHREC'07: fourleg 381–388 and bird 241–248, consecutive pairs and a few across (sparse GT).
  for (int base : {380, 240})
    for (int i = 1; i <= 8; ++i)
      for (int j = i + 1; j <= 8; ++j)
        if (j == i + 1 || j == i + 4) add("SHREC'07", "shrec07_watertight", std::to_string(base + i), std::to_string(base + j), false);
  for (std::size_t i = 0; i < out.size(); ++i) out[i].index = static_cast<int>(i);
  return out;
}

Mesh unit_copy(const Mesh& m) {
  Mesh u = m;
  u.V *= 1.0 / std::sqrt(mesh_report(m).area);
  return u;
}

struct Stats {
  std::vector<double> before, after, points, f_before, f_after, seconds, match_seconds;
};
double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / static_cast<double>(v.size());
}
}  // namespace

int main(int argc, char** argv) {
  std::string data = "../shared/data", out = "bench/out", maps_dir, pairs_file, split = "all", only_dataset;
  MapRefinementOptions ro;  // the defaults as in MatchOptions::refinement
  ro = MatchOptions{}.refinement;
  LaplacianKind laplacian = MatchOptions{}.laplacian;
  int max_pairs = 0;
  double tolerance = MatchOptions{}.refine_spectrum_tolerance;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "meshmatch_bench_refinement: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--pairs") pairs_file = next();
    else if (a == "--maps") maps_dir = next();
    else if (a == "--split") split = next();
    else if (a == "--dataset") only_dataset = next();
    else if (a == "--k-start") ro.k_start = std::atoi(next().c_str());
    else if (a == "--k-end") ro.k_end = std::atoi(next().c_str());
    else if (a == "--k-step") ro.k_step = std::atoi(next().c_str());
    else if (a == "--final") ro.final_iterations = std::atoi(next().c_str());
    else if (a == "--mu") ro.commutativity = std::atof(next().c_str());
    else if (a == "--no-orthogonal") ro.orthogonal = false;
    else if (a == "--no-bijective") ro.bijective = false;
    else if (a == "--no-ring-seeds") ro.ring_seeds = false;
    else if (a == "--laplacian") laplacian = laplacian_kind_from_name(next());
    else if (a == "--tolerance") tolerance = std::atof(next().c_str());
    else if (a == "--max-pairs") max_pairs = std::atoi(next().c_str());
    else if (a == "--out") out = next();
    else if (a == "--data") data = next();
    else {
      std::fprintf(stderr,
                   "usage: meshmatch_bench_refinement [--pairs FILE] [--maps DIR] [--split tune|report|all] [--dataset NAME] [--k-start K] "
                   "[--k-end K] [--k-step S] [--final N] [--mu M] [--no-orthogonal] [--no-bijective] [--no-ring-seeds] [--laplacian cotan|intrinsic] "
                   "[--max-pairs N] [--out DIR] [--data DIR]\n");
      return 2;
    }
  }
  if (maps_dir.empty()) maps_dir = out + "/refinement_maps";
  ::mkdir(out.c_str(), 0755);
  ::mkdir(maps_dir.c_str(), 0755);
  std::vector<Pair> pairs;
  if (!pairs_file.empty()) {
    std::ifstream in(pairs_file);
    std::string line;
    while (std::getline(in, line)) {
      std::istringstream ls(line);
      Pair p;
      std::string id;
      if (!(ls >> p.dataset >> p.dir >> p.a >> p.b >> id)) continue;
      p.identity = id == "true";
      p.index = static_cast<int>(pairs.size());
      pairs.push_back(p);
    }
  } else {
    pairs = default_pairs(data);
  }
  if (pairs.empty()) {
    std::fprintf(stderr, "meshmatch_bench_refinement: no pairs (is %s the shared data?)\n", data.c_str());
    return 1;
  }
  std::printf("refinement: k %d..%d step %d, mu %g, orthogonal %d, bijective %d, ring seeds %d, laplacian %s; GT points: %s\n",
              ro.k_start, ro.k_end, ro.k_step, ro.commutativity, ro.orthogonal, ro.bijective, ro.ring_seeds, laplacian_kind_name(laplacian),
              max_pairs > 0 ? std::to_string(max_pairs).c_str() : "all");
  std::printf("dataset | pair | split | before ×100 | after ×100 | points ×100 | <0.25 before | after | refine s | match s\n");
  std::map<std::string, Stats> stats;
  std::map<std::string, std::vector<std::vector<double>>> curves;  // dataset → per pair the after curve
  std::vector<double> thresholds;
  for (const Pair& p : pairs) {
    const bool tune = tuned_on(p);
    if (split == "tune" && !tune) continue;
    if (split == "report" && tune) continue;
    if (!only_dataset.empty() && p.dataset != only_dataset) continue;
    const std::string dir = data + "/" + p.dir + "/";
    const Mesh S = read_mesh_file(dir + p.a + ".off"), T = read_mesh_file(dir + p.b + ".off");
    const std::string key = maps_dir + "/" + p.dir + "_" + p.a + "_" + p.b;
    std::vector<int> f, g;
    double match_seconds = 0;
    if (exists(key + ".s2t") && exists(key + ".t2s")) {
      f = read_map(key + ".s2t", static_cast<int>(S.V.rows()), static_cast<int>(T.V.rows()));
      g = read_map(key + ".t2s", static_cast<int>(T.V.rows()), static_cast<int>(S.V.rows()));
    } else {
      MatchOptions mo;
      mo.refine = false;
      mo.laplacian = laplacian;
      const auto t0 = clk::now();
      Matcher m(S, T, mo);
      const MatchResult& r = m.run();
      match_seconds = std::chrono::duration<double>(clk::now() - t0).count();
      f = r.source_to_target, g = r.target_to_source;
      write_map(key + ".t2s", g);
      write_map(key + ".s2t", f);
    }
    const auto t1 = clk::now();
    const Mesh US = unit_copy(S), UT = unit_copy(T);
    LaplacianOptions lo;
    lo.kind = laplacian;
    SpectrumOptions so;
    so.tolerance = tolerance;
    const SpectralShape ss = spectral_shape(US, ro.k_end, so, lo), st = spectral_shape(UT, ro.k_end, so, lo);
    const double spectra_seconds = std::chrono::duration<double>(clk::now() - t1).count();
    const MapRefinementResult rr = refine_maps(US, ss, UT, st, f, g, ro);
    const double refine_seconds = std::chrono::duration<double>(clk::now() - t1).count();
    Correspondences gt;
    if (p.identity) gt = identity_correspondences(static_cast<int>(S.V.rows()), static_cast<int>(T.V.rows()));
    else
      gt = correspondences_from_ids(read_vertex_ids(dir + "corres/" + p.a + ".vts", static_cast<int>(S.V.rows())),
                                    read_vertex_ids(dir + "corres/" + p.b + ".vts", static_cast<int>(T.V.rows())));
    MapEvaluationOptions eo;
    eo.max_pairs = max_pairs;
    const MapEvaluation eb = evaluate_map(T, f, gt, eo), ea = evaluate_map(T, rr.source_to_target, gt, eo);
    const MapEvaluation ep = evaluate_point_map(T, rr.source_to_target_points, gt, eo);
    thresholds = ep.thresholds;
    std::printf("%s | %s %s→%s | %s | %.2f | %.2f | %.2f | %.3f | %.3f | %.2f (spectra %.2f) | %.1f\n", p.dataset.c_str(), p.dir.c_str(), p.a.c_str(), p.b.c_str(),
                tune ? "tuned on" : "held out", 100 * eb.mean, 100 * ea.mean, 100 * ep.mean, eb.fraction_below_025, ep.fraction_below_025, refine_seconds,
                spectra_seconds, match_seconds);
    std::fflush(stdout);
    for (const std::string& k : {p.dataset + " (" + (tune ? "tuned on" : "held out") + ")", p.dataset + " (all)"}) {
      Stats& s = stats[k];
      s.before.push_back(eb.mean), s.after.push_back(ea.mean), s.points.push_back(ep.mean);
      s.f_before.push_back(eb.fraction_below_025), s.f_after.push_back(ep.fraction_below_025);
      s.seconds.push_back(refine_seconds);
    }
    curves[p.dataset].push_back(ep.fraction_below);
  }
  std::ostringstream md;
  md << "| dataset | pairs | mean error ×100 before | after (vertices) | after (points) | <0.25 before | after (points) | refine s |\n"
        "|---|---|---|---|---|---|---|---|\n";
  char buf[256];
  for (const auto& [k, s] : stats) {
    std::snprintf(buf, sizeof buf, "| %s | %zu | %.2f | %.2f | %.2f | %.3f | %.3f | %.2f |\n", k.c_str(), s.before.size(), 100 * mean(s.before),
                  100 * mean(s.after), 100 * mean(s.points), mean(s.f_before), mean(s.f_after), mean(s.seconds));
    md << buf;
  }
  md << "\nCumulative curve (after, points): fraction of ground-truth points with error ≤ threshold (×√area)\n\n| dataset |";
  for (std::size_t i = 0; i < thresholds.size(); i += 5) {
    std::snprintf(buf, sizeof buf, " %.2f |", thresholds[i]);
    md << buf;
  }
  md << "\n|---|";
  for (std::size_t i = 0; i < thresholds.size(); i += 5) md << "---|";
  md << "\n";
  for (const auto& [d, cs] : curves) {
    md << "| " << d << " |";
    for (std::size_t i = 0; i < thresholds.size(); i += 5) {
      double m = 0;
      for (const auto& c : cs) m += c[i];
      std::snprintf(buf, sizeof buf, " %.3f |", m / static_cast<double>(cs.size()));
      md << buf;
    }
    md << "\n";
  }
  std::printf("\n%s", md.str().c_str());
  std::ofstream(out + "/refinement.md") << md.str();
  return 0;
}
