// meshmatch — a triangle mesh over a point cloud, from local tangent-plane Delaunay umbrellas
// (after Liu, Prabhakaran & Guo 2012, "Point-based manifold harmonics", and the first step of
// Sharp & Crane 2020, "A Laplacian for nonmanifold triangle meshes").
//
// The automatic matcher (ch. 7.1) needs geodesic distances, a cotan Laplacian (Eq. 2.18/2.19),
// mean curvature and face orientations. Point clouds have none of these; the thesis only gives
// a Laplacian for them (§5.6). This builds a mesh over the points so that all of the pipeline
// applies unchanged:
//
//   1. normals n_i (unless given): the smallest principal axis of each point's k nearest neighbours, oriented
//      consistently by propagation along a maximal spanning tree of |n_i · n_j| over the kNN
//      graph (Hoppe et al. 1992), one tree per connected part, with edges that leave the
//      tangent planes (across a thin part) weighted down;
//   2. umbrella of point i: its neighbours projected to the plane ⟂ n_i, and the triangles
//      (i, a, b) of their 2D Delaunay triangulation that contain i. These are read off the
//      convex hull of the neighbours inverted in the unit circle around i (q ↦ q / |q|²):
//      circles through i map to lines, so an edge (a, b) of the hull that has i on its inner
//      side bounds an empty circle through i, a and b. Neighbours far off the tangent plane
//      (out-of-plane angle above `max_tilt_degrees`, e.g. the other side of a thin finger)
//      are left out, so that thin parts do not get short-cut (unless that leaves none);
//   3. each triangle gets one vote from every corner whose umbrella holds it (1 … 3). They are
//      taken greedily, most votes first (then the shortest longest edge), a triangle being
//      accepted when at each of its corners it covers a counter-clockwise angular sector below π
//      (about that corner's normal) that overlaps none accepted there before: every point keeps
//      an embedded fan where the umbrellas disagree. Triangles with fewer than `min_votes` are
//      not candidates;
//   4. boundary loops of at most `max_hole_edges` (where the umbrellas left a gap) are closed by
//      ear clipping, shortest new edge first; points still without a triangle keep their whole
//      umbrella;
//   5. parts left apart (a few points beyond a crack) are joined to the rest by a triangle at
//      their shortest kNN edge (or, failing that, among their points' 64 nearest).
//
// The vertices are the input points, unchanged and in their order, so a map on the mesh is a
// map on the points. Faces are wound counter-clockwise about the propagated normals, and the
// whole mesh is flipped if its signed volume is negative (outward for closed shapes).
#pragma once

#include <meshmatch/mesh/mesh.h>

namespace meshmatch {

struct PointCloudMeshOptions {
  int neighbours = 12;            // k nearest neighbours per point (normals and umbrellas), ≥ 4
  int min_votes = 1;              // of 3: a triangle is a candidate when this many of its corners' umbrellas hold it
  double max_tilt_degrees = 40;   // neighbours further out of the tangent plane are not used
  int max_hole_edges = 12;        // boundary loops up to this long are closed (< 3: none)
  // With given normals: a point's k neighbours are the nearest whose normal is turned by at
  // most this from its own (among its 4k nearest), and only those span its umbrella (unless
  // that leaves none). Two sheets of a surface closer than the sampling density (a hand
  // resting on a thigh, legs pressed together) face opposite ways, so they stay apart; the
  // estimated normals cannot tell (their orientation propagates across such gaps), so without
  // given normals there is no such test. Measured on 5000 samples of TOSCA michael1 (exact
  // geodesics on the mesh over them against the original's, unit area): mean error 0.047
  // with estimated normals, 0.028 with given ones at 60° (thin fingers lose their neighbours
  // around the curve), 0.009 at 90°, 0.011 at 120°.
  double max_normal_angle_degrees = 90;
};

struct PointCloudMeshResult {
  Mesh mesh;                  // the points (unchanged, in order) and the kept triangles
  int candidate_triangles = 0;  // distinct umbrella triangles
  int votes3 = 0;             // of those, held by all three corners' umbrellas
  int filled_points = 0;      // points whose whole umbrella was kept (none of its triangles was accepted)
  int normal_parts = 0;       // connected parts of the kNN graph (one orientation tree each)
  int bridges = 0;            // triangles added to join parts the umbrellas left apart
  int holes = 0, filled_holes = 0;  // boundary loops of at most max_hole_edges, and those closed
};

// Throws Error(InvalidMesh) for fewer than neighbours + 1 points, non-finite coordinates, a
// cloud with no extent, or a point whose neighbours all coincide with it or lie on a line
// through it (no umbrella); Error(Usage) for options out of range.
PointCloudMeshResult point_cloud_mesh(const Vertices& points, const PointCloudMeshOptions& options = {});
// The same with the points' normals (#points × 3, e.g. a scanner's; Mesh::N), or estimated
// ones when `normals` is empty. Given normals replace step 1 (their orientation is taken as
// it is) and separate opposite sheets (max_normal_angle_degrees). Throws Error(Usage) for a
// row count other than the points', Error(InvalidMesh) for a zero or non-finite normal.
PointCloudMeshResult point_cloud_mesh(const Vertices& points, const Vertices& normals, const PointCloudMeshOptions& options = {});

}  // namespace meshmatch
