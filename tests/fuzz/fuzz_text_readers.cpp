// libFuzzer harness: the text readers that take files — QAPLIB problems and solutions, vertex
// id lists (.vts), dense maps, vertex-to-point maps, per-vertex labels and the CLI's
// correspondence pairs. The first byte picks the reader; the rest is written to a temporary
// file it reads. A meshmatch::Error is the expected outcome of bad input; anything else is a
// finding.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <string>
#include <unistd.h>

#include <meshmatch/io/qaplib_io.h>
#include <meshmatch/maps/map_evaluation.h>
#include <meshmatch/mesh/mesh.h>
#include <meshmatch/spectral/shape_descriptors.h>
#include <meshmatch/util/error.h>

#include "cli_common.h"

namespace {
const std::string& path() {
  static const std::string p = [] {
    char tmpl[] = "/tmp/meshmatch-fuzz-XXXXXX";
    const int fd = mkstemp(tmpl);
    if (fd >= 0) close(fd);
    return std::string(tmpl);
  }();
  return p;
}
meshmatch::Mesh tetrahedron() {
  meshmatch::Mesh m;
  m.V.resize(4, 3);
  m.V << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1;
  m.F.resize(4, 3);
  m.F << 0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3;
  return m;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace meshmatch;
  if (size < 1) return 0;
  {
    std::ofstream out(path(), std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data + 1), static_cast<std::streamsize>(size - 1));
  }
  static const Mesh tet = tetrahedron();
  const int which = data[0] % 8;
  try {
    switch (which) {
      case 0: (void)read_qaplib(path()); break;
      case 1: (void)read_qaplib_solution(path()); break;
      case 2: (void)read_vertex_ids(path(), 100); break;
      case 3: (void)read_vertex_ids(path(), 100, 1); break;
      case 4: (void)read_map(path(), 50, 60); break;
      case 5: (void)read_point_map(path(), 4, tet); break;
      case 6: (void)read_labels(path(), 40); break;
      case 7: (void)cli::read_vertex_pairs(path(), 30, 40); break;
    }
  } catch (const Error&) {
    // the typed error: fine
  } catch (const std::exception& e) {
    std::fprintf(stderr, "untyped exception from reader %d: %s\n", which, e.what());
    std::abort();
  }
  return 0;
}
