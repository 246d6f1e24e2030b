// The automatic matcher benchmark (thesis ch. 7.1; issue "automatic matcher" item 6), native.
//
//   meshmatch_bench_match [--quick] [--list-pairs] [--group 0|1|2|3|4] [--points N [--normals]] [--finalists N] [--prune-ratio R] [--cost-ratio R] [--oriented-ratio R] [--one-feature-set] [--pmf] [--laplacian cotan|intrinsic] [--qam-compare] [--swap-compare] [--truth-distortion] [--finalist-maps] [--finalist-table FILE] [--dataset NAME] [--out DIR] [--data DIR]
//
// --qam-compare: each pair's feature QAM (the matcher's inputs, MatchResult::qam_*) is solved
// again with and without the look-ahead cut (IsometryQamOptions::look_ahead; the baseline is
// the plain search, in the same run): nodes, seconds, their ratio, and whether the k best
// matchings are the same; a sum over the pairs at the end (stdout only).
// --swap-compare: each pair is also matched with the roles swapped (the target as the source;
// the matcher is not symmetric: 10 source features against 18 target candidates), and that
// run's target → source map is evaluated as a source → target map. Printed (stdout only): both
// fractions, both maps' exact two-way isometric distortion (40 random vertices per side), and
// per dataset the forward, swapped, "lower two-way distortion", "lower forward distortion" and
// better-of-the-two means. --dataset NAME: only that dataset's pairs (TOSCA, FAUST, SCAPE, SHREC'07).
// --finalist-maps: every finalist's final map (MatchOptions::keep_finalist_maps) is evaluated
// like the chosen one; printed per finalist: its rank, the final scores the rules see (two-way
// distortion, two-way curvature agreement, cycle error, orientation) and its fraction under
// 0.25; per dataset the chosen maps' mean against the best finalist's (oracle) (stdout only).
// --finalist-table FILE (implies --finalist-maps): one tab-separated row per finalist of every
// pair, appended to FILE: the scores the finalist rules see (early and final), its fraction
// under 0.25 (and with the flip allowed) and whether it was chosen; the input of
// bench/experiments/finalist_replay (replays choose_finalist under other policies).
// --oriented-ratio R: MatchOptions::finalist_oriented_distortion_ratio (default 1.5; 1.1, the
// plain guard's ratio, turns the wider guard off: the rule before 18 Dec).
// --one-feature-set: MatchOptions::second_neighbourhood = 0 (one run, the matcher before 18 Dec).
// --laplacian cotan|intrinsic: MatchOptions::laplacian (default cotan, the measured choice; intrinsic: the
// intrinsic Delaunay operator for the spectra and heat fields, bench/README "Robust operators").
// --pmf: MatchOptions::pmf = true (the Product Manifold Filter grows each chosen hypothesis to
// pmf_samples matches before the alignment; off by default).
// With two runs each pair prints the runs' scores and which one was kept (stdout), and the
// summary counts the pairs whose second (denser) feature set was kept.
// --truth-distortion: the exact isometric distortion of the ground-truth map and of the
// matcher's map on the same 60 evenly spaced ground-truth source vertices (mean
// |d_S(x, y)/√A_S − d_T(f x, f y)/√A_T|), over all their pairs and over the near ones only
// (d_S < 0.15·√A_S); per dataset the means and on how many pairs the matcher's map is the more
// isometric one (stdout only). Where a map that is partly wrong is more isometric than the
// truth, no intrinsic selection or refinement can prefer the truth.
// Pairs in five groups (summaries per group): tuned on, held out, fresh, fresh 2, fresh 3 (see Pair::group);
// --group runs one of them. --finalists N, --prune-ratio R, --cost-ratio R: MatchOptions::
// finalists, finalist_prune_ratio and verify_cost_ratio (defaults 6, 1.5 and 2; finalists 1 and
// prune ratio inf turn those off); the symmetric flips' finalist_flip_prune_ratio is the larger
// of R and its default 2.
//
// Every pair runs `Matcher` with default options (no user input) and is evaluated in the
// protocol of Kim, Lipman & Funkhouser 2011: geodesic distance on the target between the
// mapped and the true point, divided by √area, over (up to 400 evenly spaced) ground-truth
// points; "<0.25" is the fraction under 0.25. "flip allowed" takes, per pair, the better of
// the ground truth and its left/right-symmetric version (the .sym.vts files; SCAPE and
// SHREC'07 have none). Target geodesics are exact (window propagation): the heat method is off
// by 5–10 % of the diameter on some TOSCA 5k remeshes (victoria1: mean error 11 of 130, max 86)
// and turned correct maps into apparent failures.
// --points N: the source is a point cloud instead, N points sampled uniformly on the source
// mesh's surface (surface_sampling.h, seed 1; N = 0: the source mesh's vertices without its
// faces), meshed by the matcher (point_cloud_mesh.h). A ground-truth pair (source vertex v,
// target vertex w) becomes (the sample nearest to v, w), so the error includes the sampling
// offset (about half the sample spacing, ~0.01·√area at 5000 points). Written to
// DIR/match_accuracy_points.md. With --normals the cloud carries normals, as a scanner's would:
// each sample its triangle's (N = 0: the area-weighted vertex normals), so point_cloud_mesh
// uses them instead of estimating them (DIR/match_accuracy_points_normals.md).
// Prints a markdown table (also written to DIR/match_accuracy.md, default bench/out) with the
// per-stage seconds, and per dataset the mean fraction; the targets of the issue are
// TOSCA ≥ 0.99, SCAPE ≥ 0.93, SHREC'07 ≥ 0.81 (Blended Intrinsic Maps: 0.992 / 0.925 / 0.801).
#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <sys/stat.h>
#include <vector>

