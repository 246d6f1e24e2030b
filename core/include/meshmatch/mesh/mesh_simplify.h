// meshmatch — simplifying a large mesh for matching (quadric half-edge collapse).
//
// The matcher's cost grows faster than linearly with the vertex count (landmark geodesic
// fields, the Green's embedding, the alignment's nearest neighbours): a 50k-vertex pair takes
// ~45 s and ~1 GB in WebAssembly, and scans or CAD exports of several hundred thousand
// vertices would not finish. Near-isometric correspondence needs far fewer vertices than that,
// so the matcher (MatchOptions::max_vertices) matches a simplified copy and carries the map to
// every input vertex.
//
// simplify_mesh() collapses half-edges u → v (u is removed, v keeps its input position, so the
// simplified vertices are a subset of the input's) in order of the quadric error of Garland &
// Heckbert (SIGGRAPH 1997): Σ over the planes of u's and v's original faces, area-weighted, of
// the squared distance of v's position to them, plus planes perpendicular to boundary edges so
// that holes and borders keep their shape. A collapse is refused when it would make the mesh
// non-manifold (the link condition: u and v share exactly the neighbours opposite their common
// faces), pinch a boundary (u on a boundary, the edge not), or turn a face over (its normal
// rotating by more than ~78°) or make it degenerate or a sliver (SimplifyOptions::min_quality). Genus, boundary loops and orientation are
// kept. Every removed vertex maps to the kept vertex nearest to it, found by walking downhill
// over the simplified mesh from the vertex it was collapsed into (transitively).
#pragma once

#include <functional>
#include <vector>

#include <meshmatch/mesh/mesh.h>

namespace meshmatch {

struct SimplifyOptions {
  // Weight of the boundary planes relative to the faces' (both scale with squared length).
  double boundary_weight = 10.0;
  // Adds edge_length_weight · |uv|⁴ to a collapse's cost (same units as the quadric error:
  // area × squared distance), so that short edges go first even on flat or evenly curved
  // regions and the triangles stay closer to uniform, which the spectral and geodesic stages
  // prefer to the slivers of pure quadric decimation.
  // (0.01: a tie-breaker, mostly for flat regions where every quadric error is 0. On 7 TOSCA
  // hires pairs matched at 5k / 10k vertices, fraction under 0.25: 0.918 / 0.945 with it,
  // 0.971 / 0.911 without: single pairs flip either way, no difference shows; bench/README.)
  double edge_length_weight = 0.01;
  // A face whose normal would turn by more than acos(min_normal_cos) refuses the collapse.
  double min_normal_cos = 0.2;
  // A face whose shape quality 2·area / (longest edge)² would fall below this (and below its
  // own quality before the collapse) refuses it: 0.02 ≈ a triangle whose smallest angle is
  // ~1.2°. Without it a 111k-vertex mesh simplified to 50k kept angles of 3e-5°, and the cotan
  // Laplacian's shifted factorization failed (tests/core/mesh/test_mesh_simplify.cpp).
  double min_quality = 0.02;
  // Called now and then with the fraction of the collapses done; returning false stops the
  // simplification with Error(Cancelled).
  std::function<bool(double)> progress;
};

struct SimplifyResult {
  // The simplified mesh: the kept vertices in input order, the surviving faces re-indexed (same
  // winding). Equal to the input when `simplified` is false.
  Mesh mesh;
  std::vector<int> to_input;    // #mesh.V: simplified vertex → input vertex (same position)
  std::vector<int> from_input;  // #input.V: input vertex → itself if kept, else the simplified vertex
                                // nearest to it downhill from the one it was collapsed into; -1 for
                                // a vertex in no face
  bool simplified = false;      // false: the input had ≤ target_vertices vertices in faces
  int collapses = 0;
};

// Simplifies until at most target_vertices vertices remain in faces, or no valid collapse is
// left (then more remain: check mesh.V.rows()). target_vertices ≥ 4. Faces must index valid
// vertices (validate_mesh). O(#F log #F).
SimplifyResult simplify_mesh(const Mesh& mesh, int target_vertices, const SimplifyOptions& options = {});

}  // namespace meshmatch
