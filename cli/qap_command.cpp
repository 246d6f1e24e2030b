// meshmatch qap FILE.dat — bounds and solutions of a QAPLIB instance (thesis ch. 6).
//
//   meshmatch qap FILE.dat [--relaxation glb|lin|sdp-r3|fastbqp|tight] [--exact] [--k-best K]
//                          [--time-limit S] [--seed S] [--roundings R]
//
// Prints {"n","lower_bound","upper_bound","permutation","gap","certified_optimal","seconds",
// "iterations", ...}: permutation is 0-based, p[i] = location of facility i, and upper_bound is
// exactly Σ_ij A_ij·B_p(i)p(j) with A, B as read. --exact runs the branch and bound (the
// relaxation is used at its root); --k-best K (implies the search) adds "k_best":[{permutation,
// cost}, ...]. Defaults: lin, time limit 60 s (600 s with --exact / --k-best), seed 1.
#include <cmath>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>

#include "cli_common.h"
#include <meshmatch/qap/qap_problem.h>
#include <meshmatch/qap/qap_relaxation.h>
#include <meshmatch/qap/qap_search.h>
#include <meshmatch/io/qaplib_io.h>

namespace meshmatch::cli {

namespace {

nlohmann::json number(double v) {
  if (std::isfinite(v) && v == std::floor(v) && std::fabs(v) < 9007199254740992.0) return static_cast<long long>(v);
  return v;
}

double parse_seconds(const std::string& s) {
  char* e = nullptr;
  const double v = std::strtod(s.c_str(), &e);
  if (s.empty() || *e || !(v > 0) || !std::isfinite(v) || v > 1e7)
    throw Error(ErrorKind::Usage, "--time-limit must be a positive number of seconds, got '" + s + "'");
  return v;
}

}  // namespace

int cmd_qap(int argc, char** argv) {
  const Args a = parse(argc, argv, {"--relaxation", "--k-best", "--time-limit", "--seed", "--roundings"}, {"--exact"});
  if (a.positional.size() != 1) throw Error(ErrorKind::Usage, "qap expects exactly one FILE.dat argument");
  const QapRelaxation kind = relaxation_from_name(a.options.count("--relaxation") ? a.options.at("--relaxation") : "lin");
  const bool k_given = a.options.count("--k-best") > 0;
  const int k = k_given ? static_cast<int>(parse_int(a.options.at("--k-best"), "--k-best", 1, 100000)) : 1;
  const bool search = a.options.count("--exact") > 0 || k_given;
  const double time_limit = a.options.count("--time-limit") ? parse_seconds(a.options.at("--time-limit")) : (search ? 600.0 : 60.0);
  QapRelaxationOptions ro;
  ro.kind = kind;
  ro.time_limit = time_limit;
  if (a.options.count("--seed")) ro.seed = static_cast<std::uint64_t>(parse_int(a.options.at("--seed"), "--seed", 0, 1LL << 62));
  if (a.options.count("--roundings")) ro.roundings = static_cast<int>(parse_int(a.options.at("--roundings"), "--roundings", 0, 1000000));

  const QapProblem P = read_qaplib(a.positional[0]);
  nlohmann::json j;
  j["n"] = P.n;
  j["relaxation"] = relaxation_name(kind);
  // The contract's fields, shared by the exact search and the relaxation alone.
  auto common = [&](const auto& r) {
    j["lower_bound"] = r.lower_bound;
    j["upper_bound"] = number(r.upper_bound);
    j["permutation"] = r.permutation;
    j["gap"] = r.gap;
    j["certified_optimal"] = r.certified_optimal;
    j["seconds"] = r.seconds;
    j["iterations"] = r.iterations;
  };
  if (search) {
    QapSearchOptions so;
    so.root = ro;
    so.k_best = k;
    so.time_limit = time_limit;
    const QapSearchResult r = solve_qap_exact(P, so);
    common(r);
    j["nodes"] = r.nodes;
    j["complete"] = r.complete;
    j["root_bound"] = r.root_bound;
    if (k_given) {
      nlohmann::json kb = nlohmann::json::array();
      for (const QapCandidate& c : r.k_best) kb.push_back({{"permutation", c.permutation}, {"cost", number(c.cost)}});
      j["k_best"] = kb;
    }
  } else {
    const QapRelaxationResult r = solve_qap_relaxation(P, ro);
    common(r);
    j["converged"] = r.converged;
    j["glb"] = r.glb;
  }
  std::cout << j.dump() << "\n";
  return 0;
}

}  // namespace meshmatch::cli
