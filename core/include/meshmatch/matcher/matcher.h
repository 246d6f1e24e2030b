// meshmatch — the automatic matcher (thesis ch. 7.1): two meshes in, a dense bidirectional map
// out, no user input needed.
//
//   prepare   unit-area copies, heat-method geodesics, landmark bounds (ch. 3)
//   features  extremal-AGD feature points + farthest points (§6.4.2)
//   qap       the isometry QAP of Eq. 6.24 on them, solved exactly with its certificate and
//             the k best solutions (symmetric flips are usually among them) (ch. 6)
//   pmf       the Product Manifold Filter grows the chosen solution to a few hundred matches
//   align     Green's-function alignment from those matches → dense maps (ch. 5), with
//             orientation constraints (Eq. 5.26) from the matched features' distance fields;
//             then geodesic trilateration from the consistent landmark images
//             (geodesic_trilateration.h) and a last alignment from its samples
//   refine    the chosen maps made precise both ways, bijective spectral upsampling with a
//             local search (core/include/meshmatch/maps/map_refinement.h), and vertex-to-point maps
//
// A point cloud (no triangles) is first meshed over its points (point_cloud_mesh.h), so every
// stage applies to it unchanged; its maps are per point.
//
// Each competing one of the k best hypotheses is verified by a short alignment and scored by
// the isometric distortion, the orientation and the mean-curvature agreement of its dense map;
// the best is aligned in full.
//
// Threads (MatchOptions::threads, 0 = all, capped by parallel.h's set_max_threads): the two
// shapes are prepared concurrently, the feature fields and the verifications run in parallel;
// progress and cancellation are reported from the calling thread only.
//
// The user may pick another QAP solution, add or remove correspondences and re-run from the
// stage that depends on them only (Matcher::run_from).
#pragma once

#include <Eigen/Core>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <meshmatch/geodesic/geodesic_bounds.h>
#include <meshmatch/geodesic/geodesic_trilateration.h>
#include <meshmatch/util/profile.h>
#include <meshmatch/spectral/green_alignment.h>
#include <meshmatch/maps/map_orientation.h>
#include <meshmatch/maps/map_refinement.h>
#include <meshmatch/maps/map_upsampling.h>
#include <meshmatch/mesh/mesh.h>
#include <meshmatch/mesh/mesh_simplify.h>
#include <meshmatch/mesh/point_cloud_mesh.h>
#include <meshmatch/qap/qap_search.h>
#include <meshmatch/matcher/hypothesis_selection.h>
#include <meshmatch/matcher/shape_qap.h>
#include <meshmatch/spectral/spectral_shape.h>

