// meshmatch — TypeScript declarations of the JS API (meshmatch.mjs).

/** Error kinds, as printed by the CLI in {"error": ..., "kind": ...}, plus 'internal'. */
export type MeshmatchErrorKind =
  | 'usage'
  | 'io'
  | 'parse'
  | 'invalid_mesh'
  | 'unsupported'
  | 'too_large'
  | 'numerical'
  | 'cancelled'
  | 'internal';

/** Every rejected engine promise carries one of these. */
export class MeshmatchError extends Error {
  constructor(kind: MeshmatchErrorKind, message: string);
  readonly name: 'MeshmatchError';
  kind: MeshmatchErrorKind;
}

export type MeshFormat = 'off' | 'ply' | 'obj' | 'gltf' | 'glb' | 'xyz';

/**
 * The format from a format name ('GLB') or a file name, path or URL ('a/b.Off').
 * @throws MeshmatchError kind 'unsupported'
 */
export function formatFromName(nameOrPath: string | URL): MeshFormat;

export type WeldMode = 'auto' | 'always' | 'never';

/** Same keys and values as `meshmatch info MESH`. */
export interface MeshReport {
  vertices: number;
  faces: number;
  components: number;
  boundary_loops: number;
  non_manifold_edges: number;
  non_manifold_vertices: number;
  degenerate_faces: number;
  area: number;
  euler_characteristic: number;
  /** -1 when undefined (non-manifold or non-orientable). */
  genus: number;
  edges: number;
  boundary_edges: number;
  unreferenced_vertices: number;
  inconsistent_edges: number;
  bbox_diagonal: number;
  mean_edge_length: number;
  manifold: boolean;
  welded_vertices: number;
  /**
   * The file had points only (PLY without faces, .xyz, OFF/OBJ without faces): the engine meshed
   * them (local tangent-plane Delaunay umbrellas, same vertices in the same order), and the
   * other keys describe that mesh. Maps are then per input point.
   */
  point_cloud: boolean;
  /**
   * A point cloud whose file gave normals (PLY nx/ny/nz, or x y z nx ny nz lines in .xyz, all
   * finite and non-zero): the mesh over it used them, which keeps surfaces that nearly touch
   * (a hand on a thigh) apart. Without them normals are estimated, and such surfaces get joined.
   */
  point_cloud_normals: boolean;
}

export interface LoadedMesh {
  /** Handle for geometry / spectrum / freeMesh. */
  id: number;
  report: MeshReport;
}

export interface Geometry {
  /** 3 × vertices, xyz per vertex. */
  positions: Float32Array;
  /** 3 × faces, 0-based vertex indices, counter-clockwise. */
  indices: Uint32Array;
}

/**
 * The Laplace–Beltrami operator (core/include/meshmatch/operators/laplacian.h). 'intrinsic' (the default of spectrum,
 * distance and landmarks): the
 * cotan formula on the intrinsic Delaunay triangulation of the same surface and vertices (edge
 * flips on intrinsic lengths until every edge is locally Delaunay, mollified; non-manifold
 * meshes through their tufted cover): every edge weight ≥ 0, robust on badly shaped triangles,
 * and identical to 'cotan' on a mesh that is already Delaunay. 'cotan': the mesh's own
 * triangles (negative weights at obtuse angles; heat geodesics 1.5–15× less accurate on
 * adaptive remeshes, bench/README "Robust operators").
 */
export type LaplacianKind = 'intrinsic' | 'cotan';
// (align's and match's default is 'cotan': AlignOptions.laplacian, MatchOptions.laplacian.)

/** How an operator was built. */
export interface LaplacianReport {
  kind: LaplacianKind;
  /** Edge flips to reach the intrinsic Delaunay triangulation (0 for 'cotan'). */
  flips: number;
  /** Built on the tufted cover (a mesh with boundary or non-manifold edges: every weight ≥ 0 there too). */
  tufted: boolean;
  /** Triangulation and assembly time, seconds. */
  seconds: number;
}

/** Two shapes' operators: the kind, summed flips and seconds, and each shape's report. */
export interface LaplacianPairReport {
  kind: LaplacianKind;
  flips: number;
  seconds: number;
  source: LaplacianReport;
  target: LaplacianReport;
}

export interface SpectrumOptions {
  /** Eigenpairs wanted, 1 ≤ k ≤ vertices (default 100). */
  k?: number;
  /** The operator (default 'intrinsic'). */
  laplacian?: LaplacianKind;
  /** Also return the eigenvectors (default true). */
  vectors?: boolean;
  /** Called now and then with the fraction done, in [0, 1]; 1 when finished. */
  onProgress?: (fraction: number) => void;
  /** Aborting rejects the call with kind 'cancelled' (see Engine). */
  signal?: AbortSignal;
}

export interface Spectrum {
  /** k eigenvalues of C φ = λ W φ, ascending. */
  eigenvalues: Float64Array;
  /** n × k, vertex-major: entry (vertex i, eigenvector j) at i * k + j; W-orthonormal. null if vectors: false. */
  eigenvectors: Float64Array | null;
  /** Vertex count. */
  n: number;
  k: number;
  /** Connected components of the mesh. */
  components: number;
  /** Compute time inside the engine (Laplacian + eigensolver), seconds. */
  seconds: number;
  /** The operator the spectrum is of. */
  laplacian: LaplacianReport;
}

/** 'heat': the heat method (fast, ~1–2 % mean error); 'exact': exact polyhedral geodesics. */
export type FieldMethod = 'heat' | 'exact';

export interface DistanceOptions {
  /** Source vertex, 0 ≤ source < vertices. */
  source: number;
  /** Default 'heat'. */
  method?: FieldMethod;
  /** Heat method: t = timeScale · h² (h: mean edge length of the operator's triangulation); default 1. Ignored for 'exact'. */
  timeScale?: number;
  /** Heat method: the operator (default 'intrinsic'). Ignored for 'exact'. */
  laplacian?: LaplacianKind;
  /** Aborting rejects the call with kind 'cancelled' (see Engine). */
  signal?: AbortSignal;
}

