// meshmatch — public JS API of the WebAssembly engine (browser and Node 20).
//
// Every engine call runs inside a worker (a module Web Worker in the browser, a
// worker_threads Worker in Node) that owns the WebAssembly instance; this module only
// posts messages to it. Results arrive as transferred typed arrays, failures as rejected
// promises carrying a MeshmatchError whose kind matches the CLI's error kinds.
//
//   import { createEngine } from './meshmatch.mjs';
//   const engine = await createEngine();
//   const { id, report } = await engine.loadMesh(bytes, 'off');
//   const { eigenvalues, eigenvectors } = await engine.spectrum(id, { k: 100 });
//   const { distances } = await engine.distance(id, { source: 0, method: 'exact' });
//   await engine.landmarks(id, { count: 64 });
//   const { lower, upper } = await engine.bounds(id, { from: 0 });
//   const { sourceToTarget } = await engine.align(id, id2, { constraints: Int32Array.of(0, 0, 9, 9) });
//   engine.terminate();
//
// Types: meshmatch.d.ts next to this file.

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

const FORMATS = ['off', 'ply', 'obj', 'gltf', 'glb'];

/** 'off' | 'ply' | 'obj' | 'gltf' | 'glb' from a format name ("GLB") or a file name / path / URL ("a/b.Off"). */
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
    `unsupported mesh format '${String(nameOrPath)}' (expected .off, .ply, .obj, .gltf or .glb)`,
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

class Engine {
  #worker;
  #node;
  #pending = new Map();  // call id -> { resolve, reject, onProgress }
  #nextId = 1;
  #dead = null;  // MeshmatchError once terminated / crashed

  constructor(worker, node, threaded) {
    this.#worker = worker;
    this.#node = node;
    /** Whether this engine runs the pthreads build. */
    Object.defineProperty(this, 'threaded', { value: threaded, enumerable: true });
    this.#attach();
  }

