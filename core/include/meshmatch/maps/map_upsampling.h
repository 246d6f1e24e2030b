// meshmatch — carrying a map between simplified copies to the full meshes.
//
// The matcher matches a mesh above MatchOptions::max_vertices as a simplified copy (core/
// mesh_simplify.h: the kept vertices are a subset of the full mesh's, each removed vertex
// belongs to its nearest kept one). Giving every removed vertex the image of its kept vertex
// makes the full map piecewise constant: a 210k-vertex scan simplified to 50k maps its vertices
// onto at most 50k target vertices, in patches of ~4 with the same image, and the target's other
// vertices are never hit.
//
// upsample_map() instead places each full source vertex x on the simplified source (the
// closest point of the triangles around its kept vertex, with barycentric weights b₁, b₂, b₃ at
// corners c₁, c₂, c₃), blends the corners' images in space, P = Σ bᵢ · pos(T(cᵢ)), and takes the
// full target vertex nearest to P among those that belong to the images T(cᵢ) or to their
// neighbours on the simplified target. It is the piecewise-linear interpolation of the coarse
// map (as in the "barycentric" upsampling of maps between remeshings), snapped to vertices.
// Where the three images lie far apart (a seam of the map, e.g. where a symmetric part meets its
// neighbour) blending would land between two parts: there x keeps the image of its kept vertex.
//
// A shape that was not simplified passes itself as its own coarse copy (cell = identity).
#pragma once

#include <vector>

#include <meshmatch/mesh/mesh.h>

namespace meshmatch {

struct MapUpsamplingOptions {
  // Blend only where the three corners' images lie within max_spread × the simplified target's
  // mean edge length of one another; else x takes the image of the kept vertex it belongs to.
  double max_spread = 3.0;
  int threads = 1;  // 0 = default_threads()
};

struct MapUpsamplingResult {
  std::vector<int> map;  // #full source vertices → full target vertex
  int blended = 0;       // vertices whose image was blended from distinct images (the others: the kept vertex's image)
};

// source_full: the full source's vertex positions (#Vs × 3), in the frame of source_coarse.V;
// source_coarse: the simplified source; source_cell: #Vs, the coarse vertex each full vertex
// belongs to (a kept vertex belongs to itself); coarse_map: #coarse source vertices → coarse
// target vertex; likewise for the target. Throws Error(Usage) on inconsistent sizes or indices.
// O(#Vs · (triangles around a vertex + candidates)); no geodesics.
MapUpsamplingResult upsample_map(const Vertices& source_full, const Mesh& source_coarse, const std::vector<int>& source_cell,
                                 const std::vector<int>& coarse_map, const Vertices& target_full, const Mesh& target_coarse,
                                 const std::vector<int>& target_cell, const MapUpsamplingOptions& options = {});

}  // namespace meshmatch
