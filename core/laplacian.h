// meshmatch — the cotan Laplace–Beltrami operator (thesis §2.1.6).
#pragma once

#include <Eigen/SparseCore>
#include <cstddef>

#include "mesh.h"

namespace meshmatch {

struct LaplacianOptions {
  // Also assemble the consistent (non-lumped) FEM mass matrix of Eq. 2.18.
  bool full_mass = false;
  // |cot| of an angle is clamped to this value, so that needle and cap triangles give
  // large but finite weights (no NaN / Inf). 1e5 corresponds to an angle of ~1e-5 rad.
  double max_cotangent = 1e5;
};

struct Laplacian {
  // Stiffness matrix C, #V×#V, symmetric positive semi-definite:
  //   C_pq = -(cot α_pq + cot β_pq)/2 (p ≠ q),  C_pp = -Σ_q C_pq.
  // NOTE on signs: Eq. 2.18 writes the Dirichlet form with the opposite sign; we store
  // the positive semi-definite ⟨∇b_p, ∇b_q⟩ so that Cφ = λWφ has λ ≥ 0, as in the thesis.
  Eigen::SparseMatrix<double> C;
  // Lumped mass W_pp = Σ_{k∋p} A_k / 3 (Eq. 2.19), length #V; Σ W = surface area.
  Eigen::VectorXd W;
  // Consistent mass (Eq. 2.18), only if options.full_mass.
  Eigen::SparseMatrix<double> W_full;
  std::size_t zero_area_faces = 0;     // skipped: they carry neither mass nor stiffness
  std::size_t clamped_cotangents = 0;  // angles whose |cot| hit max_cotangent
};

// Assembles C and W for a validated mesh in O(#F). Every entry is finite.
Laplacian cotan_laplacian(const Mesh& mesh, const LaplacianOptions& options = {});

}  // namespace meshmatch
