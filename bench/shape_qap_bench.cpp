// Shape-matching QAP benchmark (thesis §6.4.2, Fig. 6.5 / 6.6), native.
//
//   meshmatch_bench_shape_qap [--quick] [--cap S] [--exact-limit S] [--feature-geodesics exact|heat]
//                             [--out DIR] [--data DIR]
//
// For pairs of near-isometric shapes from DATA (TOSCA, SCAPE, FAUST, SHREC'07) and n = 5, 10, 15
// feature points:
//  * unit-area copies of both meshes, heat-method geodesics (GeodesicFieldSolver), 64 landmark
//    fields by farthest-point sampling (landmark_bounds), n feature points per shape
//    (shape_feature_points: extremal average geodesic distance within 1/5 of the diameter, then
//    farthest points, §6.4.2), their pairwise distances from exact polyhedral geodesic fields
//    (point_distances(solver, ·) with FieldMethod::Exact; --feature-geodesics heat: heat fields, as
//    the matcher used before it switched to exact ones) and the isometry QAP of Eq. 6.24, K_{pq,rs} = 1 − exp(−(d_pr − d'_qs)²/σ²) (isometry_qap);
//  * each relaxation (GLB, LIN, FASTBQP, SDP-R3, TIGHT; default options, time-capped): the lower
//    bound c⁻, the best rounded solution c⁺ (LAP projection + 200 randomized roundings, 2-opt), the
//    relative gap (c⁺ − c⁻)/c⁺ (the library's qap_relative_gap), certified?, seconds;
//  * the exact search (solve_qap_exact, LIN root, k_best = 3): optimum c*, proven?, nodes, seconds;
//  * accuracy of the optimal permutation against the ground truth: for each source feature point
//    the nearest ground-truth source point (heat geodesics on the source; 0 for the dense identity
//    ground truth of same-vertex-order pairs), its true image on the target, and the geodesic
//    distance on the (unit-area) target between the true image and the matched target feature
//    point, i.e. the error normalized by √area (Kim et al.); mean over the n points. Where a
//    symmetric ground truth exists (BCICP .sym.vts; the left/right landmark pairs of TOSCA, SCAPE
//    and SHREC'07) the same error against the flipped ground truth decides whether the optimum is
//    the symmetric flip (both measured on the same ground-truth points). "best of 3": the smallest
//    direct error among the 3 best permutations (what a user picking a solution can reach).
// Output: a markdown table (stdout and DIR/shape_qap_fig6_5.md, default bench/out) and an SVG with
// the gap (Fig. 6.5) and the time (Fig. 6.6) per relaxation vs n (DIR/shape_qap_fig6_6.svg).
// --quick: n = 5, 10 on 2 pairs. --cap S: time cap per relaxation solve (default: GLB –, LIN 10 s,
// FASTBQP 30 s, SDP-R3 60 s, TIGHT 60 s; a given S replaces all of them).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>
#include <numeric>
#include <sstream>
#include <string>
#include <sys/stat.h>
#include <vector>

#include <meshmatch/util/error.h>
#include <meshmatch/geodesic/geodesic_bounds.h>
#include <meshmatch/geodesic/geodesic_distance.h>
#include <meshmatch/maps/map_evaluation.h>
#include <meshmatch/io/mesh_io.h>
#include <meshmatch/mesh/mesh_report.h>
#include <meshmatch/qap/qap_relaxation.h>
#include <meshmatch/qap/qap_search.h>
#include <meshmatch/matcher/shape_qap.h>

using namespace meshmatch;
using clk = std::chrono::steady_clock;