export interface DistanceField {
  /** Geodesic distance from the source to every vertex; +Infinity on other components. */
  distances: Float64Array;
  /** Time of this field inside the engine, seconds (after the solver setup). */
  seconds: number;
  /**
   * Time spent building the solver in this call (heat: the sparse factorizations; exact: the
   * adjacency), seconds; 0 when a cached solver of this mesh, method, time scale and operator was reused.
   */
  setupSeconds: number;
  /** Heat method: the operator it ran on; null for 'exact'. */
  laplacian: LaplacianReport | null;
}

export interface LandmarkOptions {
  /** Landmarks to place by farthest-point sampling (default 64); ignored with `landmarks`. */
  count?: number;
  /** Distance fields of the landmarks (default 'heat'). Exact fields give guaranteed bounds. */
  method?: FieldMethod;
  /** Picks the first landmark (default 0); farthest-point sampling is deterministic. */
  seed?: number;
  /** Use exactly these vertices as landmarks (their fields are computed in parallel). */
  landmarks?: Int32Array | ArrayLike<number>;
  /** Heat method time scale (default 1). */
  timeScale?: number;
  /** Heat method: the operator (default 'intrinsic'). */
  laplacian?: LaplacianKind;
  /**
   * Threads for the fields of given `landmarks` (threaded build; 0 = all of the pthread pool,
   * the default). Farthest-point sampling is sequential.
   */
  threads?: number;
  /** Called with the fraction of fields done, in [0, 1]; 1 when finished. */
  onProgress?: (fraction: number) => void;
  /** Aborting rejects the call with kind 'cancelled' (see Engine). */
  signal?: AbortSignal;
}

export interface Landmarks {
  /** Landmark vertices, in the order they were chosen. */
  landmarks: Int32Array;
  method: FieldMethod;
  /** Time of the landmark fields, seconds (after the solver setup). */
  seconds: number;
  /** As DistanceField.setupSeconds. */
  setupSeconds: number;
  /** As DistanceField.laplacian. */
  laplacian: LaplacianReport | null;
}

export interface Bounds {
  /** d_min(from, v) = max_r |d_r(from) − d_r(v)| for every vertex v (Eq. 3.20). */
  lower: Float32Array;
  /** d_max(from, v) = min_r d_r(from) + d_r(v) (Eq. 3.21). */
  upper: Float32Array;
  /** Vertex id of the landmark that gives lower[v]. */
  lowerLandmark: Int32Array;
  /** Vertex id of the landmark that gives upper[v]. */
  upperLandmark: Int32Array;
}

export interface PairBounds {
  lower: Float32Array;
  upper: Float32Array;
  /** Time of the queries inside the engine, seconds. */
  seconds: number;
}

export interface AlignOptions {
  /** Point constraints as (source vertex, target vertex) pairs: s0, t0, s1, t1, … */
  constraints?: Int32Array | ArrayLike<number>;
  /** Eigenpairs of each shape, 3 ≤ k ≤ 500 (default 20). Spectra are cached per mesh and k. */
  k?: number;
  /** Iterations of Algorithm 1 after the initial solve (default 20). */
  iterations?: number;
  /** Farthest-point samples per shape (default 200). */
  samples?: number;
  /** Conformality weight α ∈ [0, 1] (default 0). */
  alpha?: number;
  /** 'green' (default): Green's-function embedding; 'delta': the functional-map baseline. */
  embedding?: 'green' | 'delta';
  /** Add 16 heat kernel signatures as functional constraints (default false). */
  hks?: boolean;
  /** Per-vertex integer region labels of both shapes (together): one indicator constraint per common label. */
  labelsSource?: Int32Array | ArrayLike<number>;
  labelsTarget?: Int32Array | ArrayLike<number>;
  /** First farthest-point sample (default 0). */
  seed?: number;
  /**
   * The operator of both spectra (spectra are cached per mesh, k and operator). Default 'cotan',
   * by measurement (bench/README "Robust operators": the same errors with point constraints,
   * worse with hks and the Green's embedding on 3 of 3 TOSCA pairs).
   */
  laplacian?: LaplacianKind;
  /** Called after the initial solve (iteration 0) and after each iteration. */
  onProgress?: (progress: { iteration: number; energy: number }) => void;
  /** Aborting rejects the call with kind 'cancelled' (see Engine). */
  signal?: AbortSignal;
}

// ------------------------------------------------------------------ QAP (thesis ch. 6)

/** Progress of a QAP solve. lowerBound is always a valid bound (a certificate, never an unconverged primal value). */
export interface QapProgressEvent {
  phase: 'relaxation' | 'search';
  /** L-BFGS iterations of the relaxation so far (in 'search': those of the root relaxation). */
  iteration: number;
  /** Branch-and-bound nodes visited ('search'). */
  nodes: number;
  /** Best valid lower bound so far (in 'search': min over the open subtrees and the incumbent). */
  lowerBound: number;
  /** Cost of the best permutation found so far. */
  upperBound: number;
  /** Since the start of the solve. */
  seconds: number;
}

export type QapRelaxationName = 'glb' | 'lin' | 'sdp-r3' | 'fastbqp' | 'tight';

export interface QapOptions {
  /** Lower-bounding relaxation (default 'lin'); lifted ones need n ≤ 40 (else kind 'too_large'). */
  relaxation?: QapRelaxationName;
  /** Branch and bound to proven optimality (default true for n ≤ 15, else false; kBest > 1 implies it). */
  exact?: boolean;
  /** Number of best permutations to enumerate (default 1). */
  kBest?: number;
  /** Seconds (default 30); when exact, the root relaxation gets at most a quarter. */
  timeLimit?: number;
  /** Seed of the randomized roundings (default 1). */
  seed?: number;
  /** Called at every certificate check of the relaxation, then ≤ ~20 times per second during the search, and once at the end. */
  onProgress?: (p: QapProgressEvent) => void;
  signal?: AbortSignal;
}

