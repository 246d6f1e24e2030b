// QAP benchmark (thesis §6.4.1, Fig. 6.2 / 6.3), native.
//
//   meshmatch_bench_qap [--quick] [--cap S] [--no-exact] [--out DIR] [--data DIR]
//
// 1. Relaxations: for every QAPLIB instance with n ≤ 20 (the main QAPLIB set of
//    DATA/qaplib, 55 instances) and each relaxation (GLB, LIN, FASTBQP, SDP-R3, TIGHT): the
//    lower bound c⁻, the best of the rounded solutions c⁺ (LAP projection + 100 randomized
//    roundings, 2-opt), the relative optimality gap (c⁺ − c⁻)/|c*|, the relative error
//    (c⁺ − c*)/|c*| and the time. Each relaxation gets at most --cap seconds per instance
//    (default 10; LIN 5) so that the full run stays near 20 minutes on a 2-core machine;
//    capped solves still report valid bounds (see qap_relaxation.h) but may be weaker than
//    the converged ones. A markdown table goes to stdout and DIR/qap_table.md (default
//    bench/out), the gaps per relaxation to DIR/qap_gaps.svg.
// 2. Targets: LIN and SDP-R3 on every n = 15 instance with their default (uncapped, 60 s)
//    settings — the targets are LIN ≤ 2 s and SDP-R3 ≤ 30 s.
// 3. Exact search (unless --no-exact): branch and bound (LIN root) on every instance with
//    n ≤ 15, time limit 600 s each: proven optimum, nodes, time.
// --quick: three small instances, short caps, exact search on two of them.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <sys/stat.h>
#include <vector>

#include <meshmatch/util/error.h>
#include <meshmatch/qap/qap_relaxation.h>
#include <meshmatch/qap/qap_search.h>
#include <meshmatch/io/qaplib_io.h>

using namespace meshmatch;

