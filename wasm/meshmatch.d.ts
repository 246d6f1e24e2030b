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

export type MeshFormat = 'off' | 'ply' | 'obj' | 'gltf' | 'glb';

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

export interface SpectrumOptions {
  /** Eigenpairs wanted, 1 ≤ k ≤ vertices (default 100). */
  k?: number;
  /** Also return the eigenvectors (default true). */
  vectors?: boolean;
  /** Called now and then with the fraction done, in [0, 1]; 1 when finished. */
  onProgress?: (fraction: number) => void;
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
}

export interface EngineOptions {
  /**
   * 'auto' (default): the threaded build iff globalThis.crossOriginIsolated === true in a
   * browser (falling back to the single-threaded one if it cannot start); single-threaded in
   * Node. true / false force a build (true in a browser that is not cross-origin isolated
   * rejects with kind 'unsupported').
   */
  threads?: 'auto' | boolean;
  /**
   * Folder holding meshmatch.mjs, worker.mjs, st/ and mt/ (default: this module's folder).
   * A relative string is resolved against the page's URL (browser) or this module (Node).
   */
  baseUrl?: string | URL;
}

export interface Engine {
  /** Whether this engine runs the pthreads build. */
  readonly threaded: boolean;
  /** Parses a mesh (the bytes are copied; the caller's buffer stays usable). */
  loadMesh(bytes: ArrayBuffer | Uint8Array, format: MeshFormat, options?: { weld?: WeldMode }): Promise<LoadedMesh>;
  geometry(id: number): Promise<Geometry>;
  spectrum(id: number, options?: SpectrumOptions): Promise<Spectrum>;
  freeMesh(id: number): Promise<void>;
  /** Ends the worker at once; pending and later calls reject with kind 'cancelled'. */
  terminate(): void;
}

/** Starts an engine in a worker (module Web Worker in browsers, worker_threads in Node). */
export function createEngine(options?: EngineOptions): Promise<Engine>;