export interface QapSolution {
  /** 0-based: i ↦ permutation[i]. */
  permutation: Int32Array;
  cost: number;
}

export interface MatchSolution extends QapSolution {
  /** −1 for a QAP solution; k ≥ 0: solution k composed with a source symmetry (its orientation-preserving twin). */
  flippedFrom: number;
}

/** The bound curve: one entry per progress event (whether or not onProgress was given). */
export interface QapHistory {
  iteration: Int32Array;
  nodes: Float64Array;
  lower: Float64Array;
  upper: Float64Array;
  seconds: Float64Array;
}

export interface QapResult {
  n: number;
  /** Valid lower bound on the optimum. */
  lowerBound: number;
  /** Exactly the cost of `permutation`. */
  upperBound: number;
  /** 0-based; cost Σ_ij A_ij B_p(i)p(j) with A, B as in the file (QAPLIB's convention). */
  permutation: Int32Array;
  /** (upper − lower) / max(|upper|, 1) (integral data). */
  gap: number;
  /** The permutation is proven optimal. */
  certified: boolean;
  seconds: number;
  iterations: number;
  nodes: number;
  /** Ascending cost (at most kBest; exactly the k cheapest when an exact search completed). */
  kBest: QapSolution[];
  history: QapHistory;
  /** Whether branch and bound ran, and whether it explored the whole tree. */
  exact: boolean;
  complete: boolean;
  relaxation: QapRelaxationName;
  /** shapeQap only: vertex ids of the feature points; sourcePoints[i] ↔ targetPoints[permutation[i]]. */
  sourcePoints?: Int32Array;
  targetPoints?: Int32Array;
  /** shapeQap only: seconds spent on geodesics and feature points (cached per mesh). */
  prepareSeconds?: number;
}

export interface ShapeQapOptions extends QapOptions {
  /** Feature points per shape, 3..20 (default 10): the QAP size. */
  points?: number;
}

// ------------------------------------------------------------ matcher (thesis ch. 7.1)

export type MatchStage = 'prepare' | 'features' | 'qap' | 'pmf' | 'align' | 'refine';

/**
 * Stages arrive in order (a stage the matcher re-enters later is not reported again); rematch
 * reports 'pmf', 'align' and 'refine'. With `refine: false` the 'refine' stage reports only its
 * end (fraction 1).
 */
export interface MatchProgressEvent {
  stage: MatchStage;
  /** 0..1 within the stage. */
  fraction: number;
}

