// meshmatch — the triangle mesh type used throughout the library.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>  // cross products on rows

namespace meshmatch {

// Vertex positions, #V×3, one row per vertex.
using Vertices = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
// Triangles, #F×3, 0-based vertex indices, counter-clockwise as read from the file.
using Faces = Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor>;

struct Mesh {
  Vertices V;
  Faces F;
  // Per-vertex normals of a point cloud (#V×3), as read from its file (PLY nx/ny/nz, the 4th
  // to 6th columns of .xyz), else empty. Only point_cloud_mesh uses them; readers keep them
  // for point clouds only, and only when every one is finite and non-zero.
  Vertices N;
  Eigen::Index num_vertices() const { return V.rows(); }
  Eigen::Index num_faces() const { return F.rows(); }
};

// A point on the surface: a face and barycentric coordinates (b0 + b1 + b2 = 1) of its
// corners F(face, 0..2). A vertex-to-point map holds one per source vertex.
struct SurfacePoint {
  int face = 0;
  double b[3] = {1, 0, 0};
};

// Run by every reader after parsing: throws Error(InvalidMesh) when the mesh has no
// triangles, fewer than 3 vertices, non-finite coordinates or an index out of range.
void validate_mesh(const Mesh& mesh, bool allow_points = false);

// Σ over the faces of their areas.
double surface_area(const Mesh& mesh);

}  // namespace meshmatch
