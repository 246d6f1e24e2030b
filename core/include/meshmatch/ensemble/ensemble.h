// meshmatch — the ensemble pipeline (thesis ch. 4.3 after ch. 7's pairwise matcher): initial
// maps from a hub shape, the compact-shape-space optimization, the statistical shape model,
// and dense maps between the inputs through the urshape.
//
//   1. Initial maps: the automatic matcher (matcher.h) from the hub to every other input, its
//      vertex-to-point maps (the hub's vertices as points on each surface); or maps the caller
//      gives (then the hub is input 0). hub = −1 picks the input with the lowest mean cycle
//      error |v − g(f(v))| (Euclidean, unit-area shapes) over all N(N−1)/2 pairwise matches:
//      N(N−1)/2 matcher runs instead of N − 1. Then (hub = −1, synchronize.rounds > 0) the
//      maps between every pair are made consistent over the collection (map_synchronization.h:
//      per point the consensus of the direct map and the compositions through every other
//      input) before the hub's are taken. With a fixed hub and sync_neighbours = K > 0, a
//      sparser graph instead: the hub to every input, and each other input to the K/2 next
//      ones in input order (circularly over the inputs other than the hub): (N − 1)(1 + K/2)
//      matches, 3(N − 1) for K = 4; then the synchronization over the matched pairs (the
//      compositions through inputs matched to both ends) before the hub's maps are taken (the
//      default, K = 4; the ring's matches on simplified copies, ring_max_vertices).
//   2. Every input is scaled to unit area (the model describes shape, not size; EnsembleModel::
//      scale keeps each √area) and the urshape (the hub's mesh) is optimized on them
//      (ensemble_optimization.h).
//   3. The model (shape_model.h) of the initial and of the optimized points, with the three
//      measures, so what the optimization bought is visible.
//   4. Maps: input 0's vertex v is located on the deformed urshape on input 0 (closest point:
//      an urshape face and barycentric coordinates), and the same face and coordinates on input
//      j's deformed urshape, projected onto input j, give v's image: a point (vertex-to-point)
//      and its nearest corner (vertex map). Maps between any two inputs go the same way, so they
//      are cycle-consistent up to the projections.
// Cost: the matcher runs dominate: N − 1 from the hub (a 5k pair: ~3–8 s each natively) and
// by default 2(N − 1) in the ring on simplified copies (~0.5× each at 5k); N(N − 1)/2 with hub −1.
// They run side by side on the threads, one thread each (EnsembleBuildOptions::matches); an
// input in two or more matches is prepared once for all of them (per resolution), and held
// while they run: ~2.5 KB per vertex. The optimization is
// O(iterations · inner · N² m) plus O(N³) per evaluation; the model's leave-one-out O(N³ m).
#pragma once

#include <array>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <meshmatch/ensemble/ensemble_optimization.h>
#include <meshmatch/ensemble/map_synchronization.h>
#include <meshmatch/ensemble/shape_model.h>
#include <meshmatch/matcher/match_batch.h>
#include <meshmatch/matcher/matcher.h>
#include <meshmatch/mesh/mesh.h>

