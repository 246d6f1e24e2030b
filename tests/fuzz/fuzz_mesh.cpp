// libFuzzer harness: every mesh reader (OFF, PLY ASCII and binary, OBJ, glTF, GLB, XYZ) through
// read_mesh, then mesh_report on what it accepted. The first byte picks the format and the weld
// mode; the rest is the file. A meshmatch::Error is the expected outcome of bad input; anything
// else (another exception, a crash, a sanitizer report, a hang) is a finding.
//   scripts/fuzz.sh [SECONDS]   (builds with clang -fsanitize=fuzzer,address,undefined)
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>

#include <meshmatch/io/mesh_io.h>
#include <meshmatch/mesh/mesh_report.h>
#include <meshmatch/util/error.h>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace meshmatch;
  if (size < 1) return 0;
  static const MeshFormat formats[] = {MeshFormat::Off, MeshFormat::Ply, MeshFormat::Obj, MeshFormat::Gltf, MeshFormat::Glb, MeshFormat::Xyz};
  const MeshFormat f = formats[data[0] % 6];
  MeshReadOptions o;
  o.weld = (data[0] / 6) % 3 == 0 ? WeldMode::Auto : (data[0] / 6) % 3 == 1 ? WeldMode::Always : WeldMode::Never;
  // Keep the limits small enough that a valid claim cannot exhaust the fuzzer's memory.
  o.limits.max_vertices = 1 << 20;
  o.limits.max_faces = 1 << 21;
  o.allow_points = (data[0] / 18) % 2 == 1;
  try {
    const Mesh m = read_mesh(data + 1, size - 1, f, o);
    (void)mesh_report(m);
  } catch (const Error&) {
    // the typed error: fine
  } catch (const std::exception& e) {
    std::fprintf(stderr, "untyped exception from read_mesh (%s): %s\n", format_name(f), e.what());
    std::abort();
  }
  return 0;
}
