#include <meshmatch/maps/map_evaluation.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <random>
#include <map>
#include <sstream>

#include <meshmatch/util/error.h>
#include <meshmatch/geodesic/exact_geodesic.h>
#include <meshmatch/mesh/mesh_report.h>
#include <meshmatch/util/parallel.h>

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
    // (a huge or infinite id would not fit the integer it is converted to: found by fuzzing)
    if (!(std::abs(v) <= 1e15)) throw Error(ErrorKind::Parse, path + ":" + std::to_string(lineno) + ": vertex id out of range");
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

namespace {
// Writes `text` to path + ".part-<random>" and renames it onto path (atomic on POSIX).
void write_atomically(const std::string& path, const std::string& text) {
  std::random_device rd;
  const std::string tmp = path + ".part-" + std::to_string(rd());
  {
    std::ofstream out(tmp, std::ios::binary);
    if (!out) throw Error(ErrorKind::Io, "cannot write '" + path + "'");
    out << text;
    out.close();
    if (!out) {
      std::remove(tmp.c_str());
      throw Error(ErrorKind::Io, "cannot write '" + path + "'");
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw Error(ErrorKind::Io, "cannot write '" + path + "'");
  }
}
}  // namespace

void write_map(const std::string& path, const std::vector<int>& map) {
  std::string s;
  for (int v : map) {
    s += std::to_string(v);
    s += '\n';
  }
  write_atomically(path, s);
}

void write_point_map(const std::string& path, const std::vector<SurfacePoint>& map) {
  std::string s;
  char buf[96];
  for (const SurfacePoint& p : map) {
    std::snprintf(buf, sizeof buf, "%d %.9g %.9g %.9g\n", p.face, p.b[0], p.b[1], p.b[2]);
    s += buf;
  }
  write_atomically(path, s);
}

std::vector<SurfacePoint> read_point_map(const std::string& path, int ns, const Mesh& target) {
  std::ifstream in(path);
  if (!in) throw Error(ErrorKind::Io, "cannot read '" + path + "'");
  std::vector<SurfacePoint> out;
  std::string line;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    const std::size_t hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    std::istringstream ls(line);
    long long f;
    if (!(ls >> f)) {
      std::string rest;
      std::istringstream ws(line);
      if (ws >> rest) throw Error(ErrorKind::Parse, path + ":" + std::to_string(lineno) + ": expected 'face b0 b1 b2'");
      continue;  // blank
    }
    SurfacePoint p;
    std::string tok;
    double sum = 0;
    for (int k = 0; k < 3; ++k) {
      if (!(ls >> tok)) throw Error(ErrorKind::Parse, path + ":" + std::to_string(lineno) + ": expected 'face b0 b1 b2'");
      char* end = nullptr;
      p.b[k] = std::strtod(tok.c_str(), &end);
      if (end == tok.c_str() || *end || !std::isfinite(p.b[k]) || p.b[k] < -1e-6)
        throw Error(ErrorKind::Parse, path + ":" + std::to_string(lineno) + ": barycentric coordinates must be finite and >= 0");
      sum += p.b[k];
    }
    if (ls >> tok) throw Error(ErrorKind::Parse, path + ":" + std::to_string(lineno) + ": expected 'face b0 b1 b2', found more");
    if (f < 0 || f >= target.F.rows())
      throw Error(ErrorKind::Parse, path + ":" + std::to_string(lineno) + ": face " + std::to_string(f) + " is out of range (" +
                                        std::to_string(target.F.rows()) + " faces)");
    if (std::abs(sum - 1.0) > 1e-4) throw Error(ErrorKind::Parse, path + ":" + std::to_string(lineno) + ": barycentric coordinates must sum to 1");
    p.face = static_cast<int>(f);
    for (double& b : p.b) b = std::max(0.0, b) / sum;
    out.push_back(p);
  }
  if (static_cast<int>(out.size()) != ns)
    throw Error(ErrorKind::Parse, path + ": a point map needs one line per source vertex (" + std::to_string(ns) + "), found " +
                                      std::to_string(out.size()));
  return out;
}

