// glTF 2.0 reader (tinygltf) and writer. Reads every triangle primitive (TRIANGLES,
// TRIANGLE_STRIP, TRIANGLE_FAN) of every node of the default scene with the node's world
// transform; points and lines are skipped (and counted). Accessor ranges are checked here
// against their buffers, since tinygltf does not check them all.
#define TINYGLTF_IMPLEMENTATION
#define TINYGLTF_NO_STB_IMAGE
#define TINYGLTF_NO_STB_IMAGE_WRITE
#define TINYGLTF_NO_EXTERNAL_IMAGE
#define TINYGLTF_USE_CPP14
#include <tiny_gltf.h>

#include <Eigen/Geometry>
#include <cstring>
#include <set>
#include <string>
#include <vector>

#include <meshmatch/util/error.h>
#include <meshmatch/io/mesh_io.h>

namespace meshmatch {

namespace {

[[noreturn]] void fail(const std::string& m) { throw Error(ErrorKind::Parse, "glTF: " + m); }

bool ignore_image(tinygltf::Image*, const int, std::string*, std::string*, int, int, const unsigned char*, int, void*) {
  return true;  // images are irrelevant for geometry
}
bool no_file_exists(const std::string&, void*) { return false; }
std::string same_path(const std::string& p, void*) { return p; }
bool no_read(std::vector<unsigned char>*, std::string* err, const std::string& path, void*) {
  if (err) *err += "external file '" + path + "' cannot be loaded here; embed buffers (data URIs) or use .glb\n";
  return false;
}
bool no_write(std::string*, const std::string&, const std::vector<unsigned char>&, void*) { return false; }

// Checks a GLB container's header and chunk table before tinygltf parses it.
void check_glb_container(const std::uint8_t* d, std::size_t n) {
  auto u32 = [&](std::size_t o) {
    std::uint32_t v;
    std::memcpy(&v, d + o, 4);
    return v;
  };
  if (n < 20) fail("GLB file shorter than its 20-byte header (truncated?)");
  if (std::memcmp(d, "glTF", 4) != 0) fail("missing GLB magic 'glTF'");
  if (u32(4) != 2) fail("GLB version " + std::to_string(u32(4)) + " (only 2 is supported)");
  const std::uint64_t total = u32(8);
  if (total > n) fail("GLB header says " + std::to_string(total) + " bytes but the file has " + std::to_string(n) + " (truncated?)");
  const std::uint64_t json_len = u32(12);
  if (u32(16) != 0x4E4F534Au) fail("the first GLB chunk is not JSON");
  if (20 + json_len > total) fail("the GLB JSON chunk runs past the end of the file");
  std::uint64_t o = 20 + json_len;
  while (o + 8 <= total) {
    const std::uint64_t len = u32(static_cast<std::size_t>(o));
    if (o + 8 + len > total) fail("a GLB chunk runs past the end of the file (truncated?)");
    o += 8 + len;
  }
}

// glTF JSON nests a handful of levels (a node's extensions' objects); "extras" may hold any
// JSON. tinygltf converts extras and extensions recursively, so JSON nested 10^5 levels deep
// overflows the stack (tests/data/malformed/deep_nesting.gltf). Refused before parsing.
constexpr int kMaxJsonDepth = 128;

void check_json_depth(const std::uint8_t* d, std::size_t n) {
  int depth = 0;
  bool in_string = false;
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint8_t c = d[i];
    if (in_string) {
      if (c == '\\') ++i;
      else if (c == '"') in_string = false;
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      if (++depth > kMaxJsonDepth)
        fail("the JSON is nested deeper than " + std::to_string(kMaxJsonDepth) + " levels");
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
}

Eigen::Matrix4d local_transform(const tinygltf::Node& node) {
  Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
  if (node.matrix.size() == 16) {
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) M(r, c) = node.matrix[static_cast<std::size_t>(c * 4 + r)];  // column-major
    return M;
  }
  Eigen::Affine3d T = Eigen::Affine3d::Identity();
  if (node.translation.size() == 3) T.translate(Eigen::Vector3d(node.translation[0], node.translation[1], node.translation[2]));
  if (node.rotation.size() == 4) {
    Eigen::Quaterniond q(node.rotation[3], node.rotation[0], node.rotation[1], node.rotation[2]);  // glTF: x y z w
    if (q.norm() > 0) T.rotate(q.normalized());
  }
  if (node.scale.size() == 3) T.scale(Eigen::Vector3d(node.scale[0], node.scale[1], node.scale[2]));
  return T.matrix();
}

// Bounds-checked view of an accessor: the byte address of element i, component c.
struct AccessorView {
  const unsigned char* base = nullptr;
  std::size_t stride = 0, count = 0, comp_size = 0;
  int comp_type = 0, ncomp = 0;
  bool normalized = false;

