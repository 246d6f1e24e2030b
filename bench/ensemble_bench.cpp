// The ensemble benchmark (issue 33 item 6), native: on shared collections, the ground-truth
// error of the maps from input 0 to every other input, before (the pairwise matcher's maps
// from the hub, input 0, carried through the urshape) and after the compact-shape-space
// optimization, and the three model measures.
//
//   meshmatch_bench_ensemble [--collections a,b,…] [--iterations K] [--regularizer graph|cotan] [--weight W]
//                            [--max-pairs N] [--data DIR] [--out DIR]
//                            [--sync R [--pair-maps DIR] [--all-pairs] [--one-feature-set] [--neighbours K [--ring-max-vertices N]]
//                             [--keep-within D]]
//
// --sync R: every pair matched (as the ensemble's hub = −1 does), then R rounds of map
// synchronization (map_synchronization.h); the table then compares, from input 0, the direct
// maps and the synchronized ones, each before and after the optimization (given maps).
// --pair-maps DIR: the pairwise maps are read from DIR/<collection>/<a>-<b>.pts where present
// (vertex-to-point, `meshmatch match --out-points`; both directions of each match), else
// matched and written there.
// --all-pairs (with --sync): the error over all N (N − 1) ordered pairs instead of from input 0
// (a larger sample, and every input once a source): the direct and the synchronized maps, each
// before and after the optimization (then between every pair through the urshape, ensemble_map).
// --one-feature-set (with --sync): the pairs matched with the page's fast speed (one feature-set
// run; give another --pair-maps folder than the default matcher's).
// --neighbours K (with --sync): the synchronization sees only the pairs that
// EnsembleBuildOptions::sync_neighbours = K matches (input 0, the hub, to every input; the others
// in a ring, each to its K/2 next ones); the other maps are dropped (in --all-pairs, the
// synchronized maps' column is then nan: those pairs have no map before the optimization).
// --ring-max-vertices N (with --neighbours): the ring's pairs (neither of them input 0) matched
// on simplified copies of at most N vertices, and the synchronization's keep distance raised as
// build_ensemble does (EnsembleBuildOptions::ring_max_vertices; 0, the default here: the ring
// matched like the hub's pairs). Give a --pair-maps folder of its own: its ring pairs differ.
// --graph DIR (with --neighbours): instead of the ring, the pairs listed in DIR/<collection>.graph
// ('a b' per line, input indices) besides the hub's (an experiment on which pairs to match).
// --keep-within D: MapSynchronizationOptions::keep_direct_within (the ensemble's rule raises it
// with --ring-max-vertices).
//
// Collections (the first mesh is the hub; names in ../shared/data):
//   fourleg   SHREC'07 381–388 (different four-legged animals; sparse landmarks)
//   birds     SHREC'07 241–248 (different birds; landmarks)
//   faust0 … faust4   FAUST 5k, one subject in 4 poses each (tr_reg_0S0 … 0S3)
//   faust     FAUST 5k, all 20 (5 subjects × 4 poses)
//   cats      TOSCA 5k cat0–cat4 (poses)
//   humans    TOSCA 5k michael0–3, victoria0–2 (two people, poses)
//   scape     SCAPE mesh000–006 (one person, poses; identity ground truth)
//   noniso    TOSCA non-isometric 5k: two gorillas, three men, four women (different shapes, the
//             hub a gorilla; 900 ground-truth points across classes)
// Errors: exact geodesic distance on the target between the mapped point (vertex-to-point
// map) and the true vertex, / √area, ×100 (the papers' protocol), over up to --max-pairs
// evenly spaced ground-truth points per map; "<0.25": fraction under 0.25. The ensemble
// defaults (EnsembleOptions) were set on the synthetic ellipsoids of tests/core/ensemble and on
// faust0 only: every other collection is held out. Printed as a markdown table (stdout and
// DIR/ensemble.md).
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <fstream>
#include <iostream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <meshmatch/ensemble/ensemble.h>
#include <meshmatch/ensemble/map_synchronization.h>
#include <meshmatch/io/mesh_io.h>
#include <meshmatch/maps/map_evaluation.h>
#include <meshmatch/matcher/matcher.h>

