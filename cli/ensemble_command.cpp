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
#include <sstream>
#include <string>
#include <vector>

#include "cli_common.h"
#include <meshmatch/ensemble/ensemble.h>
#include <meshmatch/ensemble/part_ensemble.h>
#include <meshmatch/ensemble/part_synthesis.h>
#include <meshmatch/io/part_model_io.h>
#include <meshmatch/mesh/part_segmentation.h>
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
  for (const char* sub : {"/parts", "/part_models"}) {
    for (int j = 0; j < 100000; ++j) {
      bool any = false;
      for (const char* ext : {".parts", ".glb"}) {
        const std::string f = p + sub + "/" + std::to_string(j) + ext;
        if (exists(f)) any = true, std::remove(f.c_str());
      }
      if (!any && j > 300) break;
    }
    ::rmdir((p + sub).c_str());
  }
  std::remove((p + "/model.glb").c_str());
  std::remove((p + "/model.json").c_str());
  std::remove((p + "/parts_model.json").c_str());
  ::rmdir(p.c_str());
}

// MESH.<ext> next to a mesh: "<path without extension>.<ext>", else "<path>.<ext>".
std::string beside(const std::string& mesh, const std::string& ext) {
  const auto slash = mesh.find_last_of('/');
  const auto dot = mesh.find_last_of('.');
  if (dot != std::string::npos && (slash == std::string::npos || dot > slash)) {
    const std::string a = mesh.substr(0, dot) + ext;
    if (exists(a)) return a;
  }
  return mesh + ext;
}
std::string parts_path(const std::string& mesh) { return beside(mesh, ".parts"); }

// A landmark file (core: parse_landmark_vertices), errors naming the file.
std::vector<int> read_landmark_file(const std::string& path, long vertices) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(ErrorKind::Io, "cannot open the landmarks '" + path + "'");
  std::ostringstream text;
  text << in.rdbuf();
  try {
    return parse_landmark_vertices(text.str(), vertices);
  } catch (const Error& e) {
    throw Error(e.kind(), "'" + path + "' " + e.what());
  }
}

// Moves a staged output folder into place (an existing folder: file by file).
void publish(const std::string& stage, const std::string& out, const std::vector<std::string>& files) {
  if (!exists(out)) {
    if (std::rename(stage.c_str(), out.c_str()) != 0) throw Error(ErrorKind::Io, "cannot move the results to '" + out + "'");
    return;
  }
  for (const std::string& f : files) {
    const auto slash = f.find('/', 1);
    if (slash != std::string::npos) make_dir(out + f.substr(0, slash));
    if (std::rename((stage + f).c_str(), (out + f).c_str()) != 0) throw Error(ErrorKind::Io, "cannot write '" + out + f + "'");
  }
  remove_tree(stage);
}

}  // namespace

int cmd_ensemble_parts(const Args& a, const std::vector<Mesh>& inputs, const EnsembleBuildOptions& base,
                       const std::vector<std::vector<SurfacePoint>>& given, int modes);

