// meshmatch — half-edge adjacency of a triangle mesh (internal helper for geodesics).
//
// Half-edge h = 3f + c runs from F(f,c) to F(f,(c+1)%3) inside face f. opposite[h] is the
// half-edge of the neighbouring face that runs the other way along the same edge, or -1
// on the boundary. Non-manifold edges (> 2 faces) are treated as boundary for every face
// on them; edges whose two faces disagree in orientation are paired all the same.
#pragma once

#include <vector>

#include <meshmatch/mesh/mesh.h>

namespace meshmatch {

struct MeshTopology {
  std::vector<int> opposite;          // per half-edge
  std::vector<double> length;         // per half-edge
  std::vector<double> angle;          // per corner 3f+c: interior angle at F(f,c)
  std::vector<double> angle_sum;      // per vertex
  std::vector<char> boundary;         // per vertex: on a boundary (or non-manifold) edge
  std::vector<int> vertex_face_start; // CSR: corners of vertex v are
  std::vector<int> vertex_corners;    //   vertex_corners[vertex_face_start[v] .. [v+1])
  double mean_edge_length = 0;
};

MeshTopology mesh_topology(const Mesh& mesh);

}  // namespace meshmatch