namespace {

const QapRelaxation kKinds[] = {QapRelaxation::Glb, QapRelaxation::Lin, QapRelaxation::FastBqp, QapRelaxation::SdpR3,
                                QapRelaxation::Tight};
const char* kLabels[] = {"GLB", "LIN", "FASTBQP", "SDP-R3", "TIGHT"};
const char* kColors[] = {"#7f7f7f", "#1f77b4", "#2ca02c", "#d62728", "#9467bd"};
const double kDefaultCaps[] = {0, 10, 30, 60, 60};

double since(clk::time_point t0) { return std::chrono::duration<double>(clk::now() - t0).count(); }

std::vector<std::string> read_lines(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error(ErrorKind::Io, "cannot open " + path);
  std::vector<std::string> out;
  std::string line;
  while (std::getline(in, line)) out.push_back(line);
  return out;
}

// "<id> 0 0 0" (TOSCA/SCAPE .pid) or "<id> x y z" (SHREC'07 .vts): first column, 0-based.
std::vector<int> read_first_column(const std::string& path) {
  std::vector<int> ids;
  for (const std::string& l : read_lines(path)) {
    std::istringstream ss(l);
    int v;
    if (ss >> v) ids.push_back(v);
  }
  return ids;
}

// .sym.info: "a b" lines (0-based landmark indices of left/right pairs), a blank line, then the
// self-symmetric ones. Returns the landmark permutation k → sym(k).
std::vector<int> read_sym_info(const std::string& path, int count) {
  std::vector<int> s(static_cast<std::size_t>(count));
  std::iota(s.begin(), s.end(), 0);
  for (const std::string& l : read_lines(path)) {
    std::istringstream ss(l);
    int a, b;
    if (ss >> a >> b && a >= 0 && b >= 0 && a < count && b < count) s[static_cast<std::size_t>(a)] = b, s[static_cast<std::size_t>(b)] = a;
  }
  return s;
}

struct PairSpec {
  std::string dataset, label;  // e.g. "TOSCA", "wolf0–wolf1"
  std::string a, b;            // paths relative to DATA
  Correspondences gt;          // direct ground truth (source vertex, target vertex)
  Correspondences sym;         // flipped ground truth (may be empty)
  Correspondences direct_on_sym;  // the direct ground truth on the points of `sym` (for the flip decision)
  bool dense_identity = false;
};

struct Shape {
  Mesh unit;
  std::unique_ptr<GeodesicFieldSolver> solver;        // heat (landmarks, accuracy)
  std::unique_ptr<GeodesicFieldSolver> exact_solver;  // exact (feature-point distances), if asked
  std::unique_ptr<GeodesicBounds> bounds;
  double prepare_seconds = 0;
};

std::unique_ptr<Shape> prepare(const Mesh& m, bool exact_features) {
  const auto t0 = clk::now();
  auto s = std::make_unique<Shape>();
  const double area = mesh_report(m).area;
  if (!(area > 0)) throw Error(ErrorKind::InvalidMesh, "the mesh has no area");
  s->unit = m;
  s->unit.V /= std::sqrt(area);
  s->solver = std::make_unique<GeodesicFieldSolver>(s->unit);
  if (exact_features) {
    GeodesicFieldOptions eo;
    eo.method = FieldMethod::Exact;
    s->exact_solver = std::make_unique<GeodesicFieldSolver>(s->unit, eo);
  }
  LandmarkOptions lo;
  lo.count = std::min(64, static_cast<int>(m.V.rows()));
  lo.seed = 1;
  s->bounds = std::make_unique<GeodesicBounds>(landmark_bounds(*s->solver, lo).bounds);
  s->prepare_seconds = since(t0);
  return s;
}

struct Cell {
  bool ok = false;
  std::string error;
  double lb = 0, ub = 0, gap = 0, seconds = 0;
  bool certified = false, capped = false;
};

struct Row {
  std::string dataset, label;
  int n = 0;
  Cell rel[5];
  // exact search
  bool exact_ok = false;
  std::string exact_error;
  double opt = 0, exact_lb = 0, exact_seconds = 0;
  bool proven = false;
  long long nodes = 0;
  // accuracy
  double err = NAN, err_flip = NAN, err_best3 = NAN, snap = 0;
  std::string flip = "–";
  bool invalid = false;
};

std::string fmt(double v, int prec) {
  if (!std::isfinite(v)) return "–";
  char b[64];
  if (std::fabs(v) < 0.5 * std::pow(10.0, -prec)) v = 0.0;
  std::snprintf(b, sizeof b, "%.*f", prec, v);
  return b;
}

std::string sci(double v) {
  if (!std::isfinite(v)) return "–";
  char b[64];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}

std::string pct(double v) {
  if (!std::isfinite(v)) return "–";
  char b[32];
  if (v <= 0) return "0";
  std::snprintf(b, sizeof b, v < 1e-5 ? "%.0e" : (v < 0.001 ? "%.1e" : (v < 0.1 ? "%.3f" : "%.1f")), 100 * v);
  return b;
}

// Mean over GT pairs (g_s, g_t) nearest to each source feature (by Fs, #V_s × n fields of the
// features) of the target distance between g_t and the matched target feature (Ft, #V_t × n).
double feature_error(const Correspondences& gt, const Eigen::MatrixXd& Fs, const Eigen::MatrixXd& Ft,
                     const std::vector<int>& perm, double* snap) {
  if (gt.empty()) return NAN;
  const int n = static_cast<int>(perm.size());
  double e = 0, sn = 0;
  for (int i = 0; i < n; ++i) {
    std::size_t best = 0;
    double bd = INFINITY;
    for (std::size_t k = 0; k < gt.size(); ++k) {
      const double d = Fs(gt[k].first, i);
      if (d < bd) bd = d, best = k;
    }
    sn += bd;
    e += Ft(gt[best].second, perm[static_cast<std::size_t>(i)]);
  }
  if (snap) *snap = sn / n;
  return e / n;
}

void write_svg(const std::string& path, const std::vector<Row>& rows, const std::vector<int>& ns) {
  // Two panels: relative gap (Fig. 6.5) and seconds (Fig. 6.6) per relaxation (+ exact search) vs n,
  // individual pairs as dots (slightly offset per relaxation), medians as lines; log scale.
  const int PW = 420, PH = 300, left = 60, top = 30, gapx = 70, bottom = 70;
  const int W = left + 2 * PW + gapx + 20, H = top + PH + bottom;
  std::ofstream o(path);
  o << "<svg xmlns='http://www.w3.org/2000/svg' width='" << W << "' height='" << H
    << "' font-family='sans-serif' font-size='11'>\n<rect width='100%' height='100%' fill='white'/>\n";
  struct Panel {
    const char* title;
    double lo, hi;  // log10 range
    bool time;
  } panels[2] = {{"relative gap (c⁺ − c⁻)/c⁺ of Eq. 6.24 QAPs (cf. Fig. 6.5), log", -7, 0, false},
                 {"seconds per solve (cf. Fig. 6.6), log", -3, 2, true}};
  for (int pi = 0; pi < 2; ++pi) {
    const Panel& P = panels[pi];
    const int x0 = left + pi * (PW + gapx);
    auto X = [&](std::size_t ni, int k) { return x0 + (ni + 0.5) * PW / static_cast<double>(ns.size()) + (k - 2.5) * 9; };
    auto Y = [&](double v) {
      const double l = std::log10(std::max(v, std::pow(10.0, P.lo)));
      return top + (P.hi - std::min(P.hi, l)) / (P.hi - P.lo) * PH;
    };
    o << "<text x='" << x0 + PW / 2 << "' y='18' text-anchor='middle'>" << P.title << "</text>\n";
    o << "<rect x='" << x0 << "' y='" << top << "' width='" << PW << "' height='" << PH << "' fill='none' stroke='#999'/>\n";
    for (int e = static_cast<int>(P.lo); e <= static_cast<int>(P.hi); ++e) {
      const double y = Y(std::pow(10.0, e));
      o << "<line x1='" << x0 << "' x2='" << x0 + PW << "' y1='" << y << "' y2='" << y << "' stroke='#eee'/>\n";
      o << "<text x='" << x0 - 4 << "' y='" << y + 4 << "' text-anchor='end'>" << (e == P.lo && !P.time ? "≤1e" : "1e") << e << "</text>\n";
    }
    for (std::size_t ni = 0; ni < ns.size(); ++ni)
      o << "<text x='" << x0 + (ni + 0.5) * PW / ns.size() << "' y='" << top + PH + 16 << "' text-anchor='middle'>n = " << ns[ni] << "</text>\n";
    const int series = P.time ? 6 : 5;
    for (int k = 0; k < series; ++k) {
      const char* color = k < 5 ? kColors[k] : "#000000";
      std::ostringstream line;
      for (std::size_t ni = 0; ni < ns.size(); ++ni) {
        std::vector<double> vals;
        for (const Row& r : rows) {
          if (r.n != ns[ni]) continue;
          double v;
          if (k < 5) {
            if (!r.rel[k].ok) continue;
            v = P.time ? r.rel[k].seconds : r.rel[k].gap;
          } else {
            if (!r.exact_ok) continue;
            v = r.exact_seconds;
          }
          o << "<circle cx='" << X(ni, k) << "' cy='" << Y(v) << "' r='2.2' fill='" << color << "' fill-opacity='0.55'/>\n";
          vals.push_back(v);
        }
        if (!vals.empty()) {
          std::sort(vals.begin(), vals.end());
          const std::size_t h = vals.size() / 2;
          line << X(ni, k) << "," << Y(vals.size() % 2 ? vals[h] : 0.5 * (vals[h - 1] + vals[h])) << " ";
        }
      }
      o << "<polyline fill='none' stroke='" << color << "' stroke-width='1.6' points='" << line.str() << "'/>\n";
    }
  }
  for (int k = 0; k < 6; ++k) {
    o << "<rect x='" << left + 10 + 110 * k << "' y='" << H - 22 << "' width='10' height='10' fill='" << (k < 5 ? kColors[k] : "#000") << "'/>";
    o << "<text x='" << left + 24 + 110 * k << "' y='" << H - 13 << "'>" << (k < 5 ? kLabels[k] : "exact (B&amp;B)") << "</text>\n";
  }
  o << "<text x='" << left << "' y='" << H - 36 << "' fill='#555'>dots: one pair each; lines: median over pairs</text>\n";
  o << "</svg>\n";
}

}  // namespace

