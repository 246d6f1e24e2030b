// meshmatch command-line interface. Prints JSON on stdout.
// Exit codes: 0 success, 2 bad usage, 3 unreadable / invalid input (or a numerical
// failure); on failure the last line of stderr is {"error":"…","kind":"…"}.
#include <chrono>
#include <cstdlib>
#include <cmath>
#include <sstream>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>
#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include <meshmatch/util/error.h>
#include <meshmatch/geodesic/geodesic_bounds.h>
#include <meshmatch/geodesic/geodesic_distance.h>
#include <meshmatch/operators/laplacian.h>
#include <meshmatch/io/mesh_io.h>
#include <meshmatch/mesh/mesh_report.h>
#include <meshmatch/mesh/point_cloud_mesh.h>
#include <meshmatch/spectral/spectrum.h>
#include "cli_common.h"

using meshmatch::Error;
using meshmatch::ErrorKind;
using nlohmann::json;

using namespace meshmatch::cli;

namespace meshmatch::cli {
int cmd_align(int argc, char** argv);
int cmd_evaluate(int argc, char** argv);
int cmd_match(int argc, char** argv);
int cmd_ensemble(int argc, char** argv);
int cmd_synthesize(int argc, char** argv);
int cmd_qap(int argc, char** argv);
}  // namespace meshmatch::cli