/** Options left out take the engine's defaults (core/include/meshmatch/matcher/matcher.h MatchOptions; values below as of this build). */
export interface MatchOptions {
  /** Source feature points (default 10; the target gets max(18, this) candidates and the exact partial QAM matches min(10, this) pairs: every source feature by default). */
  featurePoints?: number;
  /** Distinct QAM hypotheses offered, at most (default 8); each is verified by the distortion of its dense map. */
  kBest?: number;
  /** Landmarks per shape for the geodesic bounds (default 48; exact fields up to 30 000 vertices, heat method above). */
  landmarks?: number;
  /** Grow the QAP matches with the Product Manifold Filter (default false: measured less accurate than the sparse pairs alone). */
  pmf?: boolean;
  /**
   * Symmetric flips: hypotheses composed with the source's intrinsic symmetries, appended to
   * `solutions` with `flippedFrom` set (default true). With `symmetricFlipsAlways` (default
   * true) the two lowest-distortion hypotheses are always flipped; without it only when the
   * lowest-distortion one reverses orientation (a mirror image).
   */
  symmetricFlips?: boolean;
  symmetricFlipsAlways?: boolean;
  /**
   * Choose among the competing hypotheses by the mean-curvature agreement of their maps,
   * penalized by log distortion (default true); false: by distortion alone.
   */
  selectByCurvature?: boolean;
  /** Also verify hypotheses whose QAP cost is above twice the cheapest (default false: they are never chosen, and their scores are NaN). */
  verifyAll?: boolean;
  /**
   * Finalists (default 6; 1: off; only where both meshes have at most 15 000 vertices): the
   * best this many competing hypotheses by the selection score of their rough verification maps
   * (those within 0.15 of the best) each get the whole final stage, and their final maps decide
   * (`finalistScore`). Each finalist costs one more align stage, less where it stops after the
   * alignment, before the trilateration, because its map there clearly cannot win: a cycle error
   * above 1.5× the best-ranked's there (2× for a symmetric flip, `flippedFrom` ≥ 0, which starts
   * rougher), or a clearly reversed orientation (`earlyCycle`, `earlyOrientation`).
   */
  finalists?: number;
  /**
   * What decides among the finalists (default 'guarded'). 'cycle': the best-ranked stays unless
   * another orientation-preserving final map has a cycle error below 0.85× its own (`finalCycle`,
   * `finalOrientation`). 'guarded': that winner, then among the finalists not clearly reversing
   * orientation, with an orientation score at most 0.15 below its own, whose two-way distortion
   * (`finalDistortion` + `finalDistortionBack`) is at most 1.1× its own, the one whose final maps
   * agree best in mean curvature both ways
   * (`finalCurvature` + `finalCurvatureBack`): tells a human's 180°-turned twin from the truth.
   * 'curvature': the selection score on the final maps.
   */
  finalistScore?: 'guarded' | 'cycle' | 'curvature';
  /**
   * Refine the final map by geodesic trilateration (default true): each point goes where its
   * geodesic distances to the consistent landmark images match its distances to the source's
   * landmarks (core/include/meshmatch/geodesic/geodesic_trilateration.h). Repairs misplaced parts (tails, legs) of a
   * correct hypothesis; costs two batches of landmark distance fields on the target.
   */
  trilaterate?: boolean;
  /**
   * A mesh of several connected components (separate eyes, loose scan fragments) is matched by
   * its largest component by area; the vertices of the others (and vertices in no face) take
   * the image of that component's nearest vertex in both maps (default true; `Match.components`
   * says what was matched). false: such a mesh is an error (kind 'invalid_mesh').
   */
  largestComponent?: boolean;
  /**
   * A mesh (its matched component) with more vertices is matched as a simplified copy of this
   * many (quadric half-edge collapse: a subset of its vertices, genus and boundaries kept); every
   * removed vertex belongs to the kept vertex nearest to it (default 50000, about 45 s and ≤ 1 GB
   * per pair; 0: never simplify; otherwise at least 100). `Match.components.*.simplifiedFrom`
   * says when it happened.
   */
  maxVertices?: number;
  /**
   * The final maps of a simplified mesh (default true): each removed vertex's image is blended
   * from the images of the simplified triangle it lies on and snapped to the nearest vertex of
   * the full target, so the map is smooth and reaches the target's removed vertices too (except
   * across a seam of the map). false: it takes its kept vertex's image (piecewise constant).
   * `Match.components.*.upsampled` counts the blended vertices.
   */
  upsampleMaps?: boolean;
  /**
   * A second run with a denser feature set (default true): on meshes of at most 15 000 vertices
   * the pipeline from the feature points on runs twice, with the points spaced at 0.2 and at 0.1
   * of the geodesic diameter, and the second run's map is kept only if it agrees better in mean
   * curvature both ways, is no more distorted and keeps the orientation (`Match.featureSets`).
   * false: the first run only (the features, qap and align stages once: faster).
   */
  secondFeatureSet?: boolean;
  /**
   * The operator of the spectra (Green's embeddings) and of heat-method fields. Default
   * 'cotan', by measurement on the 62 benchmark pairs (0.979 under 0.25 against 0.965 with
   * 'intrinsic', the same mean error on the pairs both get right; bench/README "Robust
   * operators"). The mean curvature always uses the mesh's own cotan operator.
   */
  laplacian?: LaplacianKind;
  /**
   * Weight of the orientation constraints (signed-area functions of the matched features'
   * distance fields, which fix front/back mirror ambiguities) in every alignment (default 0.01; 0: off).
   */
  orientationWeight?: number;
  /** PMF samples per shape (default 200). */
  pmfSamples?: number;
  /** Eigenpairs of the Green's embedding (default 20). */
  eigenpairs?: number;
  /** Alignment iterations (default 20). */
  iterations?: number;
  /** Seconds for the QAP (default 20; the feature QAM search is bounded by nodes instead). */
  qapTimeLimit?: number;
  /**
   * The final stage, 'refine' (default true): the chosen maps both ways are made precise by
   * bijective spectral upsampling (ZoomOut levels of one orthogonal functional map shared by
   * both directions, k = 10 … 150 eigenpairs) with a local search: each vertex's image moves
   * from its current one by a descent over the other mesh, so the refinement polishes the
   * chosen hypothesis and never replaces it (`chosen` and `solutions` are the same either way).
   * Then vertex-to-point maps: each vertex's image is a point on a triangle of the other mesh
   * (`sourceToTargetPoints`, `targetToSourcePoints`), so a coarse mesh is not sampled only at
   * its vertices. User-added pairs (rematch `added`) are kept as given. Costs about 1.6 s on
   * the 3 394-vertex default pair in WebAssembly (`seconds.refine`, `refinement`). false: the
   * align stage's maps, and each vertex image as a point (barycentric 1 at that vertex);
   * `refinement.method` is 'none'. Also applies to rematch().
   */
  refine?: boolean;
  onProgress?: (p: MatchProgressEvent) => void;
  signal?: AbortSignal;
}

export interface RematchOptions {
  /** Index into Match.solutions (default: the current one). */
  solution?: number;
  /** s0, t0, s1, t1, … user correspondences (vertex ids). The complete set of edits: replaces the previous rematch's. */
  added?: Int32Array | ArrayLike<number>;
  /** Source vertex ids whose correspondences are dropped (complete set, as `added`). */
  removed?: Int32Array | ArrayLike<number>;
  onProgress?: (p: MatchProgressEvent) => void;
  signal?: AbortSignal;
}

export interface FeatureSetRun {
  neighbourhood: number;
  chosen: number;
  distortion: number;
  curvature: number;
  orientation: number;
  seconds: number;
}

/**
 * A vertex-to-point map: for every vertex i of one mesh a point on the other, on its face
 * `faces[i]` (index into that mesh's triangles, `Geometry.indices` / 3) at the barycentric
 * coordinates `barycentric[3i .. 3i+2]` of the face's corners `indices[3·faces[i] + c]`
 * (c = 0, 1, 2; each ≥ 0, summing to 1):
 *   p_i = Σ_c barycentric[3i + c] · position(indices[3·faces[i] + c]).
 * Interpolate any per-vertex quantity of the other mesh (colours, texture coordinates) the same
 * way. Empty (length 0) only if the other mesh had no triangles.
 */
export interface SurfacePoints {
  faces: Int32Array;
  barycentric: Float32Array;
}

/** The refine stage's report (MatchOptions.refine). */
export interface MatchRefinement {
  /** 'spectral-upsampling' (bijective, local), or 'none' when it did not run (`refine: false`). */
  method: 'spectral-upsampling' | 'none';
  /** The whole stage (spectra of 150 eigenpairs, the levels, the points), seconds; 0 when off. */
  seconds: number;
  /** Spectral levels run (0 when off). */
  iterations: number;
  /** Eigenpairs at the last level (0 when off). */
  k: number;
  /** Fraction of the vertices (both meshes) whose vertex image the stage changed. */
  moved: number;
  /**
   * The error proxy, needing no ground truth: the two-way bijectivity error, the mean geodesic
   * distance from a sample of either mesh to its image's image, d(x, g(f(x))) (landmark lower
   * bounds; √area units), of the maps before and after the stage; lower is better. NaN when
   * the stage did not run.
   */
  errorProxyBefore: number;
  errorProxyAfter: number;
}