  // The engine is constructed by createEngine once the worker reported ready.
  #attach() {
    const onMessage = (msg) => this.#onMessage(msg);
    const onError = (err) => this.#fail(new MeshmatchError('internal', `engine worker failed: ${err?.message ?? err}`));
    if (this.#node) {
      this.#worker.on('message', onMessage);
      this.#worker.on('error', onError);
      this.#worker.on('exit', (code) => this.#fail(new MeshmatchError('internal', `engine worker exited (code ${code})`)));
      this.#worker.unref();  // an idle engine does not keep Node alive
    } else {
      this.#worker.onmessage = (e) => onMessage(e.data);
      this.#worker.onerror = (e) => { e.preventDefault?.(); onError(e); };
      this.#worker.onmessageerror = () => onError(new Error('a message could not be deserialized'));
    }
  }

  #onMessage(msg) {
    const p = this.#pending.get(msg.id);
    if (!p) return;
    if (msg.type === 'progress') {
      if (p.onProgress) {
        try { p.onProgress(msg.value); } catch (e) { queueMicrotask(() => { throw e; }); }
      }
      return;
    }
    this.#pending.delete(msg.id);
    this.#refresh();
    if (msg.ok) p.resolve(msg.result);
    else p.reject(new MeshmatchError(msg.kind, msg.message));
  }

  #refresh() {
    if (!this.#node || this.#dead) return;
    if (this.#pending.size > 0) this.#worker.ref(); else this.#worker.unref();
  }

  #fail(error) {
    if (this.#dead) return;
    this.#dead = error;
    const pending = [...this.#pending.values()];
    this.#pending.clear();
    for (const p of pending) p.reject(error);
  }

  #call(op, args, transfer = [], onProgress = undefined) {
    if (this.#dead) return Promise.reject(new MeshmatchError(this.#dead.kind, this.#dead.message));
    return new Promise((resolve, reject) => {
      const id = this.#nextId++;
      this.#pending.set(id, { resolve, reject, onProgress });
      this.#refresh();
      try {
        this.#worker.postMessage({ id, op, args }, transfer);
      } catch (e) {
        this.#pending.delete(id);
        this.#refresh();
        reject(new MeshmatchError('internal', `cannot post to the engine worker: ${e?.message ?? e}`));
      }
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
    return this.#call('loadMesh', { bytes: copy, format: fmt, weld }, [copy.buffer]);
  }

  /** @returns {Promise<{positions: Float32Array, indices: Uint32Array}>} */
  geometry(id) {
    if (!Number.isInteger(id)) return Promise.reject(new MeshmatchError('usage', `mesh id must be an integer, got ${id}`));
    return this.#call('geometry', { id });
  }

  /**
   * The k smallest Laplace–Beltrami eigenpairs (C φ = λ W φ, φᵀWφ = I).
   * @returns {Promise<{eigenvalues: Float64Array, eigenvectors: Float64Array|null, n: number, k: number, components: number, seconds: number}>}
   */
  spectrum(id, { k = 100, vectors = true, onProgress = undefined } = {}) {
    if (!Number.isInteger(id)) return Promise.reject(new MeshmatchError('usage', `mesh id must be an integer, got ${id}`));
    if (!Number.isInteger(k) || k < 1 || k > 100000)
      return Promise.reject(new MeshmatchError('usage', `k must be an integer in [1, 100000], got ${k}`));
    if (onProgress !== undefined && typeof onProgress !== 'function')
      return Promise.reject(new MeshmatchError('usage', 'onProgress must be a function'));
    return this.#call('spectrum', { id, k, vectors: !!vectors, progress: !!onProgress }, [], onProgress);
  }

  /**
   * Geodesic distances from one vertex to every vertex (thesis ch. 3): the heat method or
   * exact polyhedral geodesics. The solver (heat: its factorizations) is cached per mesh,
   * method and time scale.
   * @returns {Promise<{distances: Float64Array, seconds: number, setupSeconds: number}>}
   */
  distance(id, { source, method = 'heat', timeScale = 1 } = {}) {
    try {
      checkId(id);
      checkInt(source, 'source', 0, 2147483647);
      checkMethod(method);
      checkNumber(timeScale, 'timeScale', Number.MIN_VALUE, Number.MAX_VALUE);
    } catch (e) {
      return Promise.reject(e);
    }
    return this.#call('distance', { id, source, method, timeScale });
  }

  /**
   * Landmarks by farthest-point sampling (or the given ones) and their distance fields; keeps
   * the resulting geodesic bounds on the mesh for bounds() and boundPairs().
   * @returns {Promise<{landmarks: Int32Array, method: string, seconds: number, setupSeconds: number}>}
   */
  landmarks(id, { count = 64, method = 'heat', seed = 0, landmarks = undefined, timeScale = 1, threads = 0,
    onProgress = undefined } = {}) {
    let given = null;
    try {
      checkId(id);
      checkMethod(method);
      checkInt(seed, 'seed', 0, Number.MAX_SAFE_INTEGER);
      checkNumber(timeScale, 'timeScale', Number.MIN_VALUE, Number.MAX_VALUE);
      checkInt(threads, 'threads', 0, 256);
      checkProgress(onProgress);
      if (landmarks !== undefined && landmarks !== null) {
        given = int32Copy(landmarks, 'landmarks');
        if (given.length === 0) throw usage('landmarks must not be empty');
      } else {
        checkInt(count, 'count', 1, 100000);
      }
    } catch (e) {
      return Promise.reject(e);
    }
    const args = { id, count: given ? given.length : count, method, seed, landmarks: given, timeScale, threads,
      progress: !!onProgress };
    return this.#call('landmarks', args, given ? [given.buffer] : [], onProgress);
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
    embedding = 'green', hks = false, labelsSource = undefined, labelsTarget = undefined, seed = 0,
    onProgress = undefined } = {}) {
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
      checkProgress(onProgress);
      const c = constraints === undefined || constraints === null ? new Int32Array(0) : int32Copy(constraints, 'constraints');
      if (c.length % 2 !== 0) throw usage('constraints must hold (source, target) vertex pairs');
      const none = (x) => x === undefined || x === null;
      if (none(labelsSource) !== none(labelsTarget)) throw usage('labelsSource and labelsTarget go together');
      const ls = none(labelsSource) ? null : int32Copy(labelsSource, 'labelsSource');
      const lt = none(labelsTarget) ? null : int32Copy(labelsTarget, 'labelsTarget');
      if (c.length === 0 && !ls && !hks) throw usage('give constraints, labelsSource/labelsTarget or hks');
      options = { constraints: c, k, iterations, samples, alpha, embedding, hks, seed, labelsSource: ls, labelsTarget: lt };
      transfer.push(c.buffer);
      if (ls) transfer.push(ls.buffer, lt.buffer);
    } catch (e) {
      return Promise.reject(e);
    }
    return this.#call('align', { sourceId, targetId, options, progress: !!onProgress }, transfer, onProgress);
  }

  /** Frees a mesh loaded by loadMesh. */
  freeMesh(id) {
    if (!Number.isInteger(id)) return Promise.reject(new MeshmatchError('usage', `mesh id must be an integer, got ${id}`));
    return this.#call('freeMesh', { id }).then(() => undefined);
  }

  /** Ends the worker at once; pending and later calls reject with kind 'cancelled'. */
  terminate() {
    this.#fail(new MeshmatchError('cancelled', 'the engine was terminated'));
    try {
      const r = this.#worker.terminate();
      if (r && typeof r.catch === 'function') r.catch(() => {});
    } catch { /* already gone */ }
  }
}

/**
 * Starts an engine worker.
 * @param {{threads?: 'auto'|boolean, baseUrl?: string|URL}} [opts]
 * @returns {Promise<Engine>}
 */
export async function createEngine(opts = {}) {
  const { threads = 'auto' } = opts;
  if (threads !== 'auto' && threads !== true && threads !== false)
    throw new MeshmatchError('usage', `threads must be 'auto', true or false, got ${String(threads)}`);
  // A relative baseUrl is relative to the page (browser) / to this module (Node).
  const base = !isNode && typeof location !== 'undefined' ? location.href : import.meta.url;
  const baseUrl = opts.baseUrl === undefined ? new URL('.', import.meta.url) : new URL(String(opts.baseUrl), base);
  if (!baseUrl.href.endsWith('/')) baseUrl.href += '/';
  let threaded;
  if (threads === 'auto') threaded = !isNode && globalThis.crossOriginIsolated === true;
  else threaded = threads;
  if (threaded && !isNode && globalThis.crossOriginIsolated !== true)
    throw new MeshmatchError('unsupported',
      'the threaded engine needs a cross-origin isolated page (COOP: same-origin, COEP: require-corp)');
  if (threaded && typeof SharedArrayBuffer === 'undefined')
    throw new MeshmatchError('unsupported', 'the threaded engine needs SharedArrayBuffer');

  try {
    return await startEngine(baseUrl, threaded);
  } catch (e) {
    // 'auto' picked the threaded build: if it cannot start here, use the fallback.
    if (threads === 'auto' && threaded) return startEngine(baseUrl, false);
    throw e;
  }
}

async function startEngine(baseUrl, threaded) {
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
    worker.postMessage({ type: 'init', threaded, baseUrl: baseUrl.href });
  });

  return new Engine(worker, isNode, threaded);
}
