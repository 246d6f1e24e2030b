// meshmatch — the intrinsic Delaunay triangulation of a mesh and its Laplacian.
//
// The cotan Laplacian of Eq. 2.18/2.19 turns its edge weights negative on triangles with an
// obtuse angle, and then heat geodesics, the spectrum and everything built on it degrade.
// The intrinsic Delaunay triangulation (iDT; Bobenko & Springborn 2007, Fisher et al. 2007)
// keeps the input vertices and the polyhedral metric (the surface is the same), but replaces
// the edges by geodesic segments, flipping every edge that is not locally Delaunay
// (α + β > π for the two opposite angles) until none is left. Only edge lengths are needed:
// the new length of a flipped edge comes from laying out its two triangles in the plane.
// On the result every cotan weight ½(cot α + cot β) is ≥ 0, so the discrete maximum
// principle holds and the operator is well conditioned however the input was triangulated.
//
// Three refinements from Sharp & Crane 2020 ("A Laplacian for nonmanifold triangle meshes"):
//  - intrinsic mollification (§4.5): the same ε is added to every edge length, the smallest ε
//    for which every triangle inequality holds with a margin δ = mollify × mean edge length;
//    zero-area and needle triangles get a tiny but valid shape, nothing else changes;
//  - the tufted cover (§4.2): a mesh with boundary edges, non-manifold edges (three or more
//    faces) or inconsistently oriented neighbours is replaced by a closed manifold cover: each
//    face twice (front and back), the sides around each edge glued in their angular order
//    about the edge (a boundary edge glues a face's front to its own back). Its Laplacian
//    (halved, the cover has twice the area) acts on the input vertices. At a boundary the cover
//    is the surface's double, so flips may cross the boundary through the back side and every
//    weight is ≥ 0 there too (on the surface itself a boundary edge opposite an obtuse angle
//    cannot be flipped and keeps a negative weight); restricted to the vertex functions it is
//    the Neumann problem, as the cotan operator's natural boundary condition;
//  - bowtie vertices need nothing: the triangulation is a gluing of halfedges, never a
//    vertex ring, so a vertex may have several fans.
#pragma once

#include <array>
#include <vector>

#include <meshmatch/operators/laplacian.h>
#include <meshmatch/mesh/mesh.h>

namespace meshmatch {

struct IntrinsicTriangulationOptions {
  // Mollification margin δ = mollify × the mean input edge length (Sharp & Crane 2020 use
  // 1e-6, the value here); 0 turns it off (then a zero-area face is an invalid_mesh error).
  double mollify = 1e-6;
  // Build the tufted cover even for a closed manifold mesh (it is then two copies of the same
  // triangulation: the same operator at twice the cost; for tests). Off: the cover is used
  // only where the mesh needs it (boundary, non-manifold or inconsistently oriented edges).
  bool force_tufted_cover = false;
  // Stops flipping after this many flips × the number of edges (a guard: in exact arithmetic
  // the flip algorithm terminates, in floating point a cycle is conceivable). Edges still
  // not Delaunay then are counted in IntrinsicTriangulation::non_delaunay.
  int max_flips_per_edge = 100;
};

// A triangulation by edge lengths over the input vertex set (a Δ-complex: two faces may
// share more than one edge, an edge may join a vertex to itself). Corner c of face f is
// faces[f][c]; halfedge h = 3f + c runs from corner c to corner c+1 of face f, and the
// corner opposite it is c+2.
struct IntrinsicTriangulation {
  int num_vertices = 0;
  std::vector<std::array<int, 3>> faces;
  std::vector<int> twin;        // per halfedge: the glued halfedge (never −1: the cover has no boundary)
  std::vector<double> length;   // per halfedge (equal on twins)
  // 0.5 on a tufted cover (every face is there twice), else 1: the weight of each face in
  // the mass and stiffness on the input vertices.
  double face_weight = 1.0;
  bool tufted = false;          // the tufted cover of a mesh with boundary or non-manifold edges (or forced)
  long long flips = 0;          // edge flips done
  long long non_delaunay = 0;   // edges left with cot α + cot β < 0 (0 unless the guard hit)
  double mollified_by = 0;      // ε added to every edge length
  double seconds = 0;
  // Per input vertex: on an edge of exactly one face (the mesh's boundary; a non-manifold
  // edge is none). The heat method's Dirichlet condition uses it.
  std::vector<char> boundary_vertex;

  // The mesh's own triangulation, untouched (no flip, no cover, no mollification): then the
  // intrinsic operator is the cotan one, and callers use the extrinsic formula bit for bit.
  bool unchanged() const { return flips == 0 && !tufted && mollified_by == 0; }

  int num_faces() const { return static_cast<int>(faces.size()); }
  // Area of face f (Heron, in the numerically stable form).
  double face_area(int f) const;
  // Cotangent of the angle opposite halfedge h, in h's face.
  double opposite_cotan(int h) const;
  // The face laid out in the plane: corner 0 at the origin, corner 1 on the +x axis,
  // corner 2 above it (counter-clockwise).
  std::array<Eigen::Vector2d, 3> layout(int f) const;
};

// Builds the intrinsic Delaunay triangulation of a validated mesh. Throws
// Error(InvalidMesh) for non-finite coordinates, a mesh with no extent (every edge of
// length 0) or, with mollification off, a face that violates the triangle inequality.
// O(#F log #F) to build; the flips take O(#F) on typical meshes.
IntrinsicTriangulation intrinsic_delaunay_triangulation(const Mesh& mesh, const IntrinsicTriangulationOptions& options = {});

// Stiffness C (all off-diagonal entries ≤ 0: every cotan edge weight ≥ 0) and lumped mass W
// (Eq. 2.19 on the intrinsic faces; Σ W = the surface area) of an intrinsic triangulation,
// on its vertex set. Laplacian::kind is Intrinsic, flips / tufted / seconds are copied.
Laplacian intrinsic_laplacian(const IntrinsicTriangulation& T);

}  // namespace meshmatch
