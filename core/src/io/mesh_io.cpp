#include <meshmatch/io/mesh_io.h>

#include <algorithm>
#include <cctype>
#include <cstring>
#include <cmath>
#include <cstdio>
#include <fstream>

#include <meshmatch/util/error.h>
#include <meshmatch/mesh/weld.h>

namespace meshmatch {

double surface_area(const Mesh& M) {
  double area = 0;
  for (Eigen::Index f = 0; f < M.F.rows(); ++f) {
    const Eigen::Vector3d a = M.V.row(M.F(f, 0)).transpose(), b = M.V.row(M.F(f, 1)).transpose(), c = M.V.row(M.F(f, 2)).transpose();
    area += 0.5 * (b - a).cross(c - a).norm();
  }
  return area;
}

void validate_mesh(const Mesh& mesh, bool allow_points) {
  if (mesh.F.rows() == 0 && !allow_points)
    throw Error(ErrorKind::InvalidMesh, "the mesh has no triangles (point clouds and line sets are not surfaces)");
  if (mesh.V.rows() < 3) throw Error(ErrorKind::InvalidMesh, "the mesh has fewer than 3 vertices");
  for (Eigen::Index i = 0; i < mesh.V.rows(); ++i)
    for (int c = 0; c < 3; ++c)
      if (!std::isfinite(mesh.V(i, c)))
        throw Error(ErrorKind::InvalidMesh,
                    "vertex " + std::to_string(i) + " has a non-finite coordinate (NaN or Inf)");
  const int n = static_cast<int>(mesh.V.rows());
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f)
    for (int c = 0; c < 3; ++c) {
      const int v = mesh.F(f, c);
      if (v < 0 || v >= n)
        throw Error(ErrorKind::InvalidMesh, "face " + std::to_string(f) + " refers to vertex " + std::to_string(v) +
                                                ", but the mesh has " + std::to_string(n) + " vertices");
    }
}

const char* format_name(MeshFormat f) {
  switch (f) {
    case MeshFormat::Off: return "off";
    case MeshFormat::Ply: return "ply";
    case MeshFormat::Obj: return "obj";
    case MeshFormat::Gltf: return "gltf";
    case MeshFormat::Glb: return "glb";
    case MeshFormat::Xyz: return "xyz";
  }
  return "?";
}

MeshFormat format_from_name(const std::string& name_or_path) {
  std::string ext = name_or_path;
  const auto dot = ext.find_last_of('.');
  const auto slash = ext.find_last_of("/\\");
  if (dot != std::string::npos && (slash == std::string::npos || dot > slash)) ext = ext.substr(dot + 1);
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (ext == "off") return MeshFormat::Off;
  if (ext == "ply") return MeshFormat::Ply;
  if (ext == "obj") return MeshFormat::Obj;
  if (ext == "gltf") return MeshFormat::Gltf;
  if (ext == "glb") return MeshFormat::Glb;
  if (ext == "xyz") return MeshFormat::Xyz;
  throw Error(ErrorKind::Unsupported, "unknown mesh format '" + ext + "' (expected off, ply, obj, gltf, glb or xyz)");
}

static Mesh finish(Mesh mesh, MeshFormat format, const MeshReadOptions& options, MeshReadStats* stats) {
  if (format == MeshFormat::Xyz && !options.allow_points)
    throw Error(ErrorKind::InvalidMesh, "an .xyz file holds points only, not a surface");
  validate_mesh(mesh, options.allow_points);
  const bool weld = options.weld == WeldMode::Always ||
                    (options.weld == WeldMode::Auto &&
                     (format == MeshFormat::Gltf || format == MeshFormat::Glb || format == MeshFormat::Obj));
  if (stats) stats->file_vertices = static_cast<std::size_t>(mesh.V.rows());
  // Normals are kept for point clouds only (they orient and separate the umbrellas of
  // point_cloud_mesh), and only if all of them are usable.
  if (mesh.N.rows() > 0) {
    bool usable = mesh.F.rows() == 0 && mesh.N.rows() == mesh.V.rows();
    for (Eigen::Index i = 0; usable && i < mesh.N.rows(); ++i) {
      const double len = mesh.N.row(i).norm();
      usable = std::isfinite(len) && len > 0;
    }
    if (!usable) mesh.N.resize(0, 3);
  }
  if (!weld) return mesh;
  if (mesh.F.rows() == 0) return mesh;  // a point cloud: nothing to weld
  WeldResult w = weld_vertices(mesh, options.weld_tolerance);
  if (stats) stats->welded_vertices = w.merged;
  validate_mesh(w.mesh, options.allow_points);
  return std::move(w.mesh);
}

