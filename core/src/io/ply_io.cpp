// PLY reader and writer: ASCII, binary_little_endian and binary_big_endian 1.0. Reads the
// x/y/z (and, for point clouds, nx/ny/nz) properties of "vertex" and the vertex_indices (or
// vertex_index) list of "face";
// every other element and property is skipped. Polygons are fan-triangulated.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <sstream>
#include <string>
#include <vector>

#include <meshmatch/util/error.h>
#include <meshmatch/io/mesh_io.h>
#include "text_scanner.h"

namespace meshmatch {

namespace {

enum class Type { I8, U8, I16, U16, I32, U32, F32, F64 };

int type_size(Type t) {
  switch (t) {
    case Type::I8: case Type::U8: return 1;
    case Type::I16: case Type::U16: return 2;
    case Type::I32: case Type::U32: case Type::F32: return 4;
    case Type::F64: return 8;
  }
  return 0;
}

Type parse_type(const std::string& s) {
  if (s == "char" || s == "int8") return Type::I8;
  if (s == "uchar" || s == "uint8") return Type::U8;
  if (s == "short" || s == "int16") return Type::I16;
  if (s == "ushort" || s == "uint16") return Type::U16;
  if (s == "int" || s == "int32") return Type::I32;
  if (s == "uint" || s == "uint32") return Type::U32;
  if (s == "float" || s == "float32") return Type::F32;
  if (s == "double" || s == "float64") return Type::F64;
  throw Error(ErrorKind::Parse, "PLY: unknown property type '" + s + "'");
}

struct Property {
  std::string name;
  bool is_list = false;
  Type count_type = Type::U8;
  Type type = Type::F32;
};

struct Element {
  std::string name;
  unsigned long long count = 0;
  std::vector<Property> props;
};

enum class Encoding { Ascii, LE, BE };

[[noreturn]] void fail(const std::string& m) { throw Error(ErrorKind::Parse, "PLY: " + m); }

// A face list's vertex index, read as a number: it must be an integer that fits (a NaN, an
// infinity or 1e300 cast to an integer is undefined behaviour; the range check comes later).
long long index_of(double v) {
  if (!(v == std::floor(v) && std::abs(v) <= 9.0e15)) fail("a face's vertex index is not an integer");
  return static_cast<long long>(v);
}

class BinaryReader {
 public:
  BinaryReader(const std::uint8_t* p, const std::uint8_t* end, bool big) : p_(p), end_(end), big_(big) {}
  double read(Type t) {
    const int n = type_size(t);
    if (end_ - p_ < n) fail("file ends before the data its header describes (truncated?)");
    std::uint8_t b[8];
    std::memcpy(b, p_, static_cast<std::size_t>(n));
    p_ += n;
    const bool host_big = false;  // x86, arm and wasm are little-endian
    if (big_ != host_big)
      for (int i = 0; i < n / 2; ++i) std::swap(b[i], b[n - 1 - i]);
    switch (t) {
      case Type::I8: { std::int8_t v; std::memcpy(&v, b, 1); return v; }
      case Type::U8: return b[0];
      case Type::I16: { std::int16_t v; std::memcpy(&v, b, 2); return v; }
      case Type::U16: { std::uint16_t v; std::memcpy(&v, b, 2); return v; }
      case Type::I32: { std::int32_t v; std::memcpy(&v, b, 4); return v; }
      case Type::U32: { std::uint32_t v; std::memcpy(&v, b, 4); return v; }
      case Type::F32: { float v; std::memcpy(&v, b, 4); return v; }
      case Type::F64: { double v; std::memcpy(&v, b, 8); return v; }
    }
    return 0;
  }
  std::size_t remaining() const { return static_cast<std::size_t>(end_ - p_); }

