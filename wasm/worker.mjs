// meshmatch — the engine worker. Runs as a module Web Worker (browser) or a
// worker_threads Worker (Node 20); started by createEngine() in meshmatch.mjs.
//
// Protocol (structured-clone messages):
//   page -> worker  { type: 'init', threaded, baseUrl, cancelFlag }   once, first
//        cancelFlag: a SharedArrayBuffer (Int32Array of 1) or null: the page stores the id
//        of the call to cancel into it; the engine's progress callbacks poll it
//   worker -> page  { type: 'ready' } | { type: 'init-error', kind, message }
//   page -> worker  { id, op, args }
//        op: loadMesh | geometry | spectrum | freeMesh | distance | landmarks | bounds |
//            boundPairs | align | qap | shapeQap | match | rematch | freeMatch | ensemble |
//            ensembleParts | loadPartModel | synthesize | freePartModel | memoryStats | reserveIds
//        args.progress: post progress messages; args.cancellable: poll the cancel flag
//   worker -> page  { id, type: 'progress', value }
//        spectrum, landmarks: value = fraction done in [0, 1];
//        align: value = { iteration, energy } after each iteration (0 = initial solve);
//        qap, shapeQap: value = { phase, iteration, nodes, lowerBound, upperBound, seconds };
//        match, rematch: value = { stage, fraction }, stage in pipeline order: prepare, features,
//        qap, pmf, align, refine (rematch: pmf, align, refine)
//   worker -> page  { id, ok: true, result } | { id, ok: false, kind, message }
// Calls are executed one at a time, in order (meshmatch.mjs also sends them one at a time).
// Typed arrays in results are transferred. The Embind module and everything it returns stay
// in here.

const isNode = typeof process === 'object' && process !== null && typeof process.versions?.node === 'string';

let post;          // (message, transferList) => void
let engine = null; // the Emscripten module, once loaded
let broken = null; // message of a fatal failure (wasm trap / abort): later calls fail fast
let queue = Promise.resolve();
let cancelFlag = null;  // Int32Array over a SharedArrayBuffer, or null
let currentId = 0;      // the call running now

// The page asked to cancel the running call (polled from the engine's progress callbacks).
function cancelRequested() {
  return cancelFlag !== null && currentId !== 0 && Atomics.load(cancelFlag, 0) === currentId;
}

function errorFields(e) {
  if (e && typeof e === 'object' && typeof e.kind === 'string') return { kind: e.kind, message: String(e.message) };
  return { kind: 'internal', message: `internal error: ${e?.message ?? String(e)}` };
}

function fail(kind, message) {
  const e = new Error(message);
  e.kind = kind;
  return e;
}

// C++ results are { ok: true, ... } or { ok: false, kind, message }.
function unwrap(r) {
  if (!r || r.ok !== true) throw fail(r?.kind ?? 'internal', r?.message ?? 'engine returned no result');
  delete r.ok;
  return r;
}

async function loadEngine(threaded, baseUrl) {
  const dir = new URL(threaded ? 'mt/' : 'st/', baseUrl);
  const onAbort = (what) => { broken = `the WebAssembly engine aborted: ${what}`; };
  if (isNode) {
    const [{ createRequire }, fs, { fileURLToPath }, os] = await Promise.all([
      import('node:module'), import('node:fs'), import('node:url'), import('node:os')]);
    if (dir.protocol !== 'file:') throw fail('usage', `in Node, baseUrl must be a file: URL, got ${dir.href}`);
    const jsPath = fileURLToPath(new URL('meshmatch_engine_node.cjs', dir));
    const wasmPath = fileURLToPath(new URL('meshmatch_engine_node.wasm', dir));
    let factory, wasmBinary;
    try {
      factory = createRequire(import.meta.url)(jsPath);
      // Node 20's global fetch cannot load file paths: hand the bytes over ourselves.
      wasmBinary = fs.readFileSync(wasmPath);
    } catch (e) {
      throw fail('io', `cannot load the ${threaded ? 'threaded' : 'single-threaded'} engine from ${dir.href}: ${e.message}`);
    }
    const cores = typeof os.availableParallelism === 'function' ? os.availableParallelism() : os.cpus().length;
    const poolSize = Math.max(1, Math.min(4, cores));
    return configure(await factory({ wasmBinary, pthreadPoolSize: poolSize, onAbort }), threaded, poolSize);
  }
  let mod;
  try {
    mod = await import(new URL('meshmatch_engine.mjs', dir).href);
  } catch (e) {
    throw fail('io', `cannot load the ${threaded ? 'threaded' : 'single-threaded'} engine from ${dir.href}: ${e?.message ?? e}`);
  }
  const cores = globalThis.navigator?.hardwareConcurrency || 4;
  const poolSize = Math.max(1, Math.min(4, cores));
  return configure(await mod.default({ pthreadPoolSize: poolSize, onAbort }), threaded, poolSize);
}