namespace meshmatch {

enum class MatchStage { Prepare = 0, Features = 1, Qap = 2, Pmf = 3, Align = 4, Refine = 5 };
constexpr int kMatchStages = 6;
const char* match_stage_name(MatchStage s);  // "prepare", "features", "qap", "pmf", "align", "refine"

struct MatchOptions {
  // Feature points (§6.4.2: extrema of the average geodesic distance, then farthest points):
  // `feature_points` on the source, `target_candidates` on the target; the partial QAM
  // (isometry_qam, Eq. 6.21 with the kernel of Eq. 6.24) matches the `qam_pairs` most
  // consistent of them exactly. 10 of 18: with fewer candidates the QAM's cheapest matchings
  // were often near-copies of one wrong matching (docs/tuning_log.md "feature_points").
  int feature_points = 10;
  int target_candidates = 18;
  // The Laplace–Beltrami operator of every stage that uses one: the spectrum of the Green's
  // embeddings (ch. 5) and the heat-method fields. The mean curvature keeps the extrinsic cotan
  // operator either way (Δx = 2Hn is exact for it). Cotan by measurement: Intrinsic lost three
  // benchmark pairs and gained none (docs/tuning_log.md "laplacian"; bench/README "Robust
  // operators"); spectrum, distance and geodesic default to Intrinsic.
  LaplacianKind laplacian = LaplacianKind::Cotan;
  int qam_pairs = 10;
  int k_best = 8;            // distinct QAM hypotheses offered (symmetric flips are usually among them;
                             // TOSCA cat0→3: only the 7th is right, at 1.75× the cheapest cost)
  FeaturePointOptions features;  // count is overridden by the numbers above
  double qap_sigma_scale = 1;    // σ of Eq. 6.24 = this × the mean nearest-feature distance
  double qap_time_limit = 20;    // deprecated, ignored (CLI --time-limit, JS qapTimeLimit still accepted): the QAM search is bounded by nodes
  // Landmark fields per shape for the bounds (feature detection, distortion check): exact
  // geodesics on meshes up to exact_landmarks_max_vertices vertices, the heat method above
  // (measured: heat-method AGD extrema move by up to 0.2·√area on TOSCA 5k remeshes, which
  // breaks feature repeatability; exact fields cost ~0.1 s each at 5k vertices). 30 000
  // covers the TOSCA high-resolution meshes (19k–28k): there heat landmarks gave 0.60 on
  // horse0→5 and exact ones 1.00, at ~0.7 s per field (28k).
  int landmarks = 48;
  int exact_landmarks_max_vertices = 30000;
  // With two or more threads (threads, capped by parallel.h's set_max_threads), the two shapes
  // are prepared concurrently when both have at most this many vertices (above it the memory
  // of two simultaneous preparations counts more: the WASM heap of a 50k pair is near 1 GB).
  // The landmark fields are farthest-point samples, sequential within a shape, so this is the
  // prepare stage's only parallelism.
  int parallel_prepare_max_vertices = 30000;
  // true: the refine stage's spectra (k_end eigenpairs per shape, the same values either way)
  // are computed on a background thread during the feature-set runs, where threads allow two
  // and both meshes have at most parallel_prepare_max_vertices vertices, filling the cores the
  // runs' serial steps leave idle. Measured on FAUST 000 → 001 natively: 4.48 → 4.23 s, but the
  // peak heap in use 60.2 → 68.0 MB (the spectra and a Lanczos basis held beside the runs' data),
  // so off by default (bench/README "Speed").
  bool background_refine_spectra = false;
  // Bytes per shape of the first feature-set run's feature and trilateration fields, kept by
  // source vertex for the second run, which asks for many of them again
  // (GeodesicFieldOptions::memo_bytes; dropped before the refine stage; only where both runs
  // are made, on shapes of at most field_memo_max_vertices). The same values, so the same maps.
  // Measured (bench/README "Speed"): FAUST 5k pair 49 fields fewer, −0.24 s native, −0.3…0.7 s
  // WASM, the peak heap unchanged in all three builds; SCAPE 12.5k −0.4 s native, −1.3 s WASM
  // st, but the WASM heap grew 133 → 191 MB (st) and 191 → 229 MB (mt) — the freed fields leave
  // holes the refine stage's large blocks cannot use — hence the size limit. 0: off.
  std::size_t field_memo_bytes = std::size_t(32) << 20;
  int field_memo_max_vertices = 8000;
  // A shape without triangles (a point cloud) is meshed over its points first
  // (point_cloud_mesh.h: local tangent-plane Delaunay umbrellas); its map is still per point.
  PointCloudMeshOptions point_cloud;
  // A shape of several connected components (separate eyes or teeth, loose scan fragments, or
  // a point cloud meshed into pieces) is matched by its largest component by area
  // (core/include/meshmatch/mesh/mesh_components.h); each vertex of the others, and each vertex in no face, takes the
  // image of the component's vertex nearest to it in space, in both maps (MatchResult::
  // source_components …). Constraints and removals given on such a vertex act on that nearest
  // vertex. Components that touch at coincident vertices (a triangle soup) are welded into one
  // first (MatchResult::source_vertices_welded). false: several components are an error
  // (InvalidMesh), as Green's functions need a connected shape.
  bool largest_component = true;
  // A shape (its matched component) with more vertices than this is matched as a simplified
  // copy of max_vertices vertices (quadric half-edge collapse, core/include/meshmatch/mesh/mesh_simplify.h: its
  // vertices are a subset of the input's, genus and boundaries kept); each removed vertex
  // belongs to the kept vertex nearest to it (over the surface): constraints given on it act on
  // that vertex (MatchResult::source_simplified_from), and its images in the final maps are
  // interpolated (upsample_maps). 50000: the largest size measured (≈45 s and ≤ 1 GB in
  // WebAssembly); a 500k-vertex scan simplifies in ~10 s. 0: never simplify.
  int max_vertices = 50000;
  SimplifyOptions simplify;
  // The final maps of a simplified shape (core/include/meshmatch/maps/map_upsampling.h): each removed vertex's image is
  // blended from the images of the simplified triangle it lies on and snapped to the nearest
  // full target vertex, so the map is not constant over the ~4 vertices of each kept vertex's
  // patch and reaches the target's removed vertices too. false: the kept vertex's image (the
  // benchmark's baseline). MatchResult::source_upsampled / target_upsampled count the vertices.
  bool upsample_maps = true;
  MapUpsamplingOptions upsampling;  // (its threads: MatchOptions::threads)
  // Geodesics between the feature points. Exact (Chen–Han/ICH, ch. 3) by default: the heat
  // method's local errors (measured up to 3× too short between nearby extremities on TOSCA
  // 5k meshes) make the QAM distances inconsistent between shapes.
  FieldMethod feature_geodesics = FieldMethod::Exact;
  // Grow the matches with the Product Manifold Filter (Eq. 6.25–6.27) before the alignment.
  // Off by default: measured on TOSCA/FAUST pairs, the alignment from the sparse pairs alone
  // is more accurate (the PMF's kernel mixes up symmetric parts). Again on 18 Dec with the
  // current pipeline (bench --pmf, 8 TOSCA/FAUST pairs): the same fraction under 0.25, mean
  // error 0.034 → 0.037, 8.6× the time (bench/README.md "18 Dec (day)").
  bool pmf = false;
  int pmf_samples = 200;
  int eigenpairs = 20;       // k of the Green's embedding
  // Among the k best QAM hypotheses, take the one whose dense map (Green's alignment with
  // verify_iterations iterations) has the lowest isometric distortion: the mean
  // |d(x, y) − d'(T x, T y)| over pairs of verify_samples farthest-point samples (landmark
  // bounds d_min, Eq. 3.3). Only hypotheses whose QAM cost is at most verify_cost_ratio × the
  // cheapest compete (hypothesis_competes); distortions within (1 + verify_tie) tie, then the
  // cheapest is taken (select_hypothesis). (docs/tuning_log.md "select_by_distortion")
  bool select_by_distortion = true;
  int verify_iterations = 5;
  int verify_samples = 300;
  double verify_cost_ratio = 2.0;
  // Also verify the hypotheses that do not compete (cost above verify_cost_ratio × the
  // cheapest): they are never chosen, so by default they are skipped and their distortion,
  // orientation and curvature are NaN (the choice is the same either way).
  bool verify_all = false;
  // Keep each verified hypothesis's dense verification map (MatchResult::verification_maps):
  // #solutions × #source vertices ints, for previews of the k best solutions and diagnostics.
  bool keep_verification_maps = false;
  // Keep each finalist's final maps (MatchResult::finalist_source_to_target / _target_to_source;
  // MatchOptions::finalists), for offline replays of the finalist rules and diagnostics.
  bool keep_finalist_maps = false;
  double verify_tie = 0.05;
  // Mirror images have (nearly) the same distortion as the true map. The orientation score
  // (map_orientation: the sign of the map's Jacobian on small geodesic disks, relative to each
  // mesh's winding; +1 preserving, −1 mirror) can tell them apart. With prefer_orientation the
  // clear mirror images (score ≤ −orientation_threshold) are dropped, or replaced by a clearly
  // preserving one within mirror_distortion_ratio of the lowest distortion (select_hypothesis).
  // (docs/tuning_log.md "prefer_orientation")
  bool prefer_orientation = true;
  double mirror_distortion_ratio = 1.5;
  double orientation_threshold = 0.5;
  MapOrientationOptions orientation;
  // Symmetric flips. If the lowest-distortion competing hypothesis reverses orientation (score
  // ≤ −orientation_threshold), the QAM never offered its orientation-preserving twin. The
  // source's intrinsic symmetries are then found as the cheapest matchings of the source
  // features to themselves that are not (near) the identity (isometry_qam with the same
  // kernel), and each of the flip_hypotheses lowest-distortion reversing hypotheses π is
  // composed with each of flip_symmetries symmetries σ: π∘σ is verified like the others and
  // appended to the solutions (MatchSolution::flipped_from).
  bool symmetric_flips = true;
  // Also when no hypothesis reverses orientation: the flip_hypotheses lowest-distortion ones are
  // flipped (with the orientation constraints a left/right-swapped hypothesis rarely comes out
  // as a mirror image). Costs a self-QAM and up to flip_hypotheses × flip_symmetries more
  // verifications. (docs/tuning_log.md "symmetric_flips_always")
  bool symmetric_flips_always = true;
  // (resolve_ties, a closer look at tied hypotheses under the distortion rule, was retired on
  // 23 Dec: inert under the defaults, where the curvature rule decides; docs/tuning_log.md.)
  int flip_hypotheses = 2;
  int flip_symmetries = 2;
  // Orientation constraints: every pair (a, b) of matched feature points gives the signed area
  // functions ⟨n, ∇d_a × ∇d_b⟩ of their geodesic distance fields on both shapes, odd under
  // reflections (orientation_functions.h), added to every alignment (verification and final) as
  // functional constraints (Eq. 5.26) with this total weight; 0 turns them off. Without them a
  // human aligned from hands, feet and head (near one plane) often comes out partly mirrored
  // front to back. (docs/tuning_log.md "orientation_weight")
  double orientation_weight = 0.01;
  // Selection by curvature: after dropping the clear mirror images, the competing hypothesis
  // with the highest h − curvature_distortion_weight · ln(d / d_lowest), h its curvature
  // agreement (MatchResult::curvature, mean_curvature.h), d its distortion (rank_hypotheses).
  // Off: the distortion rule above. (docs/tuning_log.md "select_by_curvature")
  // refine_rounds / refine_samples: rounds of the final alignment that add the refine_samples
  // farthest-point samples whose images are geodesically consistent (below-median distortion)
  // as constraints; a second round changed nothing measurable.
  bool select_by_curvature = true;
  double curvature_distortion_weight = 0.1;
  int refine_rounds = 1;
  int refine_samples = 100;
  // Finalists. The verification maps are rough, so the `finalists` best competing hypotheses by
  // the selection score, those within finalist_margin of the best (select_finalists), each get
  // the whole final stage (alignment, refinement, trilateration, re-alignment), and their final
  // maps decide (finalist_score). 1 turns it off; each finalist costs up to one align stage
  // (trilaterations share target fields: TrilaterationFieldCache). Only with
  // select_by_curvature, in run(). (docs/tuning_log.md "finalists")
  int finalists = 6;
  double finalist_margin = 0.15;
  // Only where both shapes have at most this many vertices (measured on 4k–12.5k-vertex pairs;
  // at 28k each finalist's trilateration costs ~10 s in WASM).
  int finalists_max_vertices = 15000;
  // A second feature set at a smaller neighbourhood (thesis §6.4.2 extrema): when both shapes
  // have at most finalists_max_vertices vertices, the pipeline from the features on runs again
  // with features.neighbourhood = second_neighbourhood, and its map replaces the first one only
  // if it dominates it (second_run_wins: curvature agreement higher, distortion no higher,
  // orientation at most finalist_orientation_drop lower). MatchResult::feature_sets has both
  // runs' scores. ≤ 0 (or equal to features.neighbourhood): one run. Costs the features, qap and
  // align stages twice. (docs/tuning_log.md "second_neighbourhood")
  double second_neighbourhood = 0.1;
  // What decides among the finalists (choose_finalist): Cycle, the lowest two-way cycle error
  // d(x, T⁻¹(T(x))) of the final maps among the orientation-preserving ones, if below
  // finalist_cycle_ratio × the best-ranked's; GuardedCurvature (the default), from that winner
  // the best two-way mean-curvature agreement within distortion and orientation guards;
  // Curvature, the selection score on the final maps. (docs/tuning_log.md "finalist_score")
  using FinalistScore = FinalistRule;  // hypothesis_selection.h
  FinalistScore finalist_score = FinalistScore::GuardedCurvature;
  double finalist_cycle_ratio = 0.85;
  // GuardedCurvature's distortion guard: a challenger's two-way final distortion at most this ×
  // the Cycle winner's. (docs/tuning_log.md "finalist_distortion_ratio")
  double finalist_distortion_ratio = 1.1;
  // A challenger whose final orientation score is at least the winner's
  // (+ finalist_oriented_margin) passes up to finalist_oriented_distortion_ratio × its
  // distortion instead (≤ finalist_distortion_ratio: off). (docs/tuning_log.md
  // "finalist_oriented_distortion_ratio")
  double finalist_oriented_distortion_ratio = 1.5;
  double finalist_oriented_margin = 0;
  // GuardedCurvature keeps out a challenger whose final orientation score is more than this
  // below the winner's: mean curvature is the same on a mirror image, the orientation votes are
  // not. 2 turns the check off. (docs/tuning_log.md "finalist_orientation_drop")
  double finalist_orientation_drop = 0.15;
  // A challenger stops after its alignment, before the trilateration and re-alignment (about
  // 2/3 of its cost), where its map there clearly cannot win: a cycle error above
  // finalist_prune_ratio × the best-ranked's there, or an orientation score ≤
  // −orientation_threshold (finalist_continues; MatchResult::early_cycle, early_orientation).
  // ∞ turns it off. (docs/tuning_log.md "finalist_prune_ratio")
  double finalist_prune_ratio = 1.5;
  // A symmetric flip (MatchSolution::flipped_from ≥ 0) stops only above
  // finalist_flip_prune_ratio × the best-ranked's cycle error: it starts rougher and the
  // trilateration is what catches it up. (docs/tuning_log.md "finalist_flip_prune_ratio")
  // (select_by_pmf, choosing by the PMF energy, and qam_look_ahead = false, the plain QAM search,
  // were retired on 23 Dec: measured worse / only the old baseline; docs/tuning_log.md.)
  double finalist_flip_prune_ratio = 2.0;
  // Trilateration of the final map (geodesic_trilateration.h): anchors are the source's
  // landmarks, the target fields come from the anchors' images; each point goes where its
  // distances to the 70 % most consistent anchors' images match its distances to the anchors,
  // with distances as 0.1·ln(1 + d/0.1) (d in √area units). User-added pairs are kept as given.
  // (docs/tuning_log.md "trilaterate")
  bool trilaterate = true;
  TrilaterationOptions trilateration = {0.7, 2, 0.1, 0.0, 0.02, {}};
  int trilateration_anchors = 0;  // the first this many landmarks (farthest-point order); 0 = all
  // Only where both shapes' fields are exact (≤ exact_landmarks_max_vertices) and the target has
  // at most this many vertices: heat-method fields are off by up to ~8 % on remeshed shapes,
  // and on a 50k pair the extra fields and embeddings pushed the threaded WASM heap over 1 GB
  // (984–1056 MiB measured, 14 Dec).
  int trilateration_max_vertices = 30000;
  // Then align again (Green's, with the orientation constraints) with the trilaterated images
  // of the refine_samples first samples as extra constraints, rather than taking the
  // trilaterated map itself: the same accuracy, smoother (mean error of correct maps: horse0 →
  // 5 0.038 → 0.030, centaur0 → 1 0.032 → 0.029; without trilateration 0.024 and 0.025).
  bool trilateration_realign = true;
  AlignmentOptions alignment;
  // The final stage (core/include/meshmatch/maps/map_refinement.h): the chosen maps both ways are refined by
  // bijective spectral upsampling (ZoomOut levels k_start … k_end of one orthogonal functional
  // map shared by both directions), each vertex's image found by a local descent from its
  // current one, so the refinement polishes the chosen hypothesis and never replaces it; then
  // vertex-to-point maps (MatchResult::source_to_target_points). The spectra (k_end
  // eigenpairs) are on the `laplacian` operator. User-added pairs are kept as given. false:
  // the maps of the align stage, the points their vertices (the matcher before 23 Dec).
  // Measured: bench/README "Precise maps".
  bool refine = true;
  MapRefinementOptions refinement;
  // Spectra of the refine stage: Spectra's relative Ritz tolerance (SpectrumOptions::tolerance).
  double refine_spectrum_tolerance = 1e-10;
  // Their Lanczos basis (SpectrumOptions::basis_factor): 1.3k + 1 vectors (measured, SCAPE 12.5k
  // pair natively: 2 → 1.3 the same 2.6 s for the stage, peak RSS 217 → 182 MB; 1.15: 182 MB).
  double refine_basis_factor = 1.3;
  int threads = 0;
  // Called with the stage and a fraction of it; return false to cancel (Error Cancelled).
  std::function<bool(MatchStage, double)> progress;
};

// Throws Usage when an option is out of its range (those of docs/match_options.json, by core
// field name); the Matcher's constructor calls it.
void validate_match_options(const MatchOptions& options);

// The selection rules' constants (hypothesis_selection.h) as these options set them.
SelectionPolicy selection_policy(const MatchOptions& options);
FinalistPolicy finalist_policy(const MatchOptions& options);

struct MatchSolution {
  std::vector<int> permutation;  // source feature i ↔ target feature permutation[i] (−1: not matched)
  double cost = 0;               // QAM cost (Eq. 6.24 kernel) of the matched pairs
  int flipped_from = -1;         // ≥ 0: not a QAM solution but that solution composed with a
                                 // source symmetry (MatchOptions::symmetric_flips)
};

// FeatureSetRun (one run of the pipeline from the features on): hypothesis_selection.h.


// The refine stage's report (MatchOptions::refine).
struct MatchRefinement {
  std::string method = "none";  // "spectral-upsampling" (bijective, local) or "none" (off)
  double seconds = 0;           // the whole stage: spectra + levels + points
  int iterations = 0;           // spectral levels run
  int k = 0;                    // eigenpairs at the last level
  double moved = 0;             // fraction of vertices (both shapes) whose image changed
  // The error proxy, needing no ground truth: the two-way bijectivity error, mean
  // d(x, g(f(x))) over the samples of both shapes (landmark lower bounds, Eq. 3.3; √area units),
  // of the maps before and after the stage (NaN when it did not run).
  double error_proxy_before = std::numeric_limits<double>::quiet_NaN();
  double error_proxy_after = std::numeric_limits<double>::quiet_NaN();
};

struct MatchResult {
  std::vector<int> source_features, target_features;  // vertex ids
  std::vector<MatchSolution> solutions;               // the k best QAM solutions, ascending cost, then any flipped ones
  // Per solution (when select_by_distortion and there are several, else empty); NaN for the
  // ones not verified (not competing, MatchOptions::verify_all):
  std::vector<double> distortion;                     // isometric distortion of its verification map
  std::vector<double> orientation;                    // orientation score in [−1, 1] of that map
  std::vector<double> curvature;                      // mean-curvature correlation of that map (map_correlation)
  std::vector<std::vector<int>> verification_maps;    // (keep_verification_maps) per solution; empty if not verified
  // Per solution, of its final map when it was a finalist (MatchOptions::finalists), else NaN;
  // empty when there were no finalists.
  std::vector<double> final_distortion, final_curvature, final_cycle, final_orientation;
  // The same distortion and curvature agreement of its target → source map.
  std::vector<double> final_distortion_back, final_curvature_back;
  // (keep_finalist_maps) Per solution, its final maps when it was a finalist run to the end,
  // else empty; on the matched shapes (the largest component, the simplified copy).
  std::vector<std::vector<int>> finalist_source_to_target, finalist_target_to_source;
  std::vector<int> finalists;  // the finalists' solution indices, best-ranked first (empty: none)
  // Per solution, a finalist's cycle error and orientation score after its alignment, before
  // the trilateration (MatchOptions::finalist_prune_ratio), else NaN; empty without finalists.
  // A finalist stopped there has NaN final scores. NaN for all where the trilateration does not
  // run (then there is nothing to stop before).
  std::vector<double> early_cycle, early_orientation;
  long long qap_nodes = 0;                            // branch-and-bound nodes of the QAM search
  double qap_search_seconds = 0;                      // the QAM search alone (part of seconds[2])
  // The feature QAM as solved (isometry_qam): geodesic distances between the source features
  // and between the target candidates (unit-area shapes), its σ, pair count and k_best.
  Eigen::MatrixXd qam_source_distances, qam_target_distances;
  double qam_sigma = 0;
  int qam_pairs = 0, qam_k_best = 0;
  int chosen = 0;                                     // index into solutions
  // MatchOptions::second_neighbourhood: both runs, and which one the result is (the solutions,
  // features and maps above are that run's). Empty / 0 when only one ran; only the first when
  // the second failed (its error is dropped: the first run's result stands).
  std::vector<FeatureSetRun> feature_sets;
  int feature_set = 0;
  double qap_lower_bound = 0, qap_upper_bound = 0, qap_gap = 0;
  bool qap_certified = false;
  std::vector<QapProgress> qap_history;               // the QAP solve's bound curve (root relaxation, then search)
  std::vector<std::pair<int, int>> sparse;            // vertex pairs of the chosen solution (+ user edits)
  std::vector<std::pair<int, int>> dense_constraints; // what the alignment used (PMF output or sparse)
  std::vector<int> source_to_target, target_to_source;
  // Vertex-to-point maps: per source (target) vertex a point on the other shape, a face of the
  // input mesh and barycentric coordinates (MatchOptions::refine; without it, or where a shape
  // was simplified, each vertex image as a point).
  std::vector<SurfacePoint> source_to_target_points, target_to_source_points;
  MatchRefinement refinement;
  std::vector<double> alignment_energy;
  // Trilateration of the final map (MatchOptions::trilaterate): anchors it used (0: not run) and
  // the fraction of source vertices whose image it changed.
  int trilateration_anchors = 0;
  double trilateration_moved = 0;
  int trilateration_fields = 0;  // target distance fields it computed
  // With finalists: target fields computed for all of them, and taken from another's instead.
  int finalist_fields = 0, finalist_fields_shared = 0;
  // Geodesic fields both shapes' solvers took from their memo instead of computing them
  // (MatchOptions::field_memo_bytes), over all runs.
  int fields_memoized = 0;
  double seconds[kMatchStages] = {0, 0, 0, 0, 0, 0};  // per MatchStage (align: with upsample_maps' interpolation)
  // > 0: that shape was a point cloud, meshed into this many triangles (MatchOptions::point_cloud)
  int source_point_cloud_faces = 0, target_point_cloud_faces = 0;
  // Each input's connected components (MatchOptions::largest_component), the vertices of the
  // one matched (the largest by area; the input's vertex count when it is one component with
  // every vertex in a face) and that component's share of the input's area. Every index in
  // this result refers to the inputs' vertices.
  int source_components = 1, target_components = 1;
  int source_vertices_matched = 0, target_vertices_matched = 0;
  double source_area_matched = 1, target_area_matched = 1;
  // Faces of the matched component wound against their neighbours and turned before matching
  // (core/include/meshmatch/mesh/face_orientation.h; 0 for a consistently oriented mesh).
  int source_faces_reoriented = 0, target_faces_reoriented = 0;
  // Input vertices merged into coincident ones because that joined components (a triangle
  // soup, or pieces touching at duplicated vertices); the counts above are after the join.
  int source_vertices_welded = 0, target_vertices_welded = 0;
  // > 0: that shape's component had this many vertices and was matched as a simplified copy of
  // *_vertices_matched vertices (MatchOptions::max_vertices).
  int source_simplified_from = 0, target_simplified_from = 0;
  // Vertices of each shape's matched component whose final image was blended over the
  // simplified copy (MatchOptions::upsample_maps); 0 where no shape was simplified.
  int source_upsampled = 0, target_upsampled = 0;
  // The operator each shape's spectrum was computed on (MatchOptions::laplacian): kind,
  // intrinsic edge flips, tufted cover, seconds.
  LaplacianInfo source_laplacian, target_laplacian;
  // Wall-clock seconds per sub-step (util/profile.h), in order: "prepare.source.surface",
  // ".curvature", ".landmark_fields", ".spectrum" (both shapes, concurrently where the prepare
  // stage runs them so), "prepare.aligner", then per feature-set run ("run1.", "run2.")
  // "features", "qap.feature_fields", "qap.search", "qap.verify", "qap.flips", "final.pmf",
  // "final.align", "final.trilateration_fields", "final.trilateration_maps", "final.realign",
  // "final.scores", "score"; "refine.spectra", "refine.levels", "refine.proxy", "publish".
  // Steps run concurrently (finalists) add their own seconds.
  std::vector<ProfileEntry> profile;
};

class PreparedShape;

class Matcher {
 public:
  Matcher(const Mesh& source, const Mesh& target, MatchOptions options = {});
  // The source's prepare stage taken from `source_prepared` (made from this source mesh with
  // these options, see PreparedShape) instead of being done again: the same result bit for bit.
  // The prepared shape must outlive run() calls (it is copied from at each).
  Matcher(const Mesh& source, const Mesh& target, MatchOptions options, std::shared_ptr<const PreparedShape> source_prepared);
  // Either shape's prepare stage taken from a PreparedShape of it (null: prepared here), e.g.
  // an ensemble's inputs each prepared once for all the pairs they are matched in. The same
  // result bit for bit (the prepare stage is the same for a source and a target).
  Matcher(const Mesh& source, const Mesh& target, MatchOptions options, std::shared_ptr<const PreparedShape> source_prepared,
          std::shared_ptr<const PreparedShape> target_prepared);
  ~Matcher();
  // Runs every stage.
  const MatchResult& run();
  // User edits, then re-run from the first stage they affect (QAP choice → pmf; constraint
  // edits → pmf). `chosen` indexes result().solutions; `added` are extra vertex pairs,
  // `removed` source vertices whose correspondences are dropped.
  const MatchResult& rerun(int chosen, const std::vector<std::pair<int, int>>& added,
                           const std::vector<int>& removed = {});
  const MatchResult& result() const { return partial_ ? published_ : result_; }

