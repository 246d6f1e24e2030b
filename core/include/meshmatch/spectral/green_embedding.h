// meshmatch — embeddings of a shape's points in its Laplace eigenbasis (thesis §5.3–5.4).
#pragma once

#include <Eigen/Core>

#include <meshmatch/spectral/spectral_shape.h>

namespace meshmatch {

enum class EmbeddingKind {
  Green,  // g_p = Σ_{i≥2} φ_i φ_i(p)/λ_i (Eq. 5.3): L2 distances are biharmonic distances
  Delta,  // δ_p^(k) = Σ_{i≥2} φ_i φ_i(p) (Eq. 5.14, without the constant φ₁): the functional-map baseline
};

// #V × (k−1): row p holds the coefficients of g_p (or δ_p^(k)) on φ₂ … φ_k.
Eigen::MatrixXd point_embedding(const SpectralShape& s, EmbeddingKind kind);

// Biharmonic distances from vertex p to every vertex with the first k eigenpairs.
Eigen::VectorXd biharmonic_distances(const SpectralShape& s, int p);

}  // namespace meshmatch
