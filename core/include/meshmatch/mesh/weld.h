// meshmatch — merging vertices that share a position.
#pragma once

#include <cstddef>
#include <vector>

#include <meshmatch/mesh/mesh.h>

namespace meshmatch {

struct WeldResult {
  Mesh mesh;
  // old_to_new[i]: the vertex of `mesh` that input vertex i became.
  std::vector<int> old_to_new;
  std::size_t merged = 0;  // input vertices minus output vertices
};

// Merges vertices closer than tolerance × bbox diagonal (a uniform hash grid, O(n)
// expected). The first occurrence of each position keeps its place, so a mesh without
// duplicates comes back unchanged. Faces that collapse (two corners welded together)
// are dropped.
WeldResult weld_vertices(const Mesh& mesh, double relative_tolerance = 1e-7);

}  // namespace meshmatch
