// Wavefront OBJ reader (tinyobjloader, positions only) and writer. Faces are read
// untriangulated so that tinyobjloader never touches a position through an unchecked
// index; indices are validated here, then polygons are fan-triangulated.
#define TINYOBJLOADER_IMPLEMENTATION
#define TINYOBJLOADER_USE_DOUBLE
#include <tiny_obj_loader.h>

#include <cstdio>
#include <string>
#include <vector>

#include <meshmatch/util/error.h>
#include <meshmatch/io/mesh_io.h>

namespace meshmatch {

Mesh read_obj(const std::uint8_t* data, std::size_t size, const ReadLimits& limits, MeshReadStats* stats) {
  // Cheap pre-count so that absurd files are refused before tinyobjloader allocates.
  std::size_t lines = 1;
  for (std::size_t i = 0; i < size; ++i) lines += data[i] == '\n';
  if (lines > limits.max_vertices + limits.max_faces + 1'000'000)
    throw Error(ErrorKind::TooLarge, "OBJ: " + std::to_string(lines) + " lines is above the limits");

  tinyobj::ObjReaderConfig config;
  config.triangulate = false;
  config.vertex_color = false;
  tinyobj::ObjReader reader;
  const std::string text(reinterpret_cast<const char*>(data), size);
  if (!reader.ParseFromString(text, "", config)) {
    std::string err = reader.Error();
    while (!err.empty() && (err.back() == '\n' || err.back() == '\r')) err.pop_back();
    throw Error(ErrorKind::Parse, "OBJ: " + (err.empty() ? std::string("cannot parse") : err));
  }
  const tinyobj::attrib_t& attrib = reader.GetAttrib();
  const std::size_t nv = attrib.vertices.size() / 3;
  if (nv > limits.max_vertices) throw Error(ErrorKind::TooLarge, "OBJ: too many vertices");
  Mesh m;
  m.V.resize(static_cast<Eigen::Index>(nv), 3);
  for (std::size_t i = 0; i < nv; ++i)
    for (int c = 0; c < 3; ++c) m.V(static_cast<Eigen::Index>(i), c) = attrib.vertices[3 * i + static_cast<std::size_t>(c)];
  std::vector<int> tri;
  for (const tinyobj::shape_t& shape : reader.GetShapes()) {
    if (stats && (!shape.lines.indices.empty() || !shape.points.indices.empty())) stats->skipped_primitives++;
    std::size_t offset = 0;
    for (std::size_t f = 0; f < shape.mesh.num_face_vertices.size(); ++f) {
      const std::size_t k = shape.mesh.num_face_vertices[f];
      if (offset + k > shape.mesh.indices.size()) throw Error(ErrorKind::Parse, "OBJ: inconsistent face data");
      for (std::size_t j = 0; j < k; ++j) {
        const int v = shape.mesh.indices[offset + j].vertex_index;
        if (v < 0 || static_cast<std::size_t>(v) >= nv)
          throw Error(ErrorKind::InvalidMesh, "OBJ: a face of '" + shape.name + "' refers to vertex " +
                                                  std::to_string(v + 1) + " (1-based), but the file has " +
                                                  std::to_string(nv) + " vertices");
      }
      if (k >= 3) {
        if (k > 3 && stats) stats->polygons_triangulated++;
        for (std::size_t j = 1; j + 1 < k; ++j) {
          tri.push_back(shape.mesh.indices[offset].vertex_index);
          tri.push_back(shape.mesh.indices[offset + j].vertex_index);
          tri.push_back(shape.mesh.indices[offset + j + 1].vertex_index);
        }
      }
      offset += k;
      if (tri.size() / 3 > limits.max_faces) throw Error(ErrorKind::TooLarge, "OBJ: too many triangles");
    }
  }
  m.F = Eigen::Map<Faces>(tri.data(), static_cast<Eigen::Index>(tri.size() / 3), 3);
  return m;
}

std::vector<std::uint8_t> write_obj(const Mesh& mesh) {
  std::string s = "# written by meshmatch\n";
  char buf[128];
  for (Eigen::Index i = 0; i < mesh.V.rows(); ++i) {
    std::snprintf(buf, sizeof buf, "v %.17g %.17g %.17g\n", mesh.V(i, 0), mesh.V(i, 1), mesh.V(i, 2));
    s += buf;
  }
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    std::snprintf(buf, sizeof buf, "f %d %d %d\n", mesh.F(f, 0) + 1, mesh.F(f, 1) + 1, mesh.F(f, 2) + 1);
    s += buf;
  }
  return std::vector<std::uint8_t>(s.begin(), s.end());
}

}  // namespace meshmatch
