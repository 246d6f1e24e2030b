// meshmatch — a shape's low spectrum, normalized to unit area (thesis §5.6).
//
// Shapes are compared at unit surface area so that eigenvalues, Green's functions and
// descriptors are scale-invariant: the mesh is scaled by 1/√area before the cotan
// Laplacian (Eq. 5.23) and its spectrum are computed.
#pragma once

#include <Eigen/Core>

#include <meshmatch/mesh/mesh.h>
#include <meshmatch/spectral/spectrum.h>

namespace meshmatch {

struct SpectralShape {
  Eigen::VectorXd lambda;  // k eigenvalues, ascending, λ₁ = 0 (unit area)
  Eigen::MatrixXd phi;     // #V × k, φᵀ W φ = I (unit area)
  Eigen::VectorXd mass;    // lumped vertex areas, Σ = 1
  double area = 1;         // the original surface area
  LaplacianInfo laplacian; // the operator's kind, flips, build seconds
  int num_vertices() const { return static_cast<int>(phi.rows()); }
  int k() const { return static_cast<int>(lambda.size()); }
};

// Computes k eigenpairs of the unit-area copy of the mesh, on the operator `laplacian` asks
// for (default: the intrinsic Delaunay Laplacian). Throws InvalidMesh if the shape has more
// than one connected component (Green's functions need λ₂ > 0).
SpectralShape spectral_shape(const Mesh& mesh, int k, const SpectrumOptions& options = {}, const LaplacianOptions& laplacian = {});

// The same for a point cloud (no faces): Belkin–Liu Laplacian of §5.6 (point_cloud_laplacian.h),
// area = Σ of the estimated point areas.
SpectralShape spectral_shape_points(const Vertices& points, int k, const SpectrumOptions& options = {});

// Coefficients ⟨φ_i, f⟩_W of a per-vertex function (k-vector).
Eigen::VectorXd spectral_coefficients(const SpectralShape& s, const Eigen::VectorXd& f);

}  // namespace meshmatch