using namespace meshmatch;

namespace {

struct Collection {
  std::string name, dir;
  std::vector<std::string> shapes;
  enum Gt { Vts1, Vts0, Identity } gt;
  bool tuned = false;
};

std::vector<Collection> all_collections() {
  std::vector<Collection> c;
  auto range = [](const char* fmt, int a, int b) {
    std::vector<std::string> v;
    for (int i = a; i <= b; ++i) {
      char buf[64];
      std::snprintf(buf, sizeof buf, fmt, i);
      v.push_back(buf);
    }
    return v;
  };
  c.push_back({"fourleg", "shrec07_watertight", range("%d", 381, 388), Collection::Vts0});
  c.push_back({"birds", "shrec07_watertight", range("%d", 241, 248), Collection::Vts0});
  for (int s = 0; s < 5; ++s) {
    char f[32];
    std::snprintf(f, sizeof f, "tr_reg_0%d%%d", s);
    c.push_back({"faust" + std::to_string(s), "faust_5k_bcicp", range(f, 0, 3), Collection::Vts1, s == 0});
  }
  std::vector<std::string> faust;
  for (int s = 0; s < 5; ++s)
    for (int p = 0; p < 4; ++p) faust.push_back("tr_reg_0" + std::to_string(s) + std::to_string(p));
  c.push_back({"faust", "faust_5k_bcicp", faust, Collection::Vts1});
  c.push_back({"cats", "tosca_5k_bcicp", range("cat%d", 0, 4), Collection::Vts1});
  c.push_back({"humans", "tosca_5k_bcicp", {"michael0", "michael1", "michael2", "michael3", "victoria0", "victoria1", "victoria2"}, Collection::Vts1});
  c.push_back({"scape", "scape", range("mesh%03d", 0, 6), Collection::Identity});
  // (added 25 Dec, after every ensemble default was set: held out entirely)
  c.push_back({"noniso", "tosca_noniso_5k_bcicp",
               {"8_gorilla_01", "8_gorilla_02", "8_man_01", "8_man_02", "8_man_03", "8_woman_01", "8_woman_02", "8_woman_03", "8_woman_04"},
               Collection::Vts1});
  return c;
}

struct Scores {
  double mean = 0, under = 0;
};

Scores evaluate_points(const Collection& c, const std::string& data, const std::vector<Mesh>& in,
                       const std::vector<std::vector<SurfacePoint>>& from0, int max_pairs);

Scores evaluate(const Collection& c, const std::string& data, const std::vector<Mesh>& in, const EnsembleModel& E, int max_pairs) {
  return evaluate_points(c, data, in, E.map_points, max_pairs);
}

// The ground truth from input a to input b.
Correspondences ground_truth(const Collection& c, const std::string& data, const std::vector<Mesh>& in, std::size_t a, std::size_t b) {
  if (c.gt == Collection::Identity) return identity_correspondences(static_cast<int>(in[a].V.rows()), static_cast<int>(in[b].V.rows()));
  const int base = c.gt == Collection::Vts1 ? 1 : 0;
  const std::string d = data + "/" + c.dir + "/corres/";
  return correspondences_from_ids(read_vertex_ids(d + c.shapes[a] + ".vts", static_cast<int>(in[a].V.rows()), base),
                                  read_vertex_ids(d + c.shapes[b] + ".vts", static_cast<int>(in[b].V.rows()), base));
}

// from0[j]: input 0's vertices as points on input j (j ≥ 1).
Scores evaluate_points(const Collection& c, const std::string& data, const std::vector<Mesh>& in,
                       const std::vector<std::vector<SurfacePoint>>& from0, int max_pairs) {
  Scores s;
  const int n = static_cast<int>(in.size());
  MapEvaluationOptions eo;
  eo.max_pairs = max_pairs;
  for (int j = 1; j < n; ++j) {
    const Correspondences gt = ground_truth(c, data, in, 0, static_cast<std::size_t>(j));
    const MapEvaluation m = evaluate_point_map(in[static_cast<std::size_t>(j)], from0[static_cast<std::size_t>(j)], gt, eo);
    s.mean += m.mean / (n - 1);
    s.under += m.fraction_below_025 / (n - 1);
  }
  return s;
}

// Every ordered pair's map (maps[a][b], a ≠ b), not only those from input 0: N (N − 1) pairs.
Scores evaluate_all_pairs(const Collection& c, const std::string& data, const std::vector<Mesh>& in,
                          const std::vector<std::vector<std::vector<SurfacePoint>>>& maps, int max_pairs) {
  Scores s;
  const std::size_t n = in.size();
  MapEvaluationOptions eo;
  eo.max_pairs = max_pairs;
  const double count = static_cast<double>(n * (n - 1));
  for (std::size_t a = 0; a < n; ++a)
    for (std::size_t b = 0; b < n; ++b) {
      if (a == b) continue;
      if (maps[a][b].empty()) {  // not in the graph (--neighbours): no score
        s.mean = std::numeric_limits<double>::quiet_NaN();
        continue;
      }
      const MapEvaluation m = evaluate_point_map(in[b], maps[a][b], ground_truth(c, data, in, a, b), eo);
      s.mean += m.mean / count;
      s.under += m.fraction_below_025 / count;
    }
  return s;
}

bool read_points(const std::string& path, Eigen::Index count, const Mesh& on, std::vector<SurfacePoint>& out) {
  std::ifstream f(path);
  if (!f) return false;
  out.clear();
  SurfacePoint p;
  while (f >> p.face >> p.b[0] >> p.b[1] >> p.b[2]) {
    if (p.face < 0 || p.face >= on.F.rows()) return false;
    out.push_back(p);
  }
  return static_cast<Eigen::Index>(out.size()) == count;
}

void write_points(const std::string& path, const std::vector<SurfacePoint>& pts) {
  std::ofstream f(path);
  f.precision(17);
  for (const SurfacePoint& p : pts) f << p.face << ' ' << p.b[0] << ' ' << p.b[1] << ' ' << p.b[2] << '\n';
}

// Every ordered pair's vertex-to-point map (both directions of each match), cached in dir.
std::vector<std::vector<std::vector<SurfacePoint>>> pair_maps(const Collection& c, const std::vector<Mesh>& in, const std::string& dir,
                                                              double& seconds, const MatchOptions& mo,
                                                              const std::function<MatchOptions(int, int)>& pair_options = {}) {
  const std::size_t n = in.size();
  std::vector<std::vector<std::vector<SurfacePoint>>> P(n, std::vector<std::vector<SurfacePoint>>(n));
  const auto t0 = std::chrono::steady_clock::now();
  for (std::size_t a = 0; a < n; ++a)
    for (std::size_t b = a + 1; b < n; ++b) {
      const std::string ab = dir.empty() ? "" : dir + "/" + c.name + "/" + c.shapes[a] + "-" + c.shapes[b] + ".pts";
      const std::string ba = dir.empty() ? "" : dir + "/" + c.name + "/" + c.shapes[b] + "-" + c.shapes[a] + ".pts";
      if (!dir.empty() && read_points(ab, in[a].V.rows(), in[b], P[a][b]) && read_points(ba, in[b].V.rows(), in[a], P[b][a])) continue;
      Matcher M(in[a], in[b], pair_options ? pair_options(static_cast<int>(a), static_cast<int>(b)) : mo);
      const MatchResult& r = M.run();
      P[a][b] = r.source_to_target_points;
      P[b][a] = r.target_to_source_points;
      if (!dir.empty()) {
        std::filesystem::create_directories(dir + "/" + c.name);
        write_points(ab, P[a][b]);
        write_points(ba, P[b][a]);
      }
    }
  seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return P;
}

}  // namespace

