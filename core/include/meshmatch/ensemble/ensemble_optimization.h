// meshmatch — dense correspondences across a collection by making its shape space compact
// (thesis §4.3.3, Eq. 4.9, 4.12, 4.13; Kotcheff & Taylor's entropy).
//
// Every shape i holds the urshape's m vertices as points x_i(u_j) on its surface (face +
// barycentric). The energy (Eq. 4.12)
//   E(X) = E_H(X) + μ_L E_L(X),
//   E_H  = ln det(G / s + δ I)  (Eq. 4.9; G the n × n Gram matrix of the rigidly aligned,
//                                w-weighted point sets, Eq. 4.6/4.7, w the urshape's vertex areas;
//                                s = tr G / n, see normalized_entropy: δ is then relative),
//   E_L  = Σ_i Σ_j d_j |(L x_i)_j|²  with either
//          Graph: L the urshape's graph Laplacian, d_j = 1/|N_j| (Eq. 4.13: uniform sampling),
//                 μ_L = laplacian_weight / area(U) (scale-invariant; the thesis sets 0.25·10⁻⁵ ·
//                 #T / area², but on the synthetic ellipsoids the best weight fell as 1/#T, so
//                 it is resolution-independent here: 25 was best at 642 and at 2562 vertices);
//          Cotan (default): L the urshape's cotan Laplacian, d_j = 1 / its lumped mass: the
//                 bi-Laplacian (thin-plate) energy, μ_L = cotan_weight (dimensionless),
// is minimized by L-BFGS (LBFGS++) with its analytic gradient (dE_H/dG = A⁻¹/s − tr(A⁻¹G)/(n s²) I
// with A = G/s + δI, dE_H/dY = 2 Y dE_H/dG for the centred aligned data Y; dE_L/dX_i = 2 Lᵀ (d ⊙ L X_i)).
// The variables of one L-BFGS
// run are 2D offsets of each point in its face's tangent plane; after the run every point is
// projected back onto its input surface (surface_projection.h: the mesh itself, not the
// implicit surface of Eq. 4.14) and the rigid motions are re-fitted (generalized Procrustes,
// rotation + translation: §4.3.3 factors out rigid motions; the thesis optimizes a small
// rotation update with the points, here it is re-fitted between runs). δ decays geometrically
// from delta_start to delta_end over the
// outer iterations: a large δ first lets the dominant modes form, a small one then sharpens
// the spectrum (§4.3.2: δ is the accuracy of the model).
//
// Cost per outer iteration: inner_iterations × (O(n² m) for G and the gradient, O(n³) for the
// n × n solve, O(n m) for E_L) plus the projections (O(n m) local searches). Deterministic
// (no random numbers). progress(fraction) may return false to cancel (Error Cancelled).
#pragma once

#include <functional>
#include <vector>

#include <Eigen/Core>

#include <meshmatch/mesh/mesh.h>