std::vector<int> nearest_vertices(const Mesh& target, const std::vector<SurfacePoint>& points) {
  std::vector<int> out(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const SurfacePoint& p = points[i];
    if (p.face < 0 || p.face >= target.F.rows()) throw Error(ErrorKind::Usage, "point map: face out of range");
    int k = 0;
    for (int j = 1; j < 3; ++j)
      if (p.b[j] > p.b[k]) k = j;
    out[i] = target.F(p.face, k);
  }
  return out;
}

std::vector<SurfacePoint> vertex_points(const Mesh& target, const std::vector<int>& vertices) {
  const Eigen::Index nv = target.V.rows();
  std::vector<int> face(static_cast<std::size_t>(nv), -1), corner(static_cast<std::size_t>(nv), 0);
  for (Eigen::Index f = target.F.rows() - 1; f >= 0; --f)
    for (int k = 0; k < 3; ++k) face[static_cast<std::size_t>(target.F(f, k))] = static_cast<int>(f), corner[static_cast<std::size_t>(target.F(f, k))] = k;
  std::vector<SurfacePoint> out(vertices.size());
  for (std::size_t i = 0; i < vertices.size(); ++i) {
    const int v = vertices[i];
    if (v < 0 || v >= nv) throw Error(ErrorKind::Usage, "map refers to a target vertex out of range");
    if (face[static_cast<std::size_t>(v)] < 0) throw Error(ErrorKind::InvalidMesh, "target vertex " + std::to_string(v) + " is in no face");
    out[i].face = face[static_cast<std::size_t>(v)];
    out[i].b[0] = out[i].b[1] = out[i].b[2] = 0;
    out[i].b[corner[static_cast<std::size_t>(v)]] = 1;
  }
  return out;
}