// core's parallel loops may use at most the pre-started pthreads (see bindings.cpp).
function configure(module, threaded, poolSize) {
  unwrap(module.setMaxThreads(threaded ? poolSize : 1));
  return module;
}

// A progress callback for C++: throttled messages, and false once the page cancelled the
// call (C++ then throws Error Cancelled); never lets a JS exception unwind through C++ frames.
// undefined when the call wants neither progress nor cancellation.
function fractionProgress(id, args) {
  if (!args.progress && !args.cancellable) return undefined;
  let last = -1;
  return (f) => {
    if (cancelRequested()) return false;
    if (!args.progress) return true;
    try {
      if (f - last >= 0.005 || f === 1) {
        last = f;
        post({ id, type: 'progress', value: f });
      }
    } catch { /* ignore */ }
    return true;
  };
}

// The same for callbacks whose arguments become the message value via `value(...)`
// (null: a poll only, nothing is posted).
function hook(id, args, value) {
  if (!args.progress && !args.cancellable) return undefined;
  return (...a) => {
    if (cancelRequested()) return false;
    if (!args.progress) return true;
    try {
      const v = value(...a);
      if (v !== null) post({ id, type: 'progress', value: v });
    } catch { /* ignore */ }
    return true;
  };
}

const qapBuffers = (r) => [
  r.permutation.buffer, ...r.kBest.map((s) => s.permutation.buffer),
  ...Object.values(r.history).map((a) => a.buffer),
  ...(r.sourcePoints ? [r.sourcePoints.buffer, r.targetPoints.buffer] : []),
];
const ensembleBuffers = (r) => [
  r.mean.buffer, r.faces.buffer, ...r.modeVectors.map((v) => v.buffer), r.sigma.buffer, r.coefficients.buffer,
  r.compactness.buffer, r.generalization.buffer, r.specificity.buffer, r.initial.compactness.buffer,
  r.initial.generalization.buffer, r.initial.specificity.buffer, r.energy.buffer, ...r.maps.map((m) => m.buffer), r.glb.buffer,
];
const partEnsembleBuffers = (r) => {
  r.layouts = r.layouts.map((l) => JSON.parse(l));
  return [
    ...r.types.flatMap((t) => [t.shapes.buffer, t.sigma.buffer, t.coefficients.buffer, t.compactness.buffer, t.generalization.buffer,
      t.specificity.buffer, t.initial.compactness.buffer, t.initial.generalization.buffer, t.initial.specificity.buffer,
      t.rigidInitialized.buffer, t.energy.buffer]),
    ...r.docks.map((d) => d.shapes.buffer), ...r.labels.map((a) => a.buffer), ...r.labelsInitial.map((a) => a.buffer),
    ...r.maps.map((a) => a.buffer), r.relabeled.buffer,
  ];
};
const matchBuffers = (r) => [
  r.sourceToTarget.buffer, r.targetToSource.buffer, r.sourceFeatures.buffer, r.targetFeatures.buffer,
  r.sparse.buffer, r.dense.buffer, ...r.solutions.map((s) => s.permutation.buffer),
  r.distortion.buffer, r.orientation.buffer, r.curvature.buffer, r.finalDistortion.buffer, r.finalCurvature.buffer, r.finalDistortionBack.buffer, r.finalCurvatureBack.buffer, r.finalCycle.buffer,
  r.finalOrientation.buffer, r.earlyCycle.buffer, r.earlyOrientation.buffer,
  ...Object.values(r.qap.history).map((a) => a.buffer),
  r.sourceToTargetPoints.faces.buffer, r.sourceToTargetPoints.barycentric.buffer,
  r.targetToSourcePoints.faces.buffer, r.targetToSourcePoints.barycentric.buffer,
];