namespace {

const char* kUsage =
    "usage:\n"
    "  meshmatch info MESH [--weld auto|always|never]   (a point cloud: the mesh built over it)\n"
    "  meshmatch spectrum MESH [--k K] [--vectors FILE] [--weld auto|always|never] [--laplacian intrinsic|cotan]\n"
    "  meshmatch distance MESH --source V [--field heat|exact] [--time-scale T] [--laplacian intrinsic|cotan]\n"
    "  meshmatch geodesic MESH --landmarks N --pairs PAIRS [--field heat|exact] [--seed S]\n"
    "                     [--time-scale T] [--threads T] [--laplacian intrinsic|cotan]   (PAIRS: lines 'i j', 0-based)\n"
    "  meshmatch align SRC TGT --out MAP [--constraints PAIRS] [--labels-src F --labels-tgt F] [--hks]\n"
    "                  [--k 20] [--iterations 20] [--samples 200] [--alpha 0] [--embedding green|delta]\n"
    "                  [--laplacian intrinsic|cotan]\n"
    "  meshmatch evaluate SRC TGT MAP|POINTS (--gt identity|MAP | --gt-src A.vts --gt-tgt B.vts [--gt-sym-tgt S.vts])\n"
    "                  [--gt-base auto|0|1] [--field exact|heat] [--max-pairs N]\n"
    "                  (POINTS: a vertex-to-point map, 'face b0 b1 b2' per line; exact errors use all GT pairs by default)\n"
    "  meshmatch qap FILE.dat [--relaxation glb|lin|sdp-r3|fastbqp|tight] [--exact] [--k-best K] [--time-limit S] [--seed S]\n"
    "  meshmatch match SRC TGT --out MAP [--report REPORT.json] [--k-best K] [--constraints PAIRS] [--no-trilaterate]\n"
    "                  [--points N] [--solution I] [--time-limit S] [--out-reverse MAP] [--finalists N] [--whole]\n"
    "                  [--finalist-score guarded|cycle|curvature]\n"
    "                  [--max-vertices N]   (larger meshes are matched as simplified copies; 0: never)\n"
    "                  [--no-upsample]      (a simplified copy's removed vertices take their kept vertex's image)\n"
    "                  [--one-feature-set]  (no second run with the denser feature set on meshes <= 15k vertices)\n"
    "                  [--laplacian intrinsic|cotan]\n"
    "                  [--no-refine]        (keep the align stage's maps: no precise-map refinement)\n"
    "                  [--out-points FILE] [--out-points-reverse FILE]  (vertex-to-point maps, 'face b0 b1 b2' per vertex)\n"
    "  meshmatch ensemble MESH1 MESH2 MESH3 ... --out DIR [--hub I|auto] [--maps DIR] [--modes D]\n"
    "                  [--iterations K] [--seed S] [--max-vertices N] [--one-feature-set] [--no-refine]\n"
    "                  (a compact shape space over >= 3 meshes: DIR/maps/<j>.txt, DIR/points/<j>.txt from\n"
    "                   MESH1 to input j, DIR/model.glb (mean + one morph target per mode), DIR/model.json)\n"
    "                  [--concurrent-matches N]  (initial matches side by side, one thread each; 0: one per core (default), 1: one after the other)\n"
    "                  [--sync-rounds R]  (with --hub auto (every pair matched) or --sync-neighbours: R rounds (default 2, 0: off) making the maps\n"
    "                   consistent: per point the consensus of the direct map and the compositions through the other inputs)\n"
    "                  [--sync-neighbours K]  (with a fixed hub: also each other input matched to its K/2 next ones in input\n"
    "                   order, (N-1)(1+K/2) matches (K = 4, the default: 3(N-1)), then the maps synchronized over those pairs;\n"
    "                   0: the hub's N-1 matches only, the fast way)\n"
    "                  [--ring-max-vertices N]  (the ring's matches (between two inputs other than the hub) on simplified copies of at most N\n"
    "                   vertices (default 2000; 0: like the hub's); their compositions replace a hub map's image only beyond\n"
    "                   two of that copy's edges)\n"
    "                  [--parts] [--boundary-rounds R] [--part-init matcher|rigid] [--keep-boundaries] [--landmarks]  (part-based, thesis 4.4: reads MESH.parts, one part type\n"
    "                   per face line; --landmarks: MESH.landmarks, one vertex per line, line k = landmark k, -1: absent;\n"
    "                   adds DIR/parts/<i>.parts (optimized segmentation), DIR/part_models/<t>.glb,\n"
    "                   DIR/parts_model.json; the hub's maps are synchronized over the ring as above before each\n"
    "                   piece takes its own: --sync-neighbours 0 for the hub's maps only)\n"
    "  meshmatch synthesize MODEL_DIR --layout LAYOUT.json|input:K --out NEW.glb [--params P:v1,v2;...]\n"
    "                  [--iterations N] [--no-blend]  (a new assembly from a part-based model, thesis Eq. 4.16;\n"
    "                   near each seam blended toward the dock's pair geometry unless --no-blend)\n"
    "  meshmatch convert IN OUT            (format of each from its extension)\n"
    "  meshmatch --version | --help\n"
    "MESH: .off .ply .obj .gltf .glb. Output: JSON on stdout.\n"
    "--laplacian: intrinsic = the cotan operator on the intrinsic Delaunay triangulation (edge flips,\n"
    "  all weights >= 0; robust on badly shaped triangles; the default of spectrum, distance, geodesic);\n"
    "  cotan = on the mesh's own triangles (the default of align and match: measured, bench/README).\n"
    "Exit: 0 ok, 2 bad usage, 3 unreadable or invalid input; errors end stderr with\n"
    "{\"error\":\"...\",\"kind\":\"...\"}.\n";

meshmatch::MeshReadOptions read_options(const Args& a) {
  meshmatch::MeshReadOptions o;
  auto it = a.options.find("--weld");
  if (it != a.options.end()) {
    if (it->second == "auto") o.weld = meshmatch::WeldMode::Auto;
    else if (it->second == "always") o.weld = meshmatch::WeldMode::Always;
    else if (it->second == "never") o.weld = meshmatch::WeldMode::Never;
    else throw Error(ErrorKind::Usage, "--weld must be auto, always or never");
  }
  return o;
}

json report_json(const meshmatch::MeshReport& r) {
  return json{{"vertices", r.vertices},
              {"faces", r.faces},
              {"components", r.components},
              {"boundary_loops", r.boundary_loops},
              {"non_manifold_edges", r.non_manifold_edges},
              {"non_manifold_vertices", r.non_manifold_vertices},
              {"degenerate_faces", r.degenerate_faces},
              {"area", r.area},
              {"euler_characteristic", r.euler_characteristic},
              {"genus", r.genus},
              {"edges", r.edges},
              {"boundary_edges", r.boundary_edges},
              {"unreferenced_vertices", r.unreferenced_vertices},
              {"inconsistent_edges", r.inconsistent_edges},
              {"bbox_diagonal", r.bbox_diagonal},
              {"mean_edge_length", r.mean_edge_length},
              {"manifold", r.manifold}};
}

const std::string& one_mesh(const Args& a) {
  if (a.positional.size() != 1) throw Error(ErrorKind::Usage, "expected exactly one MESH argument");
  return a.positional[0];
}

int cmd_info(int argc, char** argv) {
  const Args a = parse(argc, argv, {"--weld"});
  meshmatch::MeshReadStats stats;
  meshmatch::MeshReadOptions ro = read_options(a);
  ro.allow_points = true;  // a point cloud is reported as the mesh `match` builds over it
  meshmatch::Mesh m = meshmatch::read_mesh_file(one_mesh(a), ro, &stats);
  const bool point_cloud = m.F.rows() == 0, normals = point_cloud && m.N.rows() > 0;
  if (point_cloud) m = meshmatch::point_cloud_mesh(m.V, m.N).mesh;
  json j = report_json(meshmatch::mesh_report(m));
  j["welded_vertices"] = stats.welded_vertices;
  j["point_cloud"] = point_cloud;
  j["point_cloud_normals"] = normals;  // the cloud's file gave normals, and the mesh over it used them
  std::cout << j.dump() << "\n";
  return 0;
}

int cmd_spectrum(int argc, char** argv) {
  const Args a = parse(argc, argv, {"--k", "--vectors", "--weld", "--laplacian"});
  const std::string& path = one_mesh(a);
  meshmatch::SpectrumOptions so;
  if (a.options.count("--k")) so.k = static_cast<int>(parse_int(a.options.at("--k"), "--k", 1, 100000));
  const bool want_vectors = a.options.count("--vectors") > 0;
  so.compute_vectors = want_vectors;
  const meshmatch::Mesh m = meshmatch::read_mesh_file(path, read_options(a));
  const auto t0 = std::chrono::steady_clock::now();
  const meshmatch::SpectrumResult r = meshmatch::mesh_spectrum(m, so, laplacian_options(a));
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (want_vectors) {
    const std::string& out = a.options.at("--vectors");
    std::ofstream f(out, std::ios::binary);
    if (!f) throw Error(ErrorKind::Io, "cannot write '" + out + "'");
    // Vertex-major n×k little-endian float64 (row i = eigenvector entries at vertex i).
    const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> rm = r.eigenvectors;
    f.write(reinterpret_cast<const char*>(rm.data()), static_cast<std::streamsize>(rm.size() * sizeof(double)));
    if (!f) throw Error(ErrorKind::Io, "cannot write '" + out + "'");
  }
  json j{{"eigenvalues", std::vector<double>(r.eigenvalues.data(), r.eigenvalues.data() + r.eigenvalues.size())},
         {"seconds", seconds},
         {"vertices", m.num_vertices()},
         {"components", r.components},
         {"laplacian", laplacian_json(r.laplacian)}};
  std::cout << j.dump() << "\n";
  return 0;
}

int cmd_convert(int argc, char** argv) {
  const Args a = parse(argc, argv, {"--weld"});
  if (a.positional.size() != 2) throw Error(ErrorKind::Usage, "convert needs IN and OUT");
  const meshmatch::MeshFormat out_format = meshmatch::format_from_name(a.positional[1]);
  (void)out_format;
  const meshmatch::Mesh m = meshmatch::read_mesh_file(a.positional[0], read_options(a));
  meshmatch::write_mesh_file(m, a.positional[1]);
  std::cout << json{{"vertices", m.num_vertices()}, {"faces", m.num_faces()}, {"written", a.positional[1]}}.dump(-1, ' ', false, json::error_handler_t::replace) << "\n";
  return 0;
}

meshmatch::GeodesicFieldOptions field_options(const Args& a) {
  meshmatch::GeodesicFieldOptions o;
  if (a.options.count("--field")) o.method = meshmatch::field_method_from_name(a.options.at("--field"));
  if (a.options.count("--time-scale")) {
    const std::string& t = a.options.at("--time-scale");
    char* e = nullptr;
    const double v = std::strtod(t.c_str(), &e);
    if (t.empty() || *e || !(v > 0) || !std::isfinite(v)) throw Error(ErrorKind::Usage, "--time-scale must be a positive number");
    o.heat.time_scale = v;
  }
  if (a.options.count("--threads")) o.threads = static_cast<int>(parse_int(a.options.at("--threads"), "--threads", 0, 256));
  o.heat.laplacian = laplacian_options(a);
  return o;
}

std::string format_distance(double d) {
  if (std::isinf(d)) return "inf";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.12g", d);
  return buf;
}

int cmd_distance(int argc, char** argv) {
  const Args a = parse(argc, argv, {"--source", "--field", "--time-scale", "--weld", "--laplacian"});
  const std::string& path = one_mesh(a);
  if (!a.options.count("--source")) throw Error(ErrorKind::Usage, "--source V is required");
  const long long src = parse_int(a.options.at("--source"), "--source", 0, 2'000'000'000);
  const meshmatch::GeodesicFieldOptions fo = field_options(a);
  const meshmatch::Mesh m = meshmatch::read_mesh_file(path, read_options(a));
  if (src >= m.num_vertices())
    throw Error(ErrorKind::Usage, "--source " + std::to_string(src) + " is out of range (the mesh has " +
                                      std::to_string(m.num_vertices()) + " vertices)");
  const meshmatch::GeodesicFieldSolver solver(m, fo);
  const Eigen::VectorXd d = solver.field({static_cast<int>(src)});
  std::string out;
  out.reserve(static_cast<std::size_t>(d.size()) * 14);
  for (Eigen::Index i = 0; i < d.size(); ++i) {
    out += format_distance(d[i]);
    out += '\n';
  }
  std::cout << out;
  return 0;
}

int cmd_geodesic(int argc, char** argv) {
  const Args a = parse(argc, argv, {"--landmarks", "--field", "--seed", "--pairs", "--time-scale", "--threads", "--weld", "--laplacian"});
  const std::string& path = one_mesh(a);
  if (!a.options.count("--landmarks")) throw Error(ErrorKind::Usage, "--landmarks N is required");
  if (!a.options.count("--pairs")) throw Error(ErrorKind::Usage, "--pairs FILE is required");
  meshmatch::LandmarkOptions lo;
  lo.count = static_cast<int>(parse_int(a.options.at("--landmarks"), "--landmarks", 1, 100000));
  if (a.options.count("--seed")) lo.seed = static_cast<std::uint64_t>(parse_int(a.options.at("--seed"), "--seed", 0, 1LL << 62));
  const meshmatch::GeodesicFieldOptions fo = field_options(a);
  const meshmatch::Mesh m = meshmatch::read_mesh_file(path, read_options(a));
  const auto pairs = read_vertex_pairs(a.options.at("--pairs"), m.num_vertices(), m.num_vertices());
  if (lo.count > m.num_vertices()) throw Error(ErrorKind::Usage, "--landmarks exceeds the vertex count");
  const auto t0 = std::chrono::steady_clock::now();
  const meshmatch::GeodesicFieldSolver solver(m, fo);
  const meshmatch::LandmarkBoundsResult r = meshmatch::landmark_bounds(solver, lo);
  const auto t1 = std::chrono::steady_clock::now();
  std::vector<meshmatch::GeodesicBound> b(pairs.size());
  for (std::size_t i = 0; i < pairs.size(); ++i) b[i] = r.bounds.bound(pairs[i].first, pairs[i].second);
  const auto t2 = std::chrono::steady_clock::now();
  json jp = json::array();
  for (std::size_t i = 0; i < pairs.size(); ++i)
    jp.push_back({{"i", pairs[i].first}, {"j", pairs[i].second}, {"lower", b[i].lower}, {"upper", b[i].upper},
                  {"lower_landmark", r.bounds.landmarks()[static_cast<std::size_t>(b[i].lower_landmark)]},
                  {"upper_landmark", r.bounds.landmarks()[static_cast<std::size_t>(b[i].upper_landmark)]}});
  json j{{"landmarks", r.bounds.landmarks()},
         {"field", fo.method == meshmatch::FieldMethod::Heat ? "heat" : "exact"},
         {"laplacian", solver.heat() ? laplacian_json(solver.heat()->laplacian()) : json(nullptr)},  // heat fields only
         {"pairs", jp},
         {"seconds", {{"fields", std::chrono::duration<double>(t1 - t0).count()},
                      {"queries", std::chrono::duration<double>(t2 - t1).count()}}}};
  std::cout << j.dump() << "\n";
  return 0;
}

void print_error(const std::string& message, const std::string& kind) {
  // Messages may quote invalid UTF-8 from the input file: replace it rather than throw.
  std::cerr << json{{"error", message}, {"kind", kind}}.dump(-1, ' ', false, json::error_handler_t::replace) << std::endl;
}

// glibc's allocator for one match (native CLI only; WebAssembly's never returns memory, and a
// library leaves the process's allocator to its application): blocks of up to 32 MB from the
// heap instead of fresh mmaps, and the heap's top returned to the system only beyond 64 MB
// free. By default glibc maps every large temporary afresh or trims the heap after it, so the
// same pages fault in again and again (4 % of a 5k match's samples were page faults): a FAUST
// 5k pair 3.36 → 3.11 s, peak RSS 67 → 66 MB; SCAPE 12.5k 15.9 → 15.4 s, 147 → 154 MB
// (bench/README "Speed / 25 Dec (day)"). Both settings together: either alone was slower than
// neither (3.7 and 3.9 s), each fixing glibc's threshold and disabling its adaptation. Not for
// `ensemble` (no gain there, +14 % RSS). A user's GLIBC_TUNABLES or MALLOC_*_ variables win.
void tune_allocator_for_match() {
#if defined(__GLIBC__)
  const char* tunables = std::getenv("GLIBC_TUNABLES");
  if ((tunables && std::strstr(tunables, "malloc")) || std::getenv("MALLOC_MMAP_THRESHOLD_") || std::getenv("MALLOC_TRIM_THRESHOLD_")) return;
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 64 << 20);
#endif
}
}  // namespace

