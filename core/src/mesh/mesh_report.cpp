#include <meshmatch/mesh/mesh_report.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cstdint>
#include <unordered_map>
#include <vector>

#include <meshmatch/util/union_find.h>

namespace meshmatch {

MeshReport mesh_report(const Mesh& mesh, const MeshReportOptions& options) {
  MeshReport r;
  const std::size_t nv = static_cast<std::size_t>(mesh.V.rows()), nf = static_cast<std::size_t>(mesh.F.rows());
  r.vertices = nv;
  r.faces = nf;
  if (nv == 0) return r;
  r.bbox_diagonal = (mesh.V.colwise().maxCoeff() - mesh.V.colwise().minCoeff()).norm();
  const double degenerate_threshold = options.degenerate_area * r.bbox_diagonal * r.bbox_diagonal;

  // Half-edges (f, c): corner c of face f, going from F(f,c) to F(f,c+1).
  struct HalfEdge {
    std::uint64_t key;  // min·2^32 + max
    std::uint32_t face;
    std::uint8_t corner;
    bool forward;  // F(f,c) < F(f,c+1)
  };
  std::vector<HalfEdge> he;
  he.reserve(nf * 3);
  std::vector<char> referenced(nv, 0);
  for (std::size_t f = 0; f < nf; ++f) {
    const int a = mesh.F(static_cast<Eigen::Index>(f), 0), b = mesh.F(static_cast<Eigen::Index>(f), 1),
              c = mesh.F(static_cast<Eigen::Index>(f), 2);
    const double area = 0.5 * (mesh.V.row(b) - mesh.V.row(a)).cross(mesh.V.row(c) - mesh.V.row(a)).norm();
    r.area += area;
    if (a == b || b == c || a == c || !(area > degenerate_threshold)) r.degenerate_faces++;
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t u = static_cast<std::uint32_t>(mesh.F(static_cast<Eigen::Index>(f), k));
      const std::uint32_t v = static_cast<std::uint32_t>(mesh.F(static_cast<Eigen::Index>(f), (k + 1) % 3));
      referenced[u] = 1;
      if (u == v) continue;
      const std::uint64_t key = (static_cast<std::uint64_t>(std::min(u, v)) << 32) | std::max(u, v);
      he.push_back({key, static_cast<std::uint32_t>(f), static_cast<std::uint8_t>(k), u < v});
    }
  }
  std::sort(he.begin(), he.end(), [](const HalfEdge& x, const HalfEdge& y) {
    return x.key != y.key ? x.key < y.key : x.face < y.face;
  });

  detail::UnionFind vert_sets(nv);      // connected components
  detail::UnionFind corner_sets(nf * 3);  // fans around each vertex
  detail::UnionFind boundary_sets(nv);  // boundary chains
  std::vector<char> on_boundary(nv, 0);
  double edge_length_sum = 0;
  for (std::size_t i = 0; i < he.size();) {
    std::size_t j = i;
    while (j < he.size() && he[j].key == he[i].key) ++j;
    const std::size_t count = j - i;
    const std::uint32_t u = static_cast<std::uint32_t>(he[i].key >> 32), v = static_cast<std::uint32_t>(he[i].key & 0xffffffffu);
    r.edges++;
    edge_length_sum += (mesh.V.row(u) - mesh.V.row(v)).norm();
    vert_sets.unite(u, v);
    if (count == 1) {
      r.boundary_edges++;
      on_boundary[u] = on_boundary[v] = 1;
      boundary_sets.unite(u, v);
    } else if (count > 2) {
      r.non_manifold_edges++;
    } else if (he[i].forward == he[i + 1].forward) {
      r.inconsistent_edges++;
    }
    if (count == 2) {
      // The two faces around this edge belong to the same fan at u and at v.
      for (std::uint32_t w : {u, v}) {
        std::size_t ca = 0, cb = 0;
        for (int k = 0; k < 3; ++k) {
          if (static_cast<std::uint32_t>(mesh.F(he[i].face, k)) == w) ca = he[i].face * 3u + static_cast<std::size_t>(k);
          if (static_cast<std::uint32_t>(mesh.F(he[i + 1].face, k)) == w) cb = he[i + 1].face * 3u + static_cast<std::size_t>(k);
        }
        corner_sets.unite(ca, cb);
      }
    }
    i = j;
  }
  r.mean_edge_length = r.edges ? edge_length_sum / static_cast<double>(r.edges) : 0.0;

  // Non-manifold vertices: corners of one vertex in more than one fan.
  std::vector<std::size_t> first_fan(nv, SIZE_MAX);
  std::vector<char> nm(nv, 0);
  for (std::size_t f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) {
      const std::size_t w = static_cast<std::size_t>(mesh.F(static_cast<Eigen::Index>(f), k));
      const std::size_t root = corner_sets.find(f * 3 + static_cast<std::size_t>(k));
      if (first_fan[w] == SIZE_MAX) first_fan[w] = root;
      else if (first_fan[w] != root) nm[w] = 1;
    }
  for (std::size_t w = 0; w < nv; ++w) r.non_manifold_vertices += nm[w];
  for (std::size_t w = 0; w < nv; ++w) r.unreferenced_vertices += !referenced[w];
  r.manifold = r.non_manifold_edges == 0 && r.non_manifold_vertices == 0;

  // Components, χ and boundary loops per component.
  std::unordered_map<std::size_t, std::size_t> comp_index;
  std::vector<long long> chi;
  std::vector<long long> loops;
  auto comp_of = [&](std::size_t w) {
    auto it = comp_index.emplace(vert_sets.find(w), comp_index.size());
    if (it.second) {
      chi.push_back(0);
      loops.push_back(0);
    }
    return it.first->second;
  };
  for (std::size_t w = 0; w < nv; ++w)
    if (referenced[w]) chi[comp_of(w)] += 1;
  for (std::size_t i = 0; i < he.size();) {
    std::size_t j = i;
    while (j < he.size() && he[j].key == he[i].key) ++j;
    chi[comp_of(static_cast<std::size_t>(he[i].key >> 32))] -= 1;
    i = j;
  }
  for (std::size_t f = 0; f < nf; ++f) chi[comp_of(static_cast<std::size_t>(mesh.F(static_cast<Eigen::Index>(f), 0)))] += 1;
  for (std::size_t w = 0; w < nv; ++w)
    if (on_boundary[w] && boundary_sets.find(w) == w) loops[comp_of(w)] += 1;
  r.components = comp_index.size();
  for (long long c : chi) r.euler_characteristic += c;
  for (long long l : loops) r.boundary_loops += static_cast<std::size_t>(l);
  if (r.manifold && r.inconsistent_edges == 0) {
    long long g = 0;
    bool ok = true;
    for (std::size_t c = 0; c < chi.size(); ++c) {
      const long long twice = 2 - chi[c] - loops[c];
      if (twice < 0 || twice % 2) ok = false;
      g += twice / 2;
    }
    r.genus = ok ? g : -1;
  }
  return r;
}

}  // namespace meshmatch
