// OFF reader and writer (Geomview Object File Format): [ST][C][N]OFF, counts, vertices,
// polygons "k i1 … ik [colour]". Polygons are fan-triangulated.
#include <cstdio>
#include <string>
#include <vector>

#include <meshmatch/util/error.h>
#include <meshmatch/io/mesh_io.h>
#include "text_scanner.h"

namespace meshmatch {

Mesh read_off(const std::uint8_t* data, std::size_t size, const ReadLimits& limits, MeshReadStats* stats) {
  detail::TextScanner s(reinterpret_cast<const char*>(data), reinterpret_cast<const char*>(data) + size, "OFF");
  std::string head = s.token();
  long long nv = 0, nf = 0;
  bool keyword = head.size() >= 3 && head.compare(head.size() - 3, 3, "OFF") == 0;
  if (keyword) {
    const std::string prefix = head.substr(0, head.size() - 3);
    for (char c : prefix) {
      if (c == '4' || c == 'n') throw Error(ErrorKind::Unsupported, "OFF: 4D / nD OFF files ('" + head + "') are not supported");
      if (c != 'S' && c != 'T' && c != 'C' && c != 'N') s.fail("'" + head + "' is not an OFF header");
    }
    nv = s.read_int("vertex count");
  } else {
    // Some writers omit the keyword and start with the counts.
    char* e = nullptr;
    nv = std::strtoll(head.c_str(), &e, 10);
    if (head.empty() || e != head.c_str() + head.size()) s.fail("missing 'OFF' header");
  }
  nf = s.read_int("face count");
  (void)s.read_int("edge count");
  s.skip_line();
  if (nv < 0 || nf < 0) s.fail("negative vertex or face count");
  if (static_cast<unsigned long long>(nv) > limits.max_vertices || static_cast<unsigned long long>(nf) > limits.max_faces)
    throw Error(ErrorKind::TooLarge, "OFF: header claims " + std::to_string(nv) + " vertices and " +
                                         std::to_string(nf) + " faces, above the limits");
  // Each vertex needs at least "0 0 0\n" and each face "3 0 1 2\n": refuse headers that
  // claim more than the file can hold before allocating.
  const long double need = 6.0L * nv + 8.0L * nf - 2.0L;
  if (need > static_cast<long double>(s.remaining()))
    s.fail("header claims " + std::to_string(nv) + " vertices and " + std::to_string(nf) +
           " faces, but the file is too short for them (truncated?)");

  Mesh m;
  m.V.resize(nv, 3);
  for (long long i = 0; i < nv; ++i) {
    for (int c = 0; c < 3; ++c) m.V(i, c) = s.read_double("vertex coordinate");
    s.skip_line();  // normals, colours, texture coordinates
  }
  std::vector<int> tri;
  tri.reserve(static_cast<std::size_t>(nf) * 3);
  for (long long f = 0; f < nf; ++f) {
    const long long k = s.read_int("polygon size");
    if (k < 0 || k > 1'000'000) s.fail("face " + std::to_string(f) + " has an invalid vertex count " + std::to_string(k));
    if (static_cast<std::size_t>(k) * 2 > s.remaining() + 1) s.fail("file ends inside face " + std::to_string(f));
    std::vector<long long> poly(static_cast<std::size_t>(k));
    for (long long j = 0; j < k; ++j) {
      poly[static_cast<std::size_t>(j)] = s.read_int("vertex index");
      if (poly[static_cast<std::size_t>(j)] < 0 || poly[static_cast<std::size_t>(j)] >= nv)
        throw Error(ErrorKind::InvalidMesh, "OFF: face " + std::to_string(f) + " refers to vertex " +
                                                std::to_string(poly[static_cast<std::size_t>(j)]) + " of " +
                                                std::to_string(nv));
    }
    s.skip_line();
    if (k < 3) continue;
    if (k > 3 && stats) stats->polygons_triangulated++;
    for (long long j = 1; j + 1 < k; ++j) {
      tri.push_back(static_cast<int>(poly[0]));
      tri.push_back(static_cast<int>(poly[static_cast<std::size_t>(j)]));
      tri.push_back(static_cast<int>(poly[static_cast<std::size_t>(j + 1)]));
    }
    if (tri.size() / 3 > limits.max_faces) throw Error(ErrorKind::TooLarge, "OFF: too many triangles");
  }
  m.F = Eigen::Map<Faces>(tri.data(), static_cast<Eigen::Index>(tri.size() / 3), 3);
  return m;
}

namespace {
void append(std::vector<std::uint8_t>& out, const std::string& s) { out.insert(out.end(), s.begin(), s.end()); }
}  // namespace

std::vector<std::uint8_t> write_off(const Mesh& mesh) {
  std::vector<std::uint8_t> out;
  append(out, "OFF\n" + std::to_string(mesh.V.rows()) + " " + std::to_string(mesh.F.rows()) + " 0\n");
  char buf[128];
  for (Eigen::Index i = 0; i < mesh.V.rows(); ++i) {
    std::snprintf(buf, sizeof buf, "%.17g %.17g %.17g\n", mesh.V(i, 0), mesh.V(i, 1), mesh.V(i, 2));
    append(out, buf);
  }
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    std::snprintf(buf, sizeof buf, "3 %d %d %d\n", mesh.F(f, 0), mesh.F(f, 1), mesh.F(f, 2));
    append(out, buf);
  }
  return out;
}

}  // namespace meshmatch