#include <meshmatch/geodesic/exact_geodesic.h>
#include <meshmatch/maps/map_evaluation.h>
#include <meshmatch/matcher/matcher.h>
#include <meshmatch/mesh/mesh_report.h>
#include <meshmatch/io/mesh_io.h>
#include <meshmatch/matcher/shape_qap.h>
#include <meshmatch/mesh/surface_sampling.h>

using namespace meshmatch;
using clk = std::chrono::steady_clock;

namespace {
struct Pair {
  std::string dataset, dir, a, b;
  bool identity;  // same vertex order (SCAPE, TOSCA hires); else corres/<a>.vts ↔ corres/<b>.vts
  // 0: the defaults of MatchOptions were tuned on it; 1: held out when they were set (11 Dec),
  // but looked at since (13 Dec: the orientation filter and symmetric flips were designed on
  // centaur0 → 2 and cat0 → 2); 2: fresh, added 13 Dec 14:15 and first run with the code it
  // reported on then (looked at since: the orientation constraints and the selection by
  // curvature were set on groups 0–2 on 13 Dec 16:30); 3: fresh, added 13 Dec 16:50 (the
  // finalists' rule was set on groups 0–3 on 16 Dec); 4: fresh, added 16 Dec 20:40.
  int group = 0;
};
bool exists(const std::string& p) { return std::ifstream(p).good(); }

// --swap-compare: exact isometric distortion of a pair of maps (f: S → T, g: T → S), mean
// |d_S(x, y)/√A_S − d_T(f x, f y)/√A_T| over 40 random source vertices (seed 7), and the same
// for g over 40 random target vertices; both returned (forward, backward).
struct ExactDistortion {
  const Mesh& S;
  const Mesh& T;
  ExactGeodesicSolver es, et;
  std::vector<int> xs, ys;
  std::vector<Eigen::VectorXd> ds, dt;
  double as, at;
  ExactDistortion(const Mesh& s, const Mesh& t) : S(s), T(t), es(s), et(t) {
    std::mt19937 rng(7);
    for (int i = 0; i < 40; ++i) {
      xs.push_back(static_cast<int>(rng() % S.V.rows()));
      ys.push_back(static_cast<int>(rng() % T.V.rows()));
    }
    for (int x : xs) ds.push_back(es.distances({x}));
    for (int y : ys) dt.push_back(et.distances({y}));
    as = std::sqrt(mesh_report(S).area);
    at = std::sqrt(mesh_report(T).area);
  }
  std::pair<double, double> operator()(const std::vector<int>& f, const std::vector<int>& g) {
    double fw = 0, bw = 0;
    const std::size_t n = xs.size();
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::VectorXd q = et.distances({f[static_cast<std::size_t>(xs[i])]});
      for (std::size_t j = 0; j < n; ++j)
        if (j != i) fw += std::abs(ds[i](xs[j]) / as - q(f[static_cast<std::size_t>(xs[j])]) / at);
    }
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::VectorXd q = es.distances({g[static_cast<std::size_t>(ys[i])]});
      for (std::size_t j = 0; j < n; ++j)
        if (j != i) bw += std::abs(dt[i](ys[j]) / at - q(g[static_cast<std::size_t>(ys[j])]) / as);
    }
    return {fw / static_cast<double>(n * (n - 1)), bw / static_cast<double>(n * (n - 1))};
  }
};
// --truth-distortion: the ground truth's and a map's distortion on the same source vertices.
struct TruthDistortion {
  double truth_all = 0, map_all = 0, truth_near = 0, map_near = 0;
};
TruthDistortion truth_distortion(const Mesh& S, const Mesh& T, const Correspondences& gt, const std::vector<int>& f) {
  const ExactGeodesicSolver es(S), et(T);
  const double as = std::sqrt(mesh_report(S).area), at = std::sqrt(mesh_report(T).area);
  const std::size_t n = std::min<std::size_t>(60, gt.size());
  std::vector<int> xs, ys, fs;
  for (std::size_t i = 0; i < n; ++i) {
    const auto& c = gt[i * gt.size() / n];
    xs.push_back(c.first), ys.push_back(c.second), fs.push_back(f[static_cast<std::size_t>(c.first)]);
  }
  std::vector<Eigen::VectorXd> ds, dy, df;
  for (std::size_t i = 0; i < n; ++i) {
    ds.push_back(es.distances({xs[i]}) / as);
    dy.push_back(et.distances({ys[i]}) / at);
    df.push_back(et.distances({fs[i]}) / at);
  }
  TruthDistortion r;
  int all = 0, near = 0;
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < n; ++j) {
      if (i == j) continue;
      const double d = ds[i](xs[j]), et_ = std::abs(d - dy[i](ys[j])), em = std::abs(d - df[i](fs[j]));
      r.truth_all += et_, r.map_all += em, ++all;
      if (d < 0.15) r.truth_near += et_, r.map_near += em, ++near;
    }
  r.truth_all /= std::max(all, 1), r.map_all /= std::max(all, 1);
  r.truth_near /= std::max(near, 1), r.map_near /= std::max(near, 1);
  return r;
}
}  // namespace