function qapText(args) {
  if (typeof args.text === 'string') return args.text;
  // QAPLIB files are ASCII; anything else fails to parse (kind parse) in C++.
  return new TextDecoder('utf-8', { fatal: false }).decode(args.bytes);
}

function run(op, args, id) {
  switch (op) {
    case 'loadMesh': {
      const r = unwrap(engine.loadMesh(args.bytes, args.format, args.weld, args.forcedId ?? 0));
      return { result: { id: r.id, report: r.report }, transfer: [] };
    }
    case 'geometry': {
      const r = unwrap(engine.geometry(args.id));
      return { result: r, transfer: [r.positions.buffer, r.indices.buffer] };
    }
    case 'spectrum': {
      const progress = fractionProgress(id, args);
      const r = unwrap(engine.spectrum(args.id, args.k, args.vectors, args.laplacian ?? 'intrinsic', progress));
      if (args.progress) post({ id, type: 'progress', value: 1 });
      const transfer = [r.eigenvalues.buffer];
      if (r.eigenvectors) transfer.push(r.eigenvectors.buffer);
      return { result: r, transfer };
    }
    case 'distance': {
      const r = unwrap(engine.distance(args.id, args.source, args.method, args.timeScale, args.laplacian ?? 'intrinsic'));
      return { result: r, transfer: [r.distances.buffer] };
    }
    case 'landmarks': {
      const progress = fractionProgress(id, args);
      const r = unwrap(engine.landmarks(args.id, args.count, args.method, args.seed, args.landmarks ?? null,
        args.timeScale, args.threads, args.laplacian ?? 'intrinsic', progress));
      return { result: r, transfer: [r.landmarks.buffer] };
    }
    case 'bounds': {
      const r = unwrap(engine.bounds(args.id, args.from));
      return { result: r, transfer: [r.lower.buffer, r.upper.buffer, r.lowerLandmark.buffer, r.upperLandmark.buffer] };
    }
    case 'boundPairs': {
      const r = unwrap(engine.boundPairs(args.id, args.pairs));
      return { result: r, transfer: [r.lower.buffer, r.upper.buffer] };
    }
    case 'align': {
      const progress = hook(id, args, (iteration, energy) => ({ iteration, energy }));
      const r = unwrap(engine.align(args.sourceId, args.targetId, args.options, progress));
      return {
        result: r,
        transfer: [r.sourceToTarget.buffer, r.targetToSource.buffer, r.energy.buffer, r.F.buffer],
      };
    }
    case 'freeMesh':
      unwrap(engine.freeMesh(args.id));
      return { result: undefined, transfer: [] };
    case 'qap': {
      const progress = hook(id, args, (e) => e);
      const r = unwrap(engine.qap(qapText(args), args.options, progress));
      return { result: r, transfer: qapBuffers(r) };
    }
    case 'shapeQap': {
      const progress = hook(id, args, (e) => e);
      const r = unwrap(engine.shapeQap(args.sourceId, args.targetId, args.points, args.options, progress));
      return { result: r, transfer: qapBuffers(r) };
    }
    case 'match': {
      const progress = hook(id, args, (stage, fraction) => (stage === null ? null : { stage, fraction }));
      const r = unwrap(engine.match(args.sourceId, args.targetId, args.options, progress));
      if (cancelRequested()) {  // finished before it noticed: the caller no longer wants it
        engine.freeMatch(r.id);
        throw fail('cancelled', 'matching cancelled');
      }
      return { result: r, transfer: matchBuffers(r) };
    }
    case 'rematch': {
      const progress = hook(id, args, (stage, fraction) => (stage === null ? null : { stage, fraction }));
      const r = unwrap(engine.rematch(args.matchId, args.solution, args.added, args.removed, progress));
      return { result: r, transfer: matchBuffers(r) };
    }
    case 'ensemble': {
      const progress = hook(id, args, (stage, fraction) => ({ stage, fraction }));
      const r = unwrap(engine.ensemble(args.ids, args.options, progress));
      if (cancelRequested()) throw fail('cancelled', 'ensemble cancelled');
      return { result: r, transfer: ensembleBuffers(r) };
    }
    case 'ensembleParts': {
      const progress = hook(id, args, (stage, fraction) => ({ stage, fraction }));
      const r = unwrap(engine.ensembleParts(args.ids, args.labels, args.options, progress));
      if (cancelRequested()) throw fail('cancelled', 'ensemble cancelled');
      return { result: r, transfer: partEnsembleBuffers(r) };
    }
    case 'loadPartModel':
      return { result: unwrap(engine.loadPartModel(args.json)), transfer: [] };
    case 'synthesize': {
      const r = unwrap(engine.synthesize(args.spaceId, args.layout, args.iterations, args.glb, args.blend));
      r.layout = JSON.parse(r.layout);
      return { result: r, transfer: [r.positions.buffer, r.indices.buffer, r.faceType.buffer, r.facePart.buffer, ...(r.glb ? [r.glb.buffer] : [])] };
    }
    case 'freePartModel':
      unwrap(engine.freePartModel(args.spaceId));
      return { result: undefined, transfer: [] };
    case 'freeMatch':
      unwrap(engine.freeMatch(args.matchId));
      return { result: undefined, transfer: [] };
    case 'memoryStats':
    {
      const h = engine.heapStats();
      return { result: { wasmHeapBytes: h.size, wasmHeapInUseBytes: h.inUse, wasmHeapLimitBytes: h.limit }, transfer: [] };
    }
    case 'reserveIds':
      unwrap(engine.reserveIds(args.mesh, args.match));
      return { result: undefined, transfer: [] };
    default:
      throw fail('usage', `unknown engine operation '${op}'`);
  }
}