export interface Match {
  /** Matcher handle in the worker (for rematch / freeMatch). */
  id: number;
  sourceId: number;
  targetId: number;
  /** Dense maps (vertex ids; refined by the refine stage unless `refine: false`). */
  sourceToTarget: Int32Array;
  targetToSource: Int32Array;
  /**
   * Vertex-to-point maps (one point per source vertex on the target mesh, and per target vertex
   * on the source mesh; see SurfacePoints). From the refine stage; without it, or where a mesh
   * was matched as a simplified copy (option maxVertices), each vertex image as a point
   * (barycentric 1 at the corner `sourceToTarget[i]`).
   */
  sourceToTargetPoints: SurfacePoints;
  targetToSourcePoints: SurfacePoints;
  /** The refine stage (option refine): method, seconds, levels, final k, moved fraction, error proxy before → after. */
  refinement: MatchRefinement;
  /** Feature-point vertex ids. */
  sourceFeatures: Int32Array;
  targetFeatures: Int32Array;
  /**
   * The k best QAP solutions, ascending cost (sourceFeatures[i] ↔ targetFeatures[permutation[i]];
   * −1: i unmatched), then any symmetric flips (flippedFrom ≥ 0, see MatchOptions.symmetricFlips).
   */
  solutions: MatchSolution[];
  /**
   * Per solution: isometric distortion of its verification map (lower is better), and its
   * orientation score in [−1, 1] (−1: mirror image). Empty if there was one solution; NaN for
   * solutions not verified (QAP cost above twice the cheapest, unless `verifyAll`).
   */
  distortion: Float64Array;
  orientation: Float64Array;
  /** Per solution: area-weighted correlation in [−1, 1] of the two shapes' mean curvatures under its verification map (higher is better; tells a human's map from its 180°-turned twin). */
  curvature: Float64Array;
  /**
   * Per solution, of its final map when it was a finalist (options.finalists), else NaN; empty
   * when there were none: distortion (lower is better), curvature agreement (higher is better),
   * cycle error (mean geodesic distance of a sample to its image's image, √area units; lower is
   * better) and orientation score (−1 mirror … +1; clear mirrors do not win).
   */
  finalDistortion: Float64Array;
  finalCurvature: Float64Array;
  /** The same distortion and curvature agreement of a finalist's target → source map. */
  finalDistortionBack: Float64Array;
  finalCurvatureBack: Float64Array;
  finalCycle: Float64Array;
  finalOrientation: Float64Array;
  /**
   * Per solution, a finalist's cycle error and orientation score after its alignment, before
   * the trilateration, else NaN; empty when there were none. A finalist with these but NaN final
   * scores stopped there: it could not win (cycle error above 1.5× the best-ranked's there, 2×
   * for a symmetric flip, or orientation ≤ −0.5). All NaN where the trilateration does not run (`trilaterate: false`, or
   * shapes without exact landmark fields).
   */
  earlyCycle: Float64Array;
  earlyOrientation: Float64Array;
  /** The final map's trilateration (MatchOptions trilaterate): anchors used (0: off), the fraction of source vertices it moved, target distance fields it computed. */
  trilateration: { anchors: number; moved: number; fields: number };
  /**
   * Each mesh's connected components (MatchOptions largestComponent): how many, the vertices of
   * the one matched (the whole mesh's count when it is one component with every vertex in a
   * face), that component's share of the surface area and how many of its faces were turned to
   * agree in orientation with their neighbours. Every vertex index of the result refers to the
   * whole meshes.
   */
  components: { source: MatchedPart; target: MatchedPart };
  /** Which solution the dense map uses. */
  chosen: number;
  /**
   * Both runs when the matcher ran twice (option secondFeatureSet): each run's feature spacing
   * (fraction of the diameter), the solution it chose, and its final maps' two-way distortion
   * (lower is better), two-way mean-curvature agreement (higher is better), orientation score
   * and seconds. Empty when it ran once; only the first when the second run failed (the first
   * run's result then stands).
   */
  featureSets: FeatureSetRun[];
  /** Which of featureSets the result is (its features, solutions and maps); 0 when it ran once. */
  featureSet: number;
  /** s0, t0, s1, t1, …: the chosen solution's vertex pairs plus user edits. */
  sparse: Int32Array;
  /** s0, t0, …: the PMF matches given to the alignment. */
  dense: Int32Array;
  /**
   * The feature QAM: bounds, gap, certificate (the search finished within its node budget), branch-and-bound
   * nodes visited, seconds of the search alone (part of `seconds.qap`, which includes the hypotheses' verification).
   */
  qap: { lowerBound: number; upperBound: number; gap: number; certified: boolean; nodes: number; searchSeconds: number; history: QapHistory };
  /** Per stage (of the latest run of each), and their sum (refine: 0 when off). */
  seconds: { prepare: number; features: number; qap: number; pmf: number; align: number; refine: number; total: number };
  /**
   * Wall seconds per sub-step of the latest match / rematch, in order of first appearance:
   * 'prepare.source.surface', '….curvature', '….landmark_fields', '….spectrum' (and the
   * target's), 'prepare.aligner', then per feature-set run ('run1.', 'run2.') 'features',
   * 'qap.feature_fields', 'qap.search', 'qap.verify', 'qap.flips', 'final.pmf', 'final.align',
   * 'final.trilateration_fields', 'final.trilateration_maps', 'final.realign', 'final.scores',
   * 'score'; 'refine.spectra', 'refine.levels', 'refine.proxy', 'publish'. Steps that ran
   * concurrently (the finalists, the two shapes) each add their own seconds.
   */
  profile: ProfileEntry[];
  /** The operators the two shapes' spectra were computed on (option laplacian). */
  laplacian: LaplacianPairReport;
}

/** One sub-step of Match.profile. */
export interface ProfileEntry {
  name: string;
  /** wall seconds, summed over `count` times it ran */
  seconds: number;
  count: number;
}

