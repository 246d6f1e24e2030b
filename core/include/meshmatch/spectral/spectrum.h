// meshmatch — the low end of the Laplace–Beltrami spectrum (thesis §2.1.4, §2.1.6).
//
// Solves the generalized eigenproblem C φ = λ W φ (Eq. 2.18/2.19, lumped W) for the k
// smallest λ, φᵀ W φ = I. With W diagonal this is the standard symmetric problem of
// A = W^{-1/2} C W^{-1/2} (ψ = W^{1/2} φ, as the thesis notes below Eq. 2.19), solved with
// Spectra's Lanczos in shift-invert mode on a sparse LDLᵀ factorization of A − σI.
//
// The operator is block diagonal over connected components, so each component is solved
// on its own and the results merged: the eigenvalue 0 then has exactly the multiplicity
// of the component count, which a Krylov method on the whole matrix can miss.
#pragma once

#include <Eigen/Core>
#include <functional>

#include <meshmatch/operators/laplacian.h>
#include <meshmatch/mesh/mesh.h>

namespace meshmatch {

struct SpectrumOptions {
  int k = 100;                  // eigenpairs wanted; 1 ≤ k ≤ #V
  double tolerance = 1e-10;     // Spectra's relative Ritz-value tolerance
  int max_iterations = 1000;    // implicit restarts
  // Components with at most this many vertices are solved densely (exact for any k). The dense
  // solver is O(n³) whatever k is: at 1000 vertices it took 0.77 s natively per spectrum, against
  // a match's whole prepare stage of 0.12 s by Lanczos (bench/README "Speed / 25 Dec (day)";
  // it was 1200 until then). Denser requests than max_sparse_fraction are solved densely up to
  // 5000 vertices.
  int dense_threshold = 300;
  // Larger components need k ≤ this fraction of their vertex count (Lanczos needs a
  // subspace of ~2k vectors); denser requests are refused with TooLarge.
  double max_sparse_fraction = 0.5;
  // Lanczos basis size (Spectra's ncv) for k wanted eigenpairs: max(k + 20, basis_factor·k + 1),
  // at most the component's size. 2 (the default): fewest restarts; smaller: less memory
  // (n × ncv doubles), more restarts.
  double basis_factor = 2.0;
  // Memory the Lanczos basis may take (bytes); beyond it TooLarge.
  double max_basis_bytes = 2.0e9;
  bool compute_vectors = true;
  // Called now and then with a fraction in [0,1]; return false to cancel (Error Cancelled).
  std::function<bool(double)> progress;
};

struct SpectrumResult {
  Eigen::VectorXd eigenvalues;   // k, ascending
  Eigen::MatrixXd eigenvectors;  // #V × k, W-orthonormal; the largest-|·| entry of each is > 0
  int components = 0;
  long long operations = 0;      // linear solves (sparse path)
  int restarts = 0;
  double seconds = 0;
  LaplacianInfo laplacian;       // the operator's kind, flips, build seconds (L.info)
};

SpectrumResult laplacian_spectrum(const Laplacian& L, const SpectrumOptions& options = {});
// Convenience: build_laplacian (default: the intrinsic Delaunay operator) + laplacian_spectrum.
SpectrumResult mesh_spectrum(const Mesh& mesh, const SpectrumOptions& options = {}, const LaplacianOptions& laplacian = {});

}  // namespace meshmatch