  double get(std::size_t i, int c) const {
    const unsigned char* p = base + i * stride + static_cast<std::size_t>(c) * comp_size;
    switch (comp_type) {
      case TINYGLTF_COMPONENT_TYPE_FLOAT: { float v; std::memcpy(&v, p, 4); return v; }
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: { std::uint32_t v; std::memcpy(&v, p, 4); return v; }
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: { std::uint16_t v; std::memcpy(&v, p, 2); return normalized ? v / 65535.0 : v; }
      case TINYGLTF_COMPONENT_TYPE_SHORT: { std::int16_t v; std::memcpy(&v, p, 2); return normalized ? std::max(v / 32767.0, -1.0) : v; }
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return normalized ? p[0] / 255.0 : p[0];
      case TINYGLTF_COMPONENT_TYPE_BYTE: { std::int8_t v; std::memcpy(&v, p, 1); return normalized ? std::max(v / 127.0, -1.0) : v; }
    }
    return 0;
  }
};

AccessorView view_of(const tinygltf::Model& model, int index, const char* what) {
  if (index < 0 || index >= static_cast<int>(model.accessors.size()))
    fail(std::string(what) + " accessor index " + std::to_string(index) + " does not exist");
  const tinygltf::Accessor& a = model.accessors[static_cast<std::size_t>(index)];
  if (a.sparse.isSparse) throw Error(ErrorKind::Unsupported, "glTF: sparse accessors are not supported");
  if (a.bufferView < 0 || a.bufferView >= static_cast<int>(model.bufferViews.size()))
    fail(std::string(what) + " accessor has no valid bufferView");
  const tinygltf::BufferView& bv = model.bufferViews[static_cast<std::size_t>(a.bufferView)];
  if (bv.buffer < 0 || bv.buffer >= static_cast<int>(model.buffers.size())) fail("bufferView refers to a missing buffer");
  const tinygltf::Buffer& buf = model.buffers[static_cast<std::size_t>(bv.buffer)];
  AccessorView v;
  v.comp_type = a.componentType;
  const int cs = tinygltf::GetComponentSizeInBytes(static_cast<std::uint32_t>(a.componentType));
  const int nc = tinygltf::GetNumComponentsInType(static_cast<std::uint32_t>(a.type));
  if (cs <= 0 || nc <= 0 || a.componentType == TINYGLTF_COMPONENT_TYPE_INT || cs == 8)
    fail(std::string(what) + " accessor has an invalid component type or element type");
  v.comp_size = static_cast<std::size_t>(cs);
  v.ncomp = nc;
  v.normalized = a.normalized;
  v.count = a.count;
  const std::size_t elem = v.comp_size * static_cast<std::size_t>(nc);
  v.stride = bv.byteStride ? bv.byteStride : elem;
  if (v.stride < elem) fail(std::string(what) + " bufferView stride is smaller than one element");
  const unsigned long long view_end = static_cast<unsigned long long>(bv.byteOffset) + bv.byteLength;
  if (view_end > buf.data.size()) fail("bufferView " + std::to_string(a.bufferView) + " runs past the end of its buffer");
  if (a.count > 0) {
    const unsigned long long last = static_cast<unsigned long long>(a.byteOffset) + (a.count - 1ULL) * v.stride + elem;
    if (last > bv.byteLength)
      fail(std::string(what) + " accessor " + std::to_string(index) + " (" + std::to_string(a.count) +
           " elements) runs past the end of its bufferView");
  }
  v.base = buf.data.data() + bv.byteOffset + a.byteOffset;
  return v;
}

struct Collector {
  const tinygltf::Model& model;
  const ReadLimits& limits;
  MeshReadStats* stats;
  std::vector<double> V;
  std::vector<int> F;

