// meshmatch command-line interface. Prints JSON on stdout.
// Exit codes: 0 success, 2 bad usage, 3 unreadable / invalid input (or a numerical
// failure); on failure the last line of stderr is {"error":"…","kind":"…"}.
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "error.h"
#include "laplacian.h"
#include "mesh_io.h"
#include "mesh_report.h"
#include "spectrum.h"

using meshmatch::Error;
using meshmatch::ErrorKind;
using nlohmann::json;

namespace {

const char* kUsage =
    "usage:\n"
    "  meshmatch info MESH [--weld auto|always|never]\n"
    "  meshmatch spectrum MESH [--k K] [--vectors FILE] [--weld auto|always|never]\n"
    "  meshmatch convert IN OUT            (format of each from its extension)\n"
    "  meshmatch --version | --help\n"
    "MESH: .off .ply .obj .gltf .glb. Output: JSON on stdout.\n"
    "Exit: 0 ok, 2 bad usage, 3 unreadable or invalid input; errors end stderr with\n"
    "{\"error\":\"...\",\"kind\":\"...\"}.\n";

struct Args {
  std::vector<std::string> positional;
  std::map<std::string, std::string> options;
};

Args parse(int argc, char** argv, const std::vector<std::string>& known) {
  Args a;
  for (int i = 2; i < argc; ++i) {
    std::string s = argv[i];
    if (s.rfind("--", 0) == 0) {
      std::string value;
      const auto eq = s.find('=');
      if (eq != std::string::npos) {
        value = s.substr(eq + 1);
        s = s.substr(0, eq);
      } else {
        if (i + 1 >= argc) throw Error(ErrorKind::Usage, "option " + s + " needs a value");
        value = argv[++i];
      }
      bool ok = false;
      for (const auto& k : known) ok |= k == s;
      if (!ok) throw Error(ErrorKind::Usage, "unknown option " + s);
      a.options[s] = value;
    } else {
      a.positional.push_back(s);
    }
  }
  return a;
}

long long parse_int(const std::string& s, const char* what, long long lo, long long hi) {
  char* e = nullptr;
  const long long v = std::strtoll(s.c_str(), &e, 10);
  if (s.empty() || *e || v < lo || v > hi)
    throw Error(ErrorKind::Usage, std::string(what) + " must be an integer in [" + std::to_string(lo) + ", " +
                                      std::to_string(hi) + "], got '" + s + "'");
  return v;
}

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
  const meshmatch::Mesh m = meshmatch::read_mesh_file(one_mesh(a), read_options(a), &stats);
  json j = report_json(meshmatch::mesh_report(m));
  j["welded_vertices"] = stats.welded_vertices;
  std::cout << j.dump() << "\n";
  return 0;
}

int cmd_spectrum(int argc, char** argv) {
  const Args a = parse(argc, argv, {"--k", "--vectors", "--weld"});
  const std::string& path = one_mesh(a);
  meshmatch::SpectrumOptions so;
  if (a.options.count("--k")) so.k = static_cast<int>(parse_int(a.options.at("--k"), "--k", 1, 100000));
  const bool want_vectors = a.options.count("--vectors") > 0;
  so.compute_vectors = want_vectors;
  const meshmatch::Mesh m = meshmatch::read_mesh_file(path, read_options(a));
  const auto t0 = std::chrono::steady_clock::now();
  const meshmatch::SpectrumResult r = meshmatch::mesh_spectrum(m, so);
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
         {"components", r.components}};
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
  std::cout << json{{"vertices", m.num_vertices()}, {"faces", m.num_faces()}, {"written", a.positional[1]}}.dump() << "\n";
  return 0;
}

void print_error(const std::string& message, const std::string& kind) {
  std::cerr << json{{"error", message}, {"kind", kind}}.dump() << std::endl;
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
