#!/usr/bin/env node
// The ensemble in WebAssembly (issue 33 target: 10 shapes of 5k vertices in ≤ 60 s threaded):
// engine.ensemble on N meshes, seconds per stage, per build.
//
//   node bench/ensemble_wasm_bench.mjs [--builds mt,st] [--iterations K] [--parts DIR] [--concurrent 0,1]
//                                      [--sync-neighbours K [--ring-max-vertices N]] [--one-feature-set] [MESH…]
//
// MESH… defaults to ten FAUST 5k shapes of ../shared/data (tr_reg_000–003, 010–013, 020, 021).
// --parts DIR: part-based (thesis §4.4), each mesh's labels from DIR/<name>.parts (what
// `meshmatch_bench_parts --write-parts DIR` writes); MESH… then defaults to the TOSCA 5k horses
// and centaurs; also times engine.synthesize of input 0's layout and of a swap at every dock.
// --concurrent LIST: one run per value of the concurrentMatches option (0: the initial matches
// side by side, one per pthread; 1: one after the other), each printed with an MD5 of its maps
// (the same maps either way).
// --sync-neighbours K: the syncNeighbours option (each other mesh also matched to its K/2 next
// ones, the maps synchronized; ensemble.h). --ring-max-vertices N: the ringMaxVertices option
// (those ring matches on simplified copies of at most N vertices; default 2000, 0: full).
// --one-feature-set: secondFeatureSet: false (every match at the page's fast speed).
// --baseline DIR: each run also with the baseline's package (DIR/dist/meshmatch, what
// `bash scripts/build_baseline.sh REV DIR` builds), first, in the same process: both walls, the
// ratio today ÷ baseline, and whether the maps are the same.
import crypto from 'node:crypto';
import fs from 'node:fs';
import path from 'node:path';
import { argParser, root } from './cli_args.mjs';

const { args, opt, flag } = argParser();
const builds = opt('--builds', 'mt').split(',').filter(Boolean);
const iterations = opt('--iterations', undefined);
const partsDir = opt('--parts', undefined);
const syncNeighbours = opt('--sync-neighbours', undefined);
const ringMaxVertices = opt('--ring-max-vertices', undefined);
const concurrentList = opt('--concurrent', '').split(',').filter((x) => x !== '').map(Number);
const baseline = opt('--baseline', '');
const oneFeatureSet = flag('--one-feature-set');
const md5 = (arrays) => {
  const h = crypto.createHash('md5');
  for (const a of arrays) h.update(Buffer.from(a.buffer, a.byteOffset, a.byteLength));
  return h.digest('hex').slice(0, 12);
};
const faust = path.join(root, '..', 'shared', 'data', 'faust_5k_bcicp');
const tosca = path.join(root, '..', 'shared', 'data', 'tosca_5k_bcicp');
const files = args.length ? args.map((a) => path.resolve(a))
  : partsDir ? ['horse0', 'horse5', 'horse6', 'centaur0', 'centaur1', 'centaur2'].map((s) => path.join(tosca, `${s}.off`))
    : ['000', '001', '002', '003', '010', '011', '012', '013', '020', '021'].map((s) => path.join(faust, `tr_reg_${s}.off`));
const readParts = (f) => Int32Array.from(fs.readFileSync(path.join(partsDir, path.basename(f).replace(/\.[^.]*$/, '') + '.parts'), 'utf8')
  .trim().split('\n').map(Number));
