// meshmatch — synthesis of new assemblies from a part-based shape space (thesis §4.4.1
// "Synthesis", Eq. 4.16, Fig. 4.6a).
//
// A part-based shape space (built by part_ensemble.h) holds per part type a PCA model (mean,
// modes φ_k, σ_k) on the type's urshape, the type's docking sites (boundary loops) and the
// observed docking rules with the partner parameters of both loops. An assembly picks parts
// (a type and shape parameters λ, in units of σ, each) and docks (part a's site s to part b's
// site t; a rule must have been observed, Usage error otherwise, and a site docks once).
//
// The geometry minimizes, summed over the parts p of the assembly (Eq. 4.16),
//   E = Σ_p Σ_{(i,j) ∈ edges(U_p)} ω_ij |(v_i − v_j) − R_p (y_i − y_j)|² + handles,
//   y = mean_p + Σ_k λ_k σ_k φ_k  (the part's model instance: the λ-term of Eq. 4.16 with λ given,
//   so its prior Σ λ²/2σ² is constant),
// ω_ij the cotan weights of the mean part (clamped to ≥ 10⁻³ so the system stays positive
// definite on badly shaped means), R_p one rotation per part. As in [SA07] it alternates a
// sparse linear solve for V with the per-part rotation fits (Kabsch on the ω-weighted edge
// covariance). Docked boundaries share variables (Fig. 4.6a): each vertex of site t of part b
// is the point of part a's site s loop at its partner parameter (a vertex, or an interpolation
// of two), so the result is C⁰ along every seam by construction; where the two loops are the
// same vertices (types cut from one input) the output shares them (a welded seam), else the
// seam has T-junctions. Handles are soft (weight · mean ω · |v − c|²).
// Improved smoothness (Fig. 4.6b, c): near each seam an edge's target blends from its part's
// model to the dock's pair-geometry model (PartDock::pair: a PCA of the region around the seam
// over the shapes with that dock), with weight exp(−d²/σ_bdr²) by the distance d to the site;
// the pair instance is the pair model fitted to the current seam region (its coefficients
// clamped to ±3σ) with its own rotation, re-fitted every iteration after the first.
// Cost: one sparse LDLᵀ of the assembly's vertices, then per iteration three back-solves.
// Deterministic.
#pragma once

#include <vector>

#include <Eigen/Core>

#include <meshmatch/ensemble/part_ensemble.h>
#include <meshmatch/mesh/mesh.h>

namespace meshmatch {

struct PartTypeSpace {
  int type = -1;
  Mesh mean;                       // V: the model's mean, F: the urshape's faces
  std::vector<Eigen::MatrixXd> modes;  // φ_k (m × 3; orthonormal in the w-weighted inner product)
  std::vector<double> sigma;
  Eigen::VectorXd weights;         // w (m, Σ = 1)
  std::vector<PartSite> sites;
};

struct PartShapeSpace {
  std::vector<PartTypeSpace> types;        // indexed by type (absent types: empty mean)
  std::vector<PartDock> docks;             // the docking rules
  std::vector<std::vector<int>> input_types;                      // per input: its types, ascending
  std::vector<std::vector<std::vector<int>>> input_docks;         // per input: {type a, site a, type b, site b}
  std::vector<std::vector<std::vector<double>>> coefficients;     // per input, per its type (input_types order): λ / σ
  double scale = 1;                        // lengths × scale are in the hub's units
};

// The space of an ensemble (its optimized models).
PartShapeSpace part_shape_space(const PartEnsemble& E);

struct AssemblyPart {
  int type = 0;
  std::vector<double> params;      // λ_k / σ_k for the first modes (missing ones: 0)
};
struct AssemblyDock {
  int part_a = 0, site_a = 0, part_b = 0, site_b = 0;
};
struct Assembly {
  std::vector<AssemblyPart> parts;
  std::vector<AssemblyDock> docks;
};

// An input's own layout, with its coefficients.
Assembly input_assembly(const PartShapeSpace& space, int input);

struct SynthesisHandle {
  int part = 0, vertex = 0;        // a vertex of one part of the assembly
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
};

struct SynthesisOptions {
  int iterations = 30;             // alternations of the linear solve and the rotation fits
  double handle_weight = 100;      // × the mean ω
  std::vector<SynthesisHandle> handles;
  // Blend toward the docks' pair geometry near each seam (Fig. 4.6b, c; PartDock::pair): false
  // leaves every part's own edge vectors up to the seam.
  bool blend = true;
};

struct SynthesisResult {
  Mesh mesh;                       // in the space's units × scale
  std::vector<int> face_part;      // per face: its part in the assembly
  std::vector<int> face_type;      // per face: its type
  std::vector<int> vertex_part;    // per output vertex: the part it came from (a shared seam vertex: the first)
  double energy = 0;               // Eq. 4.16 at the end (without the handles)
  int iterations = 0;
  int welded = 0;                  // seam vertices shared exactly
  int t_junctions = 0;             // seam vertices placed on the other part's loop between two of its vertices
  int blended_docks = 0;           // docks whose pair geometry was blended in
};

// Usage error for an unknown type, a site out of range, a dock no rule allows or a site docked twice.
SynthesisResult synthesize_assembly(const PartShapeSpace& space, const Assembly& assembly, const SynthesisOptions& options = {});

// The coefficients λ / σ of a point set X (m × 3, in correspondence with the model) in the
// model: X rigidly aligned to the mean (weighted Kabsch), then its w-weighted projections on the modes.
Eigen::VectorXd model_coefficients(const ShapeModel& model, const Eigen::MatrixXd& X);

}  // namespace meshmatch
