#!/usr/bin/env node
// The ensemble in WebAssembly (issue 33 target: 10 shapes of 5k vertices in ≤ 60 s threaded):
// engine.ensemble on N meshes, seconds per stage, per build.
//
//   node bench/ensemble_wasm_bench.mjs [--builds mt,st] [--iterations K] [MESH…]
//
// MESH… defaults to ten FAUST 5k shapes of ../shared/data (tr_reg_000–003, 010–013, 020, 021).
import fs from 'node:fs';
import path from 'node:path';
import { argParser, root } from './cli_args.mjs';

const { args, opt } = argParser();
const builds = opt('--builds', 'mt').split(',').filter(Boolean);
const iterations = opt('--iterations', undefined);
const faust = path.join(root, '..', 'shared', 'data', 'faust_5k_bcicp');
const files = args.length ? args.map((a) => path.resolve(a))
  : ['000', '001', '002', '003', '010', '011', '012', '013', '020', '021'].map((s) => path.join(faust, `tr_reg_${s}.off`));
const { createEngine, formatFromName } = await import(path.join(root, 'dist', 'meshmatch', 'meshmatch.mjs'));
for (const build of builds) {
  const engine = await createEngine({ threads: build === 'mt' });
  const ids = [];
  for (const f of files) ids.push((await engine.loadMesh(fs.readFileSync(f), formatFromName(f))).id);
  const t0 = performance.now();
  const m = await engine.ensemble(ids, iterations === undefined ? {} : { iterations: Number(iterations) });
  const wall = (performance.now() - t0) / 1000;
  const s = m.seconds;
  console.log(`${build}: ${files.length} meshes, ${m.vertices} points: ${wall.toFixed(1)} s wall ` +
    `(match ${s.match.toFixed(1)}, optimize ${s.optimize.toFixed(1)}, model ${s.model.toFixed(1)}, maps ${s.maps.toFixed(1)}); ` +
    `compactness(3) ${m.initial.compactness[2].toFixed(4)} → ${m.compactness[2].toFixed(4)}; peak WASM memory ${((await engine.memoryStats()).wasmHeapBytes / 1e6).toFixed(0)} MB`);
  engine.terminate();
}
