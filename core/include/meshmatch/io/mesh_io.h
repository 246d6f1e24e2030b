// meshmatch — reading and writing triangle meshes.
//
// Five formats: glTF 2.0 (.gltf with embedded / data-URI buffers, .glb), Wavefront OBJ,
// OFF and PLY (ASCII, binary little- and big-endian). Every reader
//  - checks counts claimed by a header against the bytes actually present before it
//    allocates anything sized by them, and against ReadLimits;
//  - triangulates polygons by a fan;
//  - throws meshmatch::Error with kind Parse (malformed bytes), InvalidMesh (parsed but
//    unusable: empty, NaN, index out of range), Unsupported or TooLarge, never crashes.
// glTF and OBJ files split vertices at UV / normal seams; their vertices are welded by
// position (see weld.h) so the surface is one connected manifold again. OFF and PLY keep
// the file's vertex order and count (research data refer to vertices by index).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <meshmatch/mesh/mesh.h>

namespace meshmatch {

enum class MeshFormat { Off, Ply, Obj, Gltf, Glb, Xyz };

// "off" | "ply" | "obj" | "gltf" | "glb" | "xyz" (points only: one "x y z [nx ny nz]" per line)
const char* format_name(MeshFormat f);
// From a name ("glb") or a path's extension ("a/b.GLB"); throws Error(Unsupported).
MeshFormat format_from_name(const std::string& name_or_path);

enum class WeldMode {
  Auto,    // weld glTF and OBJ, keep OFF and PLY as they are
  Always,  // weld every format
  Never,   // keep every vertex of the file
};

struct ReadLimits {
  std::size_t max_vertices = 20'000'000;  // more is refused with TooLarge
  std::size_t max_faces = 40'000'000;
};

struct MeshReadOptions {
  WeldMode weld = WeldMode::Auto;
  // Two vertices closer than weld_tolerance × (bounding-box diagonal) are merged.
  double weld_tolerance = 1e-7;
  ReadLimits limits;
  // Accept files without triangles (point clouds: PLY with vertices only, .xyz). The result
  // then has an empty face list; everything else is validated as usual.
  bool allow_points = false;
};

struct MeshReadStats {
  std::size_t file_vertices = 0;    // vertices as stored in the file (all primitives)
  std::size_t welded_vertices = 0;  // how many of them were merged into others
  std::size_t polygons_triangulated = 0;
  std::size_t skipped_primitives = 0;  // glTF points / lines, not surfaces
};

// Read from memory. For .gltf, external buffer files cannot be resolved here: use data
// URIs or .glb. stats may be null.
Mesh read_mesh(const std::uint8_t* data, std::size_t size, MeshFormat format,
               const MeshReadOptions& options = {}, MeshReadStats* stats = nullptr);
// Read a file; the format comes from the extension. A .gltf may reference external
// .bin files next to it.
Mesh read_mesh_file(const std::string& path, const MeshReadOptions& options = {},
                    MeshReadStats* stats = nullptr);

// Per-format readers (also used by read_mesh). base_dir: where a .gltf may find external
// buffers; empty forbids external files.
Mesh read_off(const std::uint8_t* data, std::size_t size, const ReadLimits& limits, MeshReadStats* stats);
Mesh read_ply(const std::uint8_t* data, std::size_t size, const ReadLimits& limits, MeshReadStats* stats);
Mesh read_obj(const std::uint8_t* data, std::size_t size, const ReadLimits& limits, MeshReadStats* stats);
Mesh read_xyz(const std::uint8_t* data, std::size_t size, const ReadLimits& limits);
Mesh read_gltf(const std::uint8_t* data, std::size_t size, bool binary, const std::string& base_dir,
               const ReadLimits& limits, MeshReadStats* stats);

// Writers (used by tests, tools and the default-mesh generator). Output is always a
// complete file in memory.
enum class PlyEncoding { Ascii, BinaryLittleEndian, BinaryBigEndian };
std::vector<std::uint8_t> write_off(const Mesh& mesh);
std::vector<std::uint8_t> write_obj(const Mesh& mesh);
std::vector<std::uint8_t> write_ply(const Mesh& mesh, PlyEncoding encoding = PlyEncoding::BinaryLittleEndian);
// glTF with one buffer as a base64 data URI (binary=false) or a GLB container (binary=true).
std::vector<std::uint8_t> write_gltf(const Mesh& mesh, bool binary);
// The mesh with one glTF morph target per entry of `displacements` (#V × 3 each: the POSITION
// offsets at weight 1; names in mesh.extras.targetNames, the convention three.js and Blender
// read), all weights 0. `extras` (a JSON text, may be empty) goes into the asset's extras.
std::vector<std::uint8_t> write_gltf_morphs(const Mesh& mesh, const std::vector<Vertices>& displacements,
                                            const std::vector<std::string>& names, bool binary,
                                            const std::string& extras_json = "");
std::vector<std::uint8_t> write_mesh(const Mesh& mesh, MeshFormat format);
void write_mesh_file(const Mesh& mesh, const std::string& path);

// Reads a whole file into memory; throws Error(Io).
std::vector<std::uint8_t> read_file_bytes(const std::string& path);

}  // namespace meshmatch
