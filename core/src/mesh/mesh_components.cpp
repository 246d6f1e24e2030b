#include <meshmatch/mesh/mesh_components.h>

#include <nanoflann.hpp>

#include <limits>
#include <numeric>
#include <string>

#include <meshmatch/util/error.h>
#include <meshmatch/util/union_find.h>

namespace meshmatch {

LargestComponentResult largest_component(const Mesh& mesh) {
  LargestComponentResult r;
  const Eigen::Index nv = mesh.V.rows();
  if (mesh.F.rows() == 0 || nv == 0) {
    r.mesh = mesh;
    r.to_input.resize(static_cast<std::size_t>(nv));
    std::iota(r.to_input.begin(), r.to_input.end(), 0);
    r.from_input = r.to_input;
    r.components = nv > 0 ? 1 : 0;
    return r;
  }
  detail::UnionFind sets(static_cast<std::size_t>(nv));
  std::vector<char> used(static_cast<std::size_t>(nv), 0);
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int v = mesh.F(f, k);
      if (v < 0 || v >= nv) throw Error(ErrorKind::InvalidMesh, "face " + std::to_string(f) + " has a vertex index out of range");
      used[static_cast<std::size_t>(v)] = 1;
      if (k > 0) sets.unite(static_cast<std::size_t>(mesh.F(f, 0)), static_cast<std::size_t>(v));
    }
  // Per component (by its root): area, lowest vertex.
  std::vector<double> area(static_cast<std::size_t>(nv), 0.0);
  std::vector<int> lowest(static_cast<std::size_t>(nv), std::numeric_limits<int>::max());
  double total = 0;
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    const Eigen::RowVector3d a = mesh.V.row(mesh.F(f, 0)), b = mesh.V.row(mesh.F(f, 1)), c = mesh.V.row(mesh.F(f, 2));
    const double A = 0.5 * (b - a).cross(c - a).norm();
    area[sets.find(static_cast<std::size_t>(mesh.F(f, 0)))] += A;
    total += A;
  }
  std::size_t best = 0;
  bool have = false;
  for (Eigen::Index v = 0; v < nv; ++v) {
    if (!used[static_cast<std::size_t>(v)]) {
      ++r.unreferenced;
      continue;
    }
    const std::size_t root = sets.find(static_cast<std::size_t>(v));
    if (lowest[root] == std::numeric_limits<int>::max()) {
      lowest[root] = static_cast<int>(v);  // v ascending: the first seen is the lowest
      ++r.components;
      if (!have || area[root] > area[best]) best = root, have = true;  // ties: the earlier (lower) one stays
    }
  }
  --r.components;  // counted from 1
  r.area_fraction = total > 0 ? area[best] / total : 1.0;
  r.whole = r.components == 1 && r.unreferenced == 0;
  if (r.whole) {
    r.mesh = mesh;
    r.to_input.resize(static_cast<std::size_t>(nv));
    std::iota(r.to_input.begin(), r.to_input.end(), 0);
    r.from_input = r.to_input;
    return r;
  }
  std::vector<int> sub(static_cast<std::size_t>(nv), -1);
  for (Eigen::Index v = 0; v < nv; ++v)
    if (used[static_cast<std::size_t>(v)] && sets.find(static_cast<std::size_t>(v)) == best) {
      sub[static_cast<std::size_t>(v)] = static_cast<int>(r.to_input.size());
      r.to_input.push_back(static_cast<int>(v));
    }
  const Eigen::Index m = static_cast<Eigen::Index>(r.to_input.size());
  r.mesh.V.resize(m, 3);
  const bool normals = mesh.N.rows() == nv;
  if (normals) r.mesh.N.resize(m, 3);
  for (Eigen::Index i = 0; i < m; ++i) {
    r.mesh.V.row(i) = mesh.V.row(r.to_input[static_cast<std::size_t>(i)]);
    if (normals) r.mesh.N.row(i) = mesh.N.row(r.to_input[static_cast<std::size_t>(i)]);
  }
  Eigen::Index nf = 0;
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) nf += sub[static_cast<std::size_t>(mesh.F(f, 0))] >= 0;
  r.mesh.F.resize(nf, 3);
  for (Eigen::Index f = 0, g = 0; f < mesh.F.rows(); ++f)
    if (sub[static_cast<std::size_t>(mesh.F(f, 0))] >= 0) {
      for (int k = 0; k < 3; ++k) r.mesh.F(g, k) = sub[static_cast<std::size_t>(mesh.F(f, k))];
      ++g;
    }
  // The others: the component's vertex nearest in space.
  using Tree = nanoflann::KDTreeEigenMatrixAdaptor<Vertices, 3, nanoflann::metric_L2, true>;
  Tree tree(3, std::cref(r.mesh.V), 10);
  r.from_input.resize(static_cast<std::size_t>(nv));
  for (Eigen::Index v = 0; v < nv; ++v) {
    if (sub[static_cast<std::size_t>(v)] >= 0) {
      r.from_input[static_cast<std::size_t>(v)] = sub[static_cast<std::size_t>(v)];
      continue;
    }
    Eigen::Index idx = 0;
    double d2 = 0;
    const Eigen::RowVector3d p = mesh.V.row(v);
    tree.query(p.data(), 1, &idx, &d2);
    r.from_input[static_cast<std::size_t>(v)] = static_cast<int>(idx);
  }
  return r;
}

std::vector<int> extend_map(const std::vector<int>& map, const LargestComponentResult& source, const LargestComponentResult& target) {
  if (map.size() != source.to_input.size())
    throw Error(ErrorKind::Usage, "extend_map: the map has " + std::to_string(map.size()) + " entries, the source component " +
                                      std::to_string(source.to_input.size()) + " vertices");
  std::vector<int> out(source.from_input.size());
  for (std::size_t x = 0; x < out.size(); ++x) {
    const int y = map[static_cast<std::size_t>(source.from_input[x])];
    if (y < 0 || static_cast<std::size_t>(y) >= target.to_input.size()) throw Error(ErrorKind::Usage, "extend_map: a map entry is out of range");
    out[x] = target.to_input[static_cast<std::size_t>(y)];
  }
  return out;
}

}  // namespace meshmatch