namespace {
void summarize(MapEvaluation& e, const MapEvaluationOptions& opt) {
  e.pairs = e.errors.size();
  if (e.errors.empty()) return;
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

Correspondences subsample(const Correspondences& gt, int max_pairs, std::size_t source_count, Eigen::Index target_count) {
  const std::size_t take = max_pairs > 0 ? std::min<std::size_t>(gt.size(), static_cast<std::size_t>(max_pairs)) : gt.size();
  Correspondences used;
  for (std::size_t i = 0; i < take; ++i) {
    const auto& c = gt[take == gt.size() ? i : i * gt.size() / take];
    if (c.first < 0 || c.first >= static_cast<int>(source_count)) throw Error(ErrorKind::Usage, "ground truth refers to a source vertex outside the map");
    if (c.second < 0 || c.second >= target_count) throw Error(ErrorKind::Usage, "ground truth refers to a target vertex out of range");
    used.push_back(c);
  }
  return used;
}

// The local exact evaluation (MapEvaluationOptions::local): per GT pair, the exact distance
// from the mapped point to the true vertex inside a growing geodesic disk.
std::vector<double> local_errors(const Mesh& target, const std::vector<SurfacePoint>& points, const Correspondences& used,
                                 const MapEvaluationOptions& opt) {
  const ExactGeodesicSolver solver(target);
  const double edge = solver.topology().mean_edge_length;
  std::vector<double> err(used.size());
  parallel_for(static_cast<int>(used.size()), opt.threads, [&](int i) {
    const auto& [s, t] = used[static_cast<std::size_t>(i)];
    const SurfacePoint& p = points[static_cast<std::size_t>(s)];
    Eigen::RowVector3d x = Eigen::RowVector3d::Zero();
    for (int k = 0; k < 3; ++k) x += p.b[k] * target.V.row(target.F(p.face, k));
    double r = 1.5 * (x - target.V.row(t)).norm() + 2.0 * edge;
    for (int round = 0;; ++round) {
      const Eigen::VectorXd d = solver.distances_from_point(p, round >= 6 ? std::numeric_limits<double>::infinity() : r);
      if (d[t] <= r || round >= 6) {
        err[static_cast<std::size_t>(i)] = d[t];
        return;
      }
      r *= 3.0;
    }
  });
  return err;
}
}  // namespace

std::vector<MapEvaluation> evaluate_maps(const Mesh& target, const std::vector<std::vector<int>>& maps,
                                         const std::vector<Correspondences>& gts, const MapEvaluationOptions& opt) {
  if (maps.size() != gts.size()) throw Error(ErrorKind::Usage, "one ground truth per map expected");
  const double scale = 1.0 / std::sqrt(mesh_report(target).area);
  std::vector<Correspondences> used(gts.size());
  for (std::size_t m = 0; m < gts.size(); ++m) {
    used[m] = subsample(gts[m], opt.max_pairs, maps[m].size(), target.V.rows());
    for (const auto& c : used[m]) {
      const int mapped = maps[m][static_cast<std::size_t>(c.first)];
      if (mapped < 0 || mapped >= target.V.rows()) throw Error(ErrorKind::Usage, "the map refers to a target vertex out of range");
    }
  }
  std::vector<MapEvaluation> out(gts.size());
  if (opt.method == FieldMethod::Exact && opt.local) {
    for (std::size_t m = 0; m < gts.size(); ++m) {
      out[m].errors = local_errors(target, vertex_points(target, maps[m]), used[m], opt);
      for (double& e : out[m].errors) e *= scale;
      summarize(out[m], opt);
    }
    return out;
  }
  // One target field per distinct true target vertex.
  std::map<int, int> field_of;
  for (const Correspondences& u : used)
    for (const auto& c : u) field_of.emplace(c.second, static_cast<int>(field_of.size()));
  std::vector<int> sources(field_of.size());
  for (const auto& [v, i] : field_of) sources[static_cast<std::size_t>(i)] = v;
  GeodesicFieldOptions fo;
  fo.method = opt.method;
  fo.threads = opt.threads;
  const GeodesicFieldSolver solver(target, fo);
  std::vector<Eigen::VectorXd> fields(sources.size());
  parallel_for(static_cast<int>(sources.size()), opt.threads, [&](int i) { fields[static_cast<std::size_t>(i)] = solver.field({sources[static_cast<std::size_t>(i)]}); });
  for (std::size_t m = 0; m < gts.size(); ++m) {
    for (const auto& [p, q] : used[m]) out[m].errors.push_back(fields[static_cast<std::size_t>(field_of.at(q))][maps[m][static_cast<std::size_t>(p)]] * scale);
    summarize(out[m], opt);
  }
  return out;
}

MapEvaluation evaluate_point_map(const Mesh& target, const std::vector<SurfacePoint>& map, const Correspondences& gt,
                                 const MapEvaluationOptions& opt) {
  const double scale = 1.0 / std::sqrt(mesh_report(target).area);
  const Correspondences used = subsample(gt, opt.max_pairs, map.size(), target.V.rows());
  for (const auto& c : used) {
    const SurfacePoint& p = map[static_cast<std::size_t>(c.first)];
    if (p.face < 0 || p.face >= target.F.rows()) throw Error(ErrorKind::Usage, "the point map refers to a target face out of range");
  }
  MapEvaluation e;
  if (opt.method == FieldMethod::Exact) {
    e.errors = local_errors(target, map, used, opt);
  } else {
    GeodesicFieldOptions fo;
    fo.method = opt.method;
    fo.threads = opt.threads;
    const GeodesicFieldSolver solver(target, fo);
    e.errors.resize(used.size());
    parallel_for(static_cast<int>(used.size()), opt.threads, [&](int i) {
      const auto& [s, t] = used[static_cast<std::size_t>(i)];
      const Eigen::VectorXd d = solver.field({t});
      const SurfacePoint& p = map[static_cast<std::size_t>(s)];
      double v = 0;
      for (int k = 0; k < 3; ++k) v += p.b[k] * d[target.F(p.face, k)];
      e.errors[static_cast<std::size_t>(i)] = v;
    });
  }
  for (double& x : e.errors) x *= scale;
  summarize(e, opt);
  return e;
}

MapEvaluation evaluate_map(const Mesh& target, const std::vector<int>& map, const Correspondences& gt, const MapEvaluationOptions& opt) {
  return evaluate_maps(target, {map}, {gt}, opt).front();
}

}  // namespace meshmatch
