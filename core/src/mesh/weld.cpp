#include <meshmatch/mesh/weld.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <unordered_map>

namespace meshmatch {

namespace {
struct CellHash {
  std::size_t operator()(const std::array<std::int64_t, 3>& c) const {
    std::uint64_t h = static_cast<std::uint64_t>(c[0]) * 73856093ULL;
    h ^= static_cast<std::uint64_t>(c[1]) * 19349663ULL;
    h ^= static_cast<std::uint64_t>(c[2]) * 83492791ULL;
    return static_cast<std::size_t>(h ^ (h >> 29));
  }
};
}  // namespace

WeldResult weld_vertices(const Mesh& mesh, double relative_tolerance) {
  WeldResult out;
  const Eigen::Index n = mesh.V.rows();
  out.old_to_new.assign(static_cast<std::size_t>(n), -1);
  if (n == 0) {
    out.mesh = mesh;
    return out;
  }
  const Eigen::RowVector3d lo = mesh.V.colwise().minCoeff();
  const Eigen::RowVector3d hi = mesh.V.colwise().maxCoeff();
  double diag = (hi - lo).norm();
  if (!(diag > 0) || !std::isfinite(diag)) diag = 1.0;
  const double tol = std::max(relative_tolerance * diag, 1e-300);
  const double cell = 2.0 * tol;  // a neighbour within tol lies in this or an adjacent cell

  std::unordered_map<std::array<std::int64_t, 3>, std::vector<int>, CellHash> grid;
  grid.reserve(static_cast<std::size_t>(n));
  std::vector<Eigen::RowVector3d> kept;
  kept.reserve(static_cast<std::size_t>(n));
  // Cell indices are clamped far inside the int64 range: a coordinate range that overflows
  // (|x| near 1e308, so hi − lo is infinite) must not turn into an out-of-range cast.
  auto cell_of = [&](double x, double l) {
    const double q = std::floor((x - l) / cell);
    constexpr double limit = 4.0e18;
    return static_cast<std::int64_t>(q >= limit ? limit : (q <= -limit ? -limit : (q == q ? q : 0.0)));
  };
  auto key_of = [&](const Eigen::RowVector3d& p) {
    return std::array<std::int64_t, 3>{cell_of(p[0], lo[0]), cell_of(p[1], lo[1]), cell_of(p[2], lo[2])};
  };
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::RowVector3d p = mesh.V.row(i);
    const auto k = key_of(p);
    int found = -1;
    for (int dx = -1; dx <= 1 && found < 0; ++dx)
      for (int dy = -1; dy <= 1 && found < 0; ++dy)
        for (int dz = -1; dz <= 1 && found < 0; ++dz) {
          auto it = grid.find({k[0] + dx, k[1] + dy, k[2] + dz});
          if (it == grid.end()) continue;
          for (int j : it->second)
            if ((kept[static_cast<std::size_t>(j)] - p).norm() <= tol) {
              found = j;
              break;
            }
        }
    if (found < 0) {
      found = static_cast<int>(kept.size());
      kept.push_back(p);
      grid[k].push_back(found);
    }
    out.old_to_new[static_cast<std::size_t>(i)] = found;
  }
  out.mesh.V.resize(static_cast<Eigen::Index>(kept.size()), 3);
  for (std::size_t i = 0; i < kept.size(); ++i) out.mesh.V.row(static_cast<Eigen::Index>(i)) = kept[i];
  out.merged = static_cast<std::size_t>(n) - kept.size();

  std::vector<Eigen::RowVector3i> faces;
  faces.reserve(static_cast<std::size_t>(mesh.F.rows()));
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    Eigen::RowVector3i t;
    for (int c = 0; c < 3; ++c) t[c] = out.old_to_new[static_cast<std::size_t>(mesh.F(f, c))];
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) continue;
    faces.push_back(t);
  }
  out.mesh.F.resize(static_cast<Eigen::Index>(faces.size()), 3);
  for (std::size_t i = 0; i < faces.size(); ++i) out.mesh.F.row(static_cast<Eigen::Index>(i)) = faces[i];
  return out;
}

}  // namespace meshmatch
