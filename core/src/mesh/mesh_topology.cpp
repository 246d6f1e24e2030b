#include <meshmatch/mesh/mesh_topology.h>

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace meshmatch {

MeshTopology mesh_topology(const Mesh& mesh) {
  const int nf = static_cast<int>(mesh.F.rows()), nv = static_cast<int>(mesh.V.rows());
  MeshTopology t;
  t.opposite.assign(static_cast<std::size_t>(3 * nf), -1);
  t.length.resize(static_cast<std::size_t>(3 * nf));
  t.angle.resize(static_cast<std::size_t>(3 * nf));
  t.angle_sum.assign(static_cast<std::size_t>(nv), 0.0);
  t.boundary.assign(static_cast<std::size_t>(nv), 0);
  struct Key {
    std::uint64_t key;
    int he;
  };
  std::vector<Key> keys;
  keys.reserve(static_cast<std::size_t>(3 * nf));
  double total = 0;
  for (int f = 0; f < nf; ++f)
    for (int c = 0; c < 3; ++c) {
      const int a = mesh.F(f, c), b = mesh.F(f, (c + 1) % 3), o = mesh.F(f, (c + 2) % 3);
      const int h = 3 * f + c;
      t.length[static_cast<std::size_t>(h)] = (mesh.V.row(b) - mesh.V.row(a)).norm();
      total += t.length[static_cast<std::size_t>(h)];
      const Eigen::RowVector3d u = mesh.V.row(b) - mesh.V.row(a), v = mesh.V.row(o) - mesh.V.row(a);
      const double ang = std::atan2(u.cross(v).norm(), u.dot(v));
      t.angle[static_cast<std::size_t>(h)] = ang;
      t.angle_sum[static_cast<std::size_t>(a)] += ang;
      const std::uint32_t lo = static_cast<std::uint32_t>(std::min(a, b)), hi = static_cast<std::uint32_t>(std::max(a, b));
      keys.push_back({(static_cast<std::uint64_t>(lo) << 32) | hi, h});
    }
  t.mean_edge_length = nf ? total / (3.0 * nf) : 0.0;
  std::sort(keys.begin(), keys.end(), [](const Key& x, const Key& y) { return x.key != y.key ? x.key < y.key : x.he < y.he; });
  for (std::size_t i = 0; i < keys.size();) {
    std::size_t j = i;
    while (j < keys.size() && keys[j].key == keys[i].key) ++j;
    if (j - i == 2) {
      t.opposite[static_cast<std::size_t>(keys[i].he)] = keys[i + 1].he;
      t.opposite[static_cast<std::size_t>(keys[i + 1].he)] = keys[i].he;
    } else {
      for (std::size_t k = i; k < j; ++k) {
        const int h = keys[k].he;
        t.boundary[static_cast<std::size_t>(mesh.F(h / 3, h % 3))] = 1;
        t.boundary[static_cast<std::size_t>(mesh.F(h / 3, (h % 3 + 1) % 3))] = 1;
      }
    }
    i = j;
  }
  t.vertex_face_start.assign(static_cast<std::size_t>(nv) + 1, 0);
  for (int f = 0; f < nf; ++f)
    for (int c = 0; c < 3; ++c) t.vertex_face_start[static_cast<std::size_t>(mesh.F(f, c)) + 1]++;
  for (int v = 0; v < nv; ++v) t.vertex_face_start[static_cast<std::size_t>(v) + 1] += t.vertex_face_start[static_cast<std::size_t>(v)];
  t.vertex_corners.resize(static_cast<std::size_t>(3 * nf));
  std::vector<int> fill(t.vertex_face_start.begin(), t.vertex_face_start.end() - 1);
  for (int f = 0; f < nf; ++f)
    for (int c = 0; c < 3; ++c) t.vertex_corners[static_cast<std::size_t>(fill[static_cast<std::size_t>(mesh.F(f, c))]++)] = 3 * f + c;
  return t;
}

}  // namespace meshmatch