int cmd_ensemble(int argc, char** argv) {
  const Args a = parse(argc, argv, {"--hub", "--maps", "--modes", "--iterations", "--seed", "--out", "--weld", "--max-vertices", "--boundary-rounds", "--part-init",
                        "--concurrent-matches", "--sync-rounds", "--sync-neighbours", "--ring-max-vertices"},
                       {"--one-feature-set", "--no-refine", "--parts", "--keep-boundaries", "--landmarks"});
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
  if (a.options.count("--sync-neighbours")) {
    if (o.hub == -1) throw Error(ErrorKind::Usage, "--sync-neighbours needs a fixed hub (--hub auto matches every pair)");
    o.sync_neighbours = static_cast<int>(parse_int(a.options.at("--sync-neighbours"), "--sync-neighbours", 0, 1000));
    if (a.options.count("--maps") && o.sync_neighbours > 0) throw Error(ErrorKind::Usage, "--sync-neighbours matches more pairs: not with --maps");
  }
  if (a.options.count("--ring-max-vertices")) {
    if (o.hub == -1 || o.sync_neighbours == 0)
      throw Error(ErrorKind::Usage, "--ring-max-vertices needs the ring's matches (a fixed hub and --sync-neighbours K > 0, the default 4)");
    o.ring_max_vertices = static_cast<int>(parse_int(a.options.at("--ring-max-vertices"), "--ring-max-vertices", 0, 100'000'000));
  }
  if (a.options.count("--sync-rounds")) {
    if (o.hub != -1 && o.sync_neighbours == 0)
      throw Error(ErrorKind::Usage, "--sync-rounds needs --hub auto (every pair matched) or --sync-neighbours K > 0 (the default)");
    o.synchronize.rounds = static_cast<int>(parse_int(a.options.at("--sync-rounds"), "--sync-rounds", 0, 20));
  }
  if (a.options.count("--iterations")) o.optimization.iterations = static_cast<int>(parse_int(a.options.at("--iterations"), "--iterations", 0, 10000));
  if (a.options.count("--seed")) o.model.seed = static_cast<std::uint64_t>(parse_int(a.options.at("--seed"), "--seed", 0, 1LL << 62));
  if (a.options.count("--one-feature-set")) o.match.second_neighbourhood = 0;
  if (a.options.count("--no-refine")) o.match.refine = false;
  if (a.options.count("--concurrent-matches"))
    o.matches.concurrent = static_cast<int>(parse_int(a.options.at("--concurrent-matches"), "--concurrent-matches", 0, 1024));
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
  if (a.options.count("--parts")) return cmd_ensemble_parts(a, inputs, o, given, modes);
  if (a.options.count("--boundary-rounds") || a.options.count("--part-init") || a.options.count("--keep-boundaries") ||
      a.options.count("--landmarks"))
    throw Error(ErrorKind::Usage, "--boundary-rounds, --part-init, --keep-boundaries and --landmarks need --parts");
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
             {"synchronization", E.synchronization_changed},
             {"initial", measures(E.initial)},
             {"seconds", {{"match", E.seconds_match}, {"optimize", E.seconds_optimize}, {"model", E.seconds_model},
                          {"maps", E.seconds_maps}, {"total", total}}},
             {"concurrent_matches", E.concurrent_matches},
             {"matches", E.matches}};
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
               {"seconds", model["seconds"]},
               {"concurrent_matches", E.concurrent_matches},
               {"matches", E.matches}};
  std::cout << summary.dump() << "\n";
  return 0;
}

