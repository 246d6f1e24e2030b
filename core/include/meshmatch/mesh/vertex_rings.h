// meshmatch — the one-ring neighbours of every vertex of a triangle mesh, as compressed rows.
#pragma once

#include <vector>

#include <meshmatch/mesh/mesh.h>

namespace meshmatch {

// The neighbours of vertex v (the other ends of its edges, ascending, each once, v itself not
// among them) are next[start[v] .. start[v + 1]). O(#F) to build.
struct VertexRings {
  std::vector<int> start, next;
  explicit VertexRings(const Mesh& m);
  int degree(int v) const { return start[static_cast<std::size_t>(v) + 1] - start[static_cast<std::size_t>(v)]; }
};

}  // namespace meshmatch
