#!/usr/bin/env node
// meshmatch — spectrum benchmark: native CLI vs WebAssembly (Node, st and mt builds).
//
//   node bench/spectrum_bench.mjs [MESH] [--k 100] [--repeats 3] [--no-vectors] [--builds st,mt]
//
// MESH defaults to ../shared/data/tosca_hires/cat0.off (relative to the repository root).
// Needs build/native/meshmatch and dist/meshmatch (scripts/build_wasm.sh). Every figure is
// the best of --repeats runs of the same work: Laplacian assembly + eigensolver, timed
// inside C++ on both sides (file parsing excluded; the native CLI's "seconds" field and
// the engine's spectrum().seconds measure the same code). The wall time of the WASM call
// (worker round trip, result transfer) is printed too.
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { argParser, root } from './cli_args.mjs';

const { args, opt, flag } = argParser();
const k = Number(opt('--k', '100'));
const repeats = Number(opt('--repeats', '3'));
const builds = opt('--builds', 'st,mt').split(',').filter(Boolean);
const vectors = !flag('--no-vectors');
const mesh = path.resolve(args[0] ?? path.join(root, '..', 'shared', 'data', 'tosca_hires', 'cat0.off'));
const native = path.join(root, 'build', 'native', 'meshmatch');
const dist = path.join(root, 'dist', 'meshmatch', 'meshmatch.mjs');

for (const [what, p] of [['mesh', mesh], ['native CLI', native], ['dist/meshmatch', dist]]) {
  if (!fs.existsSync(p)) {
    console.error(`spectrum_bench: ${what} not found: ${p}`);
    process.exit(1);
  }
}

const { createEngine, formatFromName } = await import(dist);
const bytes = fs.readFileSync(mesh);
const fmt = (s) => s.toFixed(3).padStart(7);

console.log(`mesh ${path.relative(root, mesh)}  k=${k}  vectors=${vectors}  best of ${repeats}`);
console.log(`node ${process.version}, ${os.cpus()[0]?.model ?? 'cpu'} x${os.cpus().length}`);

// The runs are interleaved (native, st, mt, native, st, mt, ...) so that load from other
// processes hits every contender alike; each figure is its best run.
const engines = [];
for (const b of builds) {
  const engine = await createEngine({ threads: b === 'mt' });
  const { id } = await engine.loadMesh(bytes, formatFromName(mesh));
  engines.push({ name: b, engine, id, times: [], walls: [], maxRel: 0 });
}
const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'meshmatch-bench-'));
const nativeTimes = [];
let nativeValues;
try {
  for (let r = 0; r < repeats; ++r) {
    const cli = ['spectrum', mesh, '--k', String(k)];
    if (vectors) cli.push('--vectors', path.join(tmp, 'v.bin'));
    const out = JSON.parse(execFileSync(native, cli, { encoding: 'utf8', maxBuffer: 1 << 26 }));
    nativeTimes.push(out.seconds);
    nativeValues = out.eigenvalues;
    const scale = Math.max(...nativeValues.map(Math.abs));
    for (const e of engines) {
      const t0 = performance.now();
      const s = await e.engine.spectrum(e.id, { k, vectors });
      e.walls.push((performance.now() - t0) / 1000);
      e.times.push(s.seconds);
      for (let j = 0; j < k; ++j) e.maxRel = Math.max(e.maxRel, Math.abs(s.eigenvalues[j] - nativeValues[j]) / scale);
    }
  }
} finally {
  fs.rmSync(tmp, { recursive: true, force: true });
  for (const e of engines) e.engine.terminate();
}
const nativeBest = Math.min(...nativeTimes);
console.log(`native        ${fmt(nativeBest)} s   runs: ${nativeTimes.map((t) => t.toFixed(3)).join(' ')}`);
const results = { native: nativeBest };
for (const e of engines) {
  const best = Math.min(...e.times);
  results[e.name] = best;
  console.log(`wasm ${e.name}       ${fmt(best)} s   runs: ${e.times.map((t) => t.toFixed(3)).join(' ')}   ` +
    `(call wall ${Math.min(...e.walls).toFixed(3)} s)   ratio wasm/native ${(best / nativeBest).toFixed(2)}   ` +
    `max |Δλ|/λmax ${e.maxRel.toExponential(1)}`);
}
console.log(JSON.stringify({ mesh: path.relative(root, mesh), k, vectors, repeats, seconds: results,
  ratio: Object.fromEntries(builds.filter((b) => b in results).map((b) => [b, results[b] / results.native])) }));
