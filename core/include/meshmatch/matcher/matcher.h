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
  // consistent of them exactly.
  // 17 Dec: target_candidates 14 → 18 and qam_pairs 8 → 10 (every source feature matched).
  // With 8 of 10 the QAM's cheapest matchings were often near-copies of one wrong matching, so
  // that fewer than k_best distinct hypotheses came out and none was right (TOSCA cat3 → 4:
  // two, 0.10 under 0.25 at best; with 10 of 18: eight, and the chosen one 0.90). Run end to
  // end on 152 pairs (60 benchmark pairs, 92 untouched ones; bench/README "17 Dec (morning)"):
  // 0.901 → 0.935 under 0.25 (TOSCA 0.923 → 0.933, FAUST 0.907 → 0.949, SCAPE 0.952 → 0.942,
  // SHREC'07 0.832 → 0.919); 25 pairs gain, 13 lose (TOSCA michael1 → 3 1.00 → 0.18, SCAPE
  // 002 → 003 1.00 → 0.71); on the 68 pairs drawn last −0.02. The price is a larger QAM search
  // (SHREC'07 241 → 245: 0.29M → 28M nodes, 5.5 s native; its budget is 50M). Since the
  // QAM's look-ahead cut (qam_look_ahead), the same search visits 0.45M nodes.
  int feature_points = 10;
  int target_candidates = 18;
  // The Laplace–Beltrami operator of every stage that uses one: the spectrum of the Green's
  // embeddings (ch. 5) and the heat-method fields (landmarks above
  // exact_landmarks_max_vertices, feature_geodesics = Heat). The mean curvature keeps the
  // extrinsic cotan operator either way (Δx = 2Hn is exact for it: it is the area gradient;
  // an intrinsic triangle's coordinates are not linear).
  // 23 Dec, measured on the 62 benchmark pairs (bench/README "Robust operators"): Cotan 0.979
  // under 0.25, mean error 0.0553; Intrinsic 0.965, 0.0575 — it loses FAUST 001 → 042 (1.00 →
  // 0.19, the turned twin), TOSCA cat2 → 3 (1.00 → 0.93) and centaur0 → 1 (1.00 → 0.97) and
  // gains none; on the 49 pairs both get right the mean error is the same (0.0410 / 0.0413).
  // The spectra differ little (TOSCA 5k victoria0: λ₁ ·10⁴ 2.2466 cotan, 2.2453 intrinsic);
  // the selection rules, set on cotan maps, tip the other way on those pairs. So the matcher
  // keeps Cotan ("switch only where it does not lose accuracy"), as does `meshmatch align`;
  // spectrum, distance and geodesic default to Intrinsic.
  LaplacianKind laplacian = LaplacianKind::Cotan;
  int qam_pairs = 10;
  int k_best = 8;            // distinct QAM hypotheses offered (symmetric flips are usually among them;
                             // TOSCA cat0→3: only the 7th is right, at 1.75× the cheapest cost)
  FeaturePointOptions features;  // count is overridden by the numbers above
  double qap_sigma_scale = 1;    // σ of Eq. 6.24 = this × the mean nearest-feature distance
  double qap_time_limit = 20;    // (kept for the API; the QAM search is bounded by nodes)
  // The QAM search's look-ahead cut (IsometryQamOptions::look_ahead; the same hypotheses).
  // false: the plain search, kept as the benchmark's baseline.
  bool qam_look_ahead = true;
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
  // bounds d_min, Eq. 3.3). The QAM cost only sees the feature points, which are never
  // perfectly repeatable; the distortion measures the whole surface. Only hypotheses whose QAM
  // cost is at most verify_cost_ratio × the cheapest compete: one that is far worse at the
  // features is wrong there, and a lower dense distortion is then an artefact of the
  // interpolation (TOSCA victoria: legs swapped, cost 1.01 against 0.23, distortion 0.029
  // against 0.036). Distortions within a factor (1 + verify_tie) count as equal: those get a
  // closer look (resolve_ties), or else the cheapest of them is taken.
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
  // Mirror images have (nearly) the same distortion as the true map: intrinsic measures cannot
  // tell them apart. The orientation score (map_orientation: the sign of the map's Jacobian on
  // small geodesic disks, relative to each mesh's winding) can: +1 preserving, −1 mirror.
  // Measured on the verification maps of the TOSCA/FAUST/SCAPE benchmark pairs: correct maps
  // +0.5…+1.0, mirror images −0.5…−1.0, maps wrong elsewhere (legs swapped) ≈ 0; the ground
  // truth scores +1.000 and its symmetric flip −1.000. With prefer_orientation: if the
  // lowest-distortion competing hypothesis scores ≤ −orientation_threshold and some competing
  // one ≥ orientation_threshold with distortion ≤ mirror_distortion_ratio × the lowest, only
  // those compete; otherwise the ones scoring ≤ −orientation_threshold are dropped. Then the
  // cost/tie rule above.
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
  // flipped (with the orientation constraints a left/right-swapped hypothesis no longer comes
  // out as a mirror image, so the trigger above rarely fires). Measured on the 48 benchmark
  // pairs (13 Dec, exact evaluation): TOSCA victoria1 → 2 0.73 → 0.99, michael1 → 2 0.62 →
  // 0.99, horse0 → 6 0.89 → 1.00, FAUST 001 → 042 0.18 → 0.73, SCAPE 000 → 004 0.63 → 1.00,
  // SHREC'07 381 → 385 0.86 → 0.95, but 381 → 382 0.95 → 0.71; +1.5 summed over the 48. Costs
  // a self-QAM and up to flip_hypotheses × flip_symmetries more verifications.
  bool symmetric_flips_always = true;
  // Hypotheses whose verification distortions tie (within verify_tie) are looked at closer:
  // each is aligned with all alignment.iterations and the lowest distortion then wins, instead
  // of the cheapest. TOSCA hires cat0 → 1: hypotheses 1 (wrong) and 4 (right) tie at 0.0595
  // against 0.0591 after verify_iterations; the closer look takes 4 (0.10 → 1.00 under 0.25).
  // Measured on the 38 benchmark pairs (13 Dec, bench/README.md): also SHREC'07 243 → 245
  // 0.25 → 0.67 and SCAPE 000 → 003 0.76 → 1.00, but SCAPE 000 → 004 0.77 → 0.66 and 000 → 006
  // 0.97 → 0.31 (its tied hypotheses are partly wrong in different ways); the others unchanged.
  // (Only with select_by_curvature off.)
  bool resolve_ties = true;
  int flip_hypotheses = 2;
  int flip_symmetries = 2;
  // Refinement rounds of the final alignment: the refine_samples farthest-point samples whose
  // images are geodesically consistent (below-median distortion) are added as constraints.
  // One round: TOSCA centaur0→1 0.91 → 1.00 under 0.25 (exact-geodesic evaluation); a second
  // round changed nothing measurable.
  // Orientation constraints: every pair (a, b) of matched feature points gives the signed area
  // functions ⟨n, ∇d_a × ∇d_b⟩ of their geodesic distance fields on both shapes, odd under
  // reflections (core/include/meshmatch/maps/orientation_functions.h), added to every alignment (verification and
  // final) as functional constraints (Eq. 5.26) with this total weight; 0 turns them off.
  // Without them the alignment of a human from hands, feet and head (near one plane) leaves
  // the sign of the front/back-odd embedding directions free and often comes out partly
  // mirrored front to back. Measured (13 Dec, heat-geodesic evaluation, best of the offered
  // hypotheses per pair): TOSCA michael0→2 0.94 → 0.99, FAUST 010→033 0.90 → 1.00, 000→021
  // 0.90 → 1.00, 001→042 0.90 → 0.99, SCAPE 000→001 0.95 → 1.00, 000→005 0.95 → 1.00; 0.933 →
  // 0.941 averaged over the 38 benchmark pairs (SHREC'07 384→387 0.95 → 0.62, a flip that is
  // no longer offered). The hypotheses then all come out orientation-preserving, so a human's
  // left/right-swapped hypothesis becomes its 180°-turned twin (front ↔ back), which the
  // distortion does not see (SCAPE 000→001: twin 0.017, truth 0.031) and the curvature does.
  double orientation_weight = 0.01;
  // Selection by curvature: after dropping the clear mirror images (orientation score ≤
  // −orientation_threshold, with prefer_orientation), the competing hypothesis with the highest
  //   h − curvature_distortion_weight · ln(d / d_lowest),
  // h its curvature agreement (MatchResult::curvature: the area-weighted correlation of the two
  // mean curvatures under its verification map, core/include/meshmatch/operators/mean_curvature.h), d its distortion: 10 %
  // more distortion costs 0.01 of correlation, twice the distortion 0.07. Off: the
  // distortion/tie rule above. Measured on the 38 benchmark pairs (13 Dec, heat-geodesic
  // evaluation, the per-hypothesis accuracies of one run, simulated): weights 0.07 to 0.12 all
  // give 0.859 averaged; 0.03 gives 0.842 (SHREC'07 381 → 382 takes a flat-curvature wrong
  // one), 0.2 gives 0.842 (SCAPE 000 → 001 takes the turned twin, whose distortion is 0.55×
  // the truth's); the distortion rule 0.759 with the orientation constraints.
  bool select_by_curvature = true;
  double curvature_distortion_weight = 0.1;
  int refine_rounds = 1;
  int refine_samples = 100;
  // Finalists. The verification maps (verify_iterations, no refinement, no trilateration) are
  // rough: on partly matched shapes the selection score above separates their hypotheses by
  // less than it varies (TOSCA cat1 → 2: its best verification map is 0.79 under 0.25 and ranks
  // fourth). So the `finalists` best competing hypotheses by that score, those within
  // finalist_margin of the best, each get the whole final stage (alignment, refinement,
  // trilateration, re-alignment), and their final maps decide (finalist_score below;
  // MatchResult::final_cycle, final_orientation, final_distortion, final_curvature). 1 turns
  // it off; each finalist costs one
  // align stage (the finalists' trilaterations share target fields whose sources lie within
  // the reuse_radius: TrilaterationFieldCache). Only with select_by_curvature and for run()
  // (rerun() takes the solution given). Measured on the 48 benchmark pairs (16 Dec, exact
  // evaluation, bench/README.md), 4 finalists deciding by the cycle rule below: TOSCA 0.959 →
  // 0.993 under 0.25 (cat0 → 4 0.59 → 0.96, cat1 → 2 0.61 → 0.96, cat0 → 3 0.965 → 1.00),
  // SHREC'07 0.767 → 0.771 (381 → 382 0.95 → 1.00, 243 → 245 0.25 → 0.33, 383 → 386 1.00 →
  // 0.905), FAUST and SCAPE unchanged; all 48 0.915 → 0.931; align-stage seconds 2.1×.
  // Deciding by the curvature score on the final maps instead (3 finalists) was worse: −0.73
  // summed over 29 pairs (SHREC'07 241 → 242 0.75 → 0.17, victoria0 → 2 0.99 → 0.59). The
  // ratio 0.85 was set on these pairs. On 14 fresh pairs added afterwards (benchmark group 4)
  // the finalists changed 2: TOSCA cat1 → 3 0.86 → 0.90, FAUST 041 → 001 0.46 → 0.20 (a turned
  // twin won, cycle ratio 0.73 against a partly wrong best-ranked map): 0.783 → 0.767 over the
  // 14, 0.801 → 0.818 with the flip allowed.
  // 17 Dec: 6 finalists within 0.15 deciding by GuardedCurvature (below; figures at
  // finalist_distortion_ratio). 4 within 0.2 or 8 within 0.2 scored the same on the held-out
  // pairs in the offline simulation; 6 is the cost compromise (5k WASM 8.7 s single-threaded).
  int finalists = 6;
  double finalist_margin = 0.15;
  // Only where both shapes have at most this many vertices (measured on 4k–12.5k-vertex pairs;
  // at 28k each finalist's trilateration costs ~10 s in WASM).
  int finalists_max_vertices = 15000;
  // A second feature set (thesis §6.4.2 extrema, here at a smaller neighbourhood). The features
  // are greedy non-maximum suppression of the AGD at features.neighbourhood × the diameter; past
  // the true extrema (paws, tail, head: ~5–6 on TOSCA) the picks lie where earlier picks' disks
  // happen to end, and at 0.2 they are often not repeatable (ground-truth image 0.08–0.17·√area
  // from every target candidate: 1.4 of 10 per TOSCA pair, 1.8 SCAPE, 3.1 SHREC'07); at 0.1
  // they crowd the extremities and repeat (0.3, 0.0, 1.0). Neither set is better alone: 0.1
  // fixes the TOSCA cats' hind paw (cat2 → 3 0.875 → 1.000) but its hypotheses mislead the
  // selection on humans (michael1 → 2 picks the turned twin) and SHREC'07 (0.899 → 0.654).
  // So when both shapes have at most finalists_max_vertices vertices, the pipeline from the
  // features on runs a second time with features.neighbourhood = second_neighbourhood, and its
  // map replaces the first one only if it dominates it: two-way mean-curvature agreement higher,
  // two-way isometric distortion (on the first run's samples) no higher, orientation score at
  // most finalist_orientation_drop lower. MatchResult::feature_sets has both runs' scores.
  // Replayed from both runs' scored finalists: 0.972 → 0.979 under 0.25 on the 62 benchmark pairs
  // it was designed on, 0.938 → 0.963 on 80 untouched ones (no pair lost on either). ≤ 0 (or
  // equal to features.neighbourhood): one run. Costs the features, qap and align stages twice:
  // on the idle machine the 5k TOSCA pair takes 2.3 → 4.7 s native and 9.2 s WASM
  // single-threaded with both runs, the 12.5k SCAPE pair 12.1 → 22.3 s native (bench/README
  // "18 Dec (day)"; the night's 12.4 → 17.0 s WASM were measured beside a CI run).
  double second_neighbourhood = 0.1;
  // What decides among the finalists: Cycle, the lowest cycle error of the final maps
  // (MatchResult::final_cycle: the mean geodesic distance from each sample of either shape to
  // its image's image, d(x, T⁻¹(T(x))), landmark lower bounds of Eq. 3.3, in √area units: a
  // map that is right is close to a bijection, one with parts mixed up is not), among the
  // finalists whose final map clearly preserves orientation (MatchResult::final_orientation ≥
  // orientation_threshold; if none, those that do not clearly reverse it; if none, all): the
  // left/right-swapped map of a human is as bijective as the truth; Curvature, the selection
  // score above on the final maps.
  // With Cycle the best-ranked finalist stays unless that lowest cycle error is below
  // finalist_cycle_ratio × its own: a human's turned twin is as bijective as the truth (cycle
  // ratios 0.88–0.98 against it on the benchmark pairs, where the verification's curvature
  // agreement had it right), a partly wrong map is not (ratios 0.55–0.81 where the switch
  // helped).
  using FinalistScore = FinalistRule;  // hypothesis_selection.h
  FinalistScore finalist_score = FinalistScore::GuardedCurvature;
  double finalist_cycle_ratio = 0.85;
  // GuardedCurvature (the default): the Cycle rule's winner w, then among the finalists not
  // clearly reversing orientation (final_orientation > −orientation_threshold) whose two-way
  // final distortion (final_distortion + final_distortion_back: source samples under T, target
  // samples under T⁻¹, landmark bounds) is at most finalist_distortion_ratio × w's, the one whose
  // final maps agree best in raw mean curvature summed over both directions (final_curvature +
  // final_curvature_back). Intrinsic scores cannot tell a human's 180°-turned twin (front ↔
  // back) from the truth, nor the swapped limbs of a shape whose limbs are alike; the curvature
  // of the final map can, but alone it also takes maps that are intrinsically worse (TOSCA
  // victoria0 → 2 0.99 → 0.59 under "Curvature"), hence the guard. Designed on 80 pairs with
  // every finalist's final map scored offline (exact geodesic distortion; then the landmark one
  // above), then run end to end (17 Dec, exact evaluation, bench/README "17 Dec (night)"),
  // fraction under 0.25, the old defaults (4 finalists within 0.1, Cycle) → these (6 within
  // 0.15, GuardedCurvature 1.1): on 24 held-out pairs (12 TOSCA, 12 SHREC'07) 0.811 → 0.890
  // (SHREC'07 0.749 → 0.910, TOSCA 0.874 → 0.871); on 20 fresh FAUST/SCAPE pairs 0.831 →
  // 0.960 (the turned twins); on the 60 benchmark pairs, which the old rules were tuned on,
  // 0.890 → 0.849 (TOSCA victoria1 → 2 0.98 → 0.29, cat2 → 4 0.97 → 0.66, SHREC'07 241 → 242
  // 0.75 → 0.17, FAUST 001 → 042 0.71 → 0.19). A finalist at the guard's edge can go either way
  // (SHREC'07 241 → 248: 1.0 or 0.17 depending on 2 % of distortion).
  double finalist_distortion_ratio = 1.1;
  // A challenger whose final orientation score is at least w's (+ finalist_oriented_margin)
  // passes the guard up to finalist_oriented_distortion_ratio × w's distortion instead. Then
  // both extrinsic cues, the mean curvature and the Jacobian signs, prefer it, and between a
  // human's turned twin and the truth the distortion is no evidence: the twin's was 0.70–0.73×
  // the truth's on the two benchmark pairs it won (SCAPE 003 → 005: two-way 0.054 against
  // 0.073, orientation 0.905 against 1.000, curvature 1.197 against 1.270; FAUST 001 → 042:
  // 0.050 against 0.071, 0.81 against 1.00), with the GuardedCurvature rule's guard at 1.1.
  // Replayed offline on every finalist's final map (17 Dec, bench/README "17 Dec (late night)"):
  // on the 62 benchmark pairs SCAPE 0.929 → 1.000 and FAUST 0.926 → 1.000 under 0.25, nothing
  // else changes (any ratio in 1.45–2 and margin in 0–0.05 the same; margin 0.1 loses SCAPE
  // 003 → 005); on 80 untouched pairs (31 SCAPE, 25 FAUST, 9 TOSCA michael/victoria, 15
  // SHREC'07) 0.927 → 0.938: SHREC'07 243 → 247 0.17 → 1.00 (orientation 1.000 against 0.989,
  // curvature 1.308 against 1.042, distortion 1.20×), nothing else; with margin 0.05, as first
  // designed on the 62, nothing changed there. finalist_oriented_distortion_ratio ≤
  // finalist_distortion_ratio turns it off.
  double finalist_oriented_distortion_ratio = 1.5;
  double finalist_oriented_margin = 0;
  // GuardedCurvature also keeps out a challenger whose final orientation score is more than
  // this below w's: mean curvature is the same on a mirror image (the left/right-swapped map of
  // a human or a cat), the orientation votes are not (TOSCA victoria1 → 2: the swapped map
  // 0.77 against the cycle winner's 0.96, with 5 % higher curvature agreement). Replayed
  // offline on the finalists' final maps (8 within 0.2 per pair, each scored on 300 exact
  // ground-truth points; 17 Dec, bench/README "17 Dec (morning)"): on 92 pairs no rule was
  // tuned on (the 24 held-out, the 20 fresh FAUST/SCAPE and 48 new ones) nothing changes
  // (0.926 under 0.25 with or without); on the 60 benchmark pairs 0.843 → 0.854 (victoria1
  // → 2 0.35 → 0.98, cat2 → 3 0.76 → 0.94; SHREC'07 243 → 245 0.42 → 0.25, 242 → 246 0.17
  // → 0.08). Any value in 0.05–0.15 gave the same there; 2 turns the check off. 0.15 since the
  // 10-of-18 QAM (replayed as below, on all 152 pairs with the flips' prune ratio 2): TOSCA
  // michael3 → 1, where the truth (0.86) is 0.12 below the turned twin (0.98), 0.20 → 1.00;
  // nothing else changes (0.2 would also take SCAPE 003 → 004 the wrong way: 0.71 → 0.27).
  double finalist_orientation_drop = 0.15;
  // A challenger (a finalist other than the best-ranked, which runs first) stops after its
  // alignment and refinement, before the trilateration and re-alignment (about 2/3 of its
  // cost), where its map there clearly cannot win: a cycle error above finalist_prune_ratio ×
  // the best-ranked's at the same point, or an orientation score ≤ −orientation_threshold
  // (MatchResult::early_cycle, early_orientation; a stopped one has NaN final scores). Measured
  // on the 46 benchmark pairs ≤ 15k vertices (16 Dec, 95 challengers): no finalist that won had
  // a ratio above 1.30 there, although the trilateration lowers a map's ratio by up to 2.4×
  // (SHREC'07 381 → 382: 1.43 → 0.61); 1.5 stops 22 of them, both on the 5k cat0 → 1 pair of
  // the WASM benchmark. ∞ turns it off.
  double finalist_prune_ratio = 1.5;
  // A challenger that is a symmetric flip (MatchSolution::flipped_from ≥ 0) stops only above
  // finalist_flip_prune_ratio × the best-ranked's cycle error: its alignment starts from a
  // feature matching composed with a self-map of the source, rougher than a QAM solution, and
  // the trilateration is what catches it up. TOSCA michael1 → 3 (17 Dec, 10 of 18 QAM): the
  // best-ranked finalist is the 180°-turned twin (cycle error 0.023 after the alignment), its
  // flip the truth (0.042, ratio 1.85: stopped at 1.5); run to the end the flip has the lower
  // final distortion and cycle error and wins (0.18 → 1.00 under 0.25). Likewise SCAPE 002 →
  // 003 and 002 → 006 (flips of the hypothesis ranked second, ratios 1.60 and 1.54: 0.71 /
  // 0.69 → 1.00). Replayed offline on 152 pairs (the 60 benchmark pairs and the 92 untouched
  // ones; every finalist of 8 within 0.2 run to the end, its final map scored on 300 exact
  // ground-truth points; 17 Dec, bench/README "17 Dec (late morning)"): 0.939 → 0.948 under
  // 0.25, those three up, SHREC'07 386 → 382 0.91 → 0.76 (a flip that now runs wins by
  // curvature); 13 % more challengers run to the end (456 against 405 final stages). 1.75 loses
  // michael1 → 3 again, 2.5 changes nothing more; ∞ (no flip stopped) neither.
  double finalist_flip_prune_ratio = 2.0;
  bool select_by_pmf = false;  // (with pmf) choose by the PMF energy instead: measured worse
  // Trilateration of the final map (core/include/meshmatch/geodesic/geodesic_trilateration.h): anchors are the source's
  // landmarks (their fields are the prepare stage's), the target fields come from the anchors'
  // images (two batches of `landmarks` fields, exact up to exact_landmarks_max_vertices); each
  // point goes where its distances to the 70 % most consistent anchors' images match its
  // distances to the anchors, with distances as 0.1·ln(1 + d/0.1) (d in √area units).
  // Measured (14 Dec, exact evaluation, 150 ground-truth points, on 12 pairs first): TOSCA
  // centaur0 → 2 0.77 → 1.00, cat0 → 2 0.93 → 1.00, cat0 → 3 0.91 → 0.96, SHREC'07 381 → 382
  // 0.71 → 0.91; cat1 → 2 0.71 → 0.65. With 1 iteration instead of 2 most of the gain is lost
  // (centaur0 → 2 0.83); with the distances as they are, good maps lose precision (centaur0 →
  // 1 1.00 → 0.97). User-added pairs are kept as given.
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
  std::vector<double> pmf_energy;                     // per solution (when select_by_pmf), else empty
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
};