export interface MatchedPart {
  /** Connected components of the mesh's faces. */
  count: number;
  /** Vertices of the component matched. */
  verticesMatched: number;
  /** Its share of the mesh's surface area, in (0, 1]. */
  areaMatched: number;
  /** Its faces wound against their neighbours, turned before matching (0 for a consistently oriented mesh). */
  facesReoriented: number;
  /**
   * Vertices merged into coincident ones before matching because that joined components (a
   * triangle soup: OFF and PLY are read as stored); `count` is after the join.
   */
  verticesWelded: number;
  /** > 0: the component had this many vertices and was matched as a simplified copy of `verticesMatched` (option maxVertices). */
  simplifiedFrom: number;
  /** Vertices of the component whose final image was blended over a simplified copy (option upsampleMaps); 0 where no mesh was simplified. */
  upsampled: number;
}

export interface Alignment {
  /** T(i): the target vertex of every source vertex. */
  sourceToTarget: Int32Array;
  /** The map back: for every target vertex, the nearest aligned source vertex. */
  targetToSource: Int32Array;
  /** Energy of the initial solve (Eq. 5.27), then of each iteration (Eq. 5.29). */
  energy: Float64Array;
  /** k × k pullback functional map (Eq. 5.11) in the unit-area eigenbases, row-major. */
  F: Float64Array;
  k: number;
  /** Point constraints used. */
  constraints: number;
  /** Functional constraints used (HKS, labels). */
  functionalConstraints: number;
  /** Alignment time inside the engine, seconds (after the spectra). */
  seconds: number;
  /** Time spent on spectra in this call, seconds (0 when both were cached). */
  spectraSeconds: number;
  /** The operators of the two spectra. */
  laplacian: LaplacianPairReport;
}

/** engine.ensemble options (thesis ch. 4.3; core/include/meshmatch/ensemble/ensemble.h). */
export interface EnsembleOptions {
  /** The urshape's mesh, an index into ids (default 0), or 'auto': the lowest mean cycle error (matches all N(N−1)/2 pairs instead of N − 1). */
  hub?: number | 'auto';
  /** With hub 'auto' or syncNeighbours: rounds making the maps consistent over the collection before the optimization (default 2; 0: off; map_synchronization.h). */
  syncRounds?: number;
  /** With a fixed hub: each other mesh also matched to its K/2 next ones (input order, circularly), then the maps synchronized over those pairs: (N − 1)(1 + K/2) matches (K = 4: 3(N − 1)) instead of all N(N − 1)/2. Default 4 (measured with the default 60 iterations: the different animals of SHREC'07 fourleg 6.28, birds 8.07 mean error ×100, against 7.43 and 28.63 with the hub's matches only; ten FAUST 5k shapes in threaded WASM 79.3 s against 50.6 s, 25 Dec); 0: the hub's matches only (the fast way). */
  syncNeighbours?: number;
  /** With syncNeighbours: the ring's matches (between two meshes other than the hub) made on simplified copies of at most this many vertices (default 2000; 0: like the hub's). Their maps only vote: a composition through them replaces a hub map's image only where they disagree by more than two of that copy's edges. */
  ringMaxVertices?: number;
  /** Outer iterations of the optimization (default 60; with parts 30; 0: the model of the matcher's maps only). */
  iterations?: number;
  /** Modes in the returned model (default min(N − 1, 10)). */
  modes?: number;
  /** Seed of the specificity samples (default 1). */
  seed?: number;
  /** For the hub's matches, as in match() (defaults: MatchOptions'). */
  maxVertices?: number;
  secondFeatureSet?: boolean;
  refine?: boolean;
  /**
   * Initial matches run side by side, one thread each (core/include/meshmatch/matcher/match_batch.h; the same maps either way):
   * 0 (default) one per pthread of the threaded engine, 1 one after the other. Where several at once would not fit the heap,
   * one after the other.
   */
  concurrentMatches?: number;
  onProgress?: (p: { stage: 'match' | 'synchronize' | 'optimize' | 'model' | 'maps'; fraction: number }) => void;
  signal?: AbortSignal;
}

/**
 * engine.ensemble options of a part-based shape space (thesis §4.4,
 * core/include/meshmatch/ensemble/part_ensemble.h): `parts` makes it one.
 */
export interface PartEnsembleOptions extends Omit<EnsembleOptions, 'hub'> {
  /** One part type (0 … 255) per face of each mesh, in the order of ids. */
  parts: (Int32Array | number[])[];
  /** The urshapes' input for the types it has (default 0; 'auto' is not available). */
  hub?: number;
  /* syncNeighbours (default 4), ringMaxVertices, syncRounds: as without parts; the whole shapes' maps are synchronized
     over the ring before each piece takes its own (PartEnsembleOptions::sync_neighbours); 0: the hub's maps only. */
  /** Alternations of the boundary optimization (default 6). */
  boundaryRounds?: number;
  /** 'matcher' (default: the matcher's maps checked against the part graph, rigid where they fail) or 'rigid' (no matching). */
  partInit?: 'matcher' | 'rigid';
  /**
   * Optional landmark correspondences: per mesh, landmark k's vertex (−1: the mesh lacks it),
   * every mesh with the same count. They constrain the matcher and pull the points throughout.
   */
  landmarks?: (Int32Array | number[])[];
  /** Drop E_B (Eq. 4.15) in the second half of the rounds, so the boundaries can move (default true; false keeps them where painted). */
  releaseBoundaries?: boolean;
}

/** One part type of a part-based shape space. */
export interface PartTypeModel extends EnsembleMeasures {
  type: number;
  /** The input whose piece is the type's urshape. */
  source: number;
  /** The inputs that have the type, ascending. */
  shapes: Int32Array;
  vertices: number;
  modes: number;
  /** Docking sites (the urshape's boundary loops). */
  sites: number;
  /** σ_k in the hub's units. */
  sigma: Float64Array;
  /** Per entry of shapes: its coefficients in units of σ, row-major shapes × modes. */
  coefficients: Float64Array;
  initial: EnsembleMeasures;
  /** Per entry of shapes: 1 where the rigid initialization was used. */
  rigidInitialized: Int32Array;
  energy: Float64Array;
}