// --parts: a part-based shape space (thesis §4.4; part_ensemble.h). Writes, besides maps/ and
// points/, DIR/parts/<i>.parts (the optimized segmentation of input i), DIR/part_models/<t>.glb
// (type t's mean with ±1σ morph targets), DIR/parts_model.json (the space, for `meshmatch
// synthesize`), DIR/model.glb (input 0's layout synthesized at its mean, one morph target per
// part mode at +1σ) and DIR/model.json.
int cmd_ensemble_parts(const Args& a, const std::vector<Mesh>& inputs, const EnsembleBuildOptions& base,
                       const std::vector<std::vector<SurfacePoint>>& given, int modes) {
  const int n = static_cast<int>(inputs.size());
  const std::string out = a.options.at("--out");
  std::vector<std::vector<int>> labels;
  for (int i = 0; i < n; ++i) {
    const std::string pp = parts_path(a.positional[static_cast<std::size_t>(i)]);
    try {
      labels.push_back(read_part_labels(pp, inputs[static_cast<std::size_t>(i)].F.rows()));
    } catch (const Error& e) {
      throw Error(e.kind(), "input " + std::to_string(i) + " ('" + a.positional[static_cast<std::size_t>(i)] + "'): " + e.what());
    }
  }
  PartEnsembleOptions o;
  o.hub = base.hub < 0 ? 0 : base.hub;
  if (base.hub < 0) throw Error(ErrorKind::Usage, "--hub auto is not available with --parts (give --hub I)");
  // The hub's maps synchronized over the ring, as without --parts (PartEnsembleOptions::
  // sync_neighbours; the flags were checked against --hub and --maps above).
  o.sync_neighbours = base.sync_neighbours;
  o.ring_max_vertices = base.ring_max_vertices;
  o.synchronize = base.synchronize;
  o.match = base.match;
  o.matches = base.matches;
  o.optimization = base.optimization;
  if (!a.options.count("--iterations")) o.optimization.iterations = PartEnsembleOptions{}.optimization.iterations;  // (the part models' own default)
  o.model = base.model;
  o.progress = base.progress;
  if (a.options.count("--boundary-rounds")) o.boundary_rounds = static_cast<int>(parse_int(a.options.at("--boundary-rounds"), "--boundary-rounds", 0, 1000));
  if (a.options.count("--keep-boundaries")) o.release_boundaries = false;
  if (a.options.count("--landmarks")) {  // MESH.landmarks next to each mesh
    for (int i = 0; i < n; ++i) {
      const std::string& m = a.positional[static_cast<std::size_t>(i)];
      try {
        o.landmarks.push_back(read_landmark_file(beside(m, ".landmarks"), inputs[static_cast<std::size_t>(i)].V.rows()));
      } catch (const Error& e) {
        throw Error(e.kind(), "input " + std::to_string(i) + " ('" + m + "'): " + e.what());
      }
    }
  }
  if (a.options.count("--part-init")) {
    const std::string& v = a.options.at("--part-init");
    if (v == "matcher") o.initialization = PartEnsembleOptions::Initialization::Matcher;
    else if (v == "rigid") o.initialization = PartEnsembleOptions::Initialization::Rigid;
    else throw Error(ErrorKind::Usage, "--part-init must be matcher or rigid");
  }
  if (!given.empty()) {
    o.initial_map = [&given, n](int source, int input) -> std::vector<SurfacePoint> {
      if (source != 0)
        throw Error(ErrorKind::Usage, "--maps are maps from input 0: with --parts, input 0 must have every part type (a type it lacks needs a map from input " +
                                          std::to_string(source) + ")");
      if (input <= 0 || input >= n) throw Error(ErrorKind::Usage, "--maps: no map to input " + std::to_string(input));
      return given[static_cast<std::size_t>(input)];
    };
  }
  const auto t0 = std::chrono::steady_clock::now();
  const PartEnsemble E = build_part_ensemble(inputs, labels, o);
  const PartShapeSpace S = part_shape_space(E);
  const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  auto measures = [&](const ShapeModel& m) {
    return json{{"compactness", m.compactness}, {"generalization", m.generalization}, {"specificity", m.specificity}};
  };
  // per type: its GLB and its entry in model.json
  json types = json::array();
  std::vector<std::pair<int, std::vector<std::uint8_t>>> type_glb;
  for (const PartTypeModel& T : E.types) {
    if (T.shapes.empty()) continue;
    const ShapeModel& M = T.model;
    const int d = std::min<int>(modes, static_cast<int>(M.modes.size()));
    const double s0 = S.scale;
    Mesh mean;
    mean.V = (M.mean * s0).eval();
    mean.F = T.urshape.F;
    std::vector<Vertices> targets;
    std::vector<std::string> names;
    std::vector<double> sigma;
    for (int k = 0; k < d; ++k) {
      targets.push_back((M.modes[static_cast<std::size_t>(k)] * (M.sigma[k] * s0)).eval());
      names.push_back("mode " + std::to_string(k + 1) + " (+1 sigma)");
      sigma.push_back(M.sigma[k] * s0);
    }
    json extras{{"meshmatch", "part type " + std::to_string(T.type) + ": mean, one morph target per mode at +1 sigma"}, {"sigma", sigma}};
    type_glb.push_back({T.type, write_gltf_morphs(mean, targets, names, true, extras.dump())});
    json coeffs = json::array();
    for (std::size_t k = 0; k < T.shapes.size(); ++k) {
      json row = json::array();
      for (int m = 0; m < d; ++m) row.push_back(M.sigma[m] > 0 ? M.coefficients(static_cast<Eigen::Index>(k), m) / M.sigma[m] : 0.0);
      coeffs.push_back(row);
    }
    json sites = json::array();
    for (const PartSite& s : T.sites) sites.push_back({{"vertices", s.vertices.size()}, {"neighbour", s.neighbour}});
    json entry{{"type", T.type}, {"source", T.source}, {"shapes", T.shapes}, {"vertices", T.urshape.V.rows()}, {"modes", d},
               {"sites", sites}, {"sigma", sigma}, {"coefficients", coeffs}, {"energy", T.energy},
               {"rigid_initialized", std::vector<int>(T.rigid_initialized.begin(), T.rigid_initialized.end())}};
    entry.update(measures(M));
    entry["initial"] = measures(T.initial);
    types.push_back(entry);
  }
  json docks = json::array();
  for (const PartDock& d : E.docks)
    docks.push_back({{"type_a", d.type_a}, {"site_a", d.site_a}, {"type_b", d.type_b}, {"site_b", d.site_b}, {"shapes", d.shapes}});
  json layouts = json::array();
  for (int i = 0; i < n; ++i) layouts.push_back(json::parse(assembly_to_json(input_assembly(S, i))));
  // model.glb: input 0's layout at the mean, one morph target per part mode
  std::vector<std::uint8_t> glb;
  json assembly_report;
  {
    Assembly A0 = input_assembly(S, 0);
    for (AssemblyPart& p : A0.parts) p.params.clear();
    const SynthesisResult R0 = synthesize_assembly(S, A0);
    std::vector<Vertices> targets;
    std::vector<std::string> names;
    for (std::size_t p = 0; p < A0.parts.size(); ++p) {
      const PartTypeSpace& T = S.types[static_cast<std::size_t>(A0.parts[p].type)];
      for (int k = 0; k < std::min<int>(modes, static_cast<int>(T.modes.size())); ++k) {
        Assembly Ak = A0;
        Ak.parts[p].params.assign(static_cast<std::size_t>(k) + 1, 0.0);
        Ak.parts[p].params[static_cast<std::size_t>(k)] = 1.0;
        const SynthesisResult Rk = synthesize_assembly(S, Ak);
        // remove the rigid difference so the morph is the shape change only
        Eigen::Matrix3d Rr;
        Eigen::Vector3d tr;
        const Eigen::MatrixXd X = Rk.mesh.V, Y = R0.mesh.V;
        weighted_rigid_fit(X, Y, Eigen::VectorXd::Constant(X.rows(), 1.0 / static_cast<double>(X.rows())), Rr, tr);
        const Eigen::MatrixXd Xa = (X * Rr.transpose()).rowwise() + tr.transpose();
        targets.push_back((Xa - Y).eval());
        names.push_back("type " + std::to_string(T.type) + " mode " + std::to_string(k + 1) + " (+1 sigma)");
      }
    }
    json extras{{"meshmatch", "part-based ensemble: input 0's layout at the mean, one morph target per part mode at +1 sigma"},
                {"face_type", R0.face_type}};
    glb = write_gltf_morphs(R0.mesh, targets, names, true, extras.dump());
    assembly_report = {{"vertices", R0.mesh.V.rows()}, {"faces", R0.mesh.F.rows()}, {"welded", R0.welded}, {"t_junctions", R0.t_junctions}};
  }
  json model{{"shapes", a.positional},
             {"hub", E.hub},
             {"parts", true},
             {"units", "input hub's units (sigma); coefficients in units of sigma; measures at unit surface area"},
             {"types", types},
             {"docks", docks},
             {"layouts", layouts},
             {"relabeled", E.relabeled},
             {"assembly", assembly_report},
             {"seconds", {{"match", E.seconds_match}, {"optimize", E.seconds_optimize}, {"model", E.seconds_model},
                          {"maps", E.seconds_maps}, {"total", total}}},
             {"concurrent_matches", E.concurrent_matches},
             {"matches", E.matches},
             {"synchronization", E.synchronization_changed}};
  const std::string stage = out + ".partial-" + std::to_string(::getpid());
  std::vector<std::string> files;
  try {
    make_dir(stage);
    for (const char* sub : {"/maps", "/points", "/parts", "/part_models"}) make_dir(stage + sub);
    for (int j = 1; j < n; ++j) {
      write_map(stage + "/maps/" + std::to_string(j) + ".txt", E.maps[static_cast<std::size_t>(j)]);
      write_point_map(stage + "/points/" + std::to_string(j) + ".txt", E.map_points[static_cast<std::size_t>(j)]);
      files.push_back("/maps/" + std::to_string(j) + ".txt");
      files.push_back("/points/" + std::to_string(j) + ".txt");
    }
    for (int i = 0; i < n; ++i) {
      write_bytes(stage + "/parts/" + std::to_string(i) + ".parts", format_part_labels(E.labels[static_cast<std::size_t>(i)]));
      files.push_back("/parts/" + std::to_string(i) + ".parts");
    }
    for (const auto& tg : type_glb) {
      write_bytes(stage + "/part_models/" + std::to_string(tg.first) + ".glb", std::string(tg.second.begin(), tg.second.end()));
      files.push_back("/part_models/" + std::to_string(tg.first) + ".glb");
    }
    write_bytes(stage + "/model.glb", std::string(glb.begin(), glb.end()));
    write_bytes(stage + "/model.json", model.dump(1) + "\n");
    write_bytes(stage + "/parts_model.json", part_space_to_json(S) + "\n");
    for (const char* f : {"/model.glb", "/model.json", "/parts_model.json"}) files.push_back(f);
    publish(stage, out, files);
  } catch (...) {
    remove_tree(stage);
    throw;
  }
  json summary{{"out", out}, {"shapes", n}, {"hub", E.hub}, {"parts", true}, {"types", static_cast<int>(types.size())},
               {"docks", static_cast<int>(E.docks.size())}, {"relabeled", E.relabeled}, {"seconds", model["seconds"]},
               {"concurrent_matches", E.concurrent_matches}, {"matches", E.matches}, {"synchronization", E.synchronization_changed}};
  json per = json::array();
  for (const json& t : types) {
    const int d = t["modes"].get<int>();
    per.push_back({{"type", t["type"]}, {"shapes", t["shapes"].size()}, {"modes", d},
                   {"compactness", {{"initial", d > 0 ? t["initial"]["compactness"][static_cast<std::size_t>(d - 1)] : json(nullptr)},
                                    {"optimized", d > 0 ? t["compactness"][static_cast<std::size_t>(d - 1)] : json(nullptr)}}}});
  }
  summary["per_type"] = per;
  std::cout << summary.dump() << "\n";
  return 0;
}

}  // namespace meshmatch::cli
