// meshmatch ensemble: dense correspondences across a collection by a compact shape space
// (thesis ch. 4.3; core/include/meshmatch/ensemble/ensemble.h), with the shape model.
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli_common.h"
#include <meshmatch/ensemble/ensemble.h>
#include <meshmatch/io/mesh_io.h>
#include <meshmatch/maps/map_evaluation.h>

using nlohmann::json;

namespace meshmatch::cli {

namespace {

bool is_dir(const std::string& p) {
  struct stat st;
  return ::stat(p.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}
bool exists(const std::string& p) {
  struct stat st;
  return ::stat(p.c_str(), &st) == 0;
}
void make_dir(const std::string& p) {
  if (is_dir(p)) return;
  if (::mkdir(p.c_str(), 0755) != 0) throw Error(ErrorKind::Io, "cannot create the folder '" + p + "'");
}
void write_bytes(const std::string& path, const std::string& bytes) {
  std::ofstream f(path, std::ios::binary);
  if (!f) throw Error(ErrorKind::Io, "cannot write '" + path + "'");
  f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!f) throw Error(ErrorKind::Io, "cannot write '" + path + "'");
}
// Removes a staging folder this command made (two levels deep at most).
void remove_tree(const std::string& p) {
  if (p.empty()) return;
  for (const char* sub : {"/maps", "/points"}) {
    for (int j = 0; j < 100000; ++j) {
      const std::string f = p + sub + "/" + std::to_string(j) + ".txt";
      if (!exists(f)) {
        if (j > 0) break;
        continue;
      }
      std::remove(f.c_str());
    }
    ::rmdir((p + sub).c_str());
  }
  std::remove((p + "/model.glb").c_str());
  std::remove((p + "/model.json").c_str());
  ::rmdir(p.c_str());
}

}  // namespace

int cmd_ensemble(int argc, char** argv) {
  const Args a = parse(argc, argv, {"--hub", "--maps", "--modes", "--iterations", "--seed", "--out", "--weld", "--max-vertices"},
                       {"--one-feature-set", "--no-refine"});
  const int n = static_cast<int>(a.positional.size());
  if (n < 3) throw Error(ErrorKind::Usage, "ensemble needs at least 3 meshes (got " + std::to_string(n) + ")");
  if (!a.options.count("--out")) throw Error(ErrorKind::Usage, "--out DIR is required");
  const std::string out = a.options.at("--out");
  if (exists(out) && !is_dir(out)) throw Error(ErrorKind::Usage, "--out '" + out + "' exists and is not a folder");
  EnsembleBuildOptions o;
  if (a.options.count("--hub")) {
    const std::string& h = a.options.at("--hub");
    o.hub = h == "auto" ? -1 : static_cast<int>(parse_int(h, "--hub", 0, n - 1));
  }
  if (a.options.count("--iterations")) o.optimization.iterations = static_cast<int>(parse_int(a.options.at("--iterations"), "--iterations", 0, 10000));
  if (a.options.count("--seed")) o.model.seed = static_cast<std::uint64_t>(parse_int(a.options.at("--seed"), "--seed", 0, 1LL << 62));
  if (a.options.count("--one-feature-set")) o.match.second_neighbourhood = 0;
  if (a.options.count("--no-refine")) o.match.refine = false;
  if (a.options.count("--max-vertices")) o.match.max_vertices = static_cast<int>(parse_int(a.options.at("--max-vertices"), "--max-vertices", 0, 100'000'000));
  int modes = std::min(n - 1, 10);
  if (a.options.count("--modes")) modes = static_cast<int>(parse_int(a.options.at("--modes"), "--modes", 1, n - 1));

  // Read every input; an unreadable one is named.
  MeshReadOptions ro;  // meshes with faces: the urshape and the constraint surfaces need triangles
  if (a.options.count("--weld")) {
    const std::string& w = a.options.at("--weld");
    if (w == "auto") ro.weld = WeldMode::Auto;
    else if (w == "always") ro.weld = WeldMode::Always;
    else if (w == "never") ro.weld = WeldMode::Never;
    else throw Error(ErrorKind::Usage, "--weld must be auto, always or never");
  }
  std::vector<Mesh> inputs;
  for (int i = 0; i < n; ++i) {
    try {
      inputs.push_back(read_mesh_file(a.positional[static_cast<std::size_t>(i)], ro));
    } catch (const Error& e) {
      throw Error(e.kind(), "input " + std::to_string(i) + " ('" + a.positional[static_cast<std::size_t>(i)] + "'): " + e.what());
    }
  }
  // Given maps: DIR/points/<j>.txt (vertex-to-point) or DIR/<j>.txt (vertex maps) for j = 1 … N−1.
  std::vector<std::vector<SurfacePoint>> given;
  if (a.options.count("--maps")) {
    const std::string dir = a.options.at("--maps");
    if (o.hub != 0 && a.options.count("--hub")) throw Error(ErrorKind::Usage, "--maps are maps from input 0: --hub must be 0");
    given.resize(static_cast<std::size_t>(n));
    for (int j = 1; j < n; ++j) {
      const std::string pts = dir + "/points/" + std::to_string(j) + ".txt", map = dir + "/" + std::to_string(j) + ".txt",
                        map2 = dir + "/maps/" + std::to_string(j) + ".txt";
      const Mesh& T = inputs[static_cast<std::size_t>(j)];
      if (exists(pts)) {
        given[static_cast<std::size_t>(j)] = read_point_map(pts, static_cast<int>(inputs[0].V.rows()), T);
        continue;
      }
      const std::string path = exists(map) ? map : map2;
      if (!exists(path)) throw Error(ErrorKind::Io, "--maps: no map for input " + std::to_string(j) + " (" + pts + ", " + map + " or " + map2 + ")");
      const std::vector<int> m = read_map(path, static_cast<int>(inputs[0].V.rows()), static_cast<int>(T.V.rows()));
      std::vector<int> face_of(static_cast<std::size_t>(T.V.rows()), -1);
      for (Eigen::Index f = 0; f < T.F.rows(); ++f)
        for (int c = 0; c < 3; ++c)
          if (face_of[static_cast<std::size_t>(T.F(f, c))] < 0) face_of[static_cast<std::size_t>(T.F(f, c))] = static_cast<int>(f);
      for (int v : m) {
        if (face_of[static_cast<std::size_t>(v)] < 0) throw Error(ErrorKind::Usage, "--maps: " + path + " maps to a vertex in no face");
        SurfacePoint p;
        p.face = face_of[static_cast<std::size_t>(v)];
        for (int c = 0; c < 3; ++c) p.b[c] = T.F(p.face, c) == v ? 1.0 : 0.0;
        given[static_cast<std::size_t>(j)].push_back(p);
      }
    }
  }
  o.progress = [](const std::string& stage, double f) {
    static std::string last;
    static int last_pct = -10;
    const int pct = static_cast<int>(f * 100);
    if (stage != last || pct >= last_pct + 10) {
      std::cerr << "ensemble: " << stage << " " << pct << " %\n";
      last = stage;
      last_pct = pct;
    }
    return true;
  };
  const auto t0 = std::chrono::steady_clock::now();
  const EnsembleModel E = build_ensemble(inputs, o, given.empty() ? nullptr : &given);
  const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  // The model in input 0's units: the mean and ±1σ morph targets.
  const ShapeModel& M = E.model;
  const int d = std::min<int>(modes, static_cast<int>(M.modes.size()));
  const double s0 = E.scale[0];
  Mesh mean;
  mean.V = (M.mean * s0).eval();
  mean.F = E.urshape.F;
  std::vector<Vertices> targets;
  std::vector<std::string> names;
  for (int k = 0; k < d; ++k) {
    targets.push_back((M.modes[static_cast<std::size_t>(k)] * (M.sigma[k] * s0)).eval());
    names.push_back("mode " + std::to_string(k + 1) + " (+1 sigma)");
  }
  auto measures = [&](const ShapeModel& m) {
    return json{{"compactness", m.compactness}, {"generalization", m.generalization}, {"specificity", m.specificity}};
  };
  std::vector<double> sigma(static_cast<std::size_t>(d));
  for (int k = 0; k < d; ++k) sigma[static_cast<std::size_t>(k)] = M.sigma[k] * s0;
  json coeffs = json::array();
  for (int i = 0; i < n; ++i) {
    json row = json::array();
    for (int k = 0; k < d; ++k) row.push_back(M.sigma[k] > 0 ? M.coefficients(i, k) / M.sigma[k] : 0.0);
    coeffs.push_back(row);
  }
  json model{{"shapes", a.positional},
             {"hub", E.hub},
             {"vertices", E.urshape.V.rows()},
             {"modes", d},
             {"units", "input 0's units (sigma); coefficients in units of sigma; measures at unit surface area"},
             {"sigma", sigma},
             {"coefficients", coeffs},
             {"compactness", M.compactness},
             {"generalization", M.generalization},
             {"specificity", M.specificity},
             {"energy", E.optimization.energy},
             {"initial", measures(E.initial)},
             {"seconds", {{"match", E.seconds_match}, {"optimize", E.seconds_optimize}, {"model", E.seconds_model},
                          {"maps", E.seconds_maps}, {"total", total}}}};
  json extras{{"meshmatch", "ensemble model: mean shape, one morph target per mode at +1 sigma"}, {"sigma", sigma}};
  const std::vector<std::uint8_t> glb = write_gltf_morphs(mean, targets, names, true, extras.dump());

  // Write into a staging folder next to DIR, then move into place: nothing half-written.
  const std::string stage = out + ".partial-" + std::to_string(::getpid());
  try {
    make_dir(stage);
    make_dir(stage + "/maps");
    make_dir(stage + "/points");
    for (int j = 1; j < n; ++j) {
      write_map(stage + "/maps/" + std::to_string(j) + ".txt", E.maps[static_cast<std::size_t>(j)]);
      write_point_map(stage + "/points/" + std::to_string(j) + ".txt", E.map_points[static_cast<std::size_t>(j)]);
    }
    write_bytes(stage + "/model.glb", std::string(glb.begin(), glb.end()));
    write_bytes(stage + "/model.json", model.dump(1) + "\n");
    if (!exists(out)) {
      if (std::rename(stage.c_str(), out.c_str()) != 0) throw Error(ErrorKind::Io, "cannot move the results to '" + out + "'");
    } else {  // an existing folder: each file renamed into place (atomic one by one)
      make_dir(out + "/maps");
      make_dir(out + "/points");
      for (int j = 1; j < n; ++j)
        for (const char* sub : {"/maps/", "/points/"}) {
          const std::string f = std::string(sub) + std::to_string(j) + ".txt";
          if (std::rename((stage + f).c_str(), (out + f).c_str()) != 0) throw Error(ErrorKind::Io, "cannot write '" + out + f + "'");
        }
      for (const char* f : {"/model.glb", "/model.json"})
        if (std::rename((stage + f).c_str(), (out + f).c_str()) != 0) throw Error(ErrorKind::Io, std::string("cannot write '") + out + f + "'");
      remove_tree(stage);
    }
  } catch (...) {
    remove_tree(stage);
    throw;
  }
  json summary{{"out", out},
               {"shapes", n},
               {"hub", E.hub},
               {"vertices", E.urshape.V.rows()},
               {"modes", d},
               {"iterations", static_cast<int>(E.optimization.delta.size())},
               {"compactness", {{"initial", E.initial.compactness[static_cast<std::size_t>(d - 1)]}, {"optimized", M.compactness[static_cast<std::size_t>(d - 1)]}}},
               {"generalization", {{"initial", E.initial.generalization[static_cast<std::size_t>(d - 1)]}, {"optimized", M.generalization[static_cast<std::size_t>(d - 1)]}}},
               {"specificity", {{"initial", E.initial.specificity[static_cast<std::size_t>(d - 1)]}, {"optimized", M.specificity[static_cast<std::size_t>(d - 1)]}}},
               {"seconds", model["seconds"]}};
  std::cout << summary.dump() << "\n";
  return 0;
}

}  // namespace meshmatch::cli