  void primitive(const tinygltf::Primitive& prim, const Eigen::Matrix4d& M) {
    if (prim.extensions.count("KHR_draco_mesh_compression"))
      throw Error(ErrorKind::Unsupported, "glTF: Draco-compressed primitives are not supported");
    const int mode = prim.mode < 0 ? TINYGLTF_MODE_TRIANGLES : prim.mode;
    if (mode != TINYGLTF_MODE_TRIANGLES && mode != TINYGLTF_MODE_TRIANGLE_STRIP && mode != TINYGLTF_MODE_TRIANGLE_FAN) {
      if (stats) stats->skipped_primitives++;
      return;
    }
    auto it = prim.attributes.find("POSITION");
    if (it == prim.attributes.end()) fail("a triangle primitive has no POSITION attribute");
    const AccessorView pos = view_of(model, it->second, "POSITION");
    if (pos.ncomp != 3) fail("POSITION accessor is not VEC3");
    if (V.size() / 3 + pos.count > limits.max_vertices) throw Error(ErrorKind::TooLarge, "glTF: too many vertices");
    const std::size_t base = V.size() / 3;
    for (std::size_t i = 0; i < pos.count; ++i) {
      const Eigen::Vector4d p(pos.get(i, 0), pos.get(i, 1), pos.get(i, 2), 1.0);
      const Eigen::Vector4d q = M * p;
      V.push_back(q[0]);
      V.push_back(q[1]);
      V.push_back(q[2]);
    }
    std::vector<std::uint32_t> idx;
    if (prim.indices >= 0) {
      const AccessorView ia = view_of(model, prim.indices, "indices");
      if (ia.ncomp != 1 || ia.comp_type == TINYGLTF_COMPONENT_TYPE_FLOAT || ia.comp_type == TINYGLTF_COMPONENT_TYPE_BYTE ||
          ia.comp_type == TINYGLTF_COMPONENT_TYPE_SHORT)
        fail("indices accessor must be SCALAR of unsigned byte, short or int");
      if (ia.count / 3 > limits.max_faces) throw Error(ErrorKind::TooLarge, "glTF: too many triangles");
      idx.resize(ia.count);
      for (std::size_t i = 0; i < ia.count; ++i) {
        const double v = ia.get(i, 0);
        if (v >= static_cast<double>(pos.count))
          throw Error(ErrorKind::InvalidMesh, "glTF: index " + std::to_string(static_cast<unsigned long long>(v)) +
                                                  " is out of range for " + std::to_string(pos.count) + " vertices");
        idx[i] = static_cast<std::uint32_t>(v);
      }
    } else {
      idx.resize(pos.count);
      for (std::size_t i = 0; i < pos.count; ++i) idx[i] = static_cast<std::uint32_t>(i);
    }
    const bool flip = M.topLeftCorner<3, 3>().determinant() < 0;  // mirrored nodes reverse winding
    auto tri = [&](std::uint32_t a, std::uint32_t b, std::uint32_t c) {
      if (flip) std::swap(b, c);
      F.push_back(static_cast<int>(base + a));
      F.push_back(static_cast<int>(base + b));
      F.push_back(static_cast<int>(base + c));
    };
    if (mode == TINYGLTF_MODE_TRIANGLES) {
      for (std::size_t i = 0; i + 2 < idx.size(); i += 3) tri(idx[i], idx[i + 1], idx[i + 2]);
    } else if (mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
      for (std::size_t i = 0; i + 2 < idx.size(); ++i)
        if (i % 2 == 0) tri(idx[i], idx[i + 1], idx[i + 2]);
        else tri(idx[i + 1], idx[i], idx[i + 2]);
    } else {
      for (std::size_t i = 1; i + 1 < idx.size(); ++i) tri(idx[0], idx[i], idx[i + 1]);
    }
    if (F.size() / 3 > limits.max_faces) throw Error(ErrorKind::TooLarge, "glTF: too many triangles");
  }

