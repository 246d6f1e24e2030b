#!/usr/bin/env node
// meshmatch — geodesic benchmark: native vs WebAssembly (Node, st and mt builds), thesis ch. 3.
//
//   node bench/geodesic_wasm_bench.mjs [--repeats 1] [--builds st,mt] [--quick] [--data DIR]
//
// On TOSCA cat0 (27 894 vertices, DIR/tosca_hires/cat0.off, DIR = ../shared/data): the heat
// method's factorization, one heat field after it, a batch of 32 heat fields on 1 thread and
// (mt build) 2 threads, one exact field (and, mt, a batch of 8 on 2 threads), and landmark
// bound queries per second with 128 landmarks (random vertex pairs, and pairs within a
// 1000-vertex set). The same sources and query sets as the native benchmark binary
// build/native/bench/meshmatch_bench_geodesic --timings-only, whose printed figures are the
// native column. Everything is timed inside C++ on both sides (engine results' seconds /
// setupSeconds), so the worker round trip and result transfer are excluded (the mean call
// wall time of one heat field is printed too). Runs interleave (native, st, mt, native, …) and
// each figure is the best of --repeats. --quick: 2 exact fields instead of 8, as the native
// --quick.
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { argParser, root } from './cli_args.mjs';

const { args, opt, flag } = argParser();
const repeats = Number(opt('--repeats', '1'));
const builds = opt('--builds', 'st,mt').split(',').filter(Boolean);
const data = path.resolve(opt('--data', path.join(root, '..', 'shared', 'data')));
const quick = flag('--quick');
const mesh = path.join(data, 'tosca_hires', 'cat0.off');
const nativeBench = path.join(root, 'build', 'native', 'bench', 'meshmatch_bench_geodesic');
const dist = path.join(root, 'dist', 'meshmatch', 'meshmatch.mjs');
for (const [what, p] of [['mesh', mesh], ['native benchmark', nativeBench], ['dist/meshmatch', dist]]) {
  if (!fs.existsSync(p)) {
    console.error(`geodesic_wasm_bench: ${what} not found: ${p}`);
    process.exit(1);
  }
}

const { createEngine } = await import(dist);
const bytes = fs.readFileSync(mesh);
console.log(`mesh ${path.relative(root, mesh)}  best of ${repeats}${quick ? '  (quick)' : ''}`);
console.log(`node ${process.version}, ${os.cpus()[0]?.model ?? 'cpu'} x${os.cpus().length}`);

// ------------------------------------------------------------------ native
function runNative() {
  const a = ['--timings-only', '--data', data];
  if (quick) a.push('--quick');
  const out = execFileSync(nativeBench, a, { encoding: 'utf8', cwd: root, maxBuffer: 1 << 24 });
  const num = '([0-9.eE+-]+)';
  const heat = new RegExp(`heat: factorization ${num} s, one field ${num} ms; batch of (\\d+): 1 thread ${num} s, 2 threads ${num} s`).exec(out);
  const exact = new RegExp(`exact: one field ${num} s; batch of (\\d+): 1 thread ${num} s, 2 threads ${num} s`).exec(out);
  const bounds = new RegExp(`random pairs over the mesh ${num} queries/s; pairs within a 1000-point set ${num} queries/s`).exec(out);
  if (!heat || !exact || !bounds) throw new Error(`cannot parse the native benchmark's output:\n${out}`);
  return {
    heatFactor: Number(heat[1]), heatField: Number(heat[2]) / 1000, heatBatch1: Number(heat[4]), heatBatch2: Number(heat[5]),
    exactField: Number(exact[1]), exactBatch2: Number(exact[4]),
    boundsRandom: Number(bounds[1]), boundsSet: Number(bounds[2]),
  };
}

// ------------------------------------------------------------------ wasm
const N = 27894;
const SOURCES = Array.from({ length: 32 }, (_, i) => (i * 877) % N); // as the native benchmark
const EXACT = SOURCES.slice(0, quick ? 2 : 8);
const Q = 1 << 22;
// Random pairs (xorshift; the native one uses mt19937: same distribution), and pairs within the
// first 1000 vertices exactly as the native benchmark.
const randomPairs = new Int32Array(2 * Q);
{
  let x = 12345;
  for (let i = 0; i < 2 * Q; ++i) {
    x ^= x << 13; x >>>= 0; x ^= x >>> 17; x ^= x << 5; x >>>= 0;
    randomPairs[i] = x % N;
  }
}
const setPairs = new Int32Array(2 * Q);
for (let i = 0; i < Q; ++i) { setPairs[2 * i] = i % 1000; setPairs[2 * i + 1] = (i * 7) % 1000; }

