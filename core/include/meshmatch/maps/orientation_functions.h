// meshmatch — orientation-sensitive functions from pairs of distance fields, as functional
// constraints for the Green's alignment (Eq. 5.26).
//
// Intrinsic data (geodesic distances from matched feature points) cannot tell a surface point
// from its mirror partner: a human's chest and back are equally far from the hands, feet and
// head, and those features lie near one plane. So the functions the alignment is given (the
// point constraints of Eq. 5.25, or distance fields as Eq. 5.26 constraints) leave the sign
// of the embedding directions that are odd under that symmetry free, and the iterated
// nearest-neighbour matching (Eq. 5.28) then often settles on a map that is partly mirrored.
//
// For two functions u, v the signed area function w = ⟨n, ∇u × ∇v⟩ (per face, n the unit
// normal of the mesh's winding) is odd under every reflection: an orientation-reversing
// isometry R carries ∇u, ∇v and n to R∇u, R∇v, Rn, and det R = −1 flips the sign. An
// orientation-preserving near-isometry T with u_M ≈ u_N ∘ T and v_M ≈ v_N ∘ T has w_M ≈ w_N ∘ T,
// so (w_M, w_N) is a functional constraint F w_N = w_M that fixes the orientation (the idea
// of the orientation term of Ren et al. 2018, "Continuous and orientation-preserving
// correspondences via functional maps", there as an operator commuting with F).
#pragma once

#include <Eigen/Core>
#include <utility>
#include <vector>

#include <meshmatch/mesh/mesh.h>

namespace meshmatch {

// fields: #V × m per-vertex functions (e.g. geodesic distances from m feature points).
// pairs: (a, b) column pairs. Returns #V × #pairs: column p is ⟨n, ∇u_a × ∇u_b⟩, per face
// with u linear on the face, averaged to the vertices with face-area weights; multiplied by
// winding (±1; pass mesh_winding(mesh) so that an inward-wound mesh gives the same function).
// Degenerate faces contribute nothing. Throws Error(Usage) on a size mismatch.
Eigen::MatrixXd orientation_functions(const Mesh& mesh, const Eigen::MatrixXd& fields, const std::vector<std::pair<int, int>>& pairs,
                                      int winding = 1);

}  // namespace meshmatch
