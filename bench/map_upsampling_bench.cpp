// Maps between simplified copies carried to the full meshes (core/include/meshmatch/maps/map_upsampling.h), native:
// the matcher's final maps with MatchOptions::upsample_maps on and off (the baseline: each
// removed vertex takes its kept vertex's image), in the same run.
//
//   meshmatch_bench_upsampling [--quick] [--data DIR]
//
// Pairs with a dense identity ground truth (same vertex order):
//   - TOSCA hires cat0 → cat0 (27 894 vertices) matched at max_vertices 5 000: the coarse map is
//     (nearly) the identity, so what is left is the upsampling's own error;
//   - TOSCA hires cat0 → cat1 matched at 5 000: a real pair, where the coarse map's error dominates;
//   - (not with --quick) michael0 (52 565) → michael0 subdivided at its edge midpoints (210 160; its
//     first 52 565 vertices are michael0's) at the default 50 000: the target is simplified 4×.
// Per map: the mean Euclidean distance between the image and the true vertex / √(target area)
// (the maps' errors are a few edge lengths, where Euclidean and geodesic distances agree), the
// fraction of the target's vertices that are an image, and the matcher's seconds. Then the cost
// of upsample_map alone on the 210k mesh (identity map between its simplified copies).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <numeric>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <meshmatch/maps/map_upsampling.h>
#include <meshmatch/matcher/matcher.h>
#include <meshmatch/io/mesh_io.h>
#include <meshmatch/mesh/mesh_report.h>
#include <meshmatch/mesh/mesh_simplify.h>

using namespace meshmatch;
using clk = std::chrono::steady_clock;

namespace {

double seconds_since(clk::time_point t0) { return std::chrono::duration<double>(clk::now() - t0).count(); }

// Every triangle into four at its edge midpoints; the input's vertices come first, in order.
Mesh subdivided(const Mesh& m) {
  std::map<std::pair<int, int>, int> mid;
  std::vector<Eigen::RowVector3d> extra;
  const int n = static_cast<int>(m.V.rows());
  auto midpoint = [&](int a, int b) {
    const std::pair<int, int> key(std::min(a, b), std::max(a, b));
    auto it = mid.find(key);
    if (it != mid.end()) return it->second;
    extra.push_back(0.5 * (m.V.row(a) + m.V.row(b)));
    return mid[key] = n + static_cast<int>(extra.size()) - 1;
  };
  Mesh out;
  out.F.resize(4 * m.F.rows(), 3);
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    const int a = m.F(f, 0), b = m.F(f, 1), c = m.F(f, 2);
    const int ab = midpoint(a, b), bc = midpoint(b, c), ca = midpoint(c, a);
    out.F.row(4 * f) << a, ab, ca;
    out.F.row(4 * f + 1) << ab, b, bc;
    out.F.row(4 * f + 2) << ca, bc, c;
    out.F.row(4 * f + 3) << ab, bc, ca;
  }
  out.V.resize(n + static_cast<Eigen::Index>(extra.size()), 3);
  out.V.topRows(n) = m.V;
  for (std::size_t i = 0; i < extra.size(); ++i) out.V.row(n + static_cast<Eigen::Index>(i)) = extra[i];
  return out;
}

struct MapFigures {
  double error = 0;    // mean |image − truth| / √area over the ground-truth vertices
  double coverage = 0; // distinct images / target vertices
};

MapFigures figures(const std::vector<int>& map, const Mesh& target, int gt_count) {
  MapFigures f;
  const double scale = std::sqrt(mesh_report(target).area);
  for (int i = 0; i < gt_count; ++i) f.error += (target.V.row(map[static_cast<std::size_t>(i)]) - target.V.row(i)).norm();
  f.error /= gt_count * scale;
  f.coverage = static_cast<double>(std::set<int>(map.begin(), map.end()).size()) / static_cast<double>(target.V.rows());
  return f;
}

}  // namespace