namespace {

struct Instance {
  std::string name;
  int n = 0;
  double opt = 0;
};

struct Cell {
  double lb = 0, ub = 0, gap = 0, err = 0, seconds = 0;
  bool certified = false, converged = false;
  bool ok = false;
  std::string error;
};

const QapRelaxation kKinds[] = {QapRelaxation::Glb, QapRelaxation::Lin, QapRelaxation::FastBqp, QapRelaxation::SdpR3,
                                QapRelaxation::Tight};
const char* kLabels[] = {"GLB", "LIN", "FASTBQP", "SDP-R3", "TIGHT"};
const char* kColors[] = {"#7f7f7f", "#1f77b4", "#2ca02c", "#d62728", "#9467bd"};

// optimal_values.tsv: set, name, n, OPT, BKS, ...; the main QAPLIB set, n ≤ max_n, known optimum.
std::vector<Instance> read_instances(const std::string& dir, int max_n) {
  std::vector<Instance> out;
  if (!std::ifstream(dir + "/optimal_values.tsv").good()) return out;
  for (const std::vector<std::string>& c : read_tsv_rows(dir + "/optimal_values.tsv")) {
    if (c.size() < 5 || c[0] != "QAPLIB") continue;
    Instance I;
    I.name = c[1];
    I.n = std::stoi(c[2]);
    if (I.n > max_n) continue;
    const double opt = std::stod(c[3]), bks = std::stod(c[4]);
    if (c.size() > 9 && !c[9].empty()) I.opt = std::stod(c[9]);  // brute force (esc8f: 6)
    else if (opt > 0 || (opt == 0 && bks == 0)) I.opt = opt;
    else continue;
    out.push_back(I);
  }
  std::stable_sort(out.begin(), out.end(), [](const Instance& a, const Instance& b) { return a.n < b.n; });
  return out;
}

double rel(double x, double opt) { return x / std::max(std::fabs(opt), 1.0); }

std::string fmt(double v, int prec = 1) {
  char b[64];
  if (!std::isfinite(v)) return "–";
  if (std::fabs(v) < 0.5 * std::pow(10.0, -prec)) v = 0.0;  // no "-0.0" for bounds like −1e-9
  if (std::fabs(v) >= 1e7) std::snprintf(b, sizeof b, "%.4g", v);
  else std::snprintf(b, sizeof b, "%.*f", prec, v);
  return b;
}

std::string pct(double v) {
  char b[32];
  if (v < 5e-5) return "0";
  std::snprintf(b, sizeof b, v < 0.1 ? "%.2f" : "%.1f", 100 * v);
  return b;
}

void write_svg(const std::string& path, const std::vector<Instance>& inst, const std::vector<std::vector<Cell>>& cells) {
  const int W = std::max(900, 18 * static_cast<int>(inst.size()) + 120), H = 420, left = 60, top = 20, bottom = 110;
  const double lo = -4, hi = 0.5;  // log10 of the relative gap; gaps below 1e-4 are drawn at 1e-4
  const int pw = W - left - 20, ph = H - top - bottom;
  auto X = [&](std::size_t i) { return left + (i + 0.5) * pw / static_cast<double>(inst.size()); };
  auto Y = [&](double g) {
    const double l = std::log10(std::max(g, 1e-4));
    return top + (hi - std::min(hi, l)) / (hi - lo) * ph;
  };
  std::ofstream o(path);
  o << "<svg xmlns='http://www.w3.org/2000/svg' width='" << W << "' height='" << H
    << "' font-family='sans-serif' font-size='11'>\n<rect width='100%' height='100%' fill='white'/>\n";
  o << "<text x='" << W / 2 << "' y='14' text-anchor='middle'>relative optimality gap (c⁺ − c⁻)/|c*| per QAPLIB instance (cf. thesis Fig. 6.2), log scale</text>\n";
  o << "<rect x='" << left << "' y='" << top << "' width='" << pw << "' height='" << ph << "' fill='none' stroke='#999'/>\n";
  for (int e = -4; e <= 0; ++e) {
    const double y = Y(std::pow(10.0, e));
    o << "<line x1='" << left << "' x2='" << left + pw << "' y1='" << y << "' y2='" << y << "' stroke='#eee'/>\n";
    o << "<text x='" << left - 4 << "' y='" << y + 4 << "' text-anchor='end'>" << (e == -4 ? "≤1e-4" : "1e" + std::to_string(e)) << "</text>\n";
  }
  for (std::size_t i = 0; i < inst.size(); ++i)
    o << "<text transform='translate(" << X(i) + 3 << "," << top + ph + 6 << ") rotate(70)'>" << inst[i].name << "</text>\n";
  for (int k = 0; k < 5; ++k) {
    o << "<polyline fill='none' stroke='" << kColors[k] << "' stroke-width='1.2' stroke-opacity='0.6' points='";
    for (std::size_t i = 0; i < inst.size(); ++i)
      if (cells[i][static_cast<std::size_t>(k)].ok) o << X(i) << "," << Y(cells[i][static_cast<std::size_t>(k)].gap) << " ";
    o << "'/>\n";
    for (std::size_t i = 0; i < inst.size(); ++i)
      if (cells[i][static_cast<std::size_t>(k)].ok)
        o << "<circle cx='" << X(i) << "' cy='" << Y(cells[i][static_cast<std::size_t>(k)].gap) << "' r='2.6' fill='" << kColors[k] << "'/>\n";
    o << "<rect x='" << left + 10 + 95 * k << "' y='" << H - 18 << "' width='10' height='10' fill='" << kColors[k] << "'/>";
    o << "<text x='" << left + 24 + 95 * k << "' y='" << H - 9 << "'>" << kLabels[k] << "</text>\n";
  }
  o << "</svg>\n";
}

}  // namespace

