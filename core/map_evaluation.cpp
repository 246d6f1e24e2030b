#include "map_evaluation.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include "error.h"
#include "mesh_report.h"
#include "parallel.h"

namespace meshmatch {

std::vector<int> read_vertex_ids(const std::string& path, int n, int base) {
  std::ifstream in(path);
  if (!in) throw Error(ErrorKind::Io, "cannot open '" + path + "'");
  std::vector<long long> raw;
  std::string line;
  bool columns = false;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    const auto hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    std::istringstream ls(line);
    double v;
    if (!(ls >> v)) {
      std::string rest;
      std::istringstream again(line);
      if (again >> rest) throw Error(ErrorKind::Parse, path + ":" + std::to_string(lineno) + ": not a vertex id");
      continue;
    }
    if (v != std::floor(v)) throw Error(ErrorKind::Parse, path + ":" + std::to_string(lineno) + ": vertex id is not an integer");
    double extra;
    if (ls >> extra) columns = true;
    raw.push_back(static_cast<long long>(v));
  }
  if (base < 0) {
    const bool has0 = std::find(raw.begin(), raw.end(), 0LL) != raw.end();
    const bool hasN = std::find(raw.begin(), raw.end(), static_cast<long long>(n)) != raw.end();
    base = has0 ? 0 : hasN ? 1 : columns ? 0 : 1;
  }
  std::vector<int> ids;
  ids.reserve(raw.size());
  for (std::size_t i = 0; i < raw.size(); ++i) {
    const long long v = raw[i] - base;
    if (v < 0 || v >= n)
      throw Error(ErrorKind::Parse, path + ": id " + std::to_string(raw[i]) + " is out of range for " + std::to_string(n) +
                                        " vertices (" + std::to_string(base) + "-based)");
    ids.push_back(static_cast<int>(v));
  }
  return ids;
}

Correspondences correspondences_from_ids(const std::vector<int>& s, const std::vector<int>& t) {
  if (s.size() != t.size())
    throw Error(ErrorKind::Parse, "ground-truth files have different lengths (" + std::to_string(s.size()) + " and " +
                                      std::to_string(t.size()) + " lines)");
  Correspondences c;
  for (std::size_t i = 0; i < s.size(); ++i) c.emplace_back(s[i], t[i]);
  return c;
}

Correspondences identity_correspondences(int a, int b) {
  Correspondences c;
  for (int i = 0; i < std::min(a, b); ++i) c.emplace_back(i, i);
  return c;
}

std::vector<int> read_map(const std::string& path, int ns, int nt) {
  std::vector<int> ids = read_vertex_ids(path, nt, 0);
  if (static_cast<int>(ids.size()) != ns)
    throw Error(ErrorKind::Parse, path + ": a map needs one line per source vertex (" + std::to_string(ns) + "), found " +
                                      std::to_string(ids.size()));
  return ids;
}

void write_map(const std::string& path, const std::vector<int>& map) {
  std::ofstream out(path);
  if (!out) throw Error(ErrorKind::Io, "cannot write '" + path + "'");
  std::string s;
  for (int v : map) {
    s += std::to_string(v);
    s += '\n';
  }
  out << s;
  if (!out) throw Error(ErrorKind::Io, "cannot write '" + path + "'");
}

std::vector<MapEvaluation> evaluate_maps(const Mesh& target, const std::vector<std::vector<int>>& maps,
                                         const std::vector<Correspondences>& gts, const MapEvaluationOptions& opt) {
  if (maps.size() != gts.size()) throw Error(ErrorKind::Usage, "one ground truth per map expected");
  const double scale = 1.0 / std::sqrt(mesh_report(target).area);
  // Subsample the GT pairs, then compute one target field per distinct true target vertex.
  std::vector<Correspondences> used(gts.size());
  std::map<int, int> field_of;
  for (std::size_t m = 0; m < gts.size(); ++m) {
    const Correspondences& gt = gts[m];
    const std::size_t take = opt.max_pairs > 0 ? std::min<std::size_t>(gt.size(), static_cast<std::size_t>(opt.max_pairs)) : gt.size();
    for (std::size_t i = 0; i < take; ++i) {
      const auto& c = gt[take == gt.size() ? i : i * gt.size() / take];
      if (c.first < 0 || c.first >= static_cast<int>(maps[m].size())) throw Error(ErrorKind::Usage, "ground truth refers to a source vertex outside the map");
      if (c.second < 0 || c.second >= target.V.rows()) throw Error(ErrorKind::Usage, "ground truth refers to a target vertex out of range");
      used[m].push_back(c);
      field_of.emplace(c.second, static_cast<int>(field_of.size()));
    }
  }
  std::vector<int> sources(field_of.size());
  for (const auto& [v, i] : field_of) sources[static_cast<std::size_t>(i)] = v;
  GeodesicFieldOptions fo;
  fo.method = opt.method;
  fo.threads = opt.threads;
  const GeodesicFieldSolver solver(target, fo);
  // Only the entries we need: keep per field the distances to the mapped points.
  std::vector<Eigen::VectorXd> fields(sources.size());
  parallel_for(static_cast<int>(sources.size()), opt.threads, [&](int i) { fields[static_cast<std::size_t>(i)] = solver.field({sources[static_cast<std::size_t>(i)]}); });
  std::vector<MapEvaluation> out(gts.size());
  for (std::size_t m = 0; m < gts.size(); ++m) {
    MapEvaluation& e = out[m];
    for (const auto& [p, q] : used[m]) {
      const int mapped = maps[m][static_cast<std::size_t>(p)];
      if (mapped < 0 || mapped >= target.V.rows()) throw Error(ErrorKind::Usage, "the map refers to a target vertex out of range");
      e.errors.push_back(fields[static_cast<std::size_t>(field_of.at(q))][mapped] * scale);
    }
    e.pairs = e.errors.size();
    if (e.errors.empty()) continue;
    std::vector<double> sorted = e.errors;
    std::sort(sorted.begin(), sorted.end());
    double sum = 0;
    for (double x : sorted) sum += x;
    e.mean = sum / static_cast<double>(sorted.size());
    e.median = sorted[sorted.size() / 2];
    e.max = sorted.back();
    for (int s = 0; s < opt.curve_steps; ++s) {
      const double th = opt.curve_max * s / std::max(1, opt.curve_steps - 1);
      e.thresholds.push_back(th);
      e.fraction_below.push_back(static_cast<double>(std::upper_bound(sorted.begin(), sorted.end(), th) - sorted.begin()) /
                                 static_cast<double>(sorted.size()));
    }
    e.fraction_below_025 = static_cast<double>(std::upper_bound(sorted.begin(), sorted.end(), 0.25) - sorted.begin()) /
                           static_cast<double>(sorted.size());
  }
  return out;
}

MapEvaluation evaluate_map(const Mesh& target, const std::vector<int>& map, const Correspondences& gt, const MapEvaluationOptions& opt) {
  return evaluate_maps(target, {map}, {gt}, opt).front();
}

}  // namespace meshmatch