/** A layout of parts and docks (core/include/meshmatch/io/part_model_io.h). */
export interface PartLayout {
  /** Start from input K's parts, docks and coefficients. */
  input?: number;
  parts?: { type: number; params?: number[] }[];
  docks?: { a: number; site_a: number; b: number; site_b: number }[];
  /** Swap a part's type keeping its docks (the site the docking rules allow). */
  replace?: { part: number; type: number; params?: number[] }[];
  /** Soft position constraints in the hub's units. */
  handles?: { part: number; vertex: number; position: [number, number, number] }[];
}

/** A part-based shape space: per type a model, the docking rules, each input's layout. */
export interface PartEnsembleModel {
  parts: true;
  hub: number;
  scale: number;
  types: PartTypeModel[];
  /** The observed docking rules: site siteA of typeA docks site siteB of typeB on `shapes`. */
  docks: { typeA: number; siteA: number; typeB: number; siteB: number; shapes: Int32Array }[];
  /** Each input's layout with its coefficients. */
  layouts: { parts: { type: number; params: number[] }[]; docks: { a: number; site_a: number; b: number; site_b: number }[] }[];
  /** Per input, per face: the optimized segmentation and the (cleaned) input one. */
  labels: Int32Array[];
  labelsInitial: Int32Array[];
  /** Faces the cleaning moved, per input. */
  relabeled: Int32Array;
  /** maps[j][v]: the vertex of input j that vertex v of input 0 maps to through its part type (−1: input j lacks that type). */
  maps: Int32Array[];
  /** The space as JSON (the CLI's parts_model.json; loadPartModel() reads it back). */
  model: string;
  /** The engine's handle of the space for synthesize() (lost if the worker is recreated: then 'usage'). */
  spaceId: number;
  seconds: { match: number; optimize: number; model: number; maps: number; total: number };
  /** The initial matches run at once (option concurrentMatches; 0: none were run). */
  concurrentMatches: number;
  /** The initial matches made (the types' sources' and, with syncNeighbours, the ring's). */
  matches: number;
  /** Per synchronization round (syncNeighbours > 0, the default): the fraction of points it changed (empty otherwise). */
  synchronization: Float64Array;
}

/** A synthesized assembly (Eq. 4.16). */
export interface Assembly {
  /** xyz per vertex in the hub's units. */
  positions: Float32Array;
  indices: Uint32Array;
  /** Per face: its part type and its part's index in the layout. */
  faceType: Int32Array;
  facePart: Int32Array;
  /** Seam vertices shared exactly, and placed on the other part's loop. */
  welded: number;
  tJunctions: number;
  /** Docks whose pair geometry was blended in near the seam (option blend). */
  blendedDocks: number;
  energy: number;
  iterations: number;
  /** The layout used (the input's, with replacements and params applied). */
  layout: PartLayout;
  /** The assembly as GLB (option glb: true). */
  glb?: Uint8Array;
}

/** The three measures as functions of the number of modes d (index d − 1), as ShapeWorks defines them; distances at unit surface area. */
export interface EnsembleMeasures {
  /** Cumulative variance fraction (higher: more compact). */
  compactness: Float64Array;
  /** Leave-one-out reconstruction error (lower is better). */
  generalization: Float64Array;
  /** Mean distance of 1000 model samples (fixed seed) to the nearest training shape (lower is better). */
  specificity: Float64Array;
}

/** A statistical shape model of the ensemble, in the first mesh's units and frame. */
export interface EnsembleModel extends EnsembleMeasures {
  hub: number;
  /** Vertices of the urshape (the hub's mesh) and so of the mean and of every mode. */
  vertices: number;
  modes: number;
  /** Mean shape, xyz per vertex (3 × vertices). */
  mean: Float32Array;
  /** The urshape's triangles (3 per face). */
  faces: Uint32Array;
  /** Per mode k: the displacement of the mean at +1σ_k, xyz per vertex: shape = mean + Σ_k λ_k · modeVectors[k] with λ in units of σ. */
  modeVectors: Float32Array[];
  /** σ_k in the first mesh's units. */
  sigma: Float64Array;
  /** Each input's coefficients in units of σ, row-major N × modes. */
  coefficients: Float64Array;
  /** The measures of the model built from the matcher's maps, before the optimization. */
  initial: EnsembleMeasures;
  /** The energy (at the final δ) before and after each outer iteration. */
  energy: Float64Array;
  /** Per synchronization round (hub 'auto'): the fraction of points it changed (empty otherwise). */
  synchronization: Float64Array;
  /** maps[j][v]: the vertex of input j that vertex v of input 0 maps to (through the urshape). */
  maps: Int32Array[];
  /** The model as a GLB: the mean mesh with one morph target per mode at +1σ. */
  glb: Uint8Array;
  seconds: { match: number; optimize: number; model: number; maps: number; total: number };
  /** The initial matches run at once (option concurrentMatches; 0: none were run). */
  concurrentMatches: number;
  /** The initial matches made (the hub's, and with syncNeighbours the ring's). */
  matches: number;
}

export interface EngineOptions {
  /**
   * 'auto' (default): the threaded build iff globalThis.crossOriginIsolated === true in a
   * browser, or in Node on two or more cores (falling back to the single-threaded one if it
   * cannot start). true / false force a build (true in a browser that is not cross-origin
   * isolated rejects with kind 'unsupported').
   */
  threads?: 'auto' | boolean;
  /**
   * Folder holding meshmatch.mjs, worker.mjs, st/ and mt/ (default: this module's folder).
   * A relative string is resolved against the page's URL (browser) or this module (Node).
   */
  baseUrl?: string | URL;
  /**
   * How a `signal` cancels a running call: 'auto' (default) through a shared flag where
   * SharedArrayBuffer is available, else by recreating the worker; 'terminate' always
   * recreates the worker (as pages without cross-origin isolation do; mainly for tests).
   */
  cancellation?: 'auto' | 'terminate';
  /**
   * The WebAssembly heap ceiling in bytes (default: the build's maximum, 4 GB). Loading,
   * spectrum(), landmarks() and match() estimate their peak memory first and reject with kind
   * 'too_large' before allocating when it does not fit under this ceiling with what is in use
   * (core/include/meshmatch/util/memory_estimate.h). A positive integer; above 4 GB it is 4 GB.
   */
  heapLimit?: number;
}