int main(int argc, char** argv) {
  bool quick = false, exact_features = true;
  double cap = 0, exact_limit = 120;
  std::string out = "bench/out", data = "../shared/data";
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--quick")) quick = true;
    else if (!std::strcmp(argv[i], "--cap") && i + 1 < argc) cap = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--exact-limit") && i + 1 < argc) exact_limit = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--feature-geodesics") && i + 1 < argc) exact_features = std::strcmp(argv[++i], "heat") != 0;
    else if (!std::strcmp(argv[i], "--out") && i + 1 < argc) out = argv[++i];
    else if (!std::strcmp(argv[i], "--data") && i + 1 < argc) data = argv[++i];
    else {
      std::fprintf(stderr, "usage: meshmatch_bench_shape_qap [--quick] [--cap S] [--exact-limit S] [--feature-geodesics exact|heat] [--out DIR] [--data DIR]\n");
      return 2;
    }
  }
  double caps[5];
  for (int k = 0; k < 5; ++k) caps[k] = cap > 0 ? cap : kDefaultCaps[k];
  mkdir(out.c_str(), 0755);

  // ---- pairs and their ground truth
  std::vector<PairSpec> pairs;
  auto identity_pair = [&](const std::string& ds, const std::string& label, const std::string& a, const std::string& b,
                           const std::string& landmarks, const std::string& sym_info) {
    PairSpec p{ds, label, a, b, {}, {}, {}, true};
    if (!landmarks.empty()) {
      const std::vector<int> L = read_first_column(data + landmarks);
      const std::vector<int> s = read_sym_info(data + sym_info, static_cast<int>(L.size()));
      for (std::size_t k = 0; k < L.size(); ++k) {
        p.sym.emplace_back(L[k], L[static_cast<std::size_t>(s[k])]);
        p.direct_on_sym.emplace_back(L[k], L[k]);
      }
    }
    pairs.push_back(std::move(p));
  };
  auto tosca = [&](const std::string& cls, const std::string& a, const std::string& b) {
    identity_pair("TOSCA", a + "–" + b, "/tosca_hires/" + a + ".off", "/tosca_hires/" + b + ".off",
                  "/tosca_hires/landmarks/" + cls + ".pid", "/tosca_hires/landmarks/" + cls + ".sym.info");
  };
  // SHREC'07: sparse landmark GT (line k ↔ line k), flipped by the class's sym.info.
  auto shrec = [&](const std::string& a, const std::string& b, int cls) {
    PairSpec p{"SHREC'07", a + "–" + b, "/shrec07_watertight/" + a + ".off", "/shrec07_watertight/" + b + ".off", {}, {}, {}, false};
    const std::vector<int> La = read_first_column(data + "/shrec07_watertight/corres/" + a + ".vts");
    const std::vector<int> Lb = read_first_column(data + "/shrec07_watertight/corres/" + b + ".vts");
    const std::vector<int> s = read_sym_info(data + "/shrec07_watertight/corres/class" + std::to_string(cls) + ".sym.info",
                                             static_cast<int>(Lb.size()));
    for (std::size_t k = 0; k < std::min(La.size(), Lb.size()); ++k) {
      p.gt.emplace_back(La[k], Lb[k]);
      p.sym.emplace_back(La[k], Lb[static_cast<std::size_t>(s[k])]);
    }
    p.direct_on_sym = p.gt;
    pairs.push_back(std::move(p));
  };
  // BCICP remeshed TOSCA (1-based .vts, A.vts[k] ↔ B.vts[k]; flipped: A.vts[k] ↔ B.sym.vts[k]).
  auto bcicp = [&](const std::string& dir, const std::string& ds, const std::string& a, const std::string& b) {
    PairSpec p{ds, a + "–" + b + " (5k)", dir + a + ".off", dir + b + ".off", {}, {}, {}, false};
    const Mesh ma = read_mesh_file(data + p.a), mb = read_mesh_file(data + p.b);
    const int na = static_cast<int>(ma.V.rows()), nb = static_cast<int>(mb.V.rows());
    p.gt = correspondences_from_ids(read_vertex_ids(data + dir + "corres/" + a + ".vts", na, 1),
                                    read_vertex_ids(data + dir + "corres/" + b + ".vts", nb, 1));
    p.sym = correspondences_from_ids(read_vertex_ids(data + dir + "corres/" + a + ".vts", na, 1),
                                     read_vertex_ids(data + dir + "corres/" + b + ".sym.vts", nb, 1));
    p.direct_on_sym = p.gt;
    pairs.push_back(std::move(p));
  };
  try {
    tosca("wolf", "wolf0", "wolf1");
    shrec("381", "382", 20);
    tosca("cat", "cat0", "cat1");
    tosca("centaur", "centaur0", "centaur1");
    tosca("horse", "horse0", "horse5");
    bcicp("/tosca_5k_bcicp/", "TOSCA", "horse0", "horse5");
    identity_pair("SCAPE", "mesh000–mesh001", "/scape/mesh000.off", "/scape/mesh001.off", "/scape/landmarks/scape.pid",
                  "/scape/landmarks/scape.sym.info");
    identity_pair("FAUST", "tr_reg_000–tr_reg_012", "/faust_reg_6890/tr_reg_000.off", "/faust_reg_6890/tr_reg_012.off", "", "");
  } catch (const Error& e) {
    std::fprintf(stderr, "cannot read the shared data under %s: %s\n", data.c_str(), e.what());
    return 1;
  }
  if (quick) pairs.resize(2);
  const std::vector<int> ns = quick ? std::vector<int>{5, 10} : std::vector<int>{5, 10, 15};

  std::ostringstream md;
  md << "# Shape-matching QAPs (Eq. 6.24) — cf. thesis Fig. 6.5 / 6.6" << (quick ? " — quick run" : "") << "\n\n"
     << "Native, single thread per solve. Unit-area meshes, heat-method geodesics, 64 landmark fields, n feature points "
     << "per shape (§6.4.2), their distances from " << (exact_features ? "exact" : "heat-method") << " geodesic fields, "
     << "K = 1 − exp(−(d − d')²/σ²). Per relaxation: c⁻ lower bound, c⁺ best rounded solution "
     << "(LAP projection + 200 roundings, 2-opt), gap = (c⁺ − c⁻)/c⁺ in %, ✓ = certified optimal by the relaxation alone, "
     << "`*` = stopped by the time cap (GLB –, LIN " << fmt(caps[1], 0) << " s, FASTBQP " << fmt(caps[2], 0) << " s, SDP-R3 "
     << fmt(caps[3], 0) << " s, TIGHT " << fmt(caps[4], 0) << " s), t in seconds. Exact: branch and bound (LIN root, "
     << "k-best 3, limit " << fmt(exact_limit, 0) << " s): c*, proven?, nodes, seconds. Accuracy of the optimum: mean "
     << "geodesic error (heat method) of the matched target feature points vs the ground-truth images (÷ √area), against the direct "
     << "and the flipped ground truth; flip = the optimum is the symmetric flip (decided on the points that have a "
     << "flipped ground truth); best-of-3 = smallest direct error among the 3 best solutions; GT snap = mean distance "
     << "(÷ √area) from a source feature point to the ground-truth point used for it (0 for a dense identity ground "
     << "truth; SHREC'07 has only 21 landmarks, so its errors include that offset).\n\n";
  std::ostringstream hdr;
  hdr << "## Relaxations (Fig. 6.5: gap, Fig. 6.6: time)\n\n| pair | n | c* |";
  for (const char* l : kLabels) hdr << " " << l << " c⁻ | c⁺ | gap % | t |";
  hdr << "\n|---|---:|---:|";
  for (int k = 0; k < 5; ++k) hdr << "---:|---:|---:|---:|";
  hdr << "\n";
  md << hdr.str();
  std::printf("%s", md.str().c_str());
  std::fflush(stdout);
  std::ostringstream acc;
  acc << "\n## Exact search and accuracy of the optimum\n\n"
      << "| pair | n | c* | proven | nodes | t exact (s) | err | err flip | flip | best-of-3 | GT snap |\n"
      << "|---|---:|---:|---|---:|---:|---:|---:|---|---:|---:|\n";

  std::vector<Row> rows;
  const auto t_all = clk::now();
  int invalid = 0;
  for (const PairSpec& p : pairs) {
    std::unique_ptr<Shape> S, T;
    try {
      S = prepare(read_mesh_file(data + p.a), exact_features);
      T = prepare(read_mesh_file(data + p.b), exact_features);
    } catch (const Error& e) {
      std::fprintf(stderr, "%s: %s (%s)\n", p.label.c_str(), e.what(), e.kind_name());
      continue;
    }
    Correspondences gt = p.gt;
    if (p.dense_identity) gt = identity_correspondences(static_cast<int>(S->unit.V.rows()), static_cast<int>(T->unit.V.rows()));
    for (int n : ns) {
      Row row;
      row.dataset = p.dataset;
      row.label = p.dataset + " " + p.label;
      row.n = n;
      FeaturePointOptions fo;
      fo.count = n;
      const std::vector<int> fs = shape_feature_points(*S->bounds, fo), ft = shape_feature_points(*T->bounds, fo);
      if (static_cast<int>(fs.size()) != n || static_cast<int>(ft.size()) != n) {
        std::fprintf(stderr, "%s n=%d: got %zu / %zu feature points\n", p.label.c_str(), n, fs.size(), ft.size());
        continue;
      }
      const GeodesicFieldSolver& gs = exact_features ? *S->exact_solver : *S->solver;
      const GeodesicFieldSolver& gt_ = exact_features ? *T->exact_solver : *T->solver;
      const QapProblem Q = isometry_qap(point_distances(gs, fs), point_distances(gt_, ft));
      // Exact search first: its optimum validates every relaxation's bounds.
      std::vector<QapCandidate> kbest;
      try {
        QapSearchOptions so;
        so.k_best = 3;
        so.time_limit = exact_limit;
        const QapSearchResult r = solve_qap_exact(Q, so);
        row.exact_ok = true;
        row.opt = r.upper_bound;
        row.exact_lb = r.lower_bound;
        row.proven = r.certified_optimal;
        row.nodes = r.nodes;
        row.exact_seconds = r.seconds;
        kbest = r.k_best;
        if (kbest.empty()) kbest.push_back({r.upper_bound, r.permutation});
      } catch (const Error& e) {
        row.exact_error = e.kind_name();
      }
      for (int k = 0; k < 5; ++k) {
        Cell& c = row.rel[k];
        QapRelaxationOptions o;
        o.kind = kKinds[k];
        if (caps[k] > 0) o.time_limit = caps[k];
        try {
          const QapRelaxationResult r = solve_qap_relaxation(Q, o);
          c.ok = true;
          c.lb = r.lower_bound;
          c.ub = r.upper_bound;
          c.gap = r.gap;
          c.seconds = r.seconds;
          c.certified = r.certified_optimal;
          c.capped = kKinds[k] != QapRelaxation::Glb && !r.converged && r.seconds >= o.time_limit;
          const double tol = 1e-9 * std::max(1.0, std::fabs(row.opt));
          if (row.exact_ok && row.proven && (r.lower_bound > row.opt + tol || r.upper_bound < row.opt - tol)) {
            std::fprintf(stderr, "INVALID BOUND %s n=%d %s: lb %.12g ub %.12g opt %.12g\n", row.label.c_str(), n, kLabels[k],
                         r.lower_bound, r.upper_bound, row.opt);
            row.invalid = true;
            ++invalid;
          }
        } catch (const Error& e) {
          c.error = e.kind_name();
        }
      }
      // Accuracy of the optimum (and of the 3 best).
      if (!kbest.empty()) {
        const Eigen::MatrixXd Fs = S->solver->fields(fs), Ft = T->solver->fields(ft);
        row.err = feature_error(gt, Fs, Ft, kbest[0].permutation, &row.snap);
        double best = INFINITY;
        for (const QapCandidate& c : kbest) best = std::min(best, feature_error(gt, Fs, Ft, c.permutation, nullptr));
        row.err_best3 = best;
        if (!p.sym.empty()) {
          row.err_flip = feature_error(p.sym, Fs, Ft, kbest[0].permutation, nullptr);
          const double direct_same_points = feature_error(p.direct_on_sym, Fs, Ft, kbest[0].permutation, nullptr);
          row.flip = row.err_flip < direct_same_points ? "yes" : "no";
        }
      }
      std::ostringstream line;
      line << "| " << row.label << " | " << n << " | " << (row.exact_ok ? sci(row.opt) : row.exact_error) << " |";
      for (int k = 0; k < 5; ++k) {
        const Cell& c = row.rel[k];
        if (c.ok)
          line << " " << sci(c.lb) << (c.capped ? "*" : "") << " | " << sci(c.ub) << " | " << pct(c.gap) << (c.certified ? " ✓" : "")
               << " | " << fmt(c.seconds, 2) << " |";
        else
          line << " " << c.error << " | | | |";
      }
      line << "\n";
      md << line.str();
      std::printf("%s", line.str().c_str());
      std::fflush(stdout);
      acc << "| " << row.label << " | " << n << " | " << (row.exact_ok ? sci(row.opt) : row.exact_error) << " | "
          << (row.exact_ok ? (row.proven ? "yes" : "**no**") : "") << " | " << row.nodes << " | " << fmt(row.exact_seconds, 2) << " | "
          << fmt(row.err, 3) << " | " << fmt(row.err_flip, 3) << " | " << row.flip << " | " << fmt(row.err_best3, 3) << " | "
          << fmt(row.snap, 3) << " |\n";
      rows.push_back(row);
    }
  }
  const double total = since(t_all);
  md << acc.str();
  std::printf("%s", acc.str().c_str());

  // ---- summary per n and relaxation, targets
  std::ostringstream sm;
  sm << "\nTotal " << fmt(total, 0) << " s (including geodesics and landmark fields).\n\n## Summary\n\n"
     << "| n | pairs | relaxation | mean gap % | max gap % | certified by the relaxation | c⁺ = c* | capped | mean t (s) | max t (s) |\n"
     << "|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|\n";
  for (int n : ns) {
    for (int k = 0; k < 5; ++k) {
      double gs = 0, gm = 0, ts = 0, tm = 0;
      int cnt = 0, cert = 0, hit = 0, capped = 0;
      for (const Row& r : rows) {
        if (r.n != n || !r.rel[k].ok) continue;
        const Cell& c = r.rel[k];
        gs += c.gap, gm = std::max(gm, c.gap), ts += c.seconds, tm = std::max(tm, c.seconds);
        cert += c.certified, capped += c.capped, ++cnt;
        hit += r.exact_ok && c.ub <= r.opt + 1e-12 * std::max(1.0, std::fabs(r.opt));
      }
      if (!cnt) continue;
      sm << "| " << n << " | " << cnt << " | " << kLabels[k] << " | " << pct(gs / cnt) << " | " << pct(gm) << " | " << cert << "/"
         << cnt << " | " << hit << "/" << cnt << " | " << capped << " | " << fmt(ts / cnt, 2) << " | " << fmt(tm, 2) << " |\n";
    }
    double ts = 0, tm = 0, es = 0, ef = 0, eb = 0;
    long long nm = 0;
    int cnt = 0, proven = 0, flips = 0, fc = 0, ec = 0;
    for (const Row& r : rows) {
      if (r.n != n || !r.exact_ok) continue;
      ts += r.exact_seconds, tm = std::max(tm, r.exact_seconds), nm = std::max(nm, r.nodes);
      proven += r.proven, ++cnt;
      if (std::isfinite(r.err)) es += r.err, ef += std::min(r.err, std::isfinite(r.err_flip) ? r.err_flip : r.err), eb += r.err_best3, ++ec;
      if (r.flip != "–") flips += r.flip == "yes", ++fc;
    }
    if (cnt)
      sm << "| " << n << " | " << cnt << " | exact (B&B, k = 3) | | | proven " << proven << "/" << cnt << " | | max nodes " << nm
         << " | " << fmt(ts / cnt, 2) << " | " << fmt(tm, 2) << " |\n";
    if (ec)
      sm << "| " << n << " | " << ec << " | accuracy of the optimum | err " << fmt(es / ec, 3) << " | up to flip "
         << fmt(ef / ec, 3) << " | flips " << flips << "/" << fc << " | best-of-3 " << fmt(eb / ec, 3) << " | | | |\n";
  }
  int proven = 0;
  double lin15 = 0;
  for (const Row& r : rows) {
    proven += r.exact_ok && r.proven;
    if (r.n == 15 && r.rel[1].ok) lin15 = std::max(lin15, r.rel[1].seconds);
  }
  const int exact_rows = static_cast<int>(rows.size());
  sm << "\n## Targets\n\n"
     << "- Shape QAPs with n ≤ 15 certified optimal (exact search): " << proven << "/" << exact_rows << " — "
     << (proven == exact_rows && exact_rows > 0 ? "**met**" : "**MISSED**") << ".\n";
  if (lin15 > 0)
    sm << "- LIN at n = 15 ≤ 2 s: slowest " << fmt(lin15, 2) << " s — " << (lin15 <= 2 ? "**met**" : "**MISSED**") << ".\n";
  else
    sm << "- LIN at n = 15 ≤ 2 s: not measured (no n = 15 in this run).\n";
  sm << "- Bound validity (every relaxation's c⁻ ≤ c* ≤ c⁺ where c* is proven): "
     << (invalid ? std::to_string(invalid) + " VIOLATIONS" : std::string("all valid")) << ".\n";
  md << sm.str();
  std::printf("%s", sm.str().c_str());
  std::ofstream(out + "/shape_qap_fig6_5.md") << md.str();
  write_svg(out + "/shape_qap_fig6_6.svg", rows, ns);
  std::printf("\nwrote %s/shape_qap_fig6_5.md and %s/shape_qap_fig6_6.svg\n", out.c_str(), out.c_str());
  return invalid ? 3 : 0;
}
