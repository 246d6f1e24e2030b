// meshmatch — keeping points on a triangle mesh while they move (the hard constraint of the
// ensemble optimization, thesis §4.3.3 "Data Modeling").
//
// The thesis fits an implicit surface (Eq. 4.14) to each input and projects the moved points
// back onto its zero level set. Here the constraint surface is the input mesh itself: a moved
// point is projected to the closest point of the faces around where it was (a breadth-first
// search over face neighbours, widened while the closest point lies on the search's rim), and
// carried as (face, barycentric). Steps are small (a fraction of an edge per L-BFGS iteration)
// so the local search finds the global closest point on any surface whose feature size exceeds
// the step. The thesis reports spurious local optima with the C⁰ mesh; the Laplacian term
// (Eq. 4.13) and the tangent-plane steps of ensemble_optimization.h smooth the motion instead.
// Measured against the implicit surface: not yet (it is not built).
#pragma once

#include <memory>
#include <vector>

#include <Eigen/Core>

#include <meshmatch/mesh/mesh.h>

namespace meshmatch {

class SurfaceProjector {
 public:
  explicit SurfaceProjector(const Mesh& mesh);

  // The 3D position of a surface point.
  Eigen::Vector3d position(const SurfacePoint& p) const;
  // Unit normal and an orthonormal tangent basis (t1, t2) of the point's face.
  void frame(int face, Eigen::Vector3d& t1, Eigen::Vector3d& t2, Eigen::Vector3d& n) const;
  // The closest point to q on the faces within `rings` face-neighbour steps of from.face,
  // widened (doubling, up to max_rings) while the closest face is on the rim of the search.
  SurfacePoint project(const SurfacePoint& from, const Eigen::Vector3d& q, int rings = 2, int max_rings = 32) const;
  // The closest point to q on the whole mesh (brute force over the faces near the nearest
  // vertices: a k-d tree over the vertices, then their faces' rings). For initialization.
  SurfacePoint project_global(const Eigen::Vector3d& q) const;

  const Mesh& mesh() const { return mesh_; }

 private:
  const Mesh& mesh_;
  std::vector<int> face_neighbours_;  // 3 per face (-1: boundary)
  std::vector<int> vertex_face_start_, vertex_faces_;
  mutable std::vector<int> mark_;
  mutable int stamp_ = 0;
  mutable std::vector<int> level_, next_;  // project()'s search fronts (kept: no allocation per call)
  // Per face: a sphere around it (centroid x, y, z and the largest corner distance, widened),
  // and slack_ (1e-6 of the bounding box's diagonal): project() skips a face that lies
  // farther from q than the best point so far, by more than the rounding of either distance
  // (so the result is the one the face would have lost to anyway, bit for bit).
  std::vector<double> sphere_;
  double slack_ = 0;
  struct VertexTree;
  mutable std::shared_ptr<VertexTree> tree_;  // built on the first project_global
  // (project and project_global are not thread-safe: one projector per thread)
};

// Closest point on triangle (a, b, c) to q; its barycentric coordinates in out (Ericson,
// Real-Time Collision Detection §5.1.5). Returns the squared distance.
double closest_point_on_triangle(const Eigen::Vector3d& q, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                 const Eigen::Vector3d& c, double out[3]);

}  // namespace meshmatch
