// meshmatch — topology and geometry report of a triangle mesh.
#pragma once

#include <cstddef>

#include <meshmatch/mesh/mesh.h>

namespace meshmatch {

struct MeshReportOptions {
  // A face is degenerate if it repeats a vertex or its area is at most
  // degenerate_area × (bounding-box diagonal)².
  double degenerate_area = 1e-14;
};

struct MeshReport {
  std::size_t vertices = 0, faces = 0;
  std::size_t edges = 0;                  // undirected edges
  std::size_t components = 0;             // connected components of the faces' vertices
  std::size_t unreferenced_vertices = 0;  // vertices in no face (not counted in components)
  std::size_t boundary_edges = 0;         // edges with exactly one face
  std::size_t boundary_loops = 0;         // connected chains of boundary edges
  std::size_t non_manifold_edges = 0;     // edges with more than two faces
  std::size_t non_manifold_vertices = 0;  // vertices whose faces form more than one fan
  std::size_t inconsistent_edges = 0;     // manifold edges whose two faces disagree in orientation
  std::size_t degenerate_faces = 0;
  double area = 0;
  double bbox_diagonal = 0;
  double mean_edge_length = 0;
  // χ = V − E + F over referenced vertices.
  long long euler_characteristic = 0;
  // Σ over components of (2 − χ_c − b_c)/2; -1 when undefined (non-manifold or non-orientable).
  long long genus = -1;
  bool manifold = false;  // no non-manifold edges or vertices
};

// O(#F log #F).
MeshReport mesh_report(const Mesh& mesh, const MeshReportOptions& options = {});

}  // namespace meshmatch