 public:
  struct Shape;  // a prepared shape (opaque; matcher.cpp)

 private:
  static double map_distortion(const Shape& from, const Shape& to, const std::vector<int>& map);
  static double map_distortion(const std::vector<int>& samples, const Eigen::MatrixXd& sample_distances, const Shape& to,
                               const std::vector<int>& map);
  void stage_prepare();
  void stage_features();
  // Features → qap → hypothesis selection → (finalists) align: run() after stage_prepare.
  void match_from_features();
  bool second_run_applies() const;
  FeatureSetRun score_run(const std::vector<int>& source_samples, const Eigen::MatrixXd& source_sample_distances,
                          const std::vector<int>& target_samples, const Eigen::MatrixXd& target_sample_distances) const;
  void stage_qap();
  // The final stage of one hypothesis — PMF (or the sparse pairs), Green's alignment, then
  // trilateration and re-alignment — computed without touching result_ (the finalists each run
  // it; apply() makes one the result). checkpoint: see align_final.
  struct FinalStage {
    std::vector<std::pair<int, int>> sparse, dense;
    std::vector<int> s2t, t2s;
    std::vector<double> energy;
    int anchors = 0, fields = 0;  // trilateration anchors used, target fields computed
    double moved = 0;             // fraction of the source vertices the trilateration moved
    double pmf_seconds = 0, align_seconds = 0;
    bool complete = true;         // false: stopped at the checkpoint, after the alignment
  };
  FinalStage final_stage(int solution, const std::function<bool(const std::vector<int>& s2t, const std::vector<int>& t2s)>& checkpoint = {}) const;
  void apply(FinalStage&& f);
  double map_distortion(const std::vector<int>& source_to_target) const;
  double cycle_error(const std::vector<int>& source_to_target, const std::vector<int>& target_to_source) const;
  std::vector<FunctionalConstraint> orientation_constraints(const std::vector<std::pair<int, int>>& sparse) const;
  double orientation_score(const std::vector<int>& source_to_target) const;
  int select_hypothesis(std::vector<std::size_t>* ties = nullptr) const;
  void add_flipped_hypotheses();
  struct Verification {
    double distortion = 0, orientation = 0, curvature = 0;
    std::vector<int> map;  // kept only with keep_verification_maps
  };
  // A hypothesis's short alignment (verify_iterations) and its scores; thread-safe (const).
  Verification verify(int q, const std::function<bool(double)>& progress) const;
  // Verifies the solutions qs (in parallel), storing their scores; the qap stage's progress
  // runs from `from` to `to`. Scores of solutions not verified are NaN.
  void verify_batch(const std::vector<int>& qs, double from, double to);
  // Green's alignment from these pairs with the orientation constraints, then `rounds`
  // refinement rounds; progress(fraction) may cancel.
  // final_map: both dense maps, on options.threads (else the forward map only, serially: the
  // verifications run in parallel).
  AlignmentResult align(const std::vector<std::pair<int, int>>& sparse, const std::vector<std::pair<int, int>>& dense,
                        int iterations, int rounds, const std::function<bool(double)>& progress, bool final_map, int threads = -1) const;
  bool competes(std::size_t q) const;
  double pmf_for(int solution, std::vector<std::pair<int, int>>& sparse, std::vector<std::pair<int, int>>& dense) const;
  // `checkpoint`, if given, sees the map after the alignment, before the trilateration (only
  // when that runs); false stops the stage there (the map stays the aligned one): returns false.
  // MatchOptions::refine: the final maps made precise (core/include/meshmatch/maps/map_refinement.h).
  void stage_refine();
  // The refine stage's spectra depend on the prepared shapes only: run() computes them on a
  // background thread while the runs from the features on are made (where two threads are
  // allowed, MatchOptions::background_refine_spectra), and stage_refine takes them from there.
  struct BackgroundSpectra;
  void start_background_spectra();
  bool align_final(FinalStage& f, const std::function<bool(const std::vector<int>& s2t, const std::vector<int>& t2s)>& checkpoint) const;
  // align_final's steps (the finalists run them in phases, choose_among_finalists):
  // whether the trilateration runs; the alignment (threads for its dense maps, −1:
  // options.threads); the trilateration (field_cache_; sequential); the re-alignment from its
  // map, `moved` and the user's pairs.
  bool trilaterates() const;
  void final_alignment(FinalStage& f, int threads, const std::function<bool(double)>& progress) const;
  TrilaterationResult final_trilateration(FinalStage& f, const std::function<bool(double)>& progress) const;
  void final_realignment(FinalStage& f, TrilaterationResult&& tr, int threads, const std::function<bool(double)>& progress) const;
  bool report(MatchStage s, double f) const;
  std::vector<std::pair<int, double>> rank_candidates() const;
  void choose_among_finalists();