Mesh read_mesh(const std::uint8_t* data, std::size_t size, MeshFormat format, const MeshReadOptions& options,
               MeshReadStats* stats) {
  MeshReadStats local;
  MeshReadStats* st = stats ? stats : &local;
  *st = MeshReadStats{};
  if (size == 0) throw Error(ErrorKind::Parse, "the file is empty");
  Mesh m;
  switch (format) {
    case MeshFormat::Off: m = read_off(data, size, options.limits, st); break;
    case MeshFormat::Ply: m = read_ply(data, size, options.limits, st); break;
    case MeshFormat::Obj: m = read_obj(data, size, options.limits, st); break;
    case MeshFormat::Gltf: m = read_gltf(data, size, false, "", options.limits, st); break;
    case MeshFormat::Glb: m = read_gltf(data, size, true, "", options.limits, st); break;
    case MeshFormat::Xyz: m = read_xyz(data, size, options.limits); break;
  }
  return finish(std::move(m), format, options, st);
}

Mesh read_xyz(const std::uint8_t* data, std::size_t size, const ReadLimits& limits) {
  // One point per line: x y z [nx ny nz [anything else]], '#' comments. Normals count only
  // when every line has them.
  std::vector<double> v, nv;
  bool normals = true;
  const char* p = reinterpret_cast<const char*>(data);
  const char* end = p + size;
  int lineno = 0;
  while (p < end) {
    const char* eol = static_cast<const char*>(std::memchr(p, '\n', static_cast<std::size_t>(end - p)));
    if (!eol) eol = end;
    std::string line(p, eol);
    p = eol + 1;
    ++lineno;
    const auto hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    double x, y, z, nx, ny, nz;
    char extra;
    const int got = std::sscanf(line.c_str(), " %lf %lf %lf %lf %lf %lf", &x, &y, &z, &nx, &ny, &nz);
    if (got == EOF || (got == 0 && std::sscanf(line.c_str(), " %c", &extra) != 1)) continue;
    if (got < 3) throw Error(ErrorKind::Parse, "XYZ: line " + std::to_string(lineno) + " is not 'x y z'");
    v.insert(v.end(), {x, y, z});
    if (got == 6 && normals)
      nv.insert(nv.end(), {nx, ny, nz});
    else
      normals = false;
    if (v.size() / 3 > limits.max_vertices) throw Error(ErrorKind::TooLarge, "XYZ: too many points");
  }
  Mesh m;
  m.V = Eigen::Map<Vertices>(v.data(), static_cast<Eigen::Index>(v.size() / 3), 3);
  m.F.resize(0, 3);
  if (normals && nv.size() == v.size()) m.N = Eigen::Map<Vertices>(nv.data(), m.V.rows(), 3);
  return m;
}

std::vector<std::uint8_t> read_file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(ErrorKind::Io, "cannot open '" + path + "'");
  in.seekg(0, std::ios::end);
  const std::streamoff len = in.tellg();
  if (len < 0) throw Error(ErrorKind::Io, "cannot read '" + path + "' (not a regular file?)");
  in.seekg(0, std::ios::beg);
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(len));
  if (len > 0 && !in.read(reinterpret_cast<char*>(bytes.data()), len))
    throw Error(ErrorKind::Io, "cannot read '" + path + "'");
  return bytes;
}

Mesh read_mesh_file(const std::string& path, const MeshReadOptions& options, MeshReadStats* stats) {
  const MeshFormat format = format_from_name(path);
  const std::vector<std::uint8_t> bytes = read_file_bytes(path);
  if (format != MeshFormat::Gltf) return read_mesh(bytes.data(), bytes.size(), format, options, stats);
  MeshReadStats local;
  MeshReadStats* st = stats ? stats : &local;
  *st = MeshReadStats{};
  if (bytes.empty()) throw Error(ErrorKind::Parse, "the file is empty");
  std::string dir = ".";
  const auto slash = path.find_last_of("/\\");
  if (slash != std::string::npos) dir = path.substr(0, slash);
  Mesh m = read_gltf(bytes.data(), bytes.size(), false, dir, options.limits, st);
  return finish(std::move(m), format, options, st);
}

std::vector<std::uint8_t> write_mesh(const Mesh& mesh, MeshFormat format) {
  switch (format) {
    case MeshFormat::Off: return write_off(mesh);
    case MeshFormat::Ply: return write_ply(mesh);
    case MeshFormat::Obj: return write_obj(mesh);
    case MeshFormat::Gltf: return write_gltf(mesh, false);
    case MeshFormat::Glb: return write_gltf(mesh, true);
    case MeshFormat::Xyz: {
      std::string s;
      char buf[128];
      for (Eigen::Index i = 0; i < mesh.V.rows(); ++i) {
        std::snprintf(buf, sizeof buf, "%.17g %.17g %.17g\n", mesh.V(i, 0), mesh.V(i, 1), mesh.V(i, 2));
        s += buf;
      }
      return std::vector<std::uint8_t>(s.begin(), s.end());
    }
  }
  return {};
}

void write_mesh_file(const Mesh& mesh, const std::string& path) {
  const std::vector<std::uint8_t> bytes = write_mesh(mesh, format_from_name(path));
  std::ofstream out(path, std::ios::binary);
  if (!out) throw Error(ErrorKind::Io, "cannot write '" + path + "'");
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  if (!out) throw Error(ErrorKind::Io, "cannot write '" + path + "'");
}

}  // namespace meshmatch