const packages = [...(baseline ? [['baseline', path.resolve(baseline)]] : []), ['today', root]];
const loaded = [];
for (const [name, dir] of packages) loaded.push({ name, ...(await import(path.join(dir, 'dist', 'meshmatch', 'meshmatch.mjs'))) });
const { formatFromName } = loaded[loaded.length - 1];
const side = [];  // (--baseline) per build and option: { baseline, today } walls and maps
for (const build of builds) for (const concurrent of concurrentList.length ? concurrentList : [undefined]) for (const pkg of loaded) {
  const tag = baseline ? `${pkg.name} ` : '';
  const engine = await pkg.createEngine({ threads: build === 'mt' });
  const extra = { ...(concurrent === undefined ? {} : { concurrentMatches: concurrent }),
    ...(syncNeighbours === undefined ? {} : { syncNeighbours: Number(syncNeighbours) }),
    ...(ringMaxVertices === undefined ? {} : { ringMaxVertices: Number(ringMaxVertices) }),
    ...(oneFeatureSet ? { secondFeatureSet: false } : {}) };
  const ids = [];
  for (const f of files) ids.push((await engine.loadMesh(fs.readFileSync(f), formatFromName(f))).id);
  const t0 = performance.now();
  if (partsDir) {
    const m = await engine.ensemble(ids, { parts: files.map(readParts), ...extra, ...(iterations === undefined ? {} : { iterations: Number(iterations) }) });
    const wall = (performance.now() - t0) / 1000;
    const s = m.seconds;
    let t1 = performance.now();
    const a = await engine.synthesize(m, 0);
    const tSyn = performance.now() - t1;
    // a swap at every dock of input 0's layout where another type docked in the collection
    const swaps = [];
    for (const d of m.layouts[0].docks) {
      const ta = m.layouts[0].parts[d.a].type, tb = m.layouts[0].parts[d.b].type;
      for (const r of m.docks) {
        const other = r.typeA === ta && r.siteA === d.site_a ? r.typeB : r.typeB === ta && r.siteB === d.site_a ? r.typeA : -1;
        if (other >= 0 && other !== tb) swaps.push({ part: d.b, type: other });
      }
    }
    const swapTimes = [];
    for (const r of swaps) {
      t1 = performance.now();
      await engine.synthesize(m, { input: 0, replace: [r] });
      swapTimes.push(((performance.now() - t1) / 1000).toFixed(2));
    }
    console.log(`${tag}${build}: ${files.length} meshes, part-based, ${m.types.length} types, ${m.docks.length} docks, ${m.concurrentMatches} matches at once: ${wall.toFixed(1)} s wall ` +
      `(match ${s.match.toFixed(1)}, optimize ${s.optimize.toFixed(1)}, model ${s.model.toFixed(1)}, maps ${s.maps.toFixed(1)}); ` +
      `synthesis of input 0's layout ${(tSyn / 1000).toFixed(2)} s (${a.positions.length / 3} vertices, ${a.blendedDocks} seams blended); ` +
      `swaps ${swapTimes.join(', ') || 'none'} s; maps ${md5(m.maps.filter(Boolean))}; peak WASM memory ${((await engine.memoryStats()).wasmHeapBytes / 1e6).toFixed(0)} MB`);
    engine.terminate();
    continue;
  }
  const m = await engine.ensemble(ids, { ...extra, ...(iterations === undefined ? {} : { iterations: Number(iterations) }) });
  const wall = (performance.now() - t0) / 1000;
  const s = m.seconds;
  const dm = Math.min(3, m.compactness.length) - 1;
  if (baseline) {
    const key = `${build}${concurrent === undefined ? '' : ` concurrent ${concurrent}`}`;
    let row = side.find((r) => r.key === key);
    if (!row) side.push(row = { key });
    row[pkg.name] = { wall, maps: md5(m.maps), match: s.match, optimize: s.optimize };
  }
  console.log(`${tag}${build}: ${files.length} meshes, ${m.vertices} points, ${m.concurrentMatches} matches at once: ${wall.toFixed(1)} s wall ` +
    `(match ${s.match.toFixed(1)}, optimize ${s.optimize.toFixed(1)}, model ${s.model.toFixed(1)}, maps ${s.maps.toFixed(1)}); ` +
    `compactness(${dm + 1}) ${m.initial.compactness[dm].toFixed(4)} → ${m.compactness[dm].toFixed(4)}; ` +
    `synchronization [${Array.from(m.synchronization ?? []).map((x) => x.toFixed(3)).join(', ')}]; maps ${md5(m.maps)}; peak WASM memory ${((await engine.memoryStats()).wasmHeapBytes / 1e6).toFixed(0)} MB`);
  engine.terminate();
}
for (const r of side) {
  if (!r.baseline || !r.today) continue;
  console.log(`${r.key}: baseline ${r.baseline.wall.toFixed(1)} s (match ${r.baseline.match.toFixed(1)}, optimize ${r.baseline.optimize.toFixed(1)}) → ` +
    `today ${r.today.wall.toFixed(1)} s (match ${r.today.match.toFixed(1)}, optimize ${r.today.optimize.toFixed(1)}): ×${(r.today.wall / r.baseline.wall).toFixed(2)}` +
    ` (optimize ×${(r.today.optimize / r.baseline.optimize).toFixed(2)}); maps ${r.today.maps === r.baseline.maps ? 'identical' : '**differ**'}`);
}
