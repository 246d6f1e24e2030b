// meshmatch — geodesic distances by the heat method (Crane, Weischedel, Wardetzky 2013).
//
//   1. heat step     (W + tC) u = δ_sources,  t = time_scale · h²  (h: an edge-length statistic)
//   2. unit field    X = −∇u / |∇u|  per face
//   3. Poisson       C φ = −∇·X,  φ shifted so that its minimum on each component is 0
// with C, W the cotan stiffness and lumped mass of Eq. 2.18/2.19 — by default on the intrinsic
// Delaunay triangulation (intrinsic_triangulation.h), where gradient and divergence are taken
// per intrinsic triangle laid out in the plane, as in CGAL's Heat_method_3 and
// geometry-central; with LaplacianKind::Cotan on the mesh's own triangles. On meshes with boundary the
// heat step is the average of the Neumann and the Dirichlet (u = 0 on the boundary)
// solutions, as the paper recommends. All factorizations are computed once, in the
// constructor; distances() is const and safe to call from several threads.
#pragma once

#include <Eigen/Core>
#include <Eigen/SparseCholesky>
#include <memory>
#include <vector>

#include <meshmatch/operators/laplacian.h>
#include <meshmatch/mesh/mesh.h>

namespace meshmatch {

enum class HeatSpacing {
  MeanEdge,          // h = mean edge length (Crane et al.'s rule; of the intrinsic edges on that operator)
  Percentile90Edge,  // h = the 90th percentile of the edge lengths
  // Default: the mean edge length, unless a probe field from vertex 0 violates the eikonal
  // equation (area-weighted mean of | |∇φ| − 1 | above 0.15), then the 90th percentile.
  // Why: on adaptive remeshes (e.g. the TOSCA 5k LRVD meshes, edge lengths spread ×5)
  // t = mean² is too short for the coarse regions: mean relative error 20–25 %, eikonal
  // residual ≈ 0.26; with the 90th percentile 2.4–4.5 % (residual ≈ 0.09). On uniform meshes
  // the mean rule is better (1–2 %, residual 0.04–0.06) and is kept.
  Auto,
};

struct HeatGeodesicOptions {
  double time_scale = 1.0;       // t = time_scale · h²
  HeatSpacing spacing = HeatSpacing::Auto;
  bool boundary_average = true;  // average Neumann and Dirichlet heat solutions
  // The operator (kind, mollification); the default is the intrinsic Delaunay Laplacian.
  LaplacianOptions laplacian;
};

class HeatGeodesicSolver {
 public:
  explicit HeatGeodesicSolver(const Mesh& mesh, HeatGeodesicOptions options = {});
  ~HeatGeodesicSolver();
  // Distance from the nearest of `sources` to every vertex; +inf on components without a source.
  Eigen::VectorXd distances(const std::vector<int>& sources) const;
  double time() const { return t_; }
  // Which spacing was used (MeanEdge or Percentile90Edge; Auto resolves to one of them).
  HeatSpacing spacing() const { return spacing_; }
  // Area-weighted mean of | |∇φ| − 1 | over the faces: 0 for an exact distance function.
  double eikonal_residual(const Eigen::VectorXd& phi) const;
  bool has_boundary() const { return has_boundary_; }
  // How the operator the solver was built on came about (kind, flips, tufted, seconds).
  const LaplacianInfo& laplacian() const { return laplacian_info_; }

 private:
  struct Impl;
  const Mesh& mesh_;
  void prepare();                                     // operator, faces, Poisson factorization: once
  void build(double time_scale, HeatSpacing spacing);  // t and the heat factorizations
  double t_ = 0;
  HeatSpacing spacing_ = HeatSpacing::MeanEdge;
  bool has_boundary_ = false;
  bool boundary_average_ = true;
  LaplacianOptions laplacian_options_;
  LaplacianInfo laplacian_info_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace meshmatch