int main(int argc, char** argv) {
  std::string data = std::string(MESHMATCH_SOURCE_DIR) + "/../shared/data", out = std::string(MESHMATCH_SOURCE_DIR) + "/bench/out";
  std::string only;
  int iterations = -1, max_pairs = 500, sync = 0, neighbours = -1;
  double keep_within = -1;
  int ring_max_vertices = 0;
  std::string graph_dir;
  bool all_pairs = false, one_feature_set = false;
  std::string pair_dir;
  EnsembleOptions::Regularizer reg = EnsembleOptions{}.regularizer;
  double weight = -1;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--collections" && i + 1 < argc) only = "," + std::string(argv[++i]) + ",";
    else if (a == "--iterations" && i + 1 < argc) iterations = std::atoi(argv[++i]);
    else if (a == "--max-pairs" && i + 1 < argc) max_pairs = std::atoi(argv[++i]);
    else if (a == "--regularizer" && i + 1 < argc) reg = std::string(argv[++i]) == "cotan" ? EnsembleOptions::Regularizer::Cotan : EnsembleOptions::Regularizer::Graph;
    else if (a == "--weight" && i + 1 < argc) weight = std::atof(argv[++i]);
    else if (a == "--data" && i + 1 < argc) data = argv[++i];
    else if (a == "--sync" && i + 1 < argc) sync = std::atoi(argv[++i]);
    else if (a == "--pair-maps" && i + 1 < argc) pair_dir = argv[++i];
    else if (a == "--all-pairs") all_pairs = true;
    else if (a == "--one-feature-set") one_feature_set = true;
    else if (a == "--neighbours" && i + 1 < argc) neighbours = std::atoi(argv[++i]);
    else if (a == "--keep-within" && i + 1 < argc) keep_within = std::atof(argv[++i]);
    else if (a == "--ring-max-vertices" && i + 1 < argc) ring_max_vertices = std::atoi(argv[++i]);
    else if (a == "--graph" && i + 1 < argc) graph_dir = argv[++i];
    else if (a == "--out" && i + 1 < argc) out = argv[++i];
    else {
      std::cerr << "usage: meshmatch_bench_ensemble [--collections a,b] [--iterations K] [--max-pairs N] [--data DIR] [--out DIR]"
                   " [--sync R [--pair-maps DIR] [--all-pairs] [--one-feature-set] [--neighbours K [--ring-max-vertices N]] [--keep-within D]]\n";
      return 2;
    }
  }
  std::ostringstream md;
  if (sync > 0 && all_pairs) {
    md << "| collection | ordered pairs | direct: mean error ×100 → optimized | <0.25 | synchronized (" << sync
       << " rounds): mean error ×100 → optimized | <0.25 | synchronized and optimized ÷ direct | s sync |\n"
          "|---|---|---|---|---|---|---|---|\n";
  } else if (sync > 0) {
    md << "| collection | split | N | direct: mean error ×100 → optimized | <0.25 | synchronized (" << sync
       << " rounds): mean error ×100 → optimized | <0.25 | changed per round | compactness(d) direct → synchronized, optimized | s match / sync |\n"
          "|---|---|---|---|---|---|---|---|---|---|\n";
  } else
  md << "| collection | split | N | mean error ×100 before → after | <0.25 before → after | compactness(d) before → after | "
        "generalization(d) | specificity(d) | d | s match / optimize |\n|---|---|---|---|---|---|---|---|---|---|\n";
  std::cout << md.str() << std::flush;
  for (const Collection& c : all_collections()) {
    if (!only.empty() && only.find("," + c.name + ",") == std::string::npos) continue;
    std::vector<Mesh> in;
    bool ok = true;
    for (const std::string& s : c.shapes) {
      try {
        in.push_back(read_mesh_file(data + "/" + c.dir + "/" + s + ".off"));
      } catch (const std::exception& e) {
        std::cerr << c.name << ": " << e.what() << " (skipped)\n";
        ok = false;
        break;
      }
    }
    if (!ok) continue;
    if (sync > 0) {
      double match_s = 0;
      MatchOptions mo;
      if (one_feature_set) mo.second_neighbourhood = 0;
      // the graph build_ensemble would match (hub 0; --neighbours), its ring's matches on
      // simplified copies with --ring-max-vertices, and its synchronization options
      EnsembleBuildOptions go;
      go.hub = 0;
      go.sync_neighbours = std::max(0, neighbours);
      go.synchronize.rounds = sync;
      go.ring_max_vertices = neighbours >= 0 ? std::max(0, ring_max_vertices) : 0;
      if (keep_within >= 0) go.synchronize.keep_direct_within = keep_within;
      const auto P = pair_maps(c, in, pair_dir, match_s, mo, [&](int a, int b) { return ensemble_pair_match_options(go, mo, a, b); });
      const std::vector<Mesh> unit = unit_area_inputs(in);
      MapSynchronizationOptions so = neighbours >= 0 ? ensemble_synchronization_options(go) : go.synchronize;
      auto G = P;  // the pairs the synchronization sees (--neighbours: a sparse graph)
      if (neighbours >= 0) {  // only the pairs build_ensemble would match (hub 0)
        std::vector<std::vector<bool>> kept(in.size(), std::vector<bool>(in.size(), false));
        std::vector<std::pair<int, int>> graph = ensemble_match_pairs(static_cast<int>(in.size()), go);
        if (!graph_dir.empty()) {  // the hub's pairs, and instead of the ring the pairs DIR/<collection>.graph lists
          EnsembleBuildOptions hub_only = go;
          hub_only.sync_neighbours = 0;
          graph = ensemble_match_pairs(static_cast<int>(in.size()), hub_only);
          std::ifstream g(graph_dir + "/" + c.name + ".graph");
          if (!g) {
            std::cerr << c.name << ": no " << graph_dir << "/" << c.name << ".graph\n";
            return 2;
          }
          for (int a, b; g >> a >> b;) graph.push_back({a, b});
        }
        for (const auto& [a, b] : graph)
          kept[static_cast<std::size_t>(a)][static_cast<std::size_t>(b)] = kept[static_cast<std::size_t>(b)][static_cast<std::size_t>(a)] = true;
        for (std::size_t a = 0; a < in.size(); ++a)
          for (std::size_t b = 0; b < in.size(); ++b)
            if (!kept[a][b]) G[a][b].clear();
      }
      const auto t1 = std::chrono::steady_clock::now();
      const MapSynchronizationResult S = synchronize_maps(unit, G, so);
      const double sync_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
      std::vector<std::vector<SurfacePoint>> direct = P[0], synced = S.maps[0];
      EnsembleBuildOptions o;
      if (iterations >= 0) o.optimization.iterations = iterations;
      o.optimization.regularizer = reg;
      if (weight >= 0) (reg == EnsembleOptions::Regularizer::Cotan ? o.optimization.cotan_weight : o.optimization.laplacian_weight) = weight;
      o.model.specificity_samples = 1000;
      if (all_pairs) o.model.measures = false;  // not reported there
      const EnsembleModel Ed = build_ensemble(in, o, &direct), Es = build_ensemble(in, o, &synced);
      if (all_pairs) {
        // the optimized ensembles' maps between every pair, through the urshape (ensemble_map)
        auto through_urshape = [&](const EnsembleModel& E) {
          std::vector<std::vector<std::vector<SurfacePoint>>> M(in.size(), std::vector<std::vector<SurfacePoint>>(in.size()));
          const std::vector<Mesh> u = unit_area_inputs(in);
          std::vector<int> vertices;
          for (std::size_t a = 0; a < in.size(); ++a)
            for (std::size_t b = 0; b < in.size(); ++b)
              if (a != b) ensemble_map(E, u, static_cast<int>(a), static_cast<int>(b), M[a][b], vertices);
          return M;
        };
        const Scores pd = evaluate_all_pairs(c, data, in, P, max_pairs), ps = evaluate_all_pairs(c, data, in, S.maps, max_pairs);
        const Scores ed = evaluate_all_pairs(c, data, in, through_urshape(Ed), max_pairs);
        const Scores es = evaluate_all_pairs(c, data, in, through_urshape(Es), max_pairs);
        char row[512];
        std::snprintf(row, sizeof row, "| %s | %zu | %.2f → %.2f | %.3f → %.3f | %.2f → %.2f | %.3f → %.3f | %.2f | %.1f |\n", c.name.c_str(),
                      in.size() * (in.size() - 1), pd.mean * 100, ed.mean * 100, pd.under, ed.under, ps.mean * 100, es.mean * 100,
                      ps.under, es.under, es.mean / pd.mean, sync_s);
        std::cout << row << std::flush;
        md << row;
        continue;
      }
      const Scores d0 = evaluate_points(c, data, in, direct, max_pairs), d1 = evaluate(c, data, in, Ed, max_pairs);
      const Scores s0 = evaluate_points(c, data, in, synced, max_pairs), s1 = evaluate(c, data, in, Es, max_pairs);
      const int dm = std::min<int>(3, static_cast<int>(in.size()) - 2);
      const std::size_t k = static_cast<std::size_t>(std::max(dm, 1) - 1);
      std::string changed;
      for (double x : S.changed) changed += (changed.empty() ? "" : ", ") + std::to_string(x).substr(0, 5);
      char row[768];
      std::snprintf(row, sizeof row, "| %s | %s | %zu | %.2f → %.2f | %.3f → %.3f | %.2f → %.2f | %.3f → %.3f | %s | %.4f → %.4f, %.4f | %.0f / %.1f |\n",
                    c.name.c_str(), c.tuned ? "tuned" : "held out", in.size(), d0.mean * 100, d1.mean * 100, d0.under, d1.under,
                    s0.mean * 100, s1.mean * 100, s0.under, s1.under, changed.c_str(), Ed.initial.compactness[k], Es.initial.compactness[k],
                    Es.model.compactness[k], match_s, sync_s);
      std::cout << row << std::flush;
      md << row;
      continue;
    }
    EnsembleBuildOptions o;
    o.hub = 0;
    o.sync_neighbours = 0;  // the matcher's maps from the hub (the default's consistent maps: --sync 2 --neighbours 4 --ring-max-vertices 2000)
    o.optimize = false;
    o.model.specificity_samples = 1000;
    const EnsembleModel before = build_ensemble(in, o);
    std::vector<std::vector<SurfacePoint>> given = before.initial_points;
    o.optimize = true;
    if (iterations >= 0) o.optimization.iterations = iterations;
    o.optimization.regularizer = reg;
    if (weight >= 0) (reg == EnsembleOptions::Regularizer::Cotan ? o.optimization.cotan_weight : o.optimization.laplacian_weight) = weight;
    const EnsembleModel after = build_ensemble(in, o, &given);
    const Scores s0 = evaluate(c, data, in, before, max_pairs), s1 = evaluate(c, data, in, after, max_pairs);
    const int d = std::min<int>(3, static_cast<int>(in.size()) - 2);  // below n − 1, where compactness is 1 by construction
    const std::size_t k = static_cast<std::size_t>(std::max(d, 1) - 1);
    char row[768];
    std::snprintf(row, sizeof row, "| %s | %s | %zu | %.2f → %.2f | %.3f → %.3f | %.4f → %.4f | %.4f → %.4f | %.4f → %.4f | %d | %.0f / %.1f |\n",
                  c.name.c_str(), c.tuned ? "tuned" : "held out", in.size(), s0.mean * 100, s1.mean * 100, s0.under, s1.under,
                  before.model.compactness[k], after.model.compactness[k], before.model.generalization[k],
                  after.model.generalization[k], before.model.specificity[k], after.model.specificity[k], std::max(d, 1),
                  before.seconds_match, after.seconds_optimize);
    std::cout << row << std::flush;
    md << row;
  }
  std::ofstream(out + "/ensemble.md") << md.str();
  return 0;
}
