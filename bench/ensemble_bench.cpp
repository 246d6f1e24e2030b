// The ensemble benchmark (issue 33 item 6), native: on shared collections, the ground-truth
// error of the maps from input 0 to every other input, before (the pairwise matcher's maps
// from the hub, input 0, carried through the urshape) and after the compact-shape-space
// optimization, and the three model measures.
//
//   meshmatch_bench_ensemble [--collections a,b,…] [--iterations K] [--regularizer graph|cotan] [--weight W]
//                            [--max-pairs N] [--data DIR] [--out DIR]
//
// Collections (the first mesh is the hub; names in ../shared/data):
//   fourleg   SHREC'07 381–388 (different four-legged animals; sparse landmarks)
//   birds     SHREC'07 241–248 (different birds; landmarks)
//   faust0 … faust4   FAUST 5k, one subject in 4 poses each (tr_reg_0S0 … 0S3)
//   faust     FAUST 5k, all 20 (5 subjects × 4 poses)
//   cats      TOSCA 5k cat0–cat4 (poses)
//   humans    TOSCA 5k michael0–3, victoria0–2 (two people, poses)
//   scape     SCAPE mesh000–006 (one person, poses; identity ground truth)
// Errors: exact geodesic distance on the target between the mapped point (vertex-to-point
// map) and the true vertex, / √area, ×100 (the papers' protocol), over up to --max-pairs
// evenly spaced ground-truth points per map; "<0.25": fraction under 0.25. The ensemble
// defaults (EnsembleOptions) were set on the synthetic ellipsoids of tests/core/ensemble and on
// faust0 only: every other collection is held out. Printed as a markdown table (stdout and
// DIR/ensemble.md).
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include <meshmatch/ensemble/ensemble.h>
#include <meshmatch/io/mesh_io.h>
#include <meshmatch/maps/map_evaluation.h>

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
  return c;
}

struct Scores {
  double mean = 0, under = 0;
};

Scores evaluate(const Collection& c, const std::string& data, const std::vector<Mesh>& in, const EnsembleModel& E, int max_pairs) {
  Scores s;
  const int n = static_cast<int>(in.size());
  MapEvaluationOptions eo;
  eo.max_pairs = max_pairs;
  for (int j = 1; j < n; ++j) {
    Correspondences gt;
    if (c.gt == Collection::Identity) {
      gt = identity_correspondences(static_cast<int>(in[0].V.rows()), static_cast<int>(in[static_cast<std::size_t>(j)].V.rows()));
    } else {
      const int base = c.gt == Collection::Vts1 ? 1 : 0;
      const std::string d = data + "/" + c.dir + "/corres/";
      gt = correspondences_from_ids(read_vertex_ids(d + c.shapes[0] + ".vts", static_cast<int>(in[0].V.rows()), base),
                                    read_vertex_ids(d + c.shapes[static_cast<std::size_t>(j)] + ".vts",
                                                    static_cast<int>(in[static_cast<std::size_t>(j)].V.rows()), base));
    }
    const MapEvaluation m = evaluate_point_map(in[static_cast<std::size_t>(j)], E.map_points[static_cast<std::size_t>(j)], gt, eo);
    s.mean += m.mean / (n - 1);
    s.under += m.fraction_below_025 / (n - 1);
  }
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  std::string data = std::string(MESHMATCH_SOURCE_DIR) + "/../shared/data", out = std::string(MESHMATCH_SOURCE_DIR) + "/bench/out";
  std::string only;
  int iterations = -1, max_pairs = 500;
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
    else if (a == "--out" && i + 1 < argc) out = argv[++i];
    else {
      std::cerr << "usage: meshmatch_bench_ensemble [--collections a,b] [--iterations K] [--max-pairs N] [--data DIR] [--out DIR]\n";
      return 2;
    }
  }
  std::ostringstream md;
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
    EnsembleBuildOptions o;
    o.hub = 0;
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
