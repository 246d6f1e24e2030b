// meshmatch align / evaluate: Green's-function alignment (thesis ch. 5) and map evaluation.
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "cli_common.h"
#include <meshmatch/spectral/green_alignment.h>
#include <meshmatch/maps/map_evaluation.h>
#include <meshmatch/io/mesh_io.h>
#include <meshmatch/spectral/shape_descriptors.h>

using nlohmann::json;

namespace meshmatch::cli {

namespace {

// Boolean flags (no value) are taken out of argv before the common parser sees it.
std::vector<char*> take_flags(int argc, char** argv, const std::vector<std::string>& flags, std::vector<std::string>& found) {
  std::vector<char*> rest;
  for (int i = 0; i < argc; ++i) {
    bool is_flag = false;
    for (const auto& f : flags)
      if (i >= 2 && f == argv[i]) {
        found.push_back(f);
        is_flag = true;
      }
    if (!is_flag) rest.push_back(argv[i]);
  }
  return rest;
}

double parse_double(const std::string& s, const char* what, double lo, double hi) {
  char* e = nullptr;
  const double v = std::strtod(s.c_str(), &e);
  if (s.empty() || *e || !(v >= lo && v <= hi))
    throw Error(ErrorKind::Usage, std::string(what) + " must be a number in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return v;
}

}  // namespace

int cmd_align(int argc, char** argv) {
  std::vector<std::string> flags;
  std::vector<char*> av = take_flags(argc, argv, {"--hks"}, flags);
  const Args a = parse(static_cast<int>(av.size()), av.data(),
                       {"--constraints", "--labels-src", "--labels-tgt", "--k", "--iterations", "--samples", "--alpha",
                        "--embedding", "--out", "--seed", "--out-reverse", "--weld", "--laplacian"});
  if (a.positional.size() != 2) throw Error(ErrorKind::Usage, "align needs SRC and TGT meshes");
  if (!a.options.count("--out")) throw Error(ErrorKind::Usage, "--out MAP is required");
  const bool hks = !flags.empty();
  const int k = a.options.count("--k") ? static_cast<int>(parse_int(a.options.at("--k"), "--k", 3, 500)) : 20;
  AlignmentOptions o;
  if (a.options.count("--iterations")) o.iterations = static_cast<int>(parse_int(a.options.at("--iterations"), "--iterations", 0, 1000));
  if (a.options.count("--samples")) o.samples = static_cast<int>(parse_int(a.options.at("--samples"), "--samples", 1, 100000));
  if (a.options.count("--alpha")) o.alpha = parse_double(a.options.at("--alpha"), "--alpha", 0, 1);
  if (a.options.count("--seed")) o.seed = static_cast<std::uint64_t>(parse_int(a.options.at("--seed"), "--seed", 0, 1LL << 62));
  if (a.options.count("--embedding")) {
    const std::string& e = a.options.at("--embedding");
    if (e == "green") o.embedding = EmbeddingKind::Green;
    else if (e == "delta") o.embedding = EmbeddingKind::Delta;
    else throw Error(ErrorKind::Usage, "--embedding must be green or delta");
  }
  if (a.options.count("--labels-src") != a.options.count("--labels-tgt"))
    throw Error(ErrorKind::Usage, "--labels-src and --labels-tgt go together");
  MeshReadOptions ro;
  ro.allow_points = true;  // point clouds (PLY without faces, .xyz) use the Laplacian of §5.6
  const Mesh src = read_mesh_file(a.positional[0], ro), tgt = read_mesh_file(a.positional[1], ro);
  std::vector<std::pair<int, int>> C0;
  if (a.options.count("--constraints"))
    C0 = read_vertex_pairs(a.options.at("--constraints"), src.V.rows(), tgt.V.rows());
  const auto t0 = std::chrono::steady_clock::now();
  // The alignment's default operator is the mesh's own cotan one, as the matcher's: measured on
  // Fig. 5.8/5.12 (bench/README "Robust operators": equal with point constraints, worse with
  // HKS + Green's embedding on 3 of 3 TOSCA pairs); --laplacian intrinsic asks for the other.
  LaplacianOptions lo;
  lo.kind = a.options.count("--laplacian") ? laplacian_kind_from_name(a.options.at("--laplacian")) : LaplacianKind::Cotan;
  auto shape = [k, &lo](const Mesh& m) { return m.F.rows() ? spectral_shape(m, k, {}, lo) : spectral_shape_points(m.V, k); };
  const SpectralShape M = shape(src), N = shape(tgt);
  const double t_spectra = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::vector<FunctionalConstraint> D0;
  if (a.options.count("--labels-src")) {
    const std::vector<int> ls = read_labels(a.options.at("--labels-src"), M.num_vertices());
    const std::vector<int> lt = read_labels(a.options.at("--labels-tgt"), N.num_vertices());
    std::vector<int> common;
    for (int l : ls)
      if (std::find(common.begin(), common.end(), l) == common.end() && std::find(lt.begin(), lt.end(), l) != lt.end()) common.push_back(l);
    const Eigen::MatrixXd Is = label_indicators(ls, common), It = label_indicators(lt, common);
    for (Eigen::Index c = 0; c < Is.cols(); ++c) D0.push_back({Is.col(c), It.col(c)});
  }
  if (hks) {
    const Eigen::MatrixXd Hs = heat_kernel_signatures(M), Ht = heat_kernel_signatures(N);
    for (Eigen::Index c = 0; c < Hs.cols(); ++c) D0.push_back({Hs.col(c), Ht.col(c)});
  }
  if (C0.empty() && D0.empty()) throw Error(ErrorKind::Usage, "give --constraints, --labels-src/--labels-tgt or --hks");
  const AlignmentResult r = align_green(M, N, C0, D0, o);
  write_map(a.options.at("--out"), r.source_to_target);
  if (a.options.count("--out-reverse")) write_map(a.options.at("--out-reverse"), r.target_to_source);
  json j{{"source_vertices", M.num_vertices()},
         {"target_vertices", N.num_vertices()},
         {"k", k},
         {"constraints", C0.size()},
         {"functional_constraints", D0.size()},
         {"energy", r.energy},
         {"laplacian", laplacian_json(M.laplacian, N.laplacian)},  // (a point cloud's: the Belkin–Liu graph, kind cotan, 0 flips)
         {"seconds", {{"spectra", t_spectra}, {"alignment", r.seconds}}},
         {"out", a.options.at("--out")}};
  std::cout << j.dump(-1, ' ', false, json::error_handler_t::replace) << "\n";
  return 0;
}

int cmd_evaluate(int argc, char** argv) {
  const Args a = parse(argc, argv, {"--gt", "--gt-src", "--gt-tgt", "--gt-sym-tgt", "--gt-base", "--field", "--max-pairs", "--weld"});
  if (a.positional.size() != 3) throw Error(ErrorKind::Usage, "evaluate needs SRC TGT MAP");
  if (!a.options.count("--gt") && !(a.options.count("--gt-src") && a.options.count("--gt-tgt")))
    throw Error(ErrorKind::Usage, "give --gt identity|MAPFILE or --gt-src A.vts --gt-tgt B.vts");
  if (a.options.count("--field")) (void)field_method_from_name(a.options.at("--field"));
  const Mesh src = read_mesh_file(a.positional[0]), tgt = read_mesh_file(a.positional[1]);
  const int ns = static_cast<int>(src.V.rows()), nt = static_cast<int>(tgt.V.rows());
  // A vertex-to-point map ("face b0 b1 b2" per line, match --out-points) or a vertex map.
  bool point_map = false;
  {
    std::ifstream in(a.positional[2]);
    if (!in) throw Error(ErrorKind::Io, "cannot read '" + a.positional[2] + "'");
    std::string line;
    while (std::getline(in, line)) {
      std::istringstream ls(line.substr(0, line.find('#')));
      std::string tok;
      int n = 0;
      while (ls >> tok) ++n;
      if (n == 0) continue;
      point_map = n == 4;
      break;
    }
  }
  std::vector<SurfacePoint> points;
  std::vector<int> map;
  if (point_map) points = read_point_map(a.positional[2], ns, tgt);
  else map = read_map(a.positional[2], ns, nt);
  int base = -1;
  if (a.options.count("--gt-base")) {
    const std::string& b = a.options.at("--gt-base");
    if (b == "0") base = 0;
    else if (b == "1") base = 1;
    else if (b != "auto") throw Error(ErrorKind::Usage, "--gt-base must be auto, 0 or 1");
  }
  std::vector<Correspondences> gts;
  if (a.options.count("--gt")) {
    const std::string& g = a.options.at("--gt");
    if (g == "identity") gts.push_back(identity_correspondences(ns, nt));
    else {
      const std::vector<int> m = read_map(g, ns, nt);
      Correspondences c;
      for (int i = 0; i < ns; ++i) c.emplace_back(i, m[static_cast<std::size_t>(i)]);
      gts.push_back(c);
    }
  } else if (a.options.count("--gt-src") && a.options.count("--gt-tgt")) {
    const std::vector<int> s = read_vertex_ids(a.options.at("--gt-src"), ns, base);
    gts.push_back(correspondences_from_ids(s, read_vertex_ids(a.options.at("--gt-tgt"), nt, base)));
    if (a.options.count("--gt-sym-tgt")) gts.push_back(correspondences_from_ids(s, read_vertex_ids(a.options.at("--gt-sym-tgt"), nt, base)));
  } else {
    throw Error(ErrorKind::Usage, "give --gt identity|MAPFILE or --gt-src A.vts --gt-tgt B.vts");
  }
  MapEvaluationOptions eo;
  if (a.options.count("--field")) eo.method = field_method_from_name(a.options.at("--field"));
  if (a.options.count("--max-pairs")) eo.max_pairs = static_cast<int>(parse_int(a.options.at("--max-pairs"), "--max-pairs", 0, 1 << 30));
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<MapEvaluation> ev;
  if (point_map) {
    for (const Correspondences& gt : gts) ev.push_back(evaluate_point_map(tgt, points, gt, eo));
  } else {
    const std::vector<std::vector<int>> maps(gts.size(), map);
    ev = evaluate_maps(tgt, maps, gts, eo);
  }
  auto to_json = [](const MapEvaluation& e) {
    return json{{"pairs", e.pairs}, {"mean_error", e.mean}, {"median_error", e.median}, {"max_error", e.max},
                {"fraction_under_0.25", e.fraction_below_025},
                {"curve", {{"thresholds", e.thresholds}, {"fraction", e.fraction_below}}}};
  };
  json j = to_json(ev[0]);
  if (ev.size() > 1) {
    j["symmetric"] = to_json(ev[1]);
    // Allowing the symmetric flip: per point, the smaller of the two errors.
    MapEvaluation best = ev[0];
    double sum = 0;
    std::size_t under = 0;
    for (std::size_t i = 0; i < best.errors.size(); ++i) {
      best.errors[i] = std::min(ev[0].errors[i], ev[1].errors[i]);
      sum += best.errors[i];
      under += best.errors[i] <= 0.25;
    }
    j["with_symmetry"] = {{"mean_error", sum / std::max<std::size_t>(1, best.errors.size())},
                          {"fraction_under_0.25", static_cast<double>(under) / std::max<std::size_t>(1, best.errors.size())}};
  }
  j["field"] = eo.method == FieldMethod::Exact ? "exact" : "heat";
  j["map"] = point_map ? "points" : "vertices";
  j["seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::cout << j.dump() << "\n";
  return 0;
}

}  // namespace meshmatch::cli
