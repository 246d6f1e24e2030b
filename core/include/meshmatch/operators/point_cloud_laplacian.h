// meshmatch — a Laplace–Beltrami operator for point clouds (thesis §5.6, after Belkin, Sun &
// Wang 2009 and Liu, Prabhakaran & Guo 2012).
//
//   C_ij = −A_i A_j exp(−‖p_i − p_j‖² / 4t) / (4π t²)  (i ≠ j),   C_ii = −Σ_j C_ij,   W = diag(A)
//
// t is chosen so that exp(−d²/4t) = 1/10, d the mean distance of the points to their 10
// nearest neighbours; A_i = π r_i²/3, r_i the mean distance to the 6 nearest points. C is
// sparsified as in §5.6: keep the coefficients larger than 1/10 of the maximal kernel value
// (i.e. neighbours within distance d) and each point's 10 largest, symmetrically.
// Deviation from Eq. 5.24 as printed: the point areas A_i A_j are included in C (the
// quadrature weights of Belkin's operator), so that W⁻¹C approximates −Δ with the right
// scale (eigenvalues comparable to the cotan Laplacian's).
#pragma once

#include <meshmatch/operators/laplacian.h>
#include <meshmatch/mesh/mesh.h>

namespace meshmatch {

struct PointCloudLaplacianOptions {
  int time_neighbours = 10;  // d: mean distance to this many nearest neighbours
  int area_neighbours = 6;   // r_i: mean distance to this many nearest neighbours
  int keep_neighbours = 10;  // always kept per row
};

Laplacian point_cloud_laplacian(const Vertices& points, const PointCloudLaplacianOptions& options = {});

}  // namespace meshmatch