async function runWasm(engine, threaded) {
  const r = {};
  const { id, report } = await engine.loadMesh(bytes, 'off');
  if (report.vertices !== N) throw new Error(`expected ${N} vertices, got ${report.vertices}`);
  // Heat: the first field builds the solver (its factorizations); then 32 single fields.
  // WebAssembly code starts in V8's baseline compiler and is optimized once hot, so every
  // measured call is preceded by a warm-up of the same code: here a solver for another time
  // scale (a new factorization of the same pattern). The cold figure is printed separately.
  r.heatFactorCold = (await engine.distance(id, { source: SOURCES[0], timeScale: 1.5 })).setupSeconds;
  const first = await engine.distance(id, { source: SOURCES[0] });
  r.heatFactor = first.setupSeconds;
  let sum = 0, wall = 0;
  for (const s of SOURCES) {
    const t0 = performance.now();
    sum += (await engine.distance(id, { source: s })).seconds;
    wall += performance.now() - t0;
  }
  r.heatField = sum / SOURCES.length;
  r.heatFieldWall = wall / 1000 / SOURCES.length;
  // Batches: the fields of given landmarks are computed by core's parallel loop.
  r.heatBatch1 = (await engine.landmarks(id, { landmarks: SOURCES, threads: 1 })).seconds;
  if (threaded) r.heatBatch2 = (await engine.landmarks(id, { landmarks: SOURCES, threads: 2 })).seconds;
  // Exact fields (the solver's setup is not counted, as natively).
  await engine.distance(id, { source: 0, method: 'exact' });
  sum = 0;
  for (const s of EXACT) sum += (await engine.distance(id, { source: s, method: 'exact' })).seconds;
  r.exactField = sum / EXACT.length;
  if (threaded) r.exactBatch2 = (await engine.landmarks(id, { landmarks: EXACT, method: 'exact', threads: 2 })).seconds;
  // Bounds with 128 heat landmarks (farthest-point sampling, seed 0, as natively).
  await engine.landmarks(id, { count: 128 });
  await engine.boundPairs(id, setPairs.subarray(0, 1 << 17)); // warm-up
  r.boundsRandom = Q / (await engine.boundPairs(id, randomPairs)).seconds;
  r.boundsSet = Q / (await engine.boundPairs(id, setPairs)).seconds;
  await engine.freeMesh(id); // a fresh solver (and factorization) for the next repeat
  return r;
}

const engines = [];
for (const b of builds) engines.push({ name: b, engine: await createEngine({ threads: b === 'mt' }), runs: [] });
const nativeRuns = [];
try {
  for (let rep = 0; rep < repeats; ++rep) {
    nativeRuns.push(runNative());
    for (const e of engines) e.runs.push(await runWasm(e.engine, e.engine.threaded));
  }
} finally {
  for (const e of engines) e.engine.terminate();
}

// ------------------------------------------------------------------ report
const ROWS = [
  // key, label, unit, kind ('time': lower is better, 'rate': higher is better), scale for printing
  ['heatFactor', 'heat: factorization', 's', 'time', 1],
  ['heatField', 'heat: one field (after factorization)', 'ms', 'time', 1000],
  ['heatBatch1', 'heat: batch of 32 fields, 1 thread', 's', 'time', 1],
  ['heatBatch2', 'heat: batch of 32 fields, 2 threads', 's', 'time', 1],
  ['exactField', 'exact: one field', 's', 'time', 1],
  ['exactBatch2', `exact: batch of ${EXACT.length} fields, 2 threads`, 's', 'time', 1],
  ['boundsRandom', 'bounds, 128 landmarks: random pairs', 'queries/s', 'rate', 1],
  ['boundsSet', 'bounds, 128 landmarks: pairs in a 1000-vertex set', 'queries/s', 'rate', 1],
];
const best = (runs, key, kind) => {
  const v = runs.map((r) => r[key]).filter((x) => typeof x === 'number' && Number.isFinite(x));
  if (!v.length) return undefined;
  return kind === 'time' ? Math.min(...v) : Math.max(...v);
};
const fmt = (x, unit, scale) => {
  if (x === undefined) return '–';
  const v = x * scale;
  return unit === 'queries/s' ? v.toExponential(2) : v < 10 ? v.toFixed(3) : v.toFixed(1);
};
const header = ['', 'native', ...engines.flatMap((e) => [`wasm ${e.name}`, `${e.name}/native`])];
const table = [header];
const json = { mesh: path.relative(root, mesh), repeats, native: {}, wasm: {}, ratio: {} };
for (const [key, label, unit, kind, scale] of ROWS) {
  const nat = best(nativeRuns, key, kind);
  json.native[key] = nat;
  const row = [`${label} (${unit})`, fmt(nat, unit, scale)];
  for (const e of engines) {
    const w = best(e.runs, key, kind);
    (json.wasm[e.name] ??= {})[key] = w;
    // Ratio of times: wasm time / native time (for rates, native rate / wasm rate).
    const ratio = w === undefined || nat === undefined ? undefined : kind === 'time' ? w / nat : nat / w;
    (json.ratio[e.name] ??= {})[key] = ratio;
    row.push(fmt(w, unit, scale), ratio === undefined ? '–' : ratio.toFixed(2));
  }
  table.push(row);
}
const widths = header.map((_, c) => Math.max(...table.map((r) => String(r[c]).length)));
for (const [i, r] of table.entries()) {
  console.log(r.map((x, c) => (c === 0 ? String(x).padEnd(widths[c]) : String(x).padStart(widths[c]))).join('  '));
  if (i === 0) console.log(widths.map((w) => '-'.repeat(w)).join('  '));
}
for (const e of engines) {
  const w = best(e.runs, 'heatFieldWall', 'time');
  console.log(`${e.name}: one heat field, call wall (worker round trip + transfer of ${N} doubles): ${(w * 1000).toFixed(2)} ms; ` +
    `first (cold, before V8 tier-up) heat factorization ${best(e.runs, 'heatFactorCold', 'time').toFixed(3)} s`);
}
console.log('ratios are wasm time / native time (for query rates: native rate / wasm rate); target ≤ 1.5');
console.log(JSON.stringify(json));