  const Mesh& source_;
  const Mesh& target_;
  MatchOptions options_;
  std::shared_ptr<const PreparedShape> source_prepared_, target_prepared_;  // (or null: prepared by stage_prepare)
  std::unique_ptr<Shape> s_, t_;
  std::unique_ptr<GreenAligner> aligner_;  // made with the shapes (stage_prepare)
  std::unique_ptr<MapOrientationScorer> orientation_;  // (stage_prepare, like aligner_; released before refine)
  std::vector<std::pair<int, int>> added_;
  std::vector<int> removed_;
  bool user_choice_ = false;
  double qam_sigma_ = 0;  // the QAM's kernel width and pair count (for the flipped hypotheses)
  int qam_pairs_ = 0;
  // The part of the Align stage's progress that final_stage() reports into (finalists).
  double align_from_ = 0, align_to_ = 1;
  // Progress of the stages after prepare when two runs are made (second_neighbourhood): run 1
  // reports into [0, 0.5], run 2 into [0.5, 1]; 0: one run.
  int run_of_two_ = 0;
  double neighbourhood_ = -1;  // the current run's feature neighbourhood (< 0: options_.features')
  TrilaterationFieldCache* field_cache_ = nullptr;  // target fields shared by the finalists' trilaterations
  mutable Profile profile_;  // MatchResult::profile of the current run()
  std::string run_prefix() const { return run_of_two_ == 2 ? "run2." : "run1."; }
  MatchResult result_;  // in the matched components' vertex indices
  // MatchOptions::largest_component: where a shape is not matched whole, result_ with every
  // vertex index taken back to the inputs' (publish()).
  bool partial_ = false;
  MatchResult published_;
  // The refine stage's vertex-to-point maps on the matched copies (unit faces): [0] S → T, [1] T → S.
  std::vector<SurfacePoint> unit_points_[2];
  // (Last: destroyed first, its thread joined while the shapes it reads still exist.)
  std::unique_ptr<BackgroundSpectra> background_;
  void publish();
  // Those points on the input's faces, one per input vertex of `from` (see publish()).
  std::vector<SurfacePoint> published_points(const std::vector<SurfacePoint>& unit_points, const Shape& from, const Shape& to,
                                             const Mesh& to_input, const std::vector<int>& published_map) const;
  // A final map in the matched components' indices (`from` → `to`) as a map between the inputs,
  // interpolated over a simplified copy (MatchOptions::upsample_maps); *upsampled counts the
  // component vertices whose image was blended.
  std::vector<int> upsampled_map(const std::vector<int>& map, const Shape& from, const Shape& to, const Mesh& from_input,
                                 const Mesh& to_input, int* upsampled) const;
};

// One shape's prepare stage as the source of a match (its unit-area copy of the matched
// component, curvature, landmark fields and bounds, spectrum: stage "prepare.source" of
// MatchResult::profile), and with MatchOptions::refine its refine-stage spectrum (k_end
// eigenpairs: half of "refine.spectra", on a second thread beside the landmark fields where two
// are allowed), made once for several matches from the same source mesh with the same options —
// an ensemble's hub → j matches (ensemble.h). Each Matcher given it copies it (a few MB at 5k
// vertices, 6 MB more for the refine spectrum: each match changes its shape's per-run state and
// geodesic memo) instead of computing them again, and returns the same result bit for bit. The
// source's feature fields, the same in every match, are shared too (the first match to need one
// computes it; up to 64 fields where MatchOptions::field_memo_max_vertices allows a memo). Immutable once
// made; may be shared by matches on several threads. `mesh` must outlive it and stay unchanged;
// a Matcher given it for another mesh (checked by address and size) or with options that change
// the prepare stage throws ErrorKind::Usage. progress(fraction) may cancel (ErrorKind::Cancelled).
class PreparedShape {
 public:
  PreparedShape(const Mesh& mesh, const MatchOptions& options, const std::function<bool(double)>& progress = {});
  ~PreparedShape();
  PreparedShape(const PreparedShape&) = delete;
  PreparedShape& operator=(const PreparedShape&) = delete;
  // The seconds it took (the prepare.source.* steps of a match that prepares it itself).
  const std::vector<ProfileEntry>& profile() const { return profile_; }
  // Fields the matches given it took from its shared store so far.
  int shared_field_hits() const { return fields_ ? fields_->hits() : 0; }

 private:
  friend class Matcher;
  const Mesh* mesh_;
  Eigen::Index vertices_, faces_;
  MatchOptions options_;  // (those the prepare stage reads: PreparedShape::compatible)
  std::unique_ptr<Matcher::Shape> shape_;
  SpectralShape refine_spectrum_;  // (empty without MatchOptions::refine)
  // The fields the matches compute on this shape (its feature points' of both feature-set
  // runs, the same in every match), shared: each computed by the first match that asks.
  std::shared_ptr<SharedFieldStore> fields_;
  std::vector<ProfileEntry> profile_;
  bool compatible(const Mesh& mesh, const MatchOptions& o) const;
  // Whether refine_spectrum_ is the one a match with options o computes for its source.
  bool refine_spectrum_for(const MatchOptions& o) const;
};

}  // namespace meshmatch
