// meshmatch — the cotan Laplace–Beltrami operator (thesis §2.1.6), on the mesh's own
// triangles or on its intrinsic Delaunay triangulation (intrinsic_triangulation.h).
#pragma once

#include <Eigen/SparseCore>
#include <cstddef>
#include <string>

#include <meshmatch/mesh/mesh.h>

namespace meshmatch {

// Which triangulation the cotan formula of Eq. 2.18/2.19 is evaluated on.
enum class LaplacianKind {
  // The mesh's own triangles: the textbook operator. Weights turn negative at obtuse angles
  // (a fifth of the faces of an adaptive remesh), which spoils heat geodesics on such meshes.
  Cotan,
  // The intrinsic Delaunay triangulation of the same surface and vertices (edge flips on
  // intrinsic lengths, mollified, a tufted cover for non-manifold input): every weight ≥ 0.
  // Identical to Cotan where the mesh is already Delaunay. The default (bench/README,
  // "Robust operators": heat error and spectrum measured for both).
  Intrinsic,
};

// "cotan" | "intrinsic"; throws Error(Usage) on anything else.
LaplacianKind laplacian_kind_from_name(const std::string& name);
const char* laplacian_kind_name(LaplacianKind kind);

struct LaplacianOptions {
  // Also assemble the consistent (non-lumped) FEM mass matrix of Eq. 2.18.
  bool full_mass = false;
  // |cot| of an angle is clamped to this value, so that needle and cap triangles give
  // large but finite weights (no NaN / Inf). 1e5 corresponds to an angle of ~1e-5 rad.
  double max_cotangent = 1e5;
  // The triangulation (build_laplacian only; cotan_laplacian is always Cotan).
  LaplacianKind kind = LaplacianKind::Intrinsic;
  // Intrinsic only: mollification margin δ = mollify × mean edge length (Sharp & Crane 2020).
  double mollify = 1e-6;
};

// How an operator was built (the CLI reports it as laplacian: {kind, flips, tufted, seconds}).
struct LaplacianInfo {
  LaplacianKind kind = LaplacianKind::Cotan;
  long long flips = 0;      // intrinsic: edge flips to reach the Delaunay triangulation
  bool tufted = false;      // intrinsic: built on the tufted cover (a mesh with boundary or non-manifold edges)
  double mollified_by = 0;  // intrinsic: ε added to every edge length
  double seconds = 0;       // assembly (and triangulation) time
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
  LaplacianInfo info;  // how it was built
};

// Assembles C and W for a validated mesh in O(#F). Every entry is finite.
Laplacian cotan_laplacian(const Mesh& mesh, const LaplacianOptions& options = {});

// The operator options.kind asks for: cotan_laplacian, or intrinsic_laplacian of the
// intrinsic Delaunay triangulation (full_mass is then refused: the lumped mass is the one
// the intrinsic operator has). Throws Error(InvalidMesh) when it cannot be built (no area,
// non-finite lengths), with the reason; the result never holds NaN.
Laplacian build_laplacian(const Mesh& mesh, const LaplacianOptions& options = {});

}  // namespace meshmatch
