// meshmatch — linear (PCA) shape models of corresponding point sets and their standard
// measures (thesis §4.3.1, Eq. 4.2–4.7; the measures as ShapeWorks defines them).
//
// Input: n shapes as m × 3 point sets in correspondence (row j of every shape is the same
// urshape vertex j), and point weights w (m, Σ w = 1: the urshape's vertex areas, so the
// sums approximate the integrals of Eq. 4.7). The shapes are aligned by generalized weighted
// Procrustes (rotation + translation, no scale and no reflection), then
//   mean  = Σ_i aligned_i / n,
//   G     = n × n Gram matrix of the weighted deviations (Eq. 4.6/4.7), G = V Λ Vᵀ,
//   modes φ_k = Σ_i V_ik (aligned_i − mean) / √λ_k  (orthonormal in the w-weighted inner product),
//   σ_k   = √(λ_k / (n − 1))  (Eq. 4.5's eigenvalues as standard deviations),
//   coefficients c_ik = √λ_k V_ik (shape i = mean + Σ_k c_ik φ_k exactly, with all n − 1 modes).
// Measures for d = 1 … n − 1 modes (distances are w-weighted mean point distances, in the
// shapes' units):
//   compactness(d)    = Σ_{k≤d} λ_k / Σ_k λ_k (the cumulative variance fraction; higher is better);
//   generalization(d) = mean over i of the distance between shape i and its reconstruction by
//                       the d-mode model built without it (leave-one-out; lower is better);
//   specificity(d)    = mean over `samples` random shapes of the d-mode model (λ_k ~ N(0, σ_k²),
//                       a fixed seed) of the distance to the nearest training shape (lower is
//                       better); on at most `specificity_points` evenly chosen points.
// Cost: O(n² m) for G and the modes, O(n³ m) for the leave-one-out models, O(samples · n · d · p)
// for specificity. Deterministic (its own normal sampler, the same on every platform).
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace meshmatch {

struct ShapeModelOptions {
  int specificity_samples = 1000;   // random shapes per mode count
  int specificity_points = 1000;    // points used for the specificity distances (all if fewer)
  std::uint64_t seed = 1;           // of the specificity samples
  int procrustes_iterations = 10;   // generalized Procrustes rounds
  bool measures = true;             // false: mean, modes, σ and coefficients only
  int threads = 0;                  // the Procrustes fits of each round (parallel_for; any count: the same model)
};

struct ShapeModel {
  Eigen::MatrixXd mean;                 // m × 3
  std::vector<Eigen::MatrixXd> modes;   // n − 1 (or fewer: only λ_k > 0) modes, m × 3 each
  Eigen::VectorXd sigma;                // per mode
  Eigen::VectorXd eigenvalues;          // λ_k of G, descending
  Eigen::MatrixXd coefficients;         // n × modes
  std::vector<Eigen::MatrixXd> aligned; // the inputs after Procrustes, m × 3 each
  std::vector<Eigen::Matrix3d> rotation;
  std::vector<Eigen::Vector3d> translation;  // aligned_i = (R_i x_ijᵀ + t_i)ᵀ
  Eigen::VectorXd weights;              // m, Σ = 1
  std::vector<double> compactness, generalization, specificity;  // [d − 1] for d modes
};

// Weighted rigid alignment (rotation + translation, Kabsch with det = +1) of X onto Y (m × 3).
void weighted_rigid_fit(const Eigen::MatrixXd& X, const Eigen::MatrixXd& Y, const Eigen::VectorXd& w, Eigen::Matrix3d& R,
                        Eigen::Vector3d& t);

// Generalized Procrustes analysis alone (the first step of build_shape_model): each shape
// rigidly fitted (weighted_rigid_fit, weights normalized to Σ = 1) to the mean of the
// previous round's aligned shapes, starting from shape 0, for `iterations` rounds (at least
// 1; it stops early once the mean moves less than 1e-12). threads: the fits of a round
// (parallel_for; the same result for any count). Usage errors as build_shape_model's.
struct ProcrustesAlignment {
  std::vector<Eigen::MatrixXd> aligned;  // m × 3 each: (R_i x_ijᵀ + t_i)ᵀ
  std::vector<Eigen::Matrix3d> rotation;
  std::vector<Eigen::Vector3d> translation;
};
ProcrustesAlignment generalized_procrustes(const std::vector<Eigen::MatrixXd>& shapes, const Eigen::VectorXd& weights, int iterations = 10,
                                           int threads = 0);

// n ≥ 2 shapes (Usage error otherwise, or when sizes differ).
ShapeModel build_shape_model(const std::vector<Eigen::MatrixXd>& shapes, const Eigen::VectorXd& weights,
                             const ShapeModelOptions& options = {});

// mean + Σ_k λ_k φ_k (λ in the shapes' units; multiply by sigma for "λ σ").
Eigen::MatrixXd model_instance(const ShapeModel& model, const Eigen::VectorXd& lambda);

// w-weighted mean point distance Σ_j w_j |A_j − B_j|.
double weighted_mean_distance(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::VectorXd& w);

}  // namespace meshmatch
