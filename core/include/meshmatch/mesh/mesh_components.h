// meshmatch — a mesh's largest connected component, and how the rest follows it.
//
// The spectral machinery (Green's functions need λ₂ > 0, thesis §5.2) and geodesic distances
// need a connected surface. Meshes met in practice often are not: separate eyeballs or teeth,
// loose scan fragments, a base plate. largest_component() keeps the component with the most
// surface area and says, for every input vertex, which vertex of it stands in for that vertex
// (itself on the component, else the component's vertex nearest in space), so that a map
// computed on the component extends to the whole input (MatchOptions::largest_component).
#pragma once

#include <vector>

#include <meshmatch/mesh/mesh.h>

namespace meshmatch {

struct LargestComponentResult {
  // The component: its faces and the vertices they use, in input order (N, if the input has
  // normals, restricted likewise). Equal to the input when `whole`.
  Mesh mesh;
  std::vector<int> to_input;    // #mesh.V: component vertex → input vertex (ascending)
  std::vector<int> from_input;  // #input.V: input vertex → its component vertex, or the component
                                // vertex nearest to it in space (vertices of other components and
                                // vertices in no face)
  int components = 1;           // connected components of the input's faces (vertices in no face not counted)
  int unreferenced = 0;         // input vertices in no face
  double area_fraction = 1;     // the component's share of the input's surface area
  bool whole = true;            // one component and every vertex in a face: mesh is the input
};

// Components are the sets of faces connected through shared vertices (as mesh_report counts
// them); the largest by area wins, ties by the lowest vertex index. A mesh without faces (a
// point cloud) is returned whole. O(#V log #V + #F).
LargestComponentResult largest_component(const Mesh& mesh);

// Extends a map computed between two components to the whole inputs:
//   out[x] = target.to_input[map[source.from_input[x]]]  for every input source vertex x.
// `map` has one entry per source component vertex, each indexing the target component.
std::vector<int> extend_map(const std::vector<int>& map, const LargestComponentResult& source, const LargestComponentResult& target);

}  // namespace meshmatch