int main(int argc, char** argv) {
  std::ios::sync_with_stdio(false);
  if (argc < 2) {
    std::cerr << kUsage;
    print_error("no command given", "usage");
    return 2;
  }
  const std::string cmd = argv[1];
  try {
    if (cmd == "--help" || cmd == "-h" || cmd == "help") {
      std::cout << kUsage;
      return 0;
    }
    if (cmd == "--version") {
      std::cout << json{{"version", "0.1.0"}}.dump() << "\n";
      return 0;
    }
    if (cmd == "info") return cmd_info(argc, argv);
    if (cmd == "spectrum") return cmd_spectrum(argc, argv);
    if (cmd == "convert") return cmd_convert(argc, argv);
    if (cmd == "distance") return cmd_distance(argc, argv);
    if (cmd == "geodesic") return cmd_geodesic(argc, argv);
    if (cmd == "align") return meshmatch::cli::cmd_align(argc, argv);
    if (cmd == "evaluate") return meshmatch::cli::cmd_evaluate(argc, argv);
    if (cmd == "match") {
      tune_allocator_for_match();
      return meshmatch::cli::cmd_match(argc, argv);
    }
    if (cmd == "ensemble") return meshmatch::cli::cmd_ensemble(argc, argv);
    if (cmd == "synthesize") return meshmatch::cli::cmd_synthesize(argc, argv);
    if (cmd == "qap") return meshmatch::cli::cmd_qap(argc, argv);
    throw Error(ErrorKind::Usage, "unknown command '" + cmd + "'");
  } catch (const Error& e) {
    if (e.kind() == ErrorKind::Usage) std::cerr << kUsage;
    print_error(e.what(), e.kind_name());
    return e.kind() == ErrorKind::Usage ? 2 : 3;
  } catch (const std::bad_alloc&) {
    print_error("out of memory", "too_large");
    return 3;
  } catch (const std::exception& e) {
    print_error(std::string("internal error: ") + e.what(), "internal");
    return 3;
  }
}
