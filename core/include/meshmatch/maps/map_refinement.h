// meshmatch — precise dense maps: refining a pair of maps S → T, T → S that are right but
// imprecise (the matcher's final stage; issue "precise dense maps").
//
// Bijective spectral upsampling (ZoomOut, Melzi et al. 2019, made consistent in both directions
// as in Ren et al. 2021, "Discrete optimization for shape matching"), restricted to a local
// search so that it polishes the map it is given and never jumps to another hypothesis:
//
//   for k = k_start, k_start + k_step, …, k_end:
//     C  = Φ_Sᵀ M_S Π_f Φ_T          pullback functional map of f (Eq. 2.22, k × k)
//     D  = Φ_Tᵀ M_T Π_g Φ_S          the same of g
//     C ← (C + Dᵀ)/2                  bijectivity: g ≈ f⁻¹ ⇒ D ≈ C⁻¹ = Cᵀ for an isometry
//     C_ij ← C_ij / (1 + μ (λ_i − λ_j)²)   Laplacian commutativity (Δ_S C = C Δ_T, §2.4.4)
//     C ← U Vᵀ (polar factor)         orthogonality: isometries are area-preserving (Eq. 2.55)
//     f(x) = argmin_y ‖Φ_S(x) C − Φ_T(y)‖,  g(y) = argmin_x ‖Φ_T(y) Cᵀ − Φ_S(x)‖
//
// (Eq. 2.48: the functional map carries a point's dual delta to its image's; in the first k
// eigenfunctions that is a point's spectral coordinates.) With C orthogonal the two
// nearest-neighbour problems are one embedding seen from both sides, so the maps stay
// mutually consistent. Each argmin is a steepest descent on the other shape's vertex graph
// started from the current images of the vertex and of its one-ring: a map can move by a few
// edges per level, so a right map is made precise and a symmetric flip stays a (precise) flip.
//
// Finally each vertex gets a point on the other surface (vertex-to-point, triangle +
// barycentric coordinates): the closest point of Φ_S(x) C to the triangles around its image,
// each triangle spanned by its corners' spectral coordinates (Ezuz & Ben-Chen 2017,
// "Deblurring and denoising of maps between shapes"), so a coarse target is not sampled only
// at its vertices.
//
// Cost per level: O((n_S + n_T) · k · s) for the descents (s: vertices visited, ~10–30) plus
// O((n_S + n_T) k²) for C; the spectra (k_end eigenpairs per shape) are the caller's.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <vector>

#include <meshmatch/mesh/mesh.h>
#include <meshmatch/spectral/spectral_shape.h>

namespace meshmatch {

struct MapRefinementOptions {
  // The schedule, measured on the 27 5k benchmark pairs (FAUST, TOSCA; bench/README "Precise
  // maps"): start 10 / end 150 / step 10 gives 1.94 / 2.12 ×100 mean error (from 4.22 / 4.24)
  // in ~1 s; step 5 1.82 / 2.11 at twice the time; start 20 2.23 (FAUST); start 4–6 breaks a
  // FAUST pair (7.0: so few eigenfunctions cannot tell left from right); end 200 2.05 (TOSCA)
  // at twice the time.
  int k_start = 10;   // eigenpairs at the first level (≤ the spectra's)
  int k_end = 150;    // at the last level (≤ the spectra's; clamped to them)
  int k_step = 10;
  int final_iterations = 0;  // extra iterations at k_end (ZoomOut's last level repeated)
  // μ of the commutativity weight (λ in units of the unit-area shapes' eigenvalues; 0: off).
  double commutativity = 0;
  bool orthogonal = true;   // polar factor of C at every level
  bool bijective = true;    // C from both maps ((C + Dᵀ)/2); false: each map from its own C
  // Descent seeds: the current image of the vertex and of its one-ring neighbours.
  bool ring_seeds = true;
  bool points = true;       // the vertex-to-point step
  int threads = 0;
  // Called after each level with the fraction done; false cancels (Error Cancelled).
  std::function<bool(double)> progress;
};

struct MapRefinementResult {
  std::vector<int> source_to_target, target_to_source;
  // (options.points) per vertex a point on the other shape; else empty.
  std::vector<SurfacePoint> source_to_target_points, target_to_source_points;
  int levels = 0;            // spectral levels run
  int k_final = 0;           // eigenpairs at the last level
  double moved = 0;          // fraction of vertices (both shapes) whose image changed
  double seconds = 0;
};

// S, T: the two meshes (the vertex graph and triangles are used); s, t: their spectra (at least
// k_end eigenpairs for the whole schedule; fewer clamp it), mass-orthonormal; f: S → T and
// g: T → S vertex maps. Throws Usage for sizes that do not match.
// The spectra are taken by value: pass them with std::move where they are not needed after, and
// their eigenvectors are freed once copied to single precision (memory: the matcher's peak).
MapRefinementResult refine_maps(const Mesh& S, SpectralShape s, const Mesh& T, SpectralShape t,
                                const std::vector<int>& f, const std::vector<int>& g,
                                const MapRefinementOptions& options = {});

}  // namespace meshmatch
