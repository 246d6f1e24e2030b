// meshmatch — public JS API of the WebAssembly engine (browser and Node 20).
//
// Every engine call runs inside a worker (a module Web Worker in the browser, a
// worker_threads Worker in Node) that owns the WebAssembly instance; this module only
// posts messages to it. Results arrive as transferred typed arrays, failures as rejected
// promises carrying a MeshmatchError whose kind matches the CLI's error kinds.
//
//   import { createEngine } from './meshmatch.mjs';   // (createMatcher: the same function)
//   const engine = await createEngine();
//   const { id, report } = await engine.loadMesh(bytes, 'off');
//   const { eigenvalues, eigenvectors } = await engine.spectrum(id, { k: 100 });
//   const { distances } = await engine.distance(id, { source: 0, method: 'exact' });
//   await engine.landmarks(id, { count: 64 });
//   const { lower, upper } = await engine.bounds(id, { from: 0 });
//   const { sourceToTarget } = await engine.align(id, id2, { constraints: Int32Array.of(0, 0, 9, 9) });
//   const q = await engine.qap(datText, { onProgress: (p) => plot(p.lowerBound, p.upperBound) });
//   const m = await engine.match(id, id2, { signal: controller.signal });  // automatic matcher
//   const m2 = await engine.rematch(m.id, { solution: 1, added: [s, t] });
//   engine.terminate();
//
// Calls run one at a time in the worker, in call order (this module queues them). A call's
// `signal` (AbortSignal) rejects it with kind 'cancelled' at once; see createEngine for how
// the running engine is stopped.
//
// Types: meshmatch.d.mts next to this file.

const KINDS = new Set([
  'usage', 'io', 'parse', 'invalid_mesh', 'unsupported', 'too_large', 'numerical', 'cancelled', 'internal',
]);

export class MeshmatchError extends Error {
  constructor(kind, message) {
    super(message);
    this.name = 'MeshmatchError';
    this.kind = KINDS.has(kind) ? kind : 'internal';
  }
}

const FORMATS = ['off', 'ply', 'obj', 'gltf', 'glb', 'xyz'];