 private:
  const std::uint8_t* p_;
  const std::uint8_t* end_;
  bool big_;
};

}  // namespace

Mesh read_ply(const std::uint8_t* data, std::size_t size, const ReadLimits& limits, MeshReadStats* stats) {
  // --- header ---
  const char* text = reinterpret_cast<const char*>(data);
  const std::size_t max_header = std::min<std::size_t>(size, 1 << 20);
  std::size_t header_end = std::string::npos;
  for (std::size_t i = 0; i + 10 <= max_header; ++i) {
    if (std::memcmp(text + i, "end_header", 10) == 0 && (i == 0 || text[i - 1] == '\n')) {
      std::size_t j = i + 10;
      while (j < size && text[j] == '\r') ++j;
      if (j < size && text[j] == '\n') ++j;
      header_end = j;
      break;
    }
  }
  if (size < 4 || std::memcmp(text, "ply", 3) != 0) fail("missing 'ply' magic");
  if (header_end == std::string::npos) fail("no 'end_header' line within the first MiB");
  std::istringstream hs(std::string(text, header_end));
  std::string line;
  std::vector<Element> elements;
  Encoding enc = Encoding::Ascii;
  bool have_format = false;
  while (std::getline(hs, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream ls(line);
    std::string kw;
    ls >> kw;
    if (kw == "format") {
      std::string f, v;
      ls >> f >> v;
      if (f == "ascii") enc = Encoding::Ascii;
      else if (f == "binary_little_endian") enc = Encoding::LE;
      else if (f == "binary_big_endian") enc = Encoding::BE;
      else fail("unknown format '" + f + "'");
      have_format = true;
    } else if (kw == "element") {
      Element e;
      std::string count;
      ls >> e.name >> count;
      char* endp = nullptr;
      errno = 0;
      e.count = std::strtoull(count.c_str(), &endp, 10);
      if (count.empty() || *endp || count[0] == '-') fail("bad element count '" + count + "' for '" + e.name + "'");
      if (errno == ERANGE) fail("element count '" + count.substr(0, 30) + "' for '" + e.name + "' is beyond 2^64");
      elements.push_back(e);
    } else if (kw == "property") {
      if (elements.empty()) fail("property before any element");
      Property p;
      std::string t;
      ls >> t;
      if (t == "list") {
        std::string ct, it;
        ls >> ct >> it >> p.name;
        p.is_list = true;
        p.count_type = parse_type(ct);
        p.type = parse_type(it);
        if (p.count_type == Type::F32 || p.count_type == Type::F64) fail("list count of floating type");
      } else {
        p.type = parse_type(t);
        ls >> p.name;
      }
      elements.back().props.push_back(p);
    } else if (kw == "ply" || kw == "comment" || kw == "obj_info" || kw == "end_header" || kw.empty()) {
    } else {
      fail("unknown header line '" + line + "'");
    }
  }
  if (!have_format) fail("missing 'format' line");

  // --- locate what we need ---
  int vx = -1, vy = -1, vz = -1, fidx = -1, nx = -1, ny = -1, nz = -1;
  const Element* vert = nullptr;
  const Element* face = nullptr;
  for (const Element& e : elements) {
    if (e.name == "vertex") {
      vert = &e;
      for (std::size_t i = 0; i < e.props.size(); ++i) {
        if (e.props[i].name == "x" && !e.props[i].is_list) vx = static_cast<int>(i);
        if (e.props[i].name == "y" && !e.props[i].is_list) vy = static_cast<int>(i);
        if (e.props[i].name == "z" && !e.props[i].is_list) vz = static_cast<int>(i);
        if (e.props[i].name == "nx" && !e.props[i].is_list) nx = static_cast<int>(i);
        if (e.props[i].name == "ny" && !e.props[i].is_list) ny = static_cast<int>(i);
        if (e.props[i].name == "nz" && !e.props[i].is_list) nz = static_cast<int>(i);
      }
    } else if (e.name == "face") {
      face = &e;
      for (std::size_t i = 0; i < e.props.size(); ++i)
        if ((e.props[i].name == "vertex_indices" || e.props[i].name == "vertex_index") && e.props[i].is_list)
          fidx = static_cast<int>(i);
    }
  }
  if (!vert) fail("no 'vertex' element");
  if (vx < 0 || vy < 0 || vz < 0) fail("the vertex element lacks x, y or z");
  if (face && face->count > 0 && fidx < 0) fail("the face element has no vertex_indices list");
  if (vert->count > limits.max_vertices) throw Error(ErrorKind::TooLarge, "PLY: " + std::to_string(vert->count) + " vertices is above the limit");
  if (face && face->count > limits.max_faces) throw Error(ErrorKind::TooLarge, "PLY: " + std::to_string(face->count) + " faces is above the limit");

  // Refuse counts the remaining bytes cannot hold, before allocating anything.
  const std::size_t body = size - header_end;
  long double need = 0;
  for (const Element& e : elements) {
    long double per = 0;
    for (const Property& p : e.props)
      per += enc == Encoding::Ascii ? 2.0L : (p.is_list ? type_size(p.count_type) : type_size(p.type));
    need += per * static_cast<long double>(e.count);
  }
  if (need > static_cast<long double>(body) + 1)
    fail("the header claims more data than the file holds (truncated, or a bogus element count)");

  Mesh m;
  m.V.resize(static_cast<Eigen::Index>(vert->count), 3);
  const bool with_normals = nx >= 0 && ny >= 0 && nz >= 0;  // (kept for point clouds only: mesh_io's finish)
  if (with_normals) m.N.resize(static_cast<Eigen::Index>(vert->count), 3);
  // Property pi of vertex r (both encodings).
  auto store_vertex = [&](unsigned long long r, int pi, double v) {
    const Eigen::Index row = static_cast<Eigen::Index>(r);
    if (pi == vx) m.V(row, 0) = v;
    if (pi == vy) m.V(row, 1) = v;
    if (pi == vz) m.V(row, 2) = v;
    if (with_normals) {
      if (pi == nx) m.N(row, 0) = v;
      if (pi == ny) m.N(row, 1) = v;
      if (pi == nz) m.N(row, 2) = v;
    }
  };
  std::vector<int> tri;
  std::vector<long long> poly;
  const long long nv = static_cast<long long>(vert->count);

  auto emit_face = [&](unsigned long long f) {
    for (long long v : poly)
      if (v < 0 || v >= nv)
        throw Error(ErrorKind::InvalidMesh, "PLY: face " + std::to_string(f) + " refers to vertex " + std::to_string(v) +
                                                " of " + std::to_string(nv));
    if (poly.size() < 3) return;
    if (poly.size() > 3 && stats) stats->polygons_triangulated++;
    for (std::size_t j = 1; j + 1 < poly.size(); ++j) {
      tri.push_back(static_cast<int>(poly[0]));
      tri.push_back(static_cast<int>(poly[j]));
      tri.push_back(static_cast<int>(poly[j + 1]));
    }
    if (tri.size() / 3 > limits.max_faces) throw Error(ErrorKind::TooLarge, "PLY: too many triangles");
  };

  if (enc == Encoding::Ascii) {
    detail::TextScanner s(text + header_end, text + size, "PLY");
    s.set_comments(false);
    for (const Element& e : elements) {
      if (e.props.empty()) continue;  // no data, whatever its count (a loop over 2^64 empty rows hangs)
      const bool is_v = &e == vert, is_f = &e == face;
      for (unsigned long long r = 0; r < e.count; ++r) {
        for (std::size_t pi = 0; pi < e.props.size(); ++pi) {
          const Property& p = e.props[pi];
          if (p.is_list) {
            const long long k = s.read_int("list length");
            if (k < 0 || static_cast<unsigned long long>(k) * 2 > s.remaining() + 1) fail("bad list length " + std::to_string(k));
            if (is_f && static_cast<int>(pi) == fidx) poly.clear();
            for (long long j = 0; j < k; ++j) {
              const double v = s.read_double("list item");
              if (is_f && static_cast<int>(pi) == fidx) poly.push_back(index_of(v));
            }
            if (is_f && static_cast<int>(pi) == fidx) emit_face(r);
          } else {
            const double v = s.read_double("property value");
            if (is_v) store_vertex(r, static_cast<int>(pi), v);
          }
        }
      }
    }
  } else {
    BinaryReader br(data + header_end, data + size, enc == Encoding::BE);
    for (const Element& e : elements) {
      if (e.props.empty()) continue;  // no data, whatever its count (a loop over 2^64 empty rows hangs)
      const bool is_v = &e == vert, is_f = &e == face;
      for (unsigned long long r = 0; r < e.count; ++r) {
        for (std::size_t pi = 0; pi < e.props.size(); ++pi) {
          const Property& p = e.props[pi];
          if (p.is_list) {
            const double kd = br.read(p.count_type);
            if (!(kd >= 0 && kd <= 4294967295.0 && kd == std::floor(kd))) fail("bad list length");
            const unsigned long long k = static_cast<unsigned long long>(kd);
            if (k * static_cast<unsigned long long>(type_size(p.type)) > br.remaining())
              fail("file ends inside a list (truncated?)");
            const bool keep = is_f && static_cast<int>(pi) == fidx;
            if (keep) poly.clear();
            for (unsigned long long j = 0; j < k; ++j) {
              const double v = br.read(p.type);
              if (keep) poly.push_back(index_of(v));
            }
            if (keep) emit_face(r);
          } else {
            const double v = br.read(p.type);
            if (is_v) store_vertex(r, static_cast<int>(pi), v);
          }
        }
      }
    }
  }
  m.F = Eigen::Map<Faces>(tri.data(), static_cast<Eigen::Index>(tri.size() / 3), 3);
  return m;
}

std::vector<std::uint8_t> write_ply(const Mesh& mesh, PlyEncoding encoding) {
  std::string header = "ply\nformat ";
  header += encoding == PlyEncoding::Ascii ? "ascii" : encoding == PlyEncoding::BinaryLittleEndian ? "binary_little_endian" : "binary_big_endian";
  header += " 1.0\ncomment written by meshmatch\nelement vertex " + std::to_string(mesh.V.rows()) +
            "\nproperty double x\nproperty double y\nproperty double z\nelement face " + std::to_string(mesh.F.rows()) +
            "\nproperty list uchar int vertex_indices\nend_header\n";
  std::vector<std::uint8_t> out(header.begin(), header.end());
  if (encoding == PlyEncoding::Ascii) {
    char buf[128];
    for (Eigen::Index i = 0; i < mesh.V.rows(); ++i) {
      const int n = std::snprintf(buf, sizeof buf, "%.17g %.17g %.17g\n", mesh.V(i, 0), mesh.V(i, 1), mesh.V(i, 2));
      out.insert(out.end(), buf, buf + n);
    }
    for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
      const int n = std::snprintf(buf, sizeof buf, "3 %d %d %d\n", mesh.F(f, 0), mesh.F(f, 1), mesh.F(f, 2));
      out.insert(out.end(), buf, buf + n);
    }
    return out;
  }
  const bool big = encoding == PlyEncoding::BinaryBigEndian;
  auto put = [&](const void* p, int n) {
    std::uint8_t b[8];
    std::memcpy(b, p, static_cast<std::size_t>(n));
    if (big)
      for (int i = 0; i < n / 2; ++i) std::swap(b[i], b[n - 1 - i]);
    out.insert(out.end(), b, b + n);
  };
  for (Eigen::Index i = 0; i < mesh.V.rows(); ++i)
    for (int c = 0; c < 3; ++c) put(&mesh.V(i, c), 8);
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    const std::uint8_t three = 3;
    out.push_back(three);
    for (int c = 0; c < 3; ++c) {
      const std::int32_t v = mesh.F(f, c);
      put(&v, 4);
    }
  }
  return out;
}

}  // namespace meshmatch
