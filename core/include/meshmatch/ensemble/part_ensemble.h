// meshmatch — part-based shape spaces (thesis §4.4.1 "Analysis"): a collection whose shapes are
// assemblies of typed parts (a coarse segmentation per shape, part_segmentation.h), one compact
// shape space per part type (the energy of §4.3, ensemble_optimization.h), parts docked along
// shared boundaries, and the part boundaries themselves optimized.
//
//   1. Decomposition: every input's labels are cleaned and cut into one piece per type
//      (decompose_parts). A type's urshape is its piece on the hub (or, for a type the hub has
//      not, on the first input that has it); every piece of a type must have the urshape's
//      topology (boundary loops and Euler characteristic; Usage error otherwise). The urshape's
//      boundary loops are the type's docking sites.
//   2. Initial correspondences (PartEnsembleOptions::initialization): the automatic matcher
//      (matcher.h, or maps the caller gives) from each urshape's input to every other input
//      that has the type (by default synchronized over a ring of more matches first,
//      PartEnsembleOptions::sync_neighbours), its vertex-to-point map restricted to the type's piece and checked
//      against the part graph, else a rigid initialization from the part graph (below). The
//      thesis cuts the pieces into discs and cross-parameterizes them (Fig. 4.5): not built.
//   3. Optimization per type, every point held on its whole input surface (so boundaries can
//      move), with soft anchors (EnsembleOptions::anchors), in `boundary_rounds` alternations
//      (§4.4.1 "Boundary optimization": closest-point consistency, then the part energies):
//        the docks are re-read (below) and each boundary vertex of a docked site gets its partner
//        point on the other type's site (the circular mean over all shapes of the closest-point
//        parameters: one consistent boundary correspondence for every instance; types cut from
//        one input share their boundary vertices exactly, Fig. 4.6a); then every type runs its
//        share of the iterations with
//          E_B (Eq. 4.15, squared): each urshape boundary vertex pulled to the closest point of
//            its piece's boundary (closest points re-found per iteration), and
//          the consistency anchors: each docked boundary vertex pulled to the midpoint between
//            itself and its partner point;
//        the types of one round run in parallel (Jacobi: each sees the others' positions from
//        the round's start). release_boundaries drops E_B in the second half (the thesis's
//        second phase: the boundaries move by the part energies, held together by the
//        consistency). The rigid motion per part is the ensemble's generalized Procrustes
//        (§4.3.3). Measured on the synthetic assemblies: see PartEnsembleOptions.
//   4. Docks: site s of type p docks site t of type q on a shape when, there, s's points lie
//      next to t's (mean distance to t's closest point < 1/4 of s's diameter); the docking
//      rules are the observed (p, s, q, t) with where they were seen and the partner
//      parameters of both loops (what synthesis glues with).
//   5. Models: per type the PCA model (shape_model.h) of its initial and optimized points; the
//      optimized segmentation: every face goes to the type whose deformed urshape is nearest
//      to its centroid; maps from input 0 to every input through the type's urshape (a vertex
//      whose type input j lacks maps to −1).
// Cost: the matcher runs (one per input and urshape source), then per type O(iterations ·
// inner · n_p² m_p + n_p³) as in ensemble_optimization.h, plus the docks O(shapes · sites · loop²).
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <meshmatch/ensemble/ensemble_optimization.h>
#include <meshmatch/ensemble/map_synchronization.h>
#include <meshmatch/ensemble/shape_model.h>
#include <meshmatch/matcher/match_batch.h>
#include <meshmatch/matcher/matcher.h>
#include <meshmatch/mesh/mesh.h>
#include <meshmatch/mesh/part_segmentation.h>

