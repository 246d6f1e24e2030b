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
//      compositions through inputs matched to both ends) before the hub's maps are taken.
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
// Cost: N − 1 matcher runs (a 5k pair: ~3–8 s each natively; side by side on the threads,
// one thread each, EnsembleBuildOptions::matches) dominate (more with hub −1 or
// sync_neighbours; an input in two or more matches is prepared once for all of them, and
// held while they run: ~2.5 KB per vertex); the optimization is
// O(iterations · inner · N² m) plus O(N³) per evaluation; the model's leave-one-out O(N³ m).
#pragma once

#include <functional>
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

struct EnsembleBuildOptions {
  int hub = 0;                       // the urshape's input; −1: lowest mean cycle error (all pairs matched)
  MapSynchronizationOptions synchronize;  // (hub = −1 or sync_neighbours > 0) the maps made consistent first; rounds 0: off
  // hub ≥ 0: besides the hub's matches, each other input matched to its sync_neighbours / 2
  // next ones (see above), and the maps synchronized; 0 (or synchronize.rounds 0): the hub's
  // matches only; N − 2 or more: every pair (ensemble_match_pairs). Measured (bench/README "Ensembles", K = 4, from input 0 / over every
  // ordered pair, mean error ×100 after the optimization): SHREC'07 fourleg 6.46 / 6.92 (every
  // pair matched: 6.42 / 6.37; hub only: 7.43 / 8.60), birds 8.32 / 6.02 (7.83 / 5.40; 28.63 /
  // 33.70), all 20 FAUST shapes 1.60 / 1.75 (1.54 / 1.59; 1.66 / 1.91), SCAPE 1.29 / 1.57.
  int sync_neighbours = 0;
  MatchOptions match;                // for the initial maps
  MatchBatchOptions matches;         // how many of them run at once, one thread each (match_batch.h)
  EnsembleOptions optimization;      // its progress is set by build_ensemble
  ShapeModelOptions model;
  bool optimize = true;              // false: the model of the initial maps only
  // Called with a stage name ("match", "optimize", "model", "maps") and its fraction; returning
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

}  // namespace meshmatch