  void node(int index, const Eigen::Matrix4d& parent, std::vector<int>& path) {
    if (index < 0 || index >= static_cast<int>(model.nodes.size())) fail("node index " + std::to_string(index) + " does not exist");
    for (int p : path)
      if (p == index) fail("the node hierarchy has a cycle through node " + std::to_string(index));
    if (path.size() > 256) fail("the node hierarchy is deeper than 256");
    const tinygltf::Node& n = model.nodes[static_cast<std::size_t>(index)];
    const Eigen::Matrix4d M = parent * local_transform(n);
    if (n.mesh >= 0) {
      if (n.mesh >= static_cast<int>(model.meshes.size())) fail("node refers to mesh " + std::to_string(n.mesh) + ", which does not exist");
      for (const tinygltf::Primitive& prim : model.meshes[static_cast<std::size_t>(n.mesh)].primitives) primitive(prim, M);
    }
    path.push_back(index);
    for (int c : n.children) node(c, M, path);
    path.pop_back();
  }
};

}  // namespace

Mesh read_gltf(const std::uint8_t* data, std::size_t size, bool binary, const std::string& base_dir,
               const ReadLimits& limits, MeshReadStats* stats) {
  if (size >= 0xFFFFFFFFull) throw Error(ErrorKind::TooLarge, "glTF: files of 4 GiB or more are not supported");
  if (binary) {
    check_glb_container(data, size);
    std::uint32_t json_len;
    std::memcpy(&json_len, data + 12, 4);
    check_json_depth(data + 20, json_len);
  } else {
    check_json_depth(data, size);
  }
  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(ignore_image, nullptr);
  if (base_dir.empty()) {
    tinygltf::FsCallbacks fs{no_file_exists, same_path, no_read, no_write, nullptr};
    loader.SetFsCallbacks(fs);
  }
  tinygltf::Model model;
  std::string err, warn;
  const bool ok = binary ? loader.LoadBinaryFromMemory(&model, &err, &warn, data, static_cast<unsigned int>(size), base_dir)
                         : loader.LoadASCIIFromString(&model, &err, &warn, reinterpret_cast<const char*>(data),
                                                      static_cast<unsigned int>(size), base_dir);
  if (!ok) {
    while (!err.empty() && (err.back() == '\n' || err.back() == '\r')) err.pop_back();
    fail(err.empty() ? std::string("cannot parse") : err);
  }
  for (const std::string& ext : model.extensionsRequired)
    if (ext == "KHR_draco_mesh_compression" || ext == "EXT_meshopt_compression")
      throw Error(ErrorKind::Unsupported, "glTF: required extension " + ext + " is not supported");

  Collector col{model, limits, stats, {}, {}};
  std::vector<int> path;
  const Eigen::Matrix4d I = Eigen::Matrix4d::Identity();
  if (!model.scenes.empty()) {
    int s = model.defaultScene;
    if (s < 0 || s >= static_cast<int>(model.scenes.size())) s = 0;
    for (int n : model.scenes[static_cast<std::size_t>(s)].nodes) col.node(n, I, path);
  } else {
    // No scene: every root node (a node nobody lists as child).
    std::vector<char> is_child(model.nodes.size(), 0);
    for (const tinygltf::Node& n : model.nodes)
      for (int c : n.children)
        if (c >= 0 && c < static_cast<int>(is_child.size())) is_child[static_cast<std::size_t>(c)] = 1;
    for (std::size_t i = 0; i < model.nodes.size(); ++i)
      if (!is_child[i]) col.node(static_cast<int>(i), I, path);
  }
  Mesh m;
  m.V = Eigen::Map<Vertices>(col.V.data(), static_cast<Eigen::Index>(col.V.size() / 3), 3);
  m.F = Eigen::Map<Faces>(col.F.data(), static_cast<Eigen::Index>(col.F.size() / 3), 3);
  if (m.F.rows() == 0) {
    const bool had_other = stats && stats->skipped_primitives > 0;
    throw Error(ErrorKind::InvalidMesh, had_other ? "glTF: the file has only point or line primitives, no triangles"
                                                  : "glTF: the scene contains no triangle primitives");
  }
  return m;
}

std::vector<std::uint8_t> write_gltf(const Mesh& mesh, bool binary) { return write_gltf_morphs(mesh, {}, {}, binary); }

std::vector<std::uint8_t> write_gltf_morphs(const Mesh& mesh, const std::vector<Vertices>& displacements,
                                            const std::vector<std::string>& names, bool binary, const std::string& extras_json) {
  const std::size_t nv = static_cast<std::size_t>(mesh.V.rows()), nf = static_cast<std::size_t>(mesh.F.rows());
  const std::size_t nt = displacements.size();
  for (const Vertices& d : displacements)
    if (static_cast<std::size_t>(d.rows()) != nv) throw Error(ErrorKind::Usage, "glTF morph target: one offset per vertex is needed");
  std::vector<unsigned char> bin((nv * 12) * (1 + nt) + nf * 12);
  auto put_vec3 = [&](std::size_t offset, const Vertices& X, std::vector<double>& lo, std::vector<double>& hi) {
    lo.assign(3, std::numeric_limits<double>::max());
    hi.assign(3, -std::numeric_limits<double>::max());
    for (std::size_t i = 0; i < nv; ++i)
      for (int c = 0; c < 3; ++c) {
        const float v = static_cast<float>(X(static_cast<Eigen::Index>(i), c));
        std::memcpy(&bin[offset + i * 12 + static_cast<std::size_t>(c) * 4], &v, 4);
        lo[static_cast<std::size_t>(c)] = std::min<double>(lo[static_cast<std::size_t>(c)], v);
        hi[static_cast<std::size_t>(c)] = std::max<double>(hi[static_cast<std::size_t>(c)], v);
      }
  };
  tinygltf::Model model;
  model.asset.version = "2.0";
  model.asset.generator = "meshmatch";
  if (!extras_json.empty()) {  // a JSON object of numbers, strings and arrays (the caller's)
    tinygltf::Value v;
    if (!tinygltf::ParseJsonAsValue(&v, nlohmann::json::parse(extras_json)))
      throw Error(ErrorKind::Usage, "glTF extras: not a JSON value");
    model.asset.extras = v;
  }
  auto add_view = [&](std::size_t offset, std::size_t length, int target) {
    tinygltf::BufferView bv;
    bv.buffer = 0;
    bv.byteOffset = offset;
    bv.byteLength = length;
    bv.target = target;
    model.bufferViews.push_back(bv);
    return static_cast<int>(model.bufferViews.size()) - 1;
  };
  auto add_accessor = [&](int view, int type, int ctype, std::size_t count, const std::vector<double>& lo, const std::vector<double>& hi) {
    tinygltf::Accessor a;
    a.bufferView = view;
    a.componentType = ctype;
    a.count = count;
    a.type = type;
    a.minValues = lo;
    a.maxValues = hi;
    model.accessors.push_back(a);
    return static_cast<int>(model.accessors.size()) - 1;
  };
  std::vector<double> lo, hi;
  put_vec3(0, mesh.V, lo, hi);
  const int pos = add_accessor(add_view(0, nv * 12, TINYGLTF_TARGET_ARRAY_BUFFER), TINYGLTF_TYPE_VEC3, TINYGLTF_COMPONENT_TYPE_FLOAT, nv, lo, hi);
  tinygltf::Primitive prim;
  prim.attributes["POSITION"] = pos;
  for (std::size_t t = 0; t < nt; ++t) {
    const std::size_t off = nv * 12 * (1 + t);
    put_vec3(off, displacements[t], lo, hi);
    const int acc = add_accessor(add_view(off, nv * 12, TINYGLTF_TARGET_ARRAY_BUFFER), TINYGLTF_TYPE_VEC3, TINYGLTF_COMPONENT_TYPE_FLOAT, nv, lo, hi);
    prim.targets.push_back({{"POSITION", acc}});
  }
  const std::size_t ioff = nv * 12 * (1 + nt);
  for (std::size_t f = 0; f < nf; ++f)
    for (int c = 0; c < 3; ++c) {
      const std::uint32_t v = static_cast<std::uint32_t>(mesh.F(static_cast<Eigen::Index>(f), c));
      std::memcpy(&bin[ioff + f * 12 + static_cast<std::size_t>(c) * 4], &v, 4);
    }
  prim.indices = add_accessor(add_view(ioff, nf * 12, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER), TINYGLTF_TYPE_SCALAR,
                              TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, nf * 3, {}, {});
  prim.mode = TINYGLTF_MODE_TRIANGLES;
  tinygltf::Buffer buffer;
  buffer.data = bin;
  model.buffers.push_back(buffer);
  tinygltf::Mesh gm;
  gm.primitives.push_back(prim);
  gm.weights.assign(nt, 0.0);
  if (!names.empty()) {
    tinygltf::Value::Array arr;
    for (const std::string& nm : names) arr.emplace_back(nm);
    tinygltf::Value::Object obj;
    obj["targetNames"] = tinygltf::Value(arr);
    gm.extras = tinygltf::Value(obj);
  }
  model.meshes.push_back(gm);
  tinygltf::Node node;
  node.mesh = 0;
  model.nodes.push_back(node);
  tinygltf::Scene scene;
  scene.nodes.push_back(0);
  model.scenes.push_back(scene);
  model.defaultScene = 0;
  tinygltf::TinyGLTF writer;
  std::ostringstream os;
  if (!writer.WriteGltfSceneToStream(&model, os, false, binary)) throw Error(ErrorKind::Io, "glTF: cannot serialize");
  const std::string s = os.str();
  return std::vector<std::uint8_t>(s.begin(), s.end());
}

}  // namespace meshmatch