/** 'off' | 'ply' | 'obj' | 'gltf' | 'glb' | 'xyz' from a format name ("GLB") or a file name / path / URL ("a/b.Off"). */
export function formatFromName(nameOrPath) {
  if (typeof nameOrPath !== 'string' && !(nameOrPath instanceof URL))
    throw new MeshmatchError('unsupported', `cannot tell the mesh format of ${String(nameOrPath)}`);
  let s = String(nameOrPath).trim().toLowerCase();
  s = s.replace(/[?#].*$/, '');  // URL query / fragment
  const dot = s.lastIndexOf('.');
  const slash = Math.max(s.lastIndexOf('/'), s.lastIndexOf('\\'));
  const ext = dot > slash ? s.slice(dot + 1) : s.slice(slash + 1);
  if (FORMATS.includes(ext)) return ext;
  throw new MeshmatchError(
    'unsupported',
    `unsupported mesh format '${String(nameOrPath)}' (expected .off, .ply, .obj, .gltf, .glb or .xyz)`,
  );
}

const isNode = typeof process === 'object' && process !== null && typeof process.versions?.node === 'string' &&
  typeof window === 'undefined';

// A worker_threads Worker inherits process.execArgv, and refuses some of it: `node
// --input-type=module -e ...` would make the engine worker fail to start. Drop the options
// that only concern the main script.
function workerExecArgv(argv) {
  const out = [];
  for (let i = 0; i < argv.length; ++i) {
    const a = argv[i];
    if (/^--(input-type|eval|print)=/.test(a)) continue;
    if (['--input-type', '-e', '--eval', '-p', '--print'].includes(a)) {
      ++i;  // and its value
      continue;
    }
    out.push(a);
  }
  return out;
}

function toBytes(bytes) {
  if (bytes instanceof Uint8Array) return bytes;
  if (bytes instanceof ArrayBuffer) return new Uint8Array(bytes);
  if (typeof SharedArrayBuffer !== 'undefined' && bytes instanceof SharedArrayBuffer) return new Uint8Array(bytes);
  if (ArrayBuffer.isView(bytes)) return new Uint8Array(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  throw new MeshmatchError('usage', 'loadMesh expects an ArrayBuffer or a Uint8Array');
}

const usage = (message) => new MeshmatchError('usage', message);
const METHODS = ['heat', 'exact'];
const EMBEDDINGS = ['green', 'delta'];
// The Laplace–Beltrami operator (core/include/meshmatch/operators/laplacian.h): 'intrinsic' (default of spectrum, distance,
// landmarks) = the cotan formula on the intrinsic Delaunay triangulation (edge flips, every
// weight ≥ 0; robust on badly shaped triangles), 'cotan' = on the mesh's own triangles (the
// default of align and match, by measurement: bench/README "Robust operators").
const LAPLACIANS = ['intrinsic', 'cotan'];

function checkId(id, what = 'mesh id') {
  if (!Number.isInteger(id)) throw usage(`${what} must be an integer, got ${id}`);
}
function checkInt(v, name, lo, hi) {
  if (!Number.isInteger(v) || v < lo || v > hi) throw usage(`${name} must be an integer in [${lo}, ${hi}], got ${v}`);
}
function checkNumber(v, name, lo, hi) {
  if (typeof v !== 'number' || !(v >= lo && v <= hi)) throw usage(`${name} must be a number in [${lo}, ${hi}], got ${v}`);
}
function checkMethod(method) {
  if (!METHODS.includes(method)) throw usage(`method must be 'heat' or 'exact', got '${method}'`);
}
function checkLaplacian(laplacian) {
  if (!LAPLACIANS.includes(laplacian)) throw usage(`laplacian must be 'intrinsic' or 'cotan', got '${laplacian}'`);
}
function checkProgress(onProgress) {
  if (onProgress !== undefined && typeof onProgress !== 'function') throw usage('onProgress must be a function');
}
// A fresh Int32Array copy (transferable; the caller keeps its own array) of integer ids.
function int32Copy(a, name) {
  if (a instanceof Int32Array) return a.slice();
  if (!(Array.isArray(a) || ArrayBuffer.isView(a)) || a instanceof DataView)
    throw usage(`${name} must be an Int32Array or an array of integers`);
  const out = new Int32Array(a.length);
  for (let i = 0; i < a.length; ++i) {
    const v = Number(a[i]);
    if (!Number.isInteger(v) || v < -2147483648 || v > 2147483647) throw usage(`${name}[${i}] is not an integer: ${a[i]}`);
    out[i] = v;
  }
  return out;
}

function checkSignal(signal) {
  if (signal !== undefined && signal !== null &&
      !(typeof signal === 'object' && typeof signal.aborted === 'boolean' && typeof signal.addEventListener === 'function'))
    throw usage('signal must be an AbortSignal');
}
const cancelledError = (op) => new MeshmatchError('cancelled', `${op} cancelled (AbortSignal)`);

// Milliseconds the engine may take to notice a cancellation through the shared flag before
// the worker is terminated and recreated instead (a stage that reports no progress).
const CANCEL_GRACE_MS = 2000;
const RESTARTING = Object.freeze({ id: 0 });  // #running while the worker is recreated

class Engine {
  #worker;
  #node;
  #baseUrl;
  #flag;            // Int32Array over a SharedArrayBuffer (id of the call to cancel), or null
  #queue = [];      // calls not yet sent to the worker (the worker runs one at a time)
  #running = null;  // the call the worker is running, or a marker while it is recreated
  #nextId = 1;
  #dead = null;     // MeshmatchError once terminated / crashed
  #meshes = new Map();  // mesh id -> { bytes, format, weld }: to reload them into a new worker
  #maxMatchId = 0;
  #restarts = 0;
  #heapLimit = 0;   // EngineOptions.heapLimit (0: the build's maximum), also for a recreated worker

  constructor(worker, node, threaded, baseUrl, flag, heapLimit) {
    this.#heapLimit = heapLimit;
    this.#worker = worker;
    this.#node = node;
    this.#baseUrl = baseUrl;
    this.#flag = flag;
    /** Whether this engine runs the pthreads build. */
    Object.defineProperty(this, 'threaded', { value: threaded, enumerable: true });
    this.#attach(worker);
  }

  /** How often the worker was recreated to cancel a call (diagnostics, not in the d.ts). */
  get restarts() { return this.#restarts; }
  /** Whether cancellation goes through the shared flag (else: worker recreation). */
  get sharedCancel() { return this.#flag !== null; }

  #attach(worker) {
    const mine = () => worker === this.#worker;
    const onMessage = (msg) => { if (mine()) this.#onMessage(msg); };
    const onError = (err) => {
      if (mine()) this.#fail(new MeshmatchError('internal', `engine worker failed: ${err?.message ?? err}`));
    };
    if (this.#node) {
      worker.on('message', onMessage);
      worker.on('error', onError);
      worker.on('exit', (code) => { if (mine()) this.#fail(new MeshmatchError('internal', `engine worker exited (code ${code})`)); });
      worker.unref();  // an idle engine does not keep Node alive
    } else {
      worker.onmessage = (e) => onMessage(e.data);
      worker.onerror = (e) => { e.preventDefault?.(); onError(e); };
      worker.onmessageerror = () => onError(new Error('a message could not be deserialized'));
    }
  }

  #onMessage(msg) {
    const c = this.#running;
    if (!c || c.id !== msg.id) return;
    if (msg.type === 'progress') {
      if (c.onProgress && !c.settled) {
        try { c.onProgress(msg.value); } catch (e) { queueMicrotask(() => { throw e; }); }
      }
      return;
    }
    this.#running = c.direct ? RESTARTING : null;
    clearTimeout(c.timer);
    if (c.direct) {
      if (msg.ok) c.resolve(msg.result); else c.reject(new MeshmatchError(msg.kind, msg.message));
      return;  // #restart goes on
    }
    if (c.settled) {
      // Aborted while it ran, but it finished: free what it created.
      if (msg.ok && c.op === 'match' && msg.result?.id) this.#internal('freeMatch', { matchId: msg.result.id });
    } else if (msg.ok) {
      this.#settle(c, true, c.onResult ? c.onResult(msg.result) : msg.result);
    } else {
      this.#settle(c, false, new MeshmatchError(msg.kind, msg.message));
    }
    this.#pump();
  }

  #settle(c, ok, value) {
    if (c.settled) return;
    c.settled = true;
    if (c.signal && c.onAbort) c.signal.removeEventListener('abort', c.onAbort);
    if (ok) c.resolve(value); else c.reject(value);
  }

  #refresh() {
    if (!this.#node || this.#dead || !this.#worker) return;
    if (this.#queue.length > 0 || this.#running) this.#worker.ref(); else this.#worker.unref();
  }

  #fail(error) {
    if (this.#dead) return;
    this.#dead = error;
    const calls = [...this.#queue];
    if (this.#running && this.#running.id) calls.push(this.#running);
    this.#queue = [];
    this.#running = null;
    for (const c of calls) {
      clearTimeout(c.timer);
      if (c.direct) c.reject(error);
      else this.#settle(c, false, error);
    }
  }

  #pump() {
    this.#refresh();
    if (this.#dead || this.#running) return;
    while (this.#queue.length > 0) {
      const c = this.#queue.shift();
      if (c.settled) continue;
      this.#running = c;
      try {
        this.#worker.postMessage({ id: c.id, op: c.op, args: c.args }, c.transfer);
      } catch (e) {
        this.#running = null;
        this.#settle(c, false, new MeshmatchError('internal', `cannot post to the engine worker: ${e?.message ?? e}`));
        continue;
      }
      break;
    }
    this.#refresh();
  }

  // A call of the engine's own (no signal, no progress); its result is ignored.
  #internal(op, args) {
    const c = { id: this.#nextId++, op, args, transfer: [], resolve: () => {}, reject: () => {} };
    this.#queue.unshift(c);
    this.#pump();
  }

  #abort(c) {
    if (c.settled) return;
    this.#settle(c, false, cancelledError(c.op));
    if (this.#running !== c) return;  // still queued: it is skipped
    if (this.#flag) {
      // The engine polls the flag in its progress callbacks and throws Error Cancelled; if
      // it does not get there soon, fall back to recreating the worker.
      Atomics.store(this.#flag, 0, c.id);
      c.timer = setTimeout(() => { if (this.#running === c) this.#restart(); }, CANCEL_GRACE_MS);
      if (this.#node && typeof c.timer?.unref === 'function') c.timer.unref();
    } else {
      this.#restart();
    }
  }

  // Terminates the worker running an aborted call and starts a new one with the same meshes
  // (reloaded from the kept bytes under their ids); matches and caches are lost.
  async #restart() {
    if (this.#dead) return;
    const old = this.#worker;
    this.#running = RESTARTING;  // the queue waits
    this.#worker = null;
    this.#restarts++;
    try {
      const r = old.terminate();
      if (r && typeof r.catch === 'function') r.catch(() => {});
    } catch { /* already gone */ }
    let worker;
    try {
      worker = await startWorker(this.#baseUrl, this.threaded, this.#flag, this.#heapLimit);
      if (this.#dead) {
        worker.terminate();
        return;
      }
      this.#worker = worker;
      this.#attach(worker);
      for (const [id, m] of this.#meshes) {
        await this.#direct('loadMesh', { bytes: m.bytes, format: m.format, weld: m.weld, forcedId: id });
      }
      const maxMesh = Math.max(0, ...this.#meshes.keys());
      await this.#direct('reserveIds', { mesh: Math.max(maxMesh + 1, this.#nextMeshFloor), match: this.#maxMatchId + 1 });
    } catch (e) {
      this.#running = null;
      this.#fail(e instanceof MeshmatchError ? e : new MeshmatchError('internal', `cannot restart the engine worker: ${e?.message ?? e}`));
      return;
    }
    this.#running = null;
    this.#pump();
  }
  #nextMeshFloor = 1;

  // Sends one message to the (new) worker outside the queue and waits for its answer.
  #direct(op, args) {
    return new Promise((resolve, reject) => {
      const id = this.#nextId++;
      this.#running = { id, op, args, direct: true, resolve, reject };
      this.#refresh();
      this.#worker.postMessage({ id, op, args });
    });
  }

  // Queues one engine call. progress / signal as the public options; onResult post-processes
  // the worker's result.
  #call(op, args, transfer = [], { onProgress = undefined, signal = undefined, onResult = undefined } = {}) {
    if (this.#dead) return Promise.reject(new MeshmatchError(this.#dead.kind, this.#dead.message));
    if (signal?.aborted) return Promise.reject(cancelledError(op));
    return new Promise((resolve, reject) => {
      const c = {
        id: this.#nextId++, op, args: { ...args, progress: !!onProgress, cancellable: !!signal }, transfer,
        onProgress, signal, onResult, resolve, reject, settled: false,
      };
      if (signal) {
        c.onAbort = () => this.#abort(c);
        signal.addEventListener('abort', c.onAbort, { once: true });
      }
      this.#queue.push(c);
      this.#pump();
    });
  }

  /**
   * Parses a mesh and keeps it in the engine.
   * @returns {Promise<{id: number, report: object}>}
   */
  loadMesh(bytes, format, { weld = 'auto' } = {}) {
    let u8, fmt;
    try {
      u8 = toBytes(bytes);
      fmt = formatFromName(String(format));
      if (!['auto', 'always', 'never'].includes(weld))
        throw new MeshmatchError('usage', `weld must be 'auto', 'always' or 'never', got '${weld}'`);
    } catch (e) {
      return Promise.reject(e);
    }
    // Copy (never a view: Node's Buffer#slice shares memory), so the caller keeps its
    // buffer while the copy is transferred.
    const copy = new Uint8Array(u8.byteLength);
    copy.set(u8);
    // Not transferred: the copy stays here, to reload the mesh if the worker has to be
    // recreated (cancellation without SharedArrayBuffer).
    return this.#call('loadMesh', { bytes: copy, format: fmt, weld }, [], {
      onResult: (r) => {
        this.#meshes.set(r.id, { bytes: copy, format: fmt, weld });
        this.#nextMeshFloor = Math.max(this.#nextMeshFloor, r.id + 1);
        return r;
      },
    });
  }

  /** @returns {Promise<{positions: Float32Array, indices: Uint32Array}>} */
  geometry(id) {
    if (!Number.isInteger(id)) return Promise.reject(new MeshmatchError('usage', `mesh id must be an integer, got ${id}`));
    return this.#call('geometry', { id });
  }

  /**
   * The k smallest Laplace–Beltrami eigenpairs (C φ = λ W φ, φᵀWφ = I), on the operator
   * `laplacian` names ('intrinsic' by default, or 'cotan').
   * @returns {Promise<{eigenvalues: Float64Array, eigenvectors: Float64Array|null, n: number, k: number, components: number, seconds: number, laplacian: LaplacianReport}>}
   */
  spectrum(id, { k = 100, vectors = true, laplacian = 'intrinsic', onProgress = undefined, signal = undefined } = {}) {
    if (!Number.isInteger(id)) return Promise.reject(new MeshmatchError('usage', `mesh id must be an integer, got ${id}`));
    if (!Number.isInteger(k) || k < 1 || k > 100000)
      return Promise.reject(new MeshmatchError('usage', `k must be an integer in [1, 100000], got ${k}`));
    if (onProgress !== undefined && typeof onProgress !== 'function')
      return Promise.reject(new MeshmatchError('usage', 'onProgress must be a function'));
    try { checkLaplacian(laplacian); checkSignal(signal); } catch (e) { return Promise.reject(e); }
    return this.#call('spectrum', { id, k, vectors: !!vectors, laplacian }, [], { onProgress, signal });
  }

  /**
   * Geodesic distances from one vertex to every vertex (thesis ch. 3): the heat method or
   * exact polyhedral geodesics. The solver (heat: its factorizations) is cached per mesh,
   * method, time scale and operator (laplacian: 'intrinsic' by default, or 'cotan'; heat only).
   * @returns {Promise<{distances: Float64Array, seconds: number, setupSeconds: number, laplacian: LaplacianReport|null}>}
   */
  distance(id, { source, method = 'heat', timeScale = 1, laplacian = 'intrinsic', signal = undefined } = {}) {
    try {
      checkId(id);
      checkInt(source, 'source', 0, 2147483647);
      checkMethod(method);
      checkNumber(timeScale, 'timeScale', Number.MIN_VALUE, Number.MAX_VALUE);
      checkLaplacian(laplacian);
      checkSignal(signal);
    } catch (e) {
      return Promise.reject(e);
    }
    return this.#call('distance', { id, source, method, timeScale, laplacian }, [], { signal });
  }

  /**
   * Landmarks by farthest-point sampling (or the given ones) and their distance fields; keeps
   * the resulting geodesic bounds on the mesh for bounds() and boundPairs().
   * @returns {Promise<{landmarks: Int32Array, method: string, seconds: number, setupSeconds: number}>}
   */
  landmarks(id, { count = 64, method = 'heat', seed = 0, landmarks = undefined, timeScale = 1, threads = 0,
    laplacian = 'intrinsic', onProgress = undefined, signal = undefined } = {}) {
    let given = null;
    try {
      checkId(id);
      checkMethod(method);
      checkLaplacian(laplacian);
      checkInt(seed, 'seed', 0, Number.MAX_SAFE_INTEGER);
      checkNumber(timeScale, 'timeScale', Number.MIN_VALUE, Number.MAX_VALUE);
      checkInt(threads, 'threads', 0, 256);
      checkProgress(onProgress);
      checkSignal(signal);
      if (landmarks !== undefined && landmarks !== null) {
        given = int32Copy(landmarks, 'landmarks');
        if (given.length === 0) throw usage('landmarks must not be empty');
      } else {
        checkInt(count, 'count', 1, 100000);
      }
    } catch (e) {
      return Promise.reject(e);
    }
    const args = { id, count: given ? given.length : count, method, seed, landmarks: given, timeScale, threads, laplacian };
    return this.#call('landmarks', args, given ? [given.buffer] : [], { onProgress, signal });
  }

  /**
   * Lower and upper geodesic bounds from one vertex to every vertex (needs landmarks()).
   * @returns {Promise<{lower: Float32Array, upper: Float32Array, lowerLandmark: Int32Array, upperLandmark: Int32Array}>}
   */
  bounds(id, { from } = {}) {
    try {
      checkId(id);
      checkInt(from, 'from', 0, 2147483647);
    } catch (e) {
      return Promise.reject(e);
    }
    return this.#call('bounds', { id, from });
  }

  /**
   * Bounds for vertex pairs (p0, q0, p1, q1, ...) (needs landmarks()).
   * @returns {Promise<{lower: Float32Array, upper: Float32Array, seconds: number}>}
   */
  boundPairs(id, pairs) {
    let copy;
    try {
      checkId(id);
      copy = int32Copy(pairs, 'pairs');
      if (copy.length % 2 !== 0) throw usage('pairs must hold an even number of vertex ids');
    } catch (e) {
      return Promise.reject(e);
    }
    return this.#call('boundPairs', { id, pairs: copy }, [copy.buffer]);
  }

  /**
   * Dense correspondence by aligning Green's-function embeddings (thesis ch. 5, Algorithm 1).
   * @returns {Promise<{sourceToTarget: Int32Array, targetToSource: Int32Array, energy: Float64Array,
   *   F: Float64Array, k: number, constraints: number, functionalConstraints: number,
   *   seconds: number, spectraSeconds: number}>}
   */
  align(sourceId, targetId, { constraints = undefined, k = 20, iterations = 20, samples = 200, alpha = 0,
    embedding = 'green', hks = false, labelsSource = undefined, labelsTarget = undefined, seed = 0, laplacian = 'cotan',
    onProgress = undefined, signal = undefined } = {}) {
    let options;
    const transfer = [];
    try {
      checkId(sourceId, 'source mesh id');
      checkId(targetId, 'target mesh id');
      checkInt(k, 'k', 3, 500);
      checkInt(iterations, 'iterations', 0, 1000);
      checkInt(samples, 'samples', 1, 100000);
      checkNumber(alpha, 'alpha', 0, 1);
      checkInt(seed, 'seed', 0, Number.MAX_SAFE_INTEGER);
      if (!EMBEDDINGS.includes(embedding)) throw usage(`embedding must be 'green' or 'delta', got '${embedding}'`);
      if (typeof hks !== 'boolean') throw usage('hks must be a boolean');
      checkLaplacian(laplacian);
      checkProgress(onProgress);
      checkSignal(signal);
      const c = constraints === undefined || constraints === null ? new Int32Array(0) : int32Copy(constraints, 'constraints');
      if (c.length % 2 !== 0) throw usage('constraints must hold (source, target) vertex pairs');
      const none = (x) => x === undefined || x === null;
      if (none(labelsSource) !== none(labelsTarget)) throw usage('labelsSource and labelsTarget go together');
      const ls = none(labelsSource) ? null : int32Copy(labelsSource, 'labelsSource');
      const lt = none(labelsTarget) ? null : int32Copy(labelsTarget, 'labelsTarget');
      if (c.length === 0 && !ls && !hks) throw usage('give constraints, labelsSource/labelsTarget or hks');
      options = { constraints: c, k, iterations, samples, alpha, embedding, hks, seed, labelsSource: ls, labelsTarget: lt, laplacian };
      transfer.push(c.buffer);
      if (ls) transfer.push(ls.buffer, lt.buffer);
    } catch (e) {
      return Promise.reject(e);
    }
    return this.#call('align', { sourceId, targetId, options }, transfer, { onProgress, signal });
  }

  /** Frees a mesh loaded by loadMesh, and the matches made with it. */
  freeMesh(id) {
    if (!Number.isInteger(id)) return Promise.reject(new MeshmatchError('usage', `mesh id must be an integer, got ${id}`));
    return this.#call('freeMesh', { id }, [], {
      onResult: () => {
        this.#meshes.delete(id);
        return undefined;
      },
    });
  }

  /**
   * Solves a QAPLIB problem (.dat bytes or text): lower bound from a lifted relaxation,
   * permutation from its roundings, and (exact, default for n ≤ 15) branch and bound to a
   * proven optimum (thesis ch. 6).
   * @returns {Promise<QapResult>}
   */
  qap(dat, options = {}) {
    let args;
    const transfer = [];
    try {
      const o = qapOptions(options);
      if (typeof dat === 'string') {
        args = { text: dat, options: o.options };
      } else {
        let u8;
        try { u8 = toBytes(dat); } catch { throw usage('qap expects an ArrayBuffer, a Uint8Array or a string'); }
        const copy = u8.slice();
        args = { bytes: copy, options: o.options };
        transfer.push(copy.buffer);
      }
      return this.#call('qap', args, transfer, { onProgress: o.onProgress, signal: o.signal });
    } catch (e) {
      return Promise.reject(e);
    }
  }

  /**
   * The isometry QAP (Eq. 6.24) between feature points of two meshes (§6.4.2: extremal
   * average geodesic distance on the unit-area meshes, then farthest points), solved as qap().
   * result.sourcePoints[i] ↔ result.targetPoints[result.permutation[i]].
   * @returns {Promise<QapResult>}
   */
  shapeQap(sourceId, targetId, options = {}) {
    try {
      checkId(sourceId, 'source mesh id');
      checkId(targetId, 'target mesh id');
      const { points = 10 } = options ?? {};
      checkInt(points, 'points', 3, 20);
      const o = qapOptions(options);
      return this.#call('shapeQap', { sourceId, targetId, points, options: o.options }, [],
        { onProgress: o.onProgress, signal: o.signal });
    } catch (e) {
      return Promise.reject(e);
    }
  }

  /**
   * The automatic matcher (thesis ch. 7.1): prepare (unit-area geodesics, landmark bounds,
   * spectra) → feature points → certified QAP with the k best solutions → PMF → Green's
   * alignment → refine (bijective spectral upsampling of the chosen maps, vertex-to-point maps;
   * option refine: false skips it). The matcher stays in the worker for rematch() until
   * freeMatch() / freeMesh().
   * @returns {Promise<Match>}
   */
  // Options left undefined take the engine's defaults (core/include/meshmatch/matcher/matcher.h MatchOptions).
  match(sourceId, targetId, { featurePoints, kBest, landmarks, pmf, symmetricFlips, symmetricFlipsAlways, selectByCurvature, verifyAll,
    trilaterate, largestComponent, maxVertices, upsampleMaps, secondFeatureSet, refine, finalists, finalistScore, orientationWeight, pmfSamples, eigenpairs, iterations, qapTimeLimit, laplacian, onProgress = undefined, signal = undefined } = {}) {
    let options;
    const opt = (v, check) => { if (v !== undefined && v !== null) check(v); };
    try {
      checkId(sourceId, 'source mesh id');
      checkId(targetId, 'target mesh id');
      opt(featurePoints, (v) => checkInt(v, 'featurePoints', 3, 30));
      opt(kBest, (v) => checkInt(v, 'kBest', 1, 100));
      opt(finalists, (v) => checkInt(v, 'finalists', 1, 100));
      opt(finalistScore, (v) => { if (!['guarded', 'cycle', 'curvature'].includes(v)) throw usage("finalistScore must be 'guarded', 'cycle' or 'curvature'"); });
      opt(landmarks, (v) => checkInt(v, 'landmarks', 1, 10000));
      opt(laplacian, checkLaplacian);
      opt(pmf, (v) => { if (typeof v !== 'boolean') throw usage('pmf must be a boolean'); });
      for (const [name, v] of Object.entries({ symmetricFlips, symmetricFlipsAlways, selectByCurvature, verifyAll, trilaterate, largestComponent, upsampleMaps, secondFeatureSet, refine }))
        opt(v, (x) => { if (typeof x !== 'boolean') throw usage(`${name} must be a boolean`); });
      opt(maxVertices, (v) => {
        checkInt(v, 'maxVertices', 0, 100000000);
        if (v > 0 && v < 100) throw usage('maxVertices must be 0 (never simplify) or at least 100');
      });
      opt(orientationWeight, (v) => checkNumber(v, 'orientationWeight', 0, 100));
      opt(pmfSamples, (v) => checkInt(v, 'pmfSamples', 1, 100000));
      opt(eigenpairs, (v) => checkInt(v, 'eigenpairs', 3, 500));
      opt(iterations, (v) => checkInt(v, 'iterations', 0, 1000));
      opt(qapTimeLimit, (v) => checkNumber(v, 'qapTimeLimit', Number.MIN_VALUE, 86400));
      checkProgress(onProgress);
      checkSignal(signal);
      options = { featurePoints, kBest, landmarks, pmf, symmetricFlips, symmetricFlipsAlways, selectByCurvature, verifyAll, trilaterate, largestComponent, maxVertices, upsampleMaps, secondFeatureSet, refine, finalists, finalistScore, orientationWeight,
        pmfSamples, eigenpairs, iterations, qapTimeLimit, laplacian };
    } catch (e) {
      return Promise.reject(e);
    }
    return this.#call('match', { sourceId, targetId, options }, [], {
      onProgress, signal,
      onResult: (r) => {
        this.#maxMatchId = Math.max(this.#maxMatchId, r.id);
        return r;
      },
    });
  }

  /**
   * Re-runs PMF, the alignment and the refine stage of a match with another QAP solution and/or user edits
   * (`added` and `removed` are the complete set of edits; they replace the previous ones).
   * @returns {Promise<Match>}
   */
  rematch(matchId, { solution = undefined, added = undefined, removed = undefined, onProgress = undefined,
    signal = undefined } = {}) {
    let args;
    const transfer = [];
    try {
      checkId(matchId, 'match id');
      if (solution !== undefined && solution !== null) checkInt(solution, 'solution', 0, 1000000);
      const a = added === undefined || added === null ? new Int32Array(0) : int32Copy(added, 'added');
      if (a.length % 2 !== 0) throw usage('added must hold (source, target) vertex pairs');
      const r = removed === undefined || removed === null ? new Int32Array(0) : int32Copy(removed, 'removed');
      checkProgress(onProgress);
      checkSignal(signal);
      args = { matchId, solution: solution ?? -1, added: a, removed: r };
      transfer.push(a.buffer, r.buffer);
    } catch (e) {
      return Promise.reject(e);
    }
    return this.#call('rematch', args, transfer, { onProgress, signal });
  }

  /**
   * A compact shape space over three or more loaded meshes (thesis ch. 4.3,
   * core/include/meshmatch/ensemble/ensemble.h): the matcher from the hub to every other mesh
   * (hub 'auto': between every pair, the maps then made consistent over the collection in
   * syncRounds rounds, core/include/meshmatch/ensemble/map_synchronization.h; with a fixed hub and
   * syncNeighbours K (default 4; 0: the hub's matches only), each other mesh also matched to its K/2 next ones and the maps synchronized over
   * those pairs: (N − 1)(1 + K/2) matches, the ring's on simplified copies of at most ringMaxVertices
   * vertices, default 2000), the ensemble optimization, the PCA model (mean, modes at +1σ, coefficients) with its three
   * measures before and after, and dense maps from the first mesh to every mesh.
   * @returns {Promise<EnsembleModel>}
   */
  ensemble(ids, { hub, syncRounds, syncNeighbours, ringMaxVertices, iterations, modes, seed, maxVertices, secondFeatureSet, refine, concurrentMatches, parts, boundaryRounds, partInit,
    releaseBoundaries, landmarks, onProgress = undefined, signal = undefined } = {}) {
    let list;
    try {
      if (!Array.isArray(ids) && !(ids instanceof Int32Array)) throw usage('ids must be an array of mesh ids');
      list = Array.from(ids);
      if (list.length < 3) throw usage(`an ensemble needs at least 3 meshes, got ${list.length}`);
      if (list.length > 64) throw usage(`an ensemble takes at most 64 meshes, got ${list.length}`);
      for (const id of list) checkId(id);
      if (new Set(list).size !== list.length) throw usage('ids must be distinct');
      const opt = (v, check) => { if (v !== undefined && v !== null) check(v); };
      opt(hub, (v) => { if (v !== 'auto') checkInt(v, 'hub', 0, list.length - 1); });
      opt(syncNeighbours, (v) => {
        checkInt(v, 'syncNeighbours', 0, 1000);
        if (hub === 'auto' && v > 0) throw usage("syncNeighbours needs a fixed hub (hub 'auto' matches every pair)");
      });
      opt(ringMaxVertices, (v) => {
        checkInt(v, 'ringMaxVertices', 0, 100000000);
        if (hub === 'auto' || syncNeighbours === 0) throw usage("ringMaxVertices needs the ring's matches (a fixed hub and syncNeighbours > 0, the default 4)");
        if (v > 0 && v < 100) throw usage('ringMaxVertices must be 0 (the ring matched like the hub\'s pairs) or at least 100');
      });
      opt(syncRounds, (v) => {
        checkInt(v, 'syncRounds', 0, 20);
        if (hub !== 'auto' && syncNeighbours === 0) throw usage("syncRounds needs hub 'auto' (every pair matched) or syncNeighbours > 0 (the default)");
      });
      opt(iterations, (v) => checkInt(v, 'iterations', 0, 10000));
      opt(modes, (v) => checkInt(v, 'modes', 1, list.length - 1));
      opt(seed, (v) => checkInt(v, 'seed', 0, 2147483647));
      opt(concurrentMatches, (v) => checkInt(v, 'concurrentMatches', 0, 64));
      opt(maxVertices, (v) => {
        checkInt(v, 'maxVertices', 0, 100000000);
        if (v > 0 && v < 100) throw usage('maxVertices must be 0 (never simplify) or at least 100');
      });
      for (const [name, v] of Object.entries({ secondFeatureSet, refine }))
        opt(v, (x) => { if (typeof x !== 'boolean') throw usage(`${name} must be a boolean`); });
      checkProgress(onProgress);
      checkSignal(signal);
    } catch (e) {
      return Promise.reject(e);
    }
    if (parts !== undefined && parts !== null) {
      // part-based (thesis §4.4, core/include/meshmatch/ensemble/part_ensemble.h): one label array per mesh
      let labels, marks;
      try {
        if (!Array.isArray(parts) || parts.length !== list.length) throw usage(`parts must be one label array per mesh (${list.length})`);
        labels = parts.map((p, i) => {
          if (!(p instanceof Int32Array) && !Array.isArray(p)) throw usage(`parts[${i}] must be an Int32Array or an array of part types`);
          const a = Int32Array.from(p);
          for (const v of a) if (!(v >= 0 && v < 256)) throw usage(`parts[${i}] holds ${v}: part types are 0 … 255`);
          return a;
        });
        if (hub === 'auto') throw usage("hub 'auto' is not available with parts: give an index");
        const opt = (v, check) => { if (v !== undefined && v !== null) check(v); };
        opt(boundaryRounds, (v) => checkInt(v, 'boundaryRounds', 0, 1000));
        opt(partInit, (v) => { if (v !== 'matcher' && v !== 'rigid') throw usage("partInit must be 'matcher' or 'rigid'"); });
        opt(releaseBoundaries, (v) => { if (typeof v !== 'boolean') throw usage('releaseBoundaries must be a boolean'); });
        if (landmarks !== undefined && landmarks !== null) {
          if (!Array.isArray(landmarks) || landmarks.length !== list.length) throw usage(`landmarks must be one list per mesh (${list.length})`);
          marks = landmarks.map((l, i) => {
            if (!(l instanceof Int32Array) && !Array.isArray(l)) throw usage(`landmarks[${i}] must be an Int32Array or an array of vertex indices`);
            const a = Int32Array.from(l);
            for (const v of a) if (!Number.isInteger(v) || v < -1) throw usage(`landmarks[${i}] holds ${v}: a vertex index, or −1 for an absent landmark`);
            if (a.length !== (Array.isArray(landmarks[0]) || landmarks[0] instanceof Int32Array ? landmarks[0].length : -1))
              throw usage(`landmarks[${i}] has ${a.length} entries, landmarks[0] ${landmarks[0].length}: one entry per landmark on every mesh`);
            return a;
          });
        }
      } catch (e) {
        return Promise.reject(e);
      }
      // (syncNeighbours, ringMaxVertices, syncRounds: the hub's maps synchronized over the ring before each piece takes its own, as without parts)
      const options = { hub, syncRounds, syncNeighbours, ringMaxVertices, iterations, modes, seed, maxVertices, secondFeatureSet, refine, concurrentMatches, boundaryRounds, partInit,
        releaseBoundaries, landmarks: marks };
      return this.#call('ensembleParts', { ids: Int32Array.from(list), labels, options },
        [...labels.map((a) => a.buffer), ...(marks ? marks.map((a) => a.buffer) : [])], { onProgress, signal });
    }
    for (const [name, v] of Object.entries({ boundaryRounds, partInit, releaseBoundaries, landmarks }))
      if (v !== undefined && v !== null) return Promise.reject(usage(`${name} needs parts`));
    const options = { hub: hub === 'auto' ? -1 : hub, syncRounds, syncNeighbours, ringMaxVertices, iterations, modes, seed, maxVertices, secondFeatureSet, refine, concurrentMatches };
    return this.#call('ensemble', { ids: Int32Array.from(list), options }, [], { onProgress, signal });
  }

  /**
   * A part model kept in the engine for synthesize(): the JSON of a part-based ensemble's
   * `.model`, or a CLI `parts_model.json`. (ensemble() with parts keeps its own: `.spaceId`.)
   * @returns {Promise<{spaceId: number, inputs: number}>}
   */
  loadPartModel(json) {
    if (typeof json !== 'string') return Promise.reject(usage('the part model must be a JSON string'));
    return this.#call('loadPartModel', { json });
  }

  /**
   * A new assembly from a part-based shape space (thesis §4.4 "Synthesis", Eq. 4.16,
   * core/include/meshmatch/ensemble/part_synthesis.h). model: a part-based ensemble result or its
   * spaceId. layout: an input's index, or { input, parts, docks, replace, handles } as in
   * core/include/meshmatch/io/part_model_io.h. params: { [part]: [λ/σ, …] } over the layout's.
   * blend (default true): blend toward the docks' pair geometry near each seam (Fig. 4.6c).
   * @returns {Promise<Assembly>}
   */
  synthesize(model, layout, { params, iterations = 0, glb = false, blend = true, signal = undefined } = {}) {
    let spaceId, text;
    try {
      spaceId = typeof model === 'number' ? model : model?.spaceId;
      checkId(spaceId, 'part model id');
      let l = typeof layout === 'number' ? { input: layout } : layout;
      if (l === null || typeof l !== 'object') throw usage('layout must be an input index or a layout object');
      if (params !== undefined && params !== null) {
        if (typeof params !== 'object') throw usage('params must be an object of part → values');
        for (const [k, v] of Object.entries(params)) {
          if (!Array.isArray(v) && !ArrayBuffer.isView(v)) throw usage(`params[${k}] must be a list of numbers`);
          for (const x of v) if (!Number.isFinite(x)) throw usage(`params[${k}] holds a value that is not finite`);
        }
        l = { ...l, params: Object.fromEntries(Object.entries(params).map(([k, v]) => [k, Array.from(v)])) };
      }
      checkInt(iterations, 'iterations', 0, 10000);
      if (typeof glb !== 'boolean') throw usage('glb must be a boolean');
      if (typeof blend !== 'boolean') throw usage('blend must be a boolean');
      checkSignal(signal);
      text = JSON.stringify(l);
    } catch (e) {
      return Promise.reject(e);
    }
    return this.#call('synthesize', { spaceId, layout: text, iterations, glb, blend }, [], { signal });
  }

  /** Frees a part model kept by ensemble() with parts or loadPartModel(). */
  freePartModel(spaceId) {
    try { checkId(spaceId, 'part model id'); } catch (e) { return Promise.reject(e); }
    return this.#call('freePartModel', { spaceId }).then(() => undefined);
  }

  /** Frees a match made by match(). */
  freeMatch(matchId) {
    try { checkId(matchId, 'match id'); } catch (e) { return Promise.reject(e); }
    return this.#call('freeMatch', { matchId }).then(() => undefined);
  }

  /** The WebAssembly memory of the engine: its size (it only grows), the bytes in use, the ceiling. */
  memoryStats() {
    return this.#call('memoryStats', {});
  }

  /** Ends the worker at once; pending and later calls reject with kind 'cancelled'. */
  terminate() {
    this.#fail(new MeshmatchError('cancelled', 'the engine was terminated'));
    try {
      const r = this.#worker?.terminate();
      if (r && typeof r.catch === 'function') r.catch(() => {});
    } catch { /* already gone */ }
  }
}

const RELAXATIONS = ['glb', 'lin', 'sdp-r3', 'fastbqp', 'tight'];

// QapOptions → what the worker gets ({ relaxation, exact: 1|0|-1, kBest, timeLimit, seed }).
function qapOptions(options) {
  if (options === null || typeof options !== 'object') throw usage('options must be an object');
  const { relaxation = 'lin', exact = undefined, kBest = 1, timeLimit = 30, seed = 1, onProgress = undefined,
    signal = undefined } = options;
  if (!RELAXATIONS.includes(relaxation))
    throw usage(`relaxation must be one of ${RELAXATIONS.join(', ')}, got '${relaxation}'`);
  if (exact !== undefined && typeof exact !== 'boolean') throw usage('exact must be a boolean');
  checkInt(kBest, 'kBest', 1, 1000);
  checkNumber(timeLimit, 'timeLimit', Number.MIN_VALUE, 86400);
  checkInt(seed, 'seed', 0, Number.MAX_SAFE_INTEGER);
  checkProgress(onProgress);
  checkSignal(signal);
  return {
    options: { relaxation, exact: exact === undefined ? -1 : exact ? 1 : 0, kBest, timeLimit, seed },
    onProgress,
    signal,
  };
}

/**
 * Starts an engine worker.
 * @param {{threads?: 'auto'|boolean, baseUrl?: string|URL, cancellation?: 'auto'|'terminate', heapLimit?: number}} [opts]
 * @returns {Promise<Engine>}
 */
export async function createEngine(opts = {}) {
  const { threads = 'auto', cancellation = 'auto', heapLimit = 0 } = opts;
  if (!(Number.isSafeInteger(heapLimit) && heapLimit >= 0))
    throw new MeshmatchError('usage', `heapLimit must be a non-negative integer (bytes), got ${String(heapLimit)}`);
  if (threads !== 'auto' && threads !== true && threads !== false)
    throw new MeshmatchError('usage', `threads must be 'auto', true or false, got ${String(threads)}`);
  if (cancellation !== 'auto' && cancellation !== 'terminate')
    throw new MeshmatchError('usage', `cancellation must be 'auto' or 'terminate', got ${String(cancellation)}`);
  // A relative baseUrl is relative to the page (browser) / to this module (Node).
  const base = !isNode && typeof location !== 'undefined' ? location.href : import.meta.url;
  const baseUrl = opts.baseUrl === undefined ? new URL('.', import.meta.url) : new URL(String(opts.baseUrl), base);
  if (!baseUrl.href.endsWith('/')) baseUrl.href += '/';
  let threaded;
  // 'auto': in a browser the threaded build needs a cross-origin isolated page; in Node
  // (SharedArrayBuffer and worker threads always there) it is taken on two or more cores:
  // 5k pair 7.4 s against 10.4–11.2 s single-threaded (bench/match_wasm_bench.mjs --quick, 2 cores, 17 Dec 21:45).
  if (threads === 'auto') threaded = isNode ? await nodeCores() >= 2 && typeof SharedArrayBuffer === 'function'
                                            : globalThis.crossOriginIsolated === true;
  else threaded = threads;
  if (threaded && !isNode && globalThis.crossOriginIsolated !== true)
    throw new MeshmatchError('unsupported',
      'the threaded engine needs a cross-origin isolated page (COOP: same-origin, COEP: require-corp)');
  if (threaded && typeof SharedArrayBuffer === 'undefined')
    throw new MeshmatchError('unsupported', 'the threaded engine needs SharedArrayBuffer');

  const shared = cancellation === 'auto';
  try {
    return await startEngine(baseUrl, threaded, shared, heapLimit);
  } catch (e) {
    // 'auto' picked the threaded build: if it cannot start here, use the fallback.
    if (threads === 'auto' && threaded) return startEngine(baseUrl, false, shared, heapLimit);
    throw e;
  }
}

async function nodeCores() {
  const os = await import('node:os');
  return typeof os.availableParallelism === 'function' ? os.availableParallelism() : os.cpus().length;
}

/** @deprecated The same function as createEngine, under its old name: use createEngine. */
export const createMatcher = createEngine;

// SharedArrayBuffer can be posted to a worker in Node and in cross-origin isolated pages.
function sharedFlag() {
  if (typeof SharedArrayBuffer === 'undefined' || typeof Atomics === 'undefined') return null;
  if (!isNode && globalThis.crossOriginIsolated !== true) return null;
  try {
    return new Int32Array(new SharedArrayBuffer(4));
  } catch {
    return null;
  }
}

async function startEngine(baseUrl, threaded, shared, heapLimit) {
  const flag = shared ? sharedFlag() : null;
  const worker = await startWorker(baseUrl, threaded, flag, heapLimit);
  return new Engine(worker, isNode, threaded, baseUrl, flag, heapLimit);
}

async function startWorker(baseUrl, threaded, flag, heapLimit = 0) {
  const workerUrl = new URL('worker.mjs', baseUrl);
  let worker;
  try {
    if (isNode) {
      const { Worker } = await import('node:worker_threads');
      worker = new Worker(workerUrl, { execArgv: workerExecArgv(process.execArgv) });
    } else {
      worker = new Worker(workerUrl, { type: 'module', name: 'meshmatch-engine' });
    }
  } catch (e) {
    throw new MeshmatchError('internal', `cannot start the engine worker ${workerUrl.href}: ${e?.message ?? e}`);
  }

  // Handshake: the worker loads the wasm build, then answers { type: 'ready' }.
  await new Promise((resolve, reject) => {
    const done = (ok, value) => {
      if (isNode) {
        worker.off('message', onMsg);
        worker.off('error', onErr);
        worker.off('exit', onExit);
      } else {
        worker.onmessage = null;
        worker.onerror = null;
      }
      if (ok) resolve(value);
      else {
        try { worker.terminate(); } catch { /* ignore */ }
        reject(value);
      }
    };
    const onMsg = (msg) => {
      if (msg?.type === 'ready') done(true);
      else if (msg?.type === 'init-error') done(false, new MeshmatchError(msg.kind, msg.message));
    };
    const onErr = (e) => done(false, new MeshmatchError('internal',
      `the engine worker failed to start (${workerUrl.href}): ${e?.message ?? 'script error'}`));
    const onExit = (code) => done(false, new MeshmatchError('internal', `the engine worker exited during start (code ${code})`));
    if (isNode) {
      worker.on('message', onMsg);
      worker.on('error', onErr);
      worker.on('exit', onExit);
    } else {
      worker.onmessage = (e) => onMsg(e.data);
      worker.onerror = (e) => { e.preventDefault?.(); onErr(e); };
    }
    worker.postMessage({ type: 'init', threaded, baseUrl: baseUrl.href, cancelFlag: flag ? flag.buffer : null, heapLimit });
  });
  return worker;
}
