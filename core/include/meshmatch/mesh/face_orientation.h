// meshmatch — making the faces of a mesh agree in orientation.
//
// Mesh files met in practice often wind some triangles one way and their neighbours the other
// (hand-edited OBJ files, exporters that flip mirrored parts, polygon soups stitched by a weld).
// The cotan Laplacian (thesis Eq. 2.18/2.19) and geodesics do not care, but everything that
// uses the surface normal does: mean curvature's sign (core/include/meshmatch/operators/mean_curvature.h), the signed-area
// orientation functions (core/include/meshmatch/maps/orientation_functions.h) and the mirror test of a map
// (core/include/meshmatch/maps/map_orientation.h). With half the faces flipped those become noise and the matcher
// picks mirror images (an ellipsoid pair with every other face flipped: mean error 0.69 of the
// semi-axis before, exact after). orient_faces() propagates one orientation across every
// manifold edge, per connected component, and keeps the orientation of the larger part of
// each component's area, so a consistently wound mesh is returned unchanged.
#pragma once

#include <cstddef>

#include <meshmatch/mesh/mesh.h>

namespace meshmatch {

struct FaceOrientationResult {
  Faces faces;                 // #F×3: the input's faces, some with two corners swapped (same order)
  std::size_t flipped = 0;     // faces whose winding was reversed
  std::size_t conflicts = 0;   // manifold edges whose faces still disagree: 0 unless a component
                               // is not orientable (a Möbius strip) or its faces overlap
  bool orientable = true;      // conflicts == 0
};

// Faces are joined across edges shared by exactly two faces (edges of one face are boundary,
// edges of three or more are non-manifold; neither propagates). Breadth-first from the
// lowest-index face of each edge-connected patch; a patch is then reversed as a whole when
// that reverses less area than keeping it. Degenerate faces (a repeated index) keep their
// winding and join nothing. O(#F log #F).
FaceOrientationResult orient_faces(const Mesh& mesh);

}  // namespace meshmatch
