// meshmatch — smoothed signed mean curvature, and how well a map carries a function over.
//
// Used by the matcher to tell a correct dense map of a human from its 180°-turned twin (left
// and right swapped, front and back swapped: orientation-preserving and, at the coarse scale,
// an intrinsic near-isometry too). Intrinsic measures barely see the difference; the mean
// curvature does: the nose, the toes, the kneecaps and the chest are convex where the back of
// the head, the heels, the hollows of the knees and the shoulder blades are flat or concave.
// Mean curvature is extrinsic, but a near-isometric change of pose only changes it at the
// joints.
#pragma once

#include <Eigen/Core>
#include <vector>

#include <meshmatch/mesh/mesh.h>

namespace meshmatch {

struct MeanCurvatureOptions {
  // The per-vertex estimate is clipped to ± clip × its median magnitude (spikes at needle
  // triangles and tips), then smoothed by one implicit heat step (W + t C) H' = W H with
  // t = smoothing × the mesh's area (resolution-independent; 2e-4 of the area averages over
  // a disk of radius ~0.02 √area).
  double clip = 4;
  double smoothing = 2e-4;
};

struct MeanCurvatureResult {
  Eigen::VectorXd H;     // #V: H = −½ ⟨Δx, n⟩ (cotan Laplacian, Eq. 2.18/2.19); > 0 where convex
  Eigen::VectorXd mass;  // #V: lumped vertex areas (Eq. 2.19)
};

// n is the vertex normal of the mesh's winding, times mesh_winding(mesh) so that an
// inward-wound closed mesh gives the same signs. Point clouds (no faces) give zeros.
MeanCurvatureResult mean_curvature(const Mesh& mesh, const MeanCurvatureOptions& options = {});

// The area-weighted Pearson correlation of f on the source and g ∘ map (g on the target) —
// 1 for a map that carries g exactly onto f. mass: the source's vertex areas. 0 if either
// side is constant. Throws Error(Usage) on a size mismatch or an out-of-range map entry.
double map_correlation(const Eigen::VectorXd& f, const Eigen::VectorXd& mass, const Eigen::VectorXd& g, const std::vector<int>& map);

}  // namespace meshmatch