namespace meshmatch {

// A soft point constraint of the ensemble energy: urshape vertex `vertex` of one shape is pulled
// to `target` (that shape's coordinates) with energy weight · |x − target|².
struct EnsembleAnchor {
  int vertex = 0;
  Eigen::Vector3d target = Eigen::Vector3d::Zero();
  double weight = 0;
};

struct EnsembleOptions {
  int iterations = 30;              // outer iterations: an L-BFGS run, projection, re-alignment, δ step
  int inner_iterations = 20;        // L-BFGS iterations per outer iteration
  double delta_start = 1e-1;        // δ / (tr G₀ / n) at the first outer iteration
  double delta_end = 1e-3;          // … at the last (geometric in between)
  // The regularizer E_L: Graph is Eq. 4.13 (the urshape's graph Laplacian: uniform sampling);
  // Cotan the bi-Laplacian of the deformed urshape with the urshape's cotan weights and mass
  // (see ensemble_optimization.cpp; zero tangentially at the urshape's own vertices).
  // Measured (correspondence error of the synthetic ellipsoids of tests/core/ensemble, 642 /
  // 2562 vertices, from 0.111; meshmatch_bench_ensemble, exact geodesic ×100, held out):
  //   Graph 25:   0.056 / 0.074; fourleg 7.58 → 7.26, birds 29.2 → 27.6, faust1 1.45 → 2.01,
  //               cats 2.47 → 2.67, SCAPE 1.31 → 1.59 (pose collections get worse);
  //   Cotan 0.01: 0.070 / 0.107 (weaker at the finer resolution); fourleg 7.58 → 7.42,
  //               faust1 1.45 → 1.42, cats 2.47 → 2.39 (better or equal on every collection).
  // Cotan is the default: it never made the matcher's maps worse where measured.
  enum class Regularizer { Graph, Cotan };
  Regularizer regularizer = Regularizer::Cotan;
  // Penalize only the tangential part of each point's Laplacian (the normal part is the
  // surface's curvature). Off: measured worse with either regularizer (ellipsoids 642 v:
  // correspondence error 0.111 → 0.109 tangential against → 0.056 full, graph; FAUST subject 0:
  // 1.46 → 2.68 against → 1.61 ×100, graph).
  bool tangential_regularizer = false;
  double laplacian_weight = 25;     // Graph: μ_L = laplacian_weight / area(U)
  double cotan_weight = 0.01;       // Cotan: μ_L = cotan_weight (the energy is dimensionless; measured above)
  // ln det(G / s + δI) with s = tr G / n instead of ln det(G + δI): only the shape of the
  // spectrum counts, so sliding every point to where the shapes agree (shrinking all variance,
  // the known bias of Eq. 4.9 on small collections) gains nothing.
  bool normalized_entropy = true;
  int fixed_shape = -1;             // this shape's points stay where they are (the urshape's own shape: its vertices); -1: all move
  bool deformed_weights = false;    // weights from the deformed meshes' vertex areas (Eq. 4.7), re-computed per outer iteration
  // Threads for the per-shape work of each evaluation and projection (0 = default_threads();
  // the same result on any number: sums over the shapes are taken in shape order).
  int threads = 0;
  std::function<bool(double)> progress;  // fraction done; false cancels
  // Soft point constraints E_A = Σ_i Σ_a weight_a |x_i(u_a) − target_a|² added to E (the part
  // boundaries of thesis Eq. 4.15 and the boundary consistency of §4.4.1, part_ensemble.h):
  // called before every L-BFGS run with the shapes' current positions (m × 3 each, their own
  // coordinates), it fills one anchor list per shape; the targets stay fixed during the run
  // (closest points re-found per outer iteration, as in ICP). Unset: no anchors.
  std::function<void(const std::vector<Eigen::MatrixXd>& positions, std::vector<std::vector<EnsembleAnchor>>& anchors)> anchors;
};

struct EnsembleResult {
  std::vector<std::vector<SurfacePoint>> points;  // per shape: urshape vertex j → its point on the shape
  std::vector<Eigen::MatrixXd> positions;         // per shape: m × 3, the points' positions
  std::vector<double> energy;     // E (with the final δ, so comparable) before and after each outer iteration
  std::vector<double> entropy;    // its E_H part
  std::vector<double> regularizer;  // its μ_L E_L part
  std::vector<double> delta;      // the δ of each outer iteration (absolute)
  std::vector<double> anchor;     // its E_A part (0 without anchors)
  double seconds = 0;
};

// shapes: n ≥ 2 meshes; urshape: the mesh whose vertices and edges define the points and E_L
// (typically one of the shapes); initial[i][j]: urshape vertex j on shape i; weights: m point
// weights (Σ = 1; the urshape's vertex areas normalized). Usage error when sizes differ.
EnsembleResult optimize_ensemble(const std::vector<Mesh>& shapes, const Mesh& urshape,
                                 const std::vector<std::vector<SurfacePoint>>& initial, const Eigen::VectorXd& weights,
                                 const EnsembleOptions& options = {});

// The urshape's normalized vertex areas (lumped mass / area): the weights of the Gram matrix.
Eigen::VectorXd urshape_weights(const Mesh& urshape);

}  // namespace meshmatch