function handle(msg) {
  if (msg?.type === 'init') {
    queue = queue.then(async () => {
      try {
        cancelFlag = msg.cancelFlag ? new Int32Array(msg.cancelFlag) : null;
        engine = await loadEngine(msg.threaded, msg.baseUrl);
        if (msg.heapLimit) unwrap(engine.setHeapLimit(msg.heapLimit));
        post({ type: 'ready' });
      } catch (e) {
        post({ type: 'init-error', ...errorFields(e) });
      }
    });
    return;
  }
  const { id, op, args } = msg ?? {};
  queue = queue.then(() => {
    try {
      if (broken) throw fail('internal', `${broken} (create a new engine)`);
      if (!engine) throw fail('internal', 'the engine is not loaded');
      currentId = id;
      if (args?.cancellable && cancelRequested()) throw fail('cancelled', `${op} cancelled`);
      const { result, transfer } = run(op, args ?? {}, id);
      currentId = 0;
      post({ id, ok: true, result }, transfer);
    } catch (e) {
      currentId = 0;
      const f = errorFields(e);
      // A JS-level exception out of the wasm instance (RuntimeError: a trap, an abort) leaves
      // the C++ heap in an unknown state: refuse further work.
      if (!(e && typeof e.kind === 'string')) broken = broken ?? `the WebAssembly engine failed: ${e?.message ?? e}`;
      post({ id, ok: false, ...f });
    }
  });
}

if (isNode) {
  const { parentPort } = await import('node:worker_threads');
  post = (m, t = []) => parentPort.postMessage(m, t);
  parentPort.on('message', handle);
} else {
  post = (m, t = []) => self.postMessage(m, t);
  self.onmessage = (e) => handle(e.data);
}