int main(int argc, char** argv) {
  bool quick = false, exact = true;
  double cap = 10;
  std::string out = "bench/out", data = "../shared/data";
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--quick")) quick = true;
    else if (!std::strcmp(argv[i], "--no-exact")) exact = false;
    else if (!std::strcmp(argv[i], "--cap") && i + 1 < argc) cap = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--out") && i + 1 < argc) out = argv[++i];
    else if (!std::strcmp(argv[i], "--data") && i + 1 < argc) data = argv[++i];
    else {
      std::fprintf(stderr, "usage: meshmatch_bench_qap [--quick] [--cap S] [--no-exact] [--out DIR] [--data DIR]\n");
      return 2;
    }
  }
  mkdir(out.c_str(), 0755);
  const std::string dir = data + "/qaplib";
  std::vector<Instance> inst = read_instances(dir, 20);
  if (inst.empty()) {
    std::fprintf(stderr, "no QAPLIB instances under %s\n", dir.c_str());
    return 1;
  }
  if (quick) {
    std::vector<Instance> q;
    for (const auto& I : inst)
      if (I.name == "esc8c" || I.name == "nug12" || I.name == "chr12a") q.push_back(I);
    inst = q;
    cap = std::min(cap, 3.0);
  }
  std::ostringstream md;
  md << "# QAP relaxations on QAPLIB (n ≤ 20)" << (quick ? " — quick run" : "") << "\n\n";
  md << "Native, single thread. Per instance and relaxation at most " << fmt(cap, 0) << " s (LIN " << fmt(std::min(cap, 5.0), 0)
     << " s); capped runs report valid but possibly unconverged bounds (`*` = stopped by the cap).\n"
     << "c⁻ lower bound, c⁺ best rounded solution (LAP projection + 100 roundings, 2-opt), c* optimum; "
     << "gap = (c⁺ − c⁻)/|c*|, err = (c⁺ − c*)/|c*| (in %), t in seconds.\n\n";
  md << "| instance | n | c* |";
  for (const char* l : kLabels) md << " " << l << " c⁻ | gap | err | t |";
  md << "\n|---|---:|---:|";
  for (int k = 0; k < 5; ++k) md << "---:|---:|---:|---:|";
  md << "\n";
  std::printf("%s", md.str().c_str());
  std::fflush(stdout);

  std::vector<std::vector<Cell>> cells(inst.size(), std::vector<Cell>(5));
  const auto t_all = std::chrono::steady_clock::now();
  for (std::size_t i = 0; i < inst.size(); ++i) {
    const Instance& I = inst[i];
    const QapProblem P = read_qaplib(dir + "/" + I.name + ".dat");
    std::ostringstream row;
    row << "| " << I.name << " | " << I.n << " | " << fmt(I.opt, 0) << " |";
    for (int k = 0; k < 5; ++k) {
      QapRelaxationOptions o;
      o.kind = kKinds[k];
      o.roundings = 100;
      o.time_limit = kKinds[k] == QapRelaxation::Lin ? std::min(cap, 5.0) : cap;
      Cell& c = cells[i][static_cast<std::size_t>(k)];
      try {
        const QapRelaxationResult r = solve_qap_relaxation(P, o);
        c.ok = true;
        c.lb = r.lower_bound;
        c.ub = r.upper_bound;
        c.seconds = r.seconds;
        c.gap = rel(r.upper_bound - r.lower_bound, I.opt);
        c.err = rel(r.upper_bound - I.opt, I.opt);
        c.certified = r.certified_optimal;
        c.converged = kKinds[k] == QapRelaxation::Glb || r.converged || r.seconds < o.time_limit;
        if (r.lower_bound > I.opt + 1e-6 || r.upper_bound < I.opt - 1e-6)
          std::fprintf(stderr, "INVALID BOUND on %s (%s): %.6f %.6f opt %.6f\n", I.name.c_str(), kLabels[k], r.lower_bound, r.upper_bound, I.opt);
      } catch (const Error& e) {
        c.error = e.kind_name();
      }
      if (c.ok)
        row << " " << fmt(c.lb, 1) << (c.converged ? "" : "*") << " | " << pct(c.gap) << " | " << pct(c.err) << " | " << fmt(c.seconds, 2) << " |";
      else
        row << " " << c.error << " | | | |";
    }
    row << "\n";
    md << row.str();
    std::printf("%s", row.str().c_str());
    std::fflush(stdout);
  }
  const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_all).count();

  // Summary and the pairwise comparison of Fig. 6.3.
  std::ostringstream sm;
  sm << "\nTotal " << fmt(total, 0) << " s.\n\n| relaxation | mean gap % | median gap % | mean err % | certified optimal | stopped by cap | mean t (s) |\n|---|---:|---:|---:|---:|---:|---:|\n";
  for (int k = 0; k < 5; ++k) {
    std::vector<double> g;
    double ge = 0, tt = 0;
    int cert = 0, capped = 0, cnt = 0;
    for (std::size_t i = 0; i < inst.size(); ++i) {
      const Cell& c = cells[i][static_cast<std::size_t>(k)];
      if (!c.ok) continue;
      g.push_back(c.gap);
      ge += c.err;
      tt += c.seconds;
      cert += c.certified;
      capped += !c.converged;
      ++cnt;
    }
    if (!cnt) continue;
    std::vector<double> s = g;
    std::sort(s.begin(), s.end());
    double mg = 0;
    for (double v : g) mg += v;
    sm << "| " << kLabels[k] << " | " << pct(mg / cnt) << " | " << pct(s[s.size() / 2]) << " | " << pct(ge / cnt) << " | " << cert << "/" << cnt
       << " | " << capped << " | " << fmt(tt / cnt, 2) << " |\n";
  }
  sm << "\nFraction of instances where the row relaxation has a smaller gap | error than the column one (cf. Fig. 6.3; ties count half):\n\n| | ";
  for (int k = 1; k < 5; ++k) sm << kLabels[k] << " | ";
  sm << "\n|---|";
  for (int k = 1; k < 5; ++k) sm << "---|";
  sm << "\n";
  for (int a = 1; a < 5; ++a) {
    sm << "| " << kLabels[a] << " | ";
    for (int b = 1; b < 5; ++b) {
      if (a == b) {
        sm << "– | ";
        continue;
      }
      double fg = 0, fe = 0;
      int cnt = 0;
      for (std::size_t i = 0; i < inst.size(); ++i) {
        const Cell& x = cells[i][static_cast<std::size_t>(a)];
        const Cell& y = cells[i][static_cast<std::size_t>(b)];
        if (!x.ok || !y.ok) continue;
        const double tg = 1e-9 * std::max(1.0, std::fabs(inst[i].opt)) / std::max(1.0, std::fabs(inst[i].opt));
        fg += x.gap < y.gap - tg ? 1 : (std::fabs(x.gap - y.gap) <= tg ? 0.5 : 0);
        fe += x.err < y.err - tg ? 1 : (std::fabs(x.err - y.err) <= tg ? 0.5 : 0);
        ++cnt;
      }
      char b2[64];
      std::snprintf(b2, sizeof b2, "%.2f \\| %.2f", cnt ? fg / cnt : 0.0, cnt ? fe / cnt : 0.0);
      sm << b2 << " | ";
    }
    sm << "\n";
  }
  md << sm.str();
  std::printf("%s", sm.str().c_str());
  std::fflush(stdout);

  // Targets: LIN and SDP-R3 with default settings on n = 15.
  std::ostringstream tg;
  tg << "\n## Targets: LIN ≤ 2 s and SDP-R3 ≤ 30 s at n = 15 (default options, 60 s limit)\n\n"
     << "| instance | c* | LIN c⁻ | LIN t (s) | SDP-R3 c⁻ | SDP-R3 t (s) | SDP-R3 certified |\n|---|---:|---:|---:|---:|---:|---|\n";
  std::printf("%s", tg.str().c_str());
  double lin_max = 0, sdp_max = 0;
  for (const Instance& I : inst) {
    if (I.n != 15 && !(quick && I.name == "nug12")) continue;
    const QapProblem P = read_qaplib(dir + "/" + I.name + ".dat");
    QapRelaxationOptions o;
    o.kind = QapRelaxation::Lin;
    const QapRelaxationResult l = solve_qap_relaxation(P, o);
    o.kind = QapRelaxation::SdpR3;
    const QapRelaxationResult s = solve_qap_relaxation(P, o);
    if (I.n == 15) lin_max = std::max(lin_max, l.seconds), sdp_max = std::max(sdp_max, s.seconds);
    std::ostringstream r;
    r << "| " << I.name << " | " << fmt(I.opt, 0) << " | " << fmt(l.lower_bound, 1) << " | " << fmt(l.seconds, 2) << " | "
      << fmt(s.lower_bound, 1) << " | " << fmt(s.seconds, 2) << " | " << (s.certified_optimal ? "yes" : "no") << " |\n";
    tg << r.str();
    std::printf("%s", r.str().c_str());
    std::fflush(stdout);
  }
  if (lin_max > 0) {
    std::ostringstream r;
    r << "\nWorst at n = 15: LIN " << fmt(lin_max, 2) << " s (target 2 s: " << (lin_max <= 2 ? "met" : "MISSED") << "), SDP-R3 "
      << fmt(sdp_max, 2) << " s (target 30 s: " << (sdp_max <= 30 ? "met" : "MISSED") << ").\n";
    tg << r.str();
    std::printf("%s", r.str().c_str());
  }
  md << tg.str();

  if (exact) {
    std::ostringstream ex;
    ex << "\n## Exact search (branch and bound, LIN root, GLB + Hahn–Grant dual ascent in the tree), n ≤ 15\n\n"
       << "| instance | n | c* | found | proven | nodes | root c⁻ | t (s) |\n|---|---:|---:|---:|---|---:|---:|---:|\n";
    std::printf("%s", ex.str().c_str());
    std::vector<Instance> ei;
    if (quick) {
      for (const auto& I : inst)
        if (I.name == "esc8c" || I.name == "nug12") ei.push_back(I);
    } else {
      for (const auto& I : inst)
        if (I.n <= 15) ei.push_back(I);
    }
    int proven = 0;
    double tmax = 0;
    for (const Instance& I : ei) {
      const QapProblem P = read_qaplib(dir + "/" + I.name + ".dat");
      QapSearchOptions so;
      so.root.kind = QapRelaxation::Lin;
      so.time_limit = 600;
      const QapSearchResult r = solve_qap_exact(P, so);
      proven += r.certified_optimal && r.upper_bound == I.opt;
      tmax = std::max(tmax, r.seconds);
      std::ostringstream row;
      row << "| " << I.name << " | " << I.n << " | " << fmt(I.opt, 0) << " | " << fmt(r.upper_bound, 0) << " | "
          << (r.certified_optimal ? "yes" : "no") << " | " << r.nodes << " | " << fmt(r.root_bound, 1) << " | " << fmt(r.seconds, 2) << " |\n";
      ex << row.str();
      std::printf("%s", row.str().c_str());
      std::fflush(stdout);
    }
    std::ostringstream r;
    r << "\n" << proven << "/" << ei.size() << " proven optimal; slowest " << fmt(tmax, 1) << " s.\n";
    ex << r.str();
    std::printf("%s", r.str().c_str());
    md << ex.str();
  }

  std::ofstream(out + "/qap_table.md") << md.str();
  write_svg(out + "/qap_gaps.svg", inst, cells);
  std::printf("\nwrote %s/qap_table.md and %s/qap_gaps.svg\n", out.c_str(), out.c_str());
  return 0;
}