int main(int argc, char** argv) {
  std::string data = "../shared/data", out = "bench/out";  // run from the repository root
  bool quick = false;
  int only_group = -1;
  bool list_pairs = false;  // print "DIR A B" per pair (after --group / --dataset / --quick) and stop
  int points = -1;  // ≥ 0: point-cloud sources (see --points)
  bool normals = false;
  bool qam_compare = false;  // --qam-compare: each pair's feature QAM with and without the look-ahead cut
  bool swap_compare = false;  // --swap-compare: the matcher with source and target swapped, too
  bool truth_dist = false;    // --truth-distortion: the ground truth's distortion beside the map's
  bool finalist_maps = false; // --finalist-maps: every finalist's final map evaluated
  std::string finalist_table;  // --finalist-table FILE
  double oriented_ratio = MatchOptions{}.finalist_oriented_distortion_ratio;  // --oriented-ratio R
  bool one_feature_set = false;  // --one-feature-set: no second run
  bool pmf = false;              // --pmf: MatchOptions::pmf on
  LaplacianKind laplacian = MatchOptions{}.laplacian;  // --laplacian cotan|intrinsic
  int second_kept = 0, second_ran = 0;
  std::string only_dataset;   // --dataset NAME: only that dataset's pairs
  int finalists = MatchOptions{}.finalists;  // --finalists N (1: off)
  double prune = MatchOptions{}.finalist_prune_ratio;  // --prune-ratio R (inf: off)
  double cost_ratio = MatchOptions{}.verify_cost_ratio;  // --cost-ratio R
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--quick")) quick = true;
    else if (!std::strcmp(argv[i], "--list-pairs")) list_pairs = true;
    else if (!std::strcmp(argv[i], "--group") && i + 1 < argc) only_group = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--points") && i + 1 < argc) points = std::max(0, std::atoi(argv[++i]));
    else if (!std::strcmp(argv[i], "--normals")) normals = true;
    else if (!std::strcmp(argv[i], "--qam-compare")) qam_compare = true;
    else if (!std::strcmp(argv[i], "--swap-compare")) swap_compare = true;
    else if (!std::strcmp(argv[i], "--truth-distortion")) truth_dist = true;
    else if (!std::strcmp(argv[i], "--finalist-maps")) finalist_maps = true;
    else if (!std::strcmp(argv[i], "--finalist-table") && i + 1 < argc) finalist_table = argv[++i], finalist_maps = true;
    else if (!std::strcmp(argv[i], "--oriented-ratio") && i + 1 < argc) oriented_ratio = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--one-feature-set")) one_feature_set = true;
    else if (!std::strcmp(argv[i], "--pmf")) pmf = true;
    else if (!std::strcmp(argv[i], "--laplacian") && i + 1 < argc) laplacian = laplacian_kind_from_name(argv[++i]);
    else if (!std::strcmp(argv[i], "--dataset") && i + 1 < argc) only_dataset = argv[++i];
    else if (!std::strcmp(argv[i], "--finalists") && i + 1 < argc) finalists = std::max(1, std::atoi(argv[++i]));
    else if (!std::strcmp(argv[i], "--prune-ratio") && i + 1 < argc) prune = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--cost-ratio") && i + 1 < argc) cost_ratio = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--out") && i + 1 < argc) out = argv[++i];
    else if (!std::strcmp(argv[i], "--data") && i + 1 < argc) data = argv[++i];
    else {
      std::fprintf(stderr, "usage: meshmatch_bench_match [--quick] [--list-pairs] [--group 0|1|2|3|4] [--points N [--normals]] [--finalists N] [--prune-ratio R] [--cost-ratio R] [--oriented-ratio R] [--one-feature-set] [--pmf] [--laplacian cotan|intrinsic] [--qam-compare] [--swap-compare] [--truth-distortion] [--finalist-maps] [--finalist-table FILE] [--dataset NAME] [--out DIR] [--data DIR]\n");
      return 2;
    }
  }
  std::vector<Pair> pairs = {
      {"TOSCA", "tosca_5k_bcicp", "cat0", "cat1", false},       {"TOSCA", "tosca_5k_bcicp", "cat0", "cat3", false},
      {"TOSCA", "tosca_5k_bcicp", "centaur0", "centaur1", false}, {"TOSCA", "tosca_5k_bcicp", "horse0", "horse5", false},
      {"TOSCA", "tosca_5k_bcicp", "wolf0", "wolf1", false},     {"TOSCA", "tosca_5k_bcicp", "michael0", "michael1", false},
      {"TOSCA", "tosca_5k_bcicp", "victoria0", "victoria1", false},
      {"FAUST", "faust_5k_bcicp", "tr_reg_000", "tr_reg_011", false}, {"FAUST", "faust_5k_bcicp", "tr_reg_020", "tr_reg_032", false},
      {"SCAPE", "scape", "mesh000", "mesh001", true},           {"SCAPE", "scape", "mesh000", "mesh004", true},
      {"SHREC'07", "shrec07_watertight", "381", "382", false},  {"SHREC'07", "shrec07_watertight", "381", "385", false},
      {"SHREC'07", "shrec07_watertight", "241", "242", false},
      {"TOSCA", "tosca_hires", "cat0", "cat1", true},           {"TOSCA", "tosca_hires", "horse0", "horse5", true},
      // Held out (group 1): not looked at while the defaults were set on 11 Dec.
      {"TOSCA", "tosca_5k_bcicp", "cat0", "cat2", false, true},  {"TOSCA", "tosca_5k_bcicp", "centaur0", "centaur2", false, true},
      {"TOSCA", "tosca_5k_bcicp", "horse0", "horse6", false, true}, {"TOSCA", "tosca_5k_bcicp", "michael0", "michael2", false, true},
      {"TOSCA", "tosca_5k_bcicp", "victoria0", "victoria2", false, true},
      {"FAUST", "faust_5k_bcicp", "tr_reg_000", "tr_reg_021", false, true}, {"FAUST", "faust_5k_bcicp", "tr_reg_010", "tr_reg_033", false, true},
      {"SCAPE", "scape", "mesh000", "mesh002", true, true},     {"SCAPE", "scape", "mesh000", "mesh005", true, true},
      {"SHREC'07", "shrec07_watertight", "383", "386", false, true}, {"SHREC'07", "shrec07_watertight", "243", "245", false, true},
      // Fresh (group 2).
      {"TOSCA", "tosca_5k_bcicp", "cat0", "cat4", false, 2},    {"TOSCA", "tosca_5k_bcicp", "michael0", "michael3", false, 2},
      {"TOSCA", "tosca_5k_bcicp", "cat1", "cat2", false, 2},    {"TOSCA", "tosca_5k_bcicp", "victoria1", "victoria2", false, 2},
      {"TOSCA", "tosca_5k_bcicp", "centaur1", "centaur2", false, 2},
      {"FAUST", "faust_5k_bcicp", "tr_reg_001", "tr_reg_042", false, 2}, {"FAUST", "faust_5k_bcicp", "tr_reg_003", "tr_reg_023", false, 2},
      {"SCAPE", "scape", "mesh000", "mesh003", true, 2},         {"SCAPE", "scape", "mesh000", "mesh006", true, 2},
      {"SHREC'07", "shrec07_watertight", "384", "387", false, 2}, {"SHREC'07", "shrec07_watertight", "244", "247", false, 2},
      // Fresh (group 3): first run with the orientation constraints and the selection by
      // curvature, after those were set on the 38 pairs above (13 Dec).
      {"TOSCA", "tosca_5k_bcicp", "michael1", "michael2", false, 3}, {"TOSCA", "tosca_5k_bcicp", "michael2", "michael3", false, 3},
      {"TOSCA", "tosca_5k_bcicp", "cat2", "cat3", false, 3},    {"TOSCA", "tosca_5k_bcicp", "horse5", "horse6", false, 3},
      {"FAUST", "faust_5k_bcicp", "tr_reg_002", "tr_reg_013", false, 3}, {"FAUST", "faust_5k_bcicp", "tr_reg_012", "tr_reg_031", false, 3},
      {"SCAPE", "scape", "mesh001", "mesh002", true, 3},         {"SCAPE", "scape", "mesh003", "mesh005", true, 3},
      {"SHREC'07", "shrec07_watertight", "246", "248", false, 3}, {"SHREC'07", "shrec07_watertight", "382", "388", false, 3},
      // Fresh (group 4): added 16 Dec 20:40, after the finalists' rule was set on the 48 pairs
      // above, and first run with it.
      {"TOSCA", "tosca_5k_bcicp", "cat1", "cat3", false, 4},    {"TOSCA", "tosca_5k_bcicp", "cat2", "cat4", false, 4},
      {"TOSCA", "tosca_5k_bcicp", "cat3", "cat4", false, 4},    {"TOSCA", "tosca_5k_bcicp", "michael1", "michael3", false, 4},
      {"FAUST", "faust_5k_bcicp", "tr_reg_022", "tr_reg_030", false, 4}, {"FAUST", "faust_5k_bcicp", "tr_reg_040", "tr_reg_043", false, 4},
      {"FAUST", "faust_5k_bcicp", "tr_reg_041", "tr_reg_001", false, 4},
      {"SCAPE", "scape", "mesh002", "mesh004", true, 4},         {"SCAPE", "scape", "mesh004", "mesh006", true, 4},
      {"SCAPE", "scape", "mesh001", "mesh005", true, 4},
      {"SHREC'07", "shrec07_watertight", "385", "387", false, 4}, {"SHREC'07", "shrec07_watertight", "383", "388", false, 4},
      {"SHREC'07", "shrec07_watertight", "242", "246", false, 4}, {"SHREC'07", "shrec07_watertight", "241", "248", false, 4},
  };
  if (quick) pairs = {pairs[2], pairs[7], pairs[9], pairs[12]};
  if (!only_dataset.empty()) pairs.erase(std::remove_if(pairs.begin(), pairs.end(), [&](const Pair& p) { return p.dataset != only_dataset; }), pairs.end());
  if (only_group >= 0) pairs.erase(std::remove_if(pairs.begin(), pairs.end(), [&](const Pair& p) { return p.group != only_group; }), pairs.end());
  if (list_pairs) {  // (bench/compare_maps.sh: the same pairs through two CLIs)
    for (const Pair& p : pairs) std::printf("%s %s %s\n", p.dir.c_str(), p.a.c_str(), p.b.c_str());
    return 0;
  }
  if (!exists(data + "/tosca_5k_bcicp/cat0.off")) {
    std::fprintf(stderr, "meshmatch_bench_match: %s has no shared data\n", data.c_str());
    return 1;
  }
  std::ostringstream md;
  if (points >= 0)
    md << "Sources are point clouds: " << (points > 0 ? std::to_string(points) + " points sampled on the source surface" : std::string("the source vertices without faces"))
       << (normals ? ", with their surface normals" : "") << ".\n\n";
  if (pmf) md << "With the Product Manifold Filter (MatchOptions::pmf).\n\n";
  md << "| dataset | pair | vertices | <0.25 | <0.25 flip allowed | mean error | QAM certified | chosen / solutions | prepare | features | qap | pmf | align | total s |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  std::map<std::string, std::vector<double>> plain, flip;
  double qam_sec[2] = {0, 0}, qam_nodes[2] = {0, 0};
  // --swap-compare, per dataset: forward, swapped, the lower two-way distortion, the lower
  // forward distortion, the better of the two (oracle); fractions under 0.25.
  std::map<std::string, std::vector<std::vector<double>>> swap_stats;
  double swap_seconds[2] = {0, 0};
  // --finalist-maps, per dataset: per pair {chosen, best finalist} fractions under 0.25.
  std::map<std::string, std::vector<std::pair<double, double>>> finalist_stats;
  // --truth-distortion, per dataset: per pair {truth all, map all, truth near, map near, fraction}.
  std::map<std::string, std::vector<std::vector<double>>> truth_stats;
  int qam_same = 0, qam_budget = 0, qam_budget_cut = 0;
  std::printf("%s", md.str().c_str());
  for (const Pair& p : pairs) {
    const std::string dir = data + "/" + p.dir + "/";
    const Mesh S = read_mesh_file(dir + p.a + ".off"), T = read_mesh_file(dir + p.b + ".off");
    Mesh cloud;  // --points: the source as a point cloud
    SurfaceSamples samples;
    if (points > 0) {
      samples = sample_surface(S, points, 1);
      cloud.V = samples.points;
      if (normals) cloud.N = samples.normals;
    } else if (points == 0) {
      cloud.V = S.V;
      if (normals) {
        cloud.N = Vertices::Zero(S.V.rows(), 3);
        for (Eigen::Index f = 0; f < S.F.rows(); ++f) {
          const Eigen::RowVector3d a = S.V.row(S.F(f, 0)), b = S.V.row(S.F(f, 1)), c = S.V.row(S.F(f, 2));
          for (int k = 0; k < 3; ++k) cloud.N.row(S.F(f, k)) += (b - a).cross(c - a);
        }
      }
    }
    const auto t0 = clk::now();
    MatchOptions mo;
    mo.finalists = finalists;
    mo.finalist_prune_ratio = prune;
    mo.finalist_flip_prune_ratio = std::max(prune, MatchOptions{}.finalist_flip_prune_ratio);
    mo.verify_cost_ratio = cost_ratio;
    mo.finalist_oriented_distortion_ratio = oriented_ratio;
    mo.keep_finalist_maps = finalist_maps;
    if (one_feature_set) mo.second_neighbourhood = 0;
    if (pmf) mo.pmf = true;
    mo.laplacian = laplacian;
    Matcher m(points >= 0 ? cloud : S, T, mo);
    const MatchResult& r = m.run();
    const double total = std::chrono::duration<double>(clk::now() - t0).count();
    const int ns = static_cast<int>(S.V.rows()), nt = static_cast<int>(T.V.rows());
    const int ncloud = points > 0 ? points : ns;
    std::vector<Correspondences> gts;
    if (p.identity) {
      gts.push_back(identity_correspondences(ns, nt));
    } else {
      const std::vector<int> s = read_vertex_ids(dir + "corres/" + p.a + ".vts", ns);
      gts.push_back(correspondences_from_ids(s, read_vertex_ids(dir + "corres/" + p.b + ".vts", nt)));
      if (exists(dir + "corres/" + p.b + ".sym.vts")) gts.push_back(correspondences_from_ids(s, read_vertex_ids(dir + "corres/" + p.b + ".sym.vts", nt)));
    }
    if (points > 0) {  // source vertex → its nearest sample
      for (Correspondences& gt : gts) {
        std::vector<int> sv;
        for (const auto& pr : gt) sv.push_back(pr.first);
        const std::vector<int> near = nearest_samples(samples, S, sv);
        for (std::size_t i = 0; i < gt.size(); ++i) gt[i].first = near[i];
      }
    }
    MapEvaluationOptions eo;
    eo.method = FieldMethod::Exact;
    eo.max_pairs = nt > 15000 ? 150 : 400;  // exact fields cost ~0.7 s each at 28k vertices
    const std::vector<std::vector<int>> maps(gts.size(), r.source_to_target);
    const std::vector<MapEvaluation> ev = evaluate_maps(T, maps, gts, eo);
    const double f = ev[0].fraction_below_025;
    const double fs = ev.size() > 1 ? std::max(f, ev[1].fraction_below_025) : f;
    const double mean = ev.size() > 1 && ev[1].fraction_below_025 > f ? ev[1].mean : ev[0].mean;
    for (const std::string& key : {p.dataset + (p.group == 4 ? " (fresh 3)" : p.group == 3 ? " (fresh 2)" : p.group == 2 ? " (fresh)" : p.group == 1 ? " (held out)" : " (tuned on)"), p.dataset + " (all)"}) {
      plain[key].push_back(f);
      flip[key].push_back(fs);
    }
    // "chosen / solutions": the index used, of the k QAM hypotheses plus any symmetric flips
    // ("f": the chosen one is a flip, MatchSolution::flipped_from).
    const bool flipped = r.solutions[static_cast<std::size_t>(r.chosen)].flipped_from >= 0;
    char line[512];
    std::snprintf(line, sizeof line, "| %s | %s/%s → %s | %d / %d | %.3f | %.3f | %.3f | %s | %d%s / %zu | %.2f | %.2f | %.2f | %.2f | %.2f | %.2f |\n",
                  p.dataset.c_str(), p.dir.c_str(), p.a.c_str(), p.b.c_str(), ncloud, nt, f, fs, mean, r.qap_certified ? "yes" : "no", r.chosen,
                  flipped ? "f" : "", r.solutions.size(), r.seconds[0], r.seconds[1], r.seconds[2], r.seconds[3], r.seconds[4], total);
    md << line;
    std::printf("%s", line);
    if (r.feature_sets.size() == 2) {  // (stdout only) the two runs (MatchOptions::second_neighbourhood)
      ++second_ran;
      second_kept += r.feature_set == 1;
      std::printf("    feature sets:");
      for (std::size_t k = 0; k < 2; ++k) {
        const FeatureSetRun& f = r.feature_sets[k];
        std::printf(" %s%.2f: solution %d distortion %.4f curvature %.3f orientation %+.2f %.1f s;", static_cast<int>(k) == r.feature_set ? "*" : "",
                    f.neighbourhood, f.chosen, f.distortion, f.curvature, f.orientation, f.seconds);
      }
      std::printf("\n");
    }
    if (!r.final_cycle.empty()) {  // (stdout only) the finalists: solution, cycle error, curvature agreement
      std::printf("    finalists:");
      for (std::size_t q = 0; q < r.final_cycle.size(); ++q)
        if (std::isfinite(r.final_cycle[q]))
          std::printf(" %zu%s cycle %.4f (aligned %.4f) curv %.3f orient %+.2f;", q, static_cast<int>(q) == r.chosen ? "*" : "", r.final_cycle[q], r.early_cycle[q], r.final_curvature[q],
                      r.final_orientation[q]);
        else if (std::isfinite(r.early_cycle[q]))
          std::printf(" %zu stopped aligned: cycle %.4f orient %+.2f;", q, r.early_cycle[q], r.early_orientation[q]);
      std::printf(" fields %d (shared %d)\n", r.finalist_fields, r.finalist_fields_shared);
    }
    if (qam_compare) {
      // The pair's feature QAM solved again with and without the look-ahead cut
      // (IsometryQamOptions::look_ahead): nodes, seconds, and whether the k best agree.
      IsometryQamOptions qo;
      qo.pairs = r.qam_pairs;
      qo.k_best = r.qam_k_best;
      qo.sigma = r.qam_sigma;
      IsometryQamResult res[2];
      double sec[2];
      for (int plain_search = 0; plain_search < 2; ++plain_search) {
        qo.look_ahead = plain_search == 0;
        const auto tq = clk::now();
        res[plain_search] = isometry_qam(r.qam_source_distances, r.qam_target_distances, qo);
        sec[plain_search] = std::chrono::duration<double>(clk::now() - tq).count();
      }
      bool same = res[0].best.size() == res[1].best.size() && res[0].complete == res[1].complete;
      for (std::size_t i = 0; same && i < res[0].best.size(); ++i) same = res[0].best[i].pairs == res[1].best[i].pairs && res[0].best[i].cost == res[1].best[i].cost;
      std::printf("    qam %d of %d → %d: look-ahead %lld nodes %.3f s%s; plain %lld nodes %.3f s%s; time ratio %.3f; same k best: %s\n", qo.pairs,
                  static_cast<int>(r.qam_source_distances.rows()), static_cast<int>(r.qam_target_distances.rows()), res[0].nodes, sec[0],
                  res[0].complete ? "" : " (budget hit)", res[1].nodes, sec[1], res[1].complete ? "" : " (budget hit)", sec[0] / sec[1],
                  res[0].complete && res[1].complete ? (same ? "yes" : "NO") : "n/a (a budget was hit)");
      qam_sec[0] += sec[0], qam_sec[1] += sec[1];
      qam_nodes[0] += static_cast<double>(res[0].nodes), qam_nodes[1] += static_cast<double>(res[1].nodes);
      qam_same += same, qam_budget += !res[1].complete, qam_budget_cut += !res[0].complete;
    }
    if (swap_compare && points < 0) {
      // The same pair with the roles swapped (T as the source): its target → source map is a
      // map S → T, evaluated like the forward one; both maps' exact two-way distortion.
      const auto ts = clk::now();
      Matcher back(T, S, mo);
      const MatchResult& rb = back.run();
      const double tb = std::chrono::duration<double>(clk::now() - ts).count();
      const double fb = evaluate_maps(T, {rb.target_to_source}, {gts[0]}, eo)[0].fraction_below_025;
      ExactDistortion dist(S, T);
      const auto d1 = dist(r.source_to_target, r.target_to_source);
      const auto d2 = dist(rb.target_to_source, rb.source_to_target);
      const double two_way = d2.first + d2.second < d1.first + d1.second ? fb : f;
      const double fwd_only = d2.first < d1.first ? fb : f;
      std::printf("    swapped roles: %.3f under 0.25 (forward %.3f) in %.1f s (forward %.1f s); exact distortion forward %.4f + %.4f, swapped %.4f + %.4f\n",
                  fb, f, tb, total, d1.first, d1.second, d2.first, d2.second);
      swap_stats[p.dataset].push_back({f, fb, two_way, fwd_only, std::max(f, fb)});
      swap_seconds[0] += total, swap_seconds[1] += tb;
    }
    if (finalist_maps && !r.finalists.empty()) {
      std::vector<int> ran;
      std::vector<std::vector<int>> fmaps;
      for (int q : r.finalists)
        // (maps of a matched component or simplified copy index other vertices: left out)
        if (r.finalist_source_to_target[static_cast<std::size_t>(q)].size() == r.source_to_target.size()) {
          ran.push_back(q);
          fmaps.push_back(r.finalist_source_to_target[static_cast<std::size_t>(q)]);
        }
      const std::vector<MapEvaluation> fe = evaluate_maps(T, fmaps, std::vector<Correspondences>(fmaps.size(), gts[0]), eo);
      std::vector<MapEvaluation> fe_sym;
      if (gts.size() > 1) fe_sym = evaluate_maps(T, fmaps, std::vector<Correspondences>(fmaps.size(), gts[1]), eo);
      if (!finalist_table.empty()) {
        std::ofstream tab(finalist_table, std::ios::app);
        const auto nan = std::numeric_limits<double>::quiet_NaN();
        for (std::size_t rank = 0; rank < r.finalists.size(); ++rank) {
          const std::size_t q = static_cast<std::size_t>(r.finalists[rank]);
          const auto k = std::find(ran.begin(), ran.end(), r.finalists[rank]) - ran.begin();
          const bool has = k < static_cast<long>(ran.size()) && std::isfinite(r.final_cycle[q]);
          const double fr = has ? fe[static_cast<std::size_t>(k)].fraction_below_025 : nan;
          const double fs = has ? std::max(fr, fe_sym.empty() ? fr : fe_sym[static_cast<std::size_t>(k)].fraction_below_025) : nan;
          char row[1024];
          std::snprintf(row, sizeof row, "%s\t%s\t%s\t%d\t%zu\t%zu\t%d\t%.9g\t%.9g\t%.9g\t%.9g\t%.9g\t%.9g\t%.9g\t%.9g\t%.6f\t%.6f\t%d\n",
                        p.dataset.c_str(), p.a.c_str(), p.b.c_str(), p.group, rank, q, r.solutions[q].flipped_from >= 0 ? 1 : 0,
                        r.early_cycle[q], r.early_orientation[q], r.final_cycle[q], r.final_orientation[q], r.final_distortion[q],
                        r.final_distortion_back[q], r.final_curvature[q], r.final_curvature_back[q], fr, fs, static_cast<int>(q) == r.chosen ? 1 : 0);
          tab << row;
        }
      }
      double best = f;
      for (std::size_t k = 0; k < ran.size(); ++k) {
        const std::size_t q = static_cast<std::size_t>(ran[k]);
        const auto rank = std::find(r.finalists.begin(), r.finalists.end(), ran[k]) - r.finalists.begin();
        std::printf("    finalist %zu%s (rank %ld%s): distortion %.4f curvature %.3f cycle %.4f orientation %+.2f: %.3f under 0.25\n", q,
                    static_cast<int>(q) == r.chosen ? "*" : "", static_cast<long>(rank), r.solutions[q].flipped_from >= 0 ? ", flip" : "",
                    r.final_distortion[q] + r.final_distortion_back[q], r.final_curvature[q] + r.final_curvature_back[q], r.final_cycle[q],
                    r.final_orientation[q], fe[k].fraction_below_025);
        best = std::max(best, fe[k].fraction_below_025);
      }
      finalist_stats[p.dataset].push_back({f, best});
    } else if (finalist_maps) {
      finalist_stats[p.dataset].push_back({f, f});
    }
    if (truth_dist && points < 0) {
      const TruthDistortion td = truth_distortion(S, T, gts[0], r.source_to_target);
      std::printf("    exact distortion on 60 ground-truth points: all pairs truth %.4f, map %.4f; near pairs (< 0.15) truth %.4f, map %.4f\n", td.truth_all,
                  td.map_all, td.truth_near, td.map_near);
      truth_stats[p.dataset].push_back({td.truth_all, td.map_all, td.truth_near, td.map_near, f});
    }
    std::fflush(stdout);
  }
  if (finalist_maps) {
    std::printf("\nfinalists (mean fraction under 0.25): dataset | pairs | chosen | best finalist (oracle)\n");
    for (const auto& [d, v] : finalist_stats) {
      double a = 0, b = 0;
      for (const auto& x : v) a += x.first / static_cast<double>(v.size()), b += x.second / static_cast<double>(v.size());
      std::printf("%s | %zu | %.3f | %.3f\n", d.c_str(), v.size(), a, b);
    }
  }
  if (truth_dist) {
    std::printf("\nexact distortion, ground truth against the matcher's map: dataset | pairs | all pairs: truth, map, map lower on | near pairs: truth, map, map lower on"
                " | pairs under 0.99 with the map lower (all pairs)\n");
    for (const auto& [d, v] : truth_stats) {
      double m[4] = {0, 0, 0, 0};
      int lower_all = 0, lower_near = 0, wrong_lower = 0, wrong = 0;
      for (const auto& x : v) {
        for (int k = 0; k < 4; ++k) m[k] += x[static_cast<std::size_t>(k)] / static_cast<double>(v.size());
        lower_all += x[1] < x[0], lower_near += x[3] < x[2];
        if (x[4] < 0.99) ++wrong, wrong_lower += x[1] < x[0];
      }
      std::printf("%s | %zu | %.4f, %.4f, %d | %.4f, %.4f, %d | %d of %d\n", d.c_str(), v.size(), m[0], m[1], lower_all, m[2], m[3], lower_near, wrong_lower, wrong);
    }
  }
  if (swap_compare) {
    std::printf("\nswapped roles (mean fraction under 0.25): dataset | pairs | forward | swapped | lower two-way distortion | lower forward distortion | better of the two\n");
    for (const auto& [d, v] : swap_stats) {
      double m[5] = {0, 0, 0, 0, 0};
      for (const auto& x : v)
        for (int k = 0; k < 5; ++k) m[k] += x[static_cast<std::size_t>(k)] / static_cast<double>(v.size());
      std::printf("%s | %zu | %.3f | %.3f | %.3f | %.3f | %.3f\n", d.c_str(), v.size(), m[0], m[1], m[2], m[3], m[4]);
    }
    std::printf("match seconds summed: forward %.1f, swapped %.1f\n", swap_seconds[0], swap_seconds[1]);
  }
  if (qam_compare)
    std::printf("\nfeature QAM over %zu pairs: look-ahead %.2f s, %.3g nodes; plain %.2f s, %.3g nodes; time ratio %.3f, node ratio %.4f; "
                "same k best on %d; plain search over budget on %d, look-ahead on %d\n",
                pairs.size(), qam_sec[0], qam_nodes[0], qam_sec[1], qam_nodes[1], qam_sec[0] / qam_sec[1], qam_nodes[0] / qam_nodes[1], qam_same,
                qam_budget, qam_budget_cut);
  md << "\n| dataset | pairs | mean <0.25 | mean <0.25 flip allowed | target |\n|---|---|---|---|---|\n";
  const std::map<std::string, std::string> target = {{"TOSCA", "0.99"}, {"SCAPE", "0.93"}, {"SHREC'07", "0.81"}, {"FAUST", "–"}};
  for (const auto& [d, v] : plain) {
    double a = 0, b = 0;
    for (double x : v) a += x;
    for (double x : flip[d]) b += x;
    char line[256];
    std::snprintf(line, sizeof line, "| %s | %zu | %.3f | %.3f | %s |\n", d.c_str(), v.size(), a / v.size(), b / v.size(), target.at(d.substr(0, d.find(' '))).c_str());
    md << line;
  }
  std::printf("%s", md.str().substr(md.str().find("\n| dataset | pairs")).c_str());
  if (second_ran) std::printf("second feature set kept on %d of %d pairs that ran it\n", second_kept, second_ran);
  mkdir(out.c_str(), 0755);
  std::ofstream(out + (points < 0 ? "/match_accuracy.md" : normals ? "/match_accuracy_points_normals.md" : "/match_accuracy_points.md")) << md.str();
  return 0;
}
