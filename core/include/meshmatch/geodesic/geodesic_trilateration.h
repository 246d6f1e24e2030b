// meshmatch — refining a dense map by geodesic trilateration from consistent anchors.
//
// A map from a Green's alignment (ch. 5) is smooth but, where its sparse correspondences were
// few or imprecise, whole parts come out slightly shifted or a thin part (a tail, a leg)
// lands on its neighbour. Geodesic distances carry the information to correct that: for
// anchors a_1 … a_K on the source with images b_i = T(a_i), a source point x should go to the
// target point y whose distances to the b_i match x's distances to the a_i,
//
//   T'(x) = argmin_y  Σ_{i ∈ A} ( d_S(x, a_i) − d_T(y, b_i) )²,
//
// with A the anchors whose images are geodesically consistent with the others (the
// keep_fraction with the lowest mean |d_S(a_i, a_j) − d_T(b_i, b_j)|; a wrong image would pull
// every point). The distance vectors (d(x, a_i))_i embed each surface in R^|A| (the
// landmark-distance embedding behind the bounds of ch. 3), so the argmin is a nearest-neighbour
// query (k-d tree). Repeating with the new images of the anchors lets corrected parts correct
// their neighbours. Near-isometries preserve the distances, so a correct map is a fixed point
// up to the vertex spacing; a map that is wrong on most anchors (a symmetric flip) is kept as
// it is — the choice among hypotheses is made before (matcher.h).
//
// Both directions come out: the inverse map queries the target's distance vectors among the
// source's.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <vector>

#include <meshmatch/geodesic/geodesic_distance.h>

namespace meshmatch {

// Target fields kept across calls (the matcher's finalists: hypotheses that agree on most of
// the shape have anchor images close to each other's). A call looks an anchor's image up
// before computing its field: a kept field whose source lies within reuse_radius of the image
// (read off that field; 0: only the image itself) is used instead, the approximation the
// second iteration's reuse makes. Fields are added until max_bytes.
struct TrilaterationFieldCache {
  std::size_t max_bytes = std::size_t(64) << 20;
  std::vector<int> sources;
  std::vector<Eigen::VectorXd> fields;
  int hits = 0;  // fields taken from the cache
  // Index of a kept field whose source is within `radius` of vertex v (the nearest), or −1.
  int find(int v, double radius) const;
  void add(int source, const Eigen::VectorXd& field);
  std::size_t bytes() const;
};

struct TrilaterationOptions {
  // Fraction of the anchors kept (the most consistent ones) in each iteration; at least 3.
  double keep_fraction = 0.7;
  int iterations = 2;  // each recomputes the target fields from the anchors' new images
  // Distances enter as c·ln(1 + d/c) with c = distance_scale (same units as the fields; 0 =
  // as they are): a near-isometry stretches long distances more in absolute terms, so far
  // anchors would otherwise outvote near ones.
  double distance_scale = 0;
  // A point keeps its current image unless the new one fits the anchors better by more than
  // this RMS distance per anchor (field units, after the transform above): trilateration snaps
  // to vertices and carries the non-isometric stretch, so where the current map is right it
  // is only moved for a real gain. 0: always move.
  double keep_tolerance = 0;
  // From the second iteration on, an anchor whose new image lies within this geodesic distance
  // of its previous one keeps the previous image and field (0: recompute all). Where the map was
  // right most anchors barely move, so an iteration then costs a few fields, not K.
  double reuse_radius = 0;
  // Called from the calling thread after each batch of target fields with the fraction done
  // (of all iterations; the second one's field count is only known when it starts); return
  // false to cancel (Error Cancelled). Empty: no reporting.
  std::function<bool(double)> progress;
  TrilaterationFieldCache* cache = nullptr;  // not owned; null: none
};

struct TrilaterationResult {
  std::vector<int> source_to_target, target_to_source;
  std::vector<int> anchors_used;       // indices into the anchors of the last iteration
  std::vector<double> anchor_distortion;  // per anchor, mean |d_S(a_i, a_j) − d_T(b_i, b_j)| of the last iteration
  int fields_computed = 0;                // target fields computed over all iterations
  double field_seconds = 0;               // wall-clock seconds spent computing them (the rest: the maps)
};

using RowMatrixXf = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// source_fields: #Vs × K, column i the geodesic distances from source vertex anchors[i]
// (float, vertex-major: GeodesicBounds' storage can be passed without a copy);
// target: the target's field solver (exact or heat); source_to_target: the map to refine
// (#Vs entries). Both meshes should be at the same scale (the matcher's unit-area copies).
// Throws Error(Usage) on inconsistent sizes or out-of-range vertices. Unreachable vertices
// (+inf in a field: another connected component) get one large distance on both shapes.
// target_to_source: the current inverse map (#Vt entries) kept by the same rule, or empty: the
// inverse is then trilaterated from scratch.
TrilaterationResult trilaterate_map(const Eigen::Ref<const RowMatrixXf>& source_fields, const std::vector<int>& anchors,
                                    const GeodesicFieldSolver& target, const std::vector<int>& source_to_target,
                                    const TrilaterationOptions& options = {}, const std::vector<int>& target_to_source = {});

}  // namespace meshmatch