namespace meshmatch {

struct PartEnsembleOptions {
  int hub = 0;                    // the input whose pieces are the urshapes (types it lacks: their first input)
  MatchOptions match;             // for the initial correspondences
  MatchBatchOptions matches;      // how many of them run at once, one thread each (match_batch.h)
  // Cycle-consistent initial maps, as build_ensemble makes them (ensemble.h, map_synchronization.h):
  // with sync_neighbours K > 0 (and synchronize.rounds > 0, the matcher's maps, initialization
  // Matcher, no initial_map) each input other than the hub is also matched to its K/2 next ones
  // in input order (ensemble_match_pairs; those ring matches on simplified copies of at most
  // ring_max_vertices vertices), and the whole shapes' maps are synchronized over those pairs
  // before they are restricted to the pieces, a composition only through an input that has the
  // vertex's part type (MapSynchronizationOptions::vertex_types: a vertex takes its faces'
  // majority type) and crossing layouts no more often than the direct map (input_layouts: one
  // per set of types present). 0: the hub's matches only (the part-based ensemble before 25 Dec).
  // Measured (bench/README "Part-based shape spaces / 25 Dec", part-based error ×100, 0 → 4):
  // SHREC'07 birds 11.52 → 8.82, fourleg 6.41 → 6.22, horses + centaurs 3.19 → 3.16 (dense
  // within class) and 5.59 → 5.24 (landmarks horse → centaur), cats 2.35 → 2.40, horses and
  // centaurs alone unchanged. Without the two rules horses + centaurs rose to 4.82 (types only:
  // 4.21). Cost: 2(N − 1) more matches on simplified copies, plus the synchronization.
  int sync_neighbours = 4;
  int ring_max_vertices = 2000;
  MapSynchronizationOptions synchronize;
  // The per-type optimization; `iterations` is the total per type: half for phase 1, the rest
  // split over the boundary rounds (δ decays over all of them).
  EnsembleOptions optimization;
  ShapeModelOptions model;
  PartOptions parts;
  bool optimize = true;           // false: the models of the initial correspondences only
  // Alternations of the boundary optimization: each re-reads the docks and their partner points
  // from the current correspondences, then runs every type's optimization for its share of the
  // iterations with E_B and the consistency anchors.
  int boundary_rounds = 6;
  // The thesis's second phase: E_B dropped for the second half of the rounds, so the boundaries
  // move by the part energies, held together by the consistency alone.
  bool release_boundaries = true;
  // Anchor weights, dimensionless: an anchor's energy is weight · |x − target|² / (|∂U| ℓ²) with
  // |∂U| the urshape's boundary vertices and ℓ its mean edge length, so moving the whole
  // boundary by one edge length costs `weight`.
  double boundary_weight = 10;    // μ_B of E_B (Eq. 4.15)
  // The boundary consistency. Measured on the synthetic assemblies of
  // tests/core/ensemble/part_shapes.h (6 rounds, 30 iterations; faces with the true label where
  // the boundaries were painted right / where the body–arm boundary was painted a quarter arm
  // too far on half the shapes (0.921 as painted); mean seam gap in edge lengths):
  //   E_B kept:     weight 0: 1.000 / 0.924, gap 0.24;  1: 1.000 / 0.924, 0.16;  3: 1.000 / 0.924, 0.11
  //   E_B released: weight 1: 0.963 / 0.957, 0.57;      3: 1.000 / 0.938, 0.21;  5: 1.000 / 0.930, 0.14;
  //                 10: 1.000 / 0.927, 0.09
  // so released with weight 3: right boundaries stay, misplaced ones move part of the way.
  double consistency_weight = 3;
  // Optional landmark correspondences (§4.4.1: "a few additional landmark matches"):
  // landmarks[i][k] is the vertex of input i that is landmark k (−1: input i lacks it), every
  // input with the same number. They constrain the matcher (the pairs from a type's source to
  // each input, as the matcher's added constraints) and pull the points as anchors throughout
  // (landmark_weight / ℓ² per landmark, ℓ the urshape's mean edge length). Empty: none.
  // Measured on the synthetic assemblies with correspondences twisted by 1.2 rad (the body's
  // mean angular error, 0.459 rad without landmarks), one / three landmarks per part:
  // weight 0.1: 0.253 / 0.033, 0.3: 0.254 / 0.035, 1: 0.281 / 0.039, 3: 0.389 / 0.061,
  // 10: 0.554 / 0.206, 100: 0.755 / 0.572 (a strong pull bends the surface around the point).
  std::vector<std::vector<int>> landmarks;
  double landmark_weight = 0.3;
  int threads = 0;                // for the types of a round (0: default)
  // The initial correspondences given instead of matched: called with (source, input), it
  // returns the source input's vertices as points on the input (one per source vertex).
  // Unset: the automatic matcher.
  std::function<std::vector<SurfacePoint>(int source, int input)> initial_map;
  // Matcher: the matcher's (or initial_map's) correspondences restricted to the piece, checked
  // against the part graph (every docking site must land at the piece's loop that borders the
  // same type; a near-symmetric shape can make the matcher flip a part); where the check fails,
  // Rigid for that piece. Rigid: no matching; a similarity from the part graph (the sites' loop
  // centroids and the area centroid onto the piece's, scale √(area ratio)) refined by ICP, then
  // closest points on the piece.
  enum class Initialization { Matcher, Rigid };
  Initialization initialization = Initialization::Matcher;
  std::function<bool(const std::string& stage, double fraction)> progress;  // "match", "synchronize" (sync_neighbours), "optimize", "model", "maps"; false cancels
};

struct PartSite {
  std::vector<int> vertices;      // urshape vertices along the loop, in order
  int neighbour = -1;             // the type across it on the urshape's own input (−1: an open boundary)
};

struct PartDock {
  int type_a = 0, site_a = 0, type_b = 0, site_b = 0;   // (type_a, site_a) < (type_b, site_b)
  std::vector<int> shapes;        // inputs where it is observed
  // Per vertex of site a's loop: its place on site b's loop (k + f: f of the way from loop
  // vertex k to k + 1, cyclic), and the same for b on a.
  std::vector<double> a_on_b, b_on_a;
  // The pair geometry (§4.4.1 "Improved smoothness", Fig. 4.6b): the urshape vertices of each
  // side within 2 σ_bdr of its site (σ_bdr = a third of that part's diameter, Euclidean on the
  // urshape), and a PCA model of their positions (band a's rows, then band b's) over the shapes
  // where the dock is seen (a mean only when seen once). Synthesis blends toward it near the seam.
  std::vector<int> band_a, band_b;
  double sigma_a = 0, sigma_b = 0;   // σ_bdr of each side
  ShapeModel pair;
};

struct PartTypeModel {
  int type = -1;
  int source = -1;                          // the input whose piece is the urshape
  Mesh urshape;                             // that piece (unit area of its input)
  std::vector<int> urshape_vertices;        // urshape vertex → source input vertex
  std::vector<PartSite> sites;
  std::vector<int> shapes;                  // the inputs that have the type, ascending
  std::vector<std::vector<SurfacePoint>> initial_points, points;  // per entry of shapes: urshape vertex → point on the whole input
  std::vector<char> rigid_initialized;      // per entry of shapes: the rigid initialization was used
  ShapeModel initial, model;                // no modes when one input has the type
  std::vector<double> energy;               // the type's energy before and after each outer iteration (all phases; anchors included)
};

struct PartEnsemble {
  int hub = 0;
  std::vector<double> scale;                // per input: √area (everything is at unit area)
  std::vector<PartTypeModel> types;         // indexed by type id; a type no input has: shapes empty
  std::vector<PartDock> docks;              // the docking rules (read off the optimized points)
  std::vector<std::vector<int>> labels_initial, labels;  // per input, per face: the cleaned input and the optimized segmentation
  std::vector<int> relabeled;               // per input: faces the cleaning moved
  std::vector<std::vector<int>> maps;       // from input 0 to each input j (−1: the vertex's type is absent on j)
  std::vector<std::vector<SurfacePoint>> map_points;  // (face −1 where the map is −1)
  std::vector<std::vector<std::vector<int>>> layouts;  // per input: its docks as {type a, site a, type b, site b}
  int concurrent_matches = 0;  // the initial matches run at once (0: none run)
  int matches = 0;             // the initial matches made (the types' sources' and the ring's; 0 with initial_map)
  std::vector<double> synchronization_changed;  // (PartEnsembleOptions::sync_neighbours) per round: map_synchronization.h
  double seconds_match = 0, seconds_optimize = 0, seconds_model = 0, seconds_maps = 0;
};

// inputs: N ≥ 3 meshes; labels: one per face of each.
PartEnsemble build_part_ensemble(const std::vector<Mesh>& inputs, const std::vector<std::vector<int>>& labels,
                                 const PartEnsembleOptions& options = {});

// Input a's vertices mapped to input b through their types' urshapes (each vertex is placed on
// the nearest deformed urshape of input a, the same place on b's, projected onto b): points on
// b (face −1) and nearest vertices (−1) where b lacks the vertex's type. unit_inputs: the
// inputs at unit area (unit_area_inputs, ensemble.h).
void part_ensemble_map(const PartEnsemble& E, const std::vector<Mesh>& unit_inputs, int a, int b, std::vector<SurfacePoint>& points,
                       std::vector<int>& vertices);

// The positions (unit area) of a type's points on the k-th of its shapes.
Eigen::MatrixXd part_positions(const PartEnsemble& E, const std::vector<Mesh>& unit_inputs, int type, int k);

}  // namespace meshmatch
