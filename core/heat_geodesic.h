// meshmatch — geodesic distances by the heat method (Crane, Weischedel, Wardetzky 2013).
//
//   1. heat step     (W + tC) u = δ_sources,  t = time_scale · h²  (h: mean edge length)
//   2. unit field    X = −∇u / |∇u|  per face
//   3. Poisson       C φ = −∇·X,  φ shifted so that its minimum on each component is 0
// with C, W the cotan stiffness and lumped mass of Eq. 2.18/2.19. On meshes with boundary the
// heat step is the average of the Neumann and the Dirichlet (u = 0 on the boundary)
// solutions, as the paper recommends. All factorizations are computed once, in the
// constructor; distances() is const and safe to call from several threads.
#pragma once

#include <Eigen/Core>
#include <Eigen/SparseCholesky>
#include <memory>
#include <vector>

#include "laplacian.h"
#include "mesh.h"

namespace meshmatch {

struct HeatGeodesicOptions {
  double time_scale = 1.0;       // t = time_scale · (mean edge length)²
  bool boundary_average = true;  // average Neumann and Dirichlet heat solutions
};

class HeatGeodesicSolver {
 public:
  explicit HeatGeodesicSolver(const Mesh& mesh, HeatGeodesicOptions options = {});
  ~HeatGeodesicSolver();
  // Distance from the nearest of `sources` to every vertex; +inf on components without a source.
  Eigen::VectorXd distances(const std::vector<int>& sources) const;
  double time() const { return t_; }
  bool has_boundary() const { return has_boundary_; }

 private:
  struct Impl;
  const Mesh& mesh_;
  double t_ = 0;
  bool has_boundary_ = false;
  std::unique_ptr<Impl> impl_;
};

}  // namespace meshmatch