int main(int argc, char** argv) {
  bool quick = false;
  std::string data = "../shared/data";
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--quick")) quick = true;
    else if (!std::strcmp(argv[i], "--data") && i + 1 < argc) data = argv[++i];
    else {
      std::fprintf(stderr, "usage: meshmatch_bench_upsampling [--quick] [--data DIR]\n");
      return 2;
    }
  }
  struct Case {
    std::string label;
    Mesh source, target;
    int max_vertices;
  };
  std::vector<Case> cases;
  try {
    const Mesh cat0 = read_mesh_file(data + "/tosca_hires/cat0.off"), cat1 = read_mesh_file(data + "/tosca_hires/cat1.off");
    cases.push_back({"TOSCA hires cat0 → cat0, at 5 000", cat0, cat0, 5000});
    cases.push_back({"TOSCA hires cat0 → cat1, at 5 000", cat0, cat1, 5000});
    if (!quick) {
      const Mesh michael0 = read_mesh_file(data + "/tosca_hires/michael0.off");
      cases.push_back({"michael0 → michael0 subdivided, at 50 000", michael0, subdivided(michael0), 50000});
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cannot read the meshes under %s: %s\n", data.c_str(), e.what());
    return 1;
  }
  std::printf("| pair | vertices | maps | s→t error | t→s error | target hit | source hit | blended s / t | seconds |\n");
  std::printf("|---|---|---|---:|---:|---:|---:|---|---:|\n");
  for (const Case& c : cases) {
    const int gt = static_cast<int>(std::min(c.source.V.rows(), c.target.V.rows()));
    MapFigures base_st{}, base_ts{};
    for (int up = 0; up < 2; ++up) {
      MatchOptions mo;
      mo.max_vertices = c.max_vertices;
      mo.upsample_maps = up == 1;
      const auto t0 = clk::now();
      Matcher m(c.source, c.target, mo);
      const MatchResult r = m.run();
      const double secs = seconds_since(t0);
      const MapFigures st = figures(r.source_to_target, c.target, gt), ts = figures(r.target_to_source, c.source, gt);
      if (!up) base_st = st, base_ts = ts;
      std::printf("| %s | %lld → %lld | %s | %.5f%s | %.5f%s | %.3f | %.3f | %d / %d | %.1f |\n", c.label.c_str(),
                  static_cast<long long>(c.source.V.rows()), static_cast<long long>(c.target.V.rows()),
                  up ? "upsampled" : "piecewise constant (baseline)", st.error,
                  up ? (" (" + std::to_string(st.error / base_st.error).substr(0, 5) + "×)").c_str() : "", ts.error,
                  up ? (" (" + std::to_string(ts.error / base_ts.error).substr(0, 5) + "×)").c_str() : "", st.coverage, ts.coverage,
                  r.source_upsampled, r.target_upsampled, secs);
      std::fflush(stdout);
    }
  }
  // The cost of upsample_map alone on the largest mesh: the identity between its simplified copies.
  const Mesh big = quick ? cases[0].target : cases.back().target;
  const SimplifyResult sr = simplify_mesh(big, quick ? 5000 : 50000);
  std::vector<int> id(static_cast<std::size_t>(sr.mesh.V.rows()));
  std::iota(id.begin(), id.end(), 0);
  for (int threads : {1, 0}) {
    MapUpsamplingOptions uo;
    uo.threads = threads;
    const auto t0 = clk::now();
    const MapUpsamplingResult r = upsample_map(big.V, sr.mesh, sr.from_input, id, big.V, sr.mesh, sr.from_input, uo);
    const double secs = seconds_since(t0);
    int fixed = 0;
    for (std::size_t i = 0; i < r.map.size(); ++i) fixed += r.map[i] == static_cast<int>(i);
    std::printf("upsample_map alone, %lld → %lld vertices simplified, %s: %.3f s; %.4f of the vertices map to themselves\n",
                static_cast<long long>(big.V.rows()), static_cast<long long>(sr.mesh.V.rows()), threads == 1 ? "1 thread" : "all threads",
                secs, static_cast<double>(fixed) / static_cast<double>(r.map.size()));
  }
  return 0;
}
