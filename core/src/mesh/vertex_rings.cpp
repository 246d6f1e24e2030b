#include <meshmatch/mesh/vertex_rings.h>

#include <algorithm>

namespace meshmatch {

VertexRings::VertexRings(const Mesh& m) {
  const std::size_t n = static_cast<std::size_t>(m.V.rows());
  std::vector<std::vector<int>> adj(n);
  for (Eigen::Index f = 0; f < m.F.rows(); ++f)
    for (int c = 0; c < 3; ++c) {
      const int a = m.F(f, c), b = m.F(f, (c + 1) % 3);
      if (a == b) continue;
      adj[static_cast<std::size_t>(a)].push_back(b);
      adj[static_cast<std::size_t>(b)].push_back(a);
    }
  start.assign(n + 1, 0);
  for (std::size_t v = 0; v < n; ++v) {
    std::sort(adj[v].begin(), adj[v].end());
    adj[v].erase(std::unique(adj[v].begin(), adj[v].end()), adj[v].end());
    start[v + 1] = start[v] + static_cast<int>(adj[v].size());
  }
  next.reserve(static_cast<std::size_t>(start[n]));
  for (const auto& a : adj) next.insert(next.end(), a.begin(), a.end());
}

}  // namespace meshmatch