namespace meshmatch {

// The optimization's defaults in an ensemble: EnsembleOptions with 60 outer iterations instead
// of 30 (the same δ schedule 0.1 → 0.001 over twice the steps). Measured (bench/README
// "Ensembles", the default consistent maps, from input 0, mean error ×100, 30 → 60): SHREC'07
// fourleg 6.49 → 6.28, birds 8.52 → 8.07, TOSCA cats 2.47 → 2.46, FAUST all 20 1.61 → 1.62,
// SCAPE 1.25 → 1.25; twice the optimization's time (ten FAUST 5k shapes in threaded WASM: ~6 s
// more). The part-based ensemble keeps EnsembleOptions' 30 (part_ensemble.h).
inline EnsembleOptions ensemble_optimization_defaults() {
  EnsembleOptions e;
  e.iterations = 60;
  return e;
}

struct EnsembleBuildOptions {
  int hub = 0;                       // the urshape's input; −1: lowest mean cycle error (all pairs matched)
  MapSynchronizationOptions synchronize;  // (hub = −1 or sync_neighbours > 0) the maps made consistent first; rounds 0: off
  // hub ≥ 0: besides the hub's matches, each other input matched to its sync_neighbours / 2
  // next ones (see above), and the maps synchronized; 0 (or synchronize.rounds 0): the hub's
  // matches only; N − 2 or more: every pair (ensemble_match_pairs). Ignored with hub −1 (every
  // pair is matched). The default, 4: (N − 1) hub matches and 2(N − 1) ring matches on simplified
  // copies (ring_max_vertices). Measured (bench/README "Ensembles", from input 0, mean error ×100
  // after the optimization, both at 30 iterations; hub only → this default): SHREC'07 fourleg
  // 7.43 → 6.49, birds 28.63 → 8.52 (different animals: a flipped or shifted pairwise map
  // repaired by the compositions), FAUST all 20 1.66 → 1.61, TOSCA cats 2.40 → 2.47 (2.47 before
  // the optimization: no worse than the matcher's maps), SCAPE 1.29 → 1.25. Cost: the ring's
  // matches (ten FAUST 5k shapes in threaded WASM: 52.6 → 84.2 s); 0 for the fast way.
  int sync_neighbours = 4;
  // The ring's matches (sync_neighbours, between two inputs other than the hub) are made on
  // simplified copies of at most this many vertices (MatchOptions::max_vertices; their final
  // maps interpolated onto the inputs, map_upsampling.h); 0: like the hub's. Their maps only
  // vote in the synchronization (a composition through them replaces a hub map's image only
  // where it disagrees by more than MapSynchronizationOptions::keep_direct_within), so they
  // need to be right more than precise. Measured (bench/README "Ensembles", K = 4, from input 0,
  // mean error ×100 after the optimization, the ring at full resolution (keep distance 0) → at
  // 2000 vertices (and its keep distance)): fourleg 6.46 → 6.49, birds 8.32 → 8.52, all 20 FAUST
  // 1.60 → 1.61, TOSCA cats 2.38 → 2.47; a ring match of two FAUST 5k shapes takes 0.47× the time
  // (native 3.92 → 1.83 s), ten FAUST shapes in threaded WASM 115.2 → 84.2 s, peak 289 → 200 MB (both at 30 iterations).
  int ring_max_vertices = 2000;
  MatchOptions match;                // for the initial maps
  MatchBatchOptions matches;         // how many of them run at once, one thread each (match_batch.h)
  EnsembleOptions optimization = ensemble_optimization_defaults();  // its progress is set by build_ensemble
  ShapeModelOptions model;
  bool optimize = true;              // false: the model of the initial maps only
  // Called with a stage name ("match", "synchronize", "optimize", "model", "maps") and its fraction; returning
  // false cancels (Error Cancelled).
  std::function<bool(const std::string& stage, double fraction)> progress;
};

struct EnsembleModel {
  int hub = 0;
  Mesh urshape;                              // the hub's mesh (unit area)
  std::vector<double> scale;                 // per input: √area (inputs are optimized at unit area)
  std::vector<std::vector<SurfacePoint>> initial_points, points;  // per input: urshape vertex → point
  EnsembleResult optimization;
  ShapeModel initial, model;                 // of the initial and of the optimized points
  // Dense maps from input 0 to every input j (j = 0: to itself, through the urshape).
  std::vector<std::vector<int>> maps;
  std::vector<std::vector<SurfacePoint>> map_points;
  int concurrent_matches = 0;                // the initial matches run at once (0: none run)
  int matches = 0;                           // the initial matches made (ensemble_match_pairs; 0 with given maps)
  std::vector<double> synchronization_changed;  // per synchronization round: the fraction of points it changed (hub = −1)
  double seconds_match = 0, seconds_optimize = 0, seconds_model = 0, seconds_maps = 0;
};

// inputs: N ≥ 3 meshes (Usage error otherwise). given (optional): per input j, input 0's
// vertices as points on input j (given[0] may be empty); then no matching is done and the hub is 0.
EnsembleModel build_ensemble(const std::vector<Mesh>& inputs, const EnsembleBuildOptions& options = {},
                             const std::vector<std::vector<SurfacePoint>>* given = nullptr);

// Input a's vertices mapped to input b through the urshape (points on b, and nearest vertices).
void ensemble_map(const EnsembleModel& model, const std::vector<Mesh>& unit_inputs, int a, int b,
                  std::vector<SurfacePoint>& points, std::vector<int>& vertices);

// The inputs at unit area (as the model holds them).
std::vector<Mesh> unit_area_inputs(const std::vector<Mesh>& inputs, std::vector<double>* scale = nullptr);

// The pairs build_ensemble matches for n inputs: hub −1 every pair (a < b); else (hub, j) for
// every other j, then, with sync_neighbours K > 0 and synchronize.rounds > 0, each non-hub input
// with its K/2 next ones in the ring of the non-hub inputs (input order, circularly).
std::vector<std::pair<int, int>> ensemble_match_pairs(int n, const EnsembleBuildOptions& options);

// The inputs prepared once for the matches of `pairs` (matcher.h PreparedShape; the same maps
// as each match preparing its own): [0] with `match`, for the pairs that are not ring pairs,
// [1] with the ring's options (ensemble_pair_match_options of a ring pair), for those that are
// (is_ring(k)). An entry is non-null only for an input in two or more pairs of its kind, counting
// both ends (both_ends) or only the first. progress(0) is called during each (false cancels);
// an input's error is rethrown with its kind, naming the input ("input i: …", 1-based).
std::array<std::vector<std::shared_ptr<const PreparedShape>>, 2> prepare_ensemble_inputs(
    const std::vector<Mesh>& inputs, const std::vector<std::pair<int, int>>& pairs, const std::function<bool(std::size_t)>& is_ring,
    const EnsembleBuildOptions& options, const MatchOptions& match, bool both_ends, const std::function<bool(double)>& progress);

// The options of the match of pair (a, b) of ensemble_match_pairs: `match` (with its threads
// and progress as given), or, for a ring pair (hub ≥ 0, neither a nor b the hub), the same
// with MatchOptions::max_vertices at most ring_max_vertices.
MatchOptions ensemble_pair_match_options(const EnsembleBuildOptions& options, const MatchOptions& match, int a, int b);

// The synchronization's options build_ensemble uses: `synchronize`, and where the ring's matches
// are made on simplified copies (hub ≥ 0, sync_neighbours > 0, ring_max_vertices > 0),
// keep_direct_within at least two mean edge lengths of such a copy at unit area
// (√(4 / (√3 · 2 · ring_max_vertices)) each: 0.048 for 2000 vertices). A composition through a
// map made at that resolution is only that precise, so it replaces a hub map's image only where
// they disagree by more. Measured (bench/README "Ensembles", K = 4, ring at 2000 vertices, from
// input 0, keep 0 → this): fourleg 6.33 → 6.49, birds 8.39 → 8.52, FAUST 1.63 → 1.61, TOSCA cats
// 2.56 → 2.47 (the pose collection, whose pairwise maps are right (2.47), no longer made worse;
// the different animals lose a little of their gain).
MapSynchronizationOptions ensemble_synchronization_options(const EnsembleBuildOptions& options);

}  // namespace meshmatch
