// meshmatch — cycle-consistent initial maps for an ensemble (the step before thesis ch. 4.3's
// optimization, when every pair of inputs has been matched).
//
// A pairwise map a → b can be wrong where the maps a → i → b through the other inputs agree
// with each other: the matcher's errors on different pairs are mostly independent (a flipped
// leg here, a shifted wing there), so at a point where most of the N − 1 candidates — the
// direct map and the N − 2 compositions — land close together, that cluster is the better
// estimate. Per ordered pair (a, b) and vertex v of a, each candidate's cost is the sum of its
// Euclidean distances (unit-area inputs) to the other candidates' points on b; the costs are
// averaged `smoothing` times over v's closed one-ring on a (so neighbouring vertices choose
// alike rather than each its own outlier), and v takes the candidate of least cost (the direct
// map on ties, and where the least-cost candidate lies within keep_direct_within of it). One round does this for all ordered pairs from the previous round's maps (all
// at once: the order of the pairs does not matter); `rounds` rounds. This is the per-point
// consistent-path selection of map-network methods (Nguyen et al., "An optimization approach
// to improving collections of shape maps", 2011), with the medoid as the consensus.
//
// Composition a → i → b: v's image on i is a surface point (face, barycentric); the images on b
// of that face's three corners are blended by its barycentric coordinates (the composition's
// linear interpolation) for the consensus, and a winning blend is projected back onto b (its
// closest point, searched from the face of the corner of largest weight's image). With
// `interpolate` off, v's image is snapped to that corner instead (the earlier method: half an
// edge of error per composition).
//
// Cost per round: O(N (N − 1)³ m) distance evaluations for N inputs of m vertices (8 inputs of
// 7k vertices: 19 M, both rounds 0.6–1.9 s natively on two threads; 20 of 5k: 7 s), the pairs
// on `threads` threads, plus one surface projector per pair; memory: one more set of the
// N (N − 1) point maps. Measured (bench/README "Ensembles", 2 rounds, mean error ×100 after
// the optimization): from input 0, SHREC'07 birds 29.2 → 7.8, fourleg 7.6 → 6.4, pose
// collections 0.88–1.00×; over every ordered pair, fourleg 8.9 → 6.4, birds 12.3 → 5.4.
#pragma once

#include <functional>
#include <vector>

#include <meshmatch/mesh/mesh.h>

namespace meshmatch {

struct MapSynchronizationOptions {
  int rounds = 2;     // 0: the maps as given
  int smoothing = 3;  // one-ring averagings of the candidates' costs
  // Compositions interpolated (see above) rather than snapped to the nearest corner. Measured
  // (meshmatch_bench_ensemble --sync 2 --all-pairs, mean error ×100 over all ordered pairs,
  // snapped → interpolated): fourleg 7.05 → 7.00, birds 6.91 → 6.83, FAUST subject 0 1.86 → 1.76,
  // subject 1 1.56 → 1.50, TOSCA cats 2.73 → 2.66, SCAPE 1.65 → 1.64.
  bool interpolate = true;
  // A vertex keeps its direct image unless the least-cost candidate lies farther than this
  // from it (Euclidean, unit-area inputs): compositions carry two maps' imprecision, so they
  // should repair gross errors (a flipped leg, a wrong wing), not move a right image by a
  // fraction of an edge. 0: always the least-cost candidate (the earlier rule).
  double keep_direct_within = 0.0;
  // Part types (part-based ensembles, part_ensemble.h): vertex_types[i][v] is the part type of
  // input i's vertex v (≥ 0; −1: any). A composition a → i → b is a candidate for vertex v of a
  // only where input i has a vertex of v's type: through a shape that lacks v's part it means
  // nothing, and several such shapes agree with each other (a horse's head composed through
  // three centaurs lands on their human torsos alike and would outvote the direct map and the
  // other horses). Empty: every composition is a candidate (one per input, one per vertex, else
  // Usage error).
  std::vector<std::vector<int>> vertex_types;
  // Layouts (part-based ensembles: inputs with the same set of part types share one):
  // input_layouts[i] ≥ 0. A composition a → i → b is a candidate only where it crosses layouts
  // no more often than the direct map: through an input of a's layout if a and b share one, else
  // through one of a's or b's. A map between different layouts (a horse to a centaur) is made
  // between shapes that are not near-isometric, and such maps are wrong alike (every centaur the
  // same way), so two of them in a row agree with each other more than they agree with the truth.
  // Empty: every input is a candidate intermediate.
  std::vector<int> input_layouts;
  int threads = 0;    // 0: all cores (parallel_for)
  // Called from the calling thread after each block of 8 pairs with the fraction done (of all
  // rounds); false cancels (Error Cancelled).
  std::function<bool(double)> progress;
};

struct MapSynchronizationResult {
  // maps[a][b] (a ≠ b): input a's vertices as points on input b; maps[a][a] empty.
  std::vector<std::vector<std::vector<SurfacePoint>>> maps;
  // Per round: the fraction of (pair, vertex) entries that took a composed candidate.
  std::vector<double> changed;
};

// inputs: N ≥ 3 meshes at unit area (unit_area_inputs, ensemble.h: the consensus distances are
// then scale-free); maps[a][b] for every a ≠ b: one point per vertex of a on b. Usage error on
// fewer than 3 inputs or maps that do not fit.
// (maps by value: move them in, so that only one more set is held while a round runs.)
MapSynchronizationResult synchronize_maps(const std::vector<Mesh>& inputs, std::vector<std::vector<std::vector<SurfacePoint>>> maps,
                                          const MapSynchronizationOptions& options = {});

}  // namespace meshmatch