class Matcher {
 public:
  Matcher(const Mesh& source, const Mesh& target, MatchOptions options = {});
  ~Matcher();
  // Runs every stage.
  const MatchResult& run();
  // User edits, then re-run from the first stage they affect (QAP choice → pmf; constraint
  // edits → pmf). `chosen` indexes result().solutions; `added` are extra vertex pairs,
  // `removed` source vertices whose correspondences are dropped.
  const MatchResult& rerun(int chosen, const std::vector<std::pair<int, int>>& added,
                           const std::vector<int>& removed = {});
  const MatchResult& result() const { return partial_ ? published_ : result_; }

 private:
  struct Shape;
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
  void stage_pmf();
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
                        int iterations, int rounds, const std::function<bool(double)>& progress, bool final_map) const;
  bool competes(std::size_t q) const;
  double pmf_for(int solution, std::vector<std::pair<int, int>>& sparse, std::vector<std::pair<int, int>>& dense) const;
  // `checkpoint`, if given, sees the map after the alignment, before the trilateration (only
  // when that runs); false stops the stage there (the map stays the aligned one): returns false.
  // MatchOptions::refine: the final maps made precise (core/include/meshmatch/maps/map_refinement.h).
  void stage_refine();
  bool stage_align(const std::function<bool(const std::vector<int>& s2t, const std::vector<int>& t2s)>& checkpoint = {});
  bool report(MatchStage s, double f) const;
  std::vector<std::pair<int, double>> rank_candidates() const;
  void choose_among_finalists();

  const Mesh& source_;
  const Mesh& target_;
  MatchOptions options_;
  std::unique_ptr<Shape> s_, t_;
  std::unique_ptr<GreenAligner> aligner_;  // made with the shapes (stage_prepare)
  std::vector<std::pair<int, int>> added_;
  std::vector<int> removed_;
  bool user_choice_ = false;
  double qam_sigma_ = 0;  // the QAM's kernel width and pair count (for the flipped hypotheses)
  int qam_pairs_ = 0;
  // The part of the Align stage's progress that stage_align() reports into (finalists).
  double align_from_ = 0, align_to_ = 1;
  // Progress of the stages after prepare when two runs are made (second_neighbourhood): run 1
  // reports into [0, 0.5], run 2 into [0.5, 1]; 0: one run.
  int run_of_two_ = 0;
  double neighbourhood_ = -1;  // the current run's feature neighbourhood (< 0: options_.features')
  TrilaterationFieldCache* field_cache_ = nullptr;  // target fields shared by the finalists' trilaterations
  MatchResult result_;  // in the matched components' vertex indices
  // MatchOptions::largest_component: where a shape is not matched whole, result_ with every
  // vertex index taken back to the inputs' (publish()).
  bool partial_ = false;
  MatchResult published_;
  // The refine stage's vertex-to-point maps on the matched copies (unit faces): [0] S → T, [1] T → S.
  std::vector<SurfacePoint> unit_points_[2];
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

}  // namespace meshmatch