export interface Engine {
  /** Whether this engine runs the pthreads build. */
  readonly threaded: boolean;
  /** Parses a mesh (the bytes are copied; the caller's buffer stays usable). */
  loadMesh(bytes: ArrayBuffer | Uint8Array, format: MeshFormat, options?: { weld?: WeldMode }): Promise<LoadedMesh>;
  geometry(id: number): Promise<Geometry>;
  spectrum(id: number, options?: SpectrumOptions): Promise<Spectrum>;
  /** Geodesic distances from one vertex (the solver is cached per mesh, method and time scale). */
  distance(id: number, options: DistanceOptions): Promise<DistanceField>;
  /** Places landmarks and keeps their geodesic bounds on the mesh (replacing earlier ones). */
  landmarks(id: number, options?: LandmarkOptions): Promise<Landmarks>;
  /** Bounds from one vertex to all; rejects with kind 'usage' before landmarks(). */
  bounds(id: number, options: { from: number }): Promise<Bounds>;
  /** Bounds of vertex pairs p0, q0, p1, q1, …; rejects with kind 'usage' before landmarks(). */
  boundPairs(id: number, pairs: Int32Array | ArrayLike<number>): Promise<PairBounds>;
  /** Dense correspondence from the source to the target mesh (Green's-function alignment). */
  align(sourceId: number, targetId: number, options: AlignOptions): Promise<Alignment>;
  /** Frees a mesh, everything computed on it and the matches made with it. */
  freeMesh(id: number): Promise<void>;
  /**
   * A QAPLIB .dat file (bytes or text). Errors: 'parse' (malformed), 'too_large' (lifted
   * relaxation with n > 40), 'usage'.
   */
  qap(dat: ArrayBuffer | Uint8Array | string, options?: QapOptions): Promise<QapResult>;
  /**
   * Feature points on both meshes (shape_feature_points on the landmark bounds of the
   * unit-area meshes), the isometry QAP of Eq. 6.24 from their geodesic distances, solved as qap().
   */
  shapeQap(sourceId: number, targetId: number, options?: ShapeQapOptions): Promise<QapResult>;
  /** The automatic matcher; the result stays in the worker for rematch(). */
  match(sourceId: number, targetId: number, options?: MatchOptions): Promise<Match>;
  /** Re-runs PMF + alignment + refine only (the match's own options, refine included); kind 'usage' for a freed or lost match. */
  rematch(matchId: number, options: RematchOptions): Promise<Match>;
  freeMatch(matchId: number): Promise<void>;
  /** A compact shape space over ≥ 3 loaded meshes (thesis ch. 4.3): model, measures before / after, maps from the first mesh. */
  ensemble(ids: number[] | Int32Array, options?: EnsembleOptions): Promise<EnsembleModel>;
  /** A part-based shape space (thesis §4.4): one model per part type, docking rules, the optimized segmentation. */
  ensemble(ids: number[] | Int32Array, options: PartEnsembleOptions): Promise<PartEnsembleModel>;
  /** Keeps a part model (a PartEnsembleModel's `model`, or a CLI parts_model.json) for synthesize(). */
  loadPartModel(json: string): Promise<{ spaceId: number; inputs: number }>;
  /**
   * A new assembly: layout an input's index or a PartLayout; params { [part]: λ/σ values }.
   * Rejects with kind 'usage' for a dock the collection never showed, 'parse' for a bad layout.
   */
  synthesize(model: PartEnsembleModel | number, layout: number | PartLayout,
    options?: { params?: Record<number, number[]>; iterations?: number; glb?: boolean; blend?: boolean; signal?: AbortSignal }): Promise<Assembly>;
  freePartModel(spaceId: number): Promise<void>;
  /**
   * wasmHeapBytes: the WebAssembly memory size (it only grows: the peak so far of this worker's
   * engine); wasmHeapInUseBytes: bytes allocated now (malloc's count); wasmHeapLimitBytes: the
   * ceiling work is checked against (EngineOptions.heapLimit).
   */
  memoryStats(): Promise<{ wasmHeapBytes: number; wasmHeapInUseBytes: number; wasmHeapLimitBytes: number }>;
  /** Ends the worker at once; pending and later calls reject with kind 'cancelled'. */
  terminate(): void;
}

/**
 * Starts an engine in a worker (module Web Worker in browsers, worker_threads in Node).
 *
 * Cancellation (every `signal` option): aborting rejects the call with kind 'cancelled' at
 * once. Where SharedArrayBuffer is available (Node; cross-origin isolated pages) the engine
 * notices a shared flag in its progress callbacks and stays usable; otherwise (or if it does
 * not notice within 2 s) the worker is terminated and recreated: the meshes loaded so far
 * are reloaded under the same ids from bytes kept on the JS side (their caches and the
 * matches are lost; rematch on a lost match rejects with kind 'usage'). Calls queued
 * meanwhile still complete.
 *
 * An engine's first match is slower than its later ones: V8 compiles WebAssembly lazily and
 * optimizes a function only after it has run a while (a 5k pair in the threaded build on 2 cores:
 * ~4.5 s the first time, ~3.9 s after; bench/README "Speed", 25 Dec). The page matches its
 * default pair when it loads, so a user's pair never pays it; to hide it in an app, match a small
 * pair (e.g. `maxVertices: 500`) while nothing else is waiting.
 */
export function createEngine(options?: EngineOptions): Promise<Engine>;

/** @deprecated The same function as createEngine, under its old name: use createEngine. */
export const createMatcher: typeof createEngine;
