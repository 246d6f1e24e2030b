#!/usr/bin/env node
// meshmatch — alignment benchmark: native vs WebAssembly (Node, st and mt builds), thesis ch. 5.
//
//   node bench/alignment_wasm_bench.mjs [--repeats 1] [--builds st,mt] [--data DIR] [--no-check]
//
// TOSCA cat0 → cat1 (27 894 vertices each, same vertex order; DIR/tosca_hires, DIR =
// ../shared/data), k = 20, 20 iterations, 200 samples, α = 0, Green's embedding, 6 point
// constraints i ↔ i for i = 0, 5000, …, 25000: the same work as the last part of
// build/native/bench/meshmatch_bench_alignment (run with --timing-only; its printed figures
// are the native column). The figure compared is the alignment time after the spectra, the
// best of 3 calls (spectra cached after the first), timed inside C++ on both sides; the
// spectra (k = 20, both meshes) are printed too. Runs interleave (native, st, mt, …); each
// figure is the best of --repeats. Unless --no-check, the WASM map is also compared with the
// map of the native CLI (`meshmatch align`, same constraints and defaults).
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { argParser, root } from './cli_args.mjs';

const { args, opt, flag } = argParser();
const repeats = Number(opt('--repeats', '1'));
const builds = opt('--builds', 'st,mt').split(',').filter(Boolean);
const data = path.resolve(opt('--data', path.join(root, '..', 'shared', 'data')));
const check = !flag('--no-check');
const SRC = path.join(data, 'tosca_hires', 'cat0.off'), TGT = path.join(data, 'tosca_hires', 'cat1.off');
const nativeBench = path.join(root, 'build', 'native', 'bench', 'meshmatch_bench_alignment');
const cli = path.join(root, 'build', 'native', 'meshmatch');
const dist = path.join(root, 'dist', 'meshmatch', 'meshmatch.mjs');
for (const [what, p] of [['source mesh', SRC], ['target mesh', TGT], ['native benchmark', nativeBench], ['dist/meshmatch', dist]]) {
  if (!fs.existsSync(p)) {
    console.error(`alignment_wasm_bench: ${what} not found: ${p}`);
    process.exit(1);
  }
}
const { createEngine } = await import(dist);
const CONSTRAINTS = [0, 5000, 10000, 15000, 20000, 25000]; // as the native benchmark
const pairs = Int32Array.from(CONSTRAINTS.flatMap((v) => [v, v]));
console.log(`${path.relative(root, SRC)} → ${path.relative(root, TGT)}  k=20, 20 iterations, 6 constraints i↔i, best of ${repeats}`);
console.log(`node ${process.version}, ${os.cpus()[0]?.model ?? 'cpu'} x${os.cpus().length}`);

function runNative() {
  const out = execFileSync(nativeBench, ['--timing-only', '--data', data], { encoding: 'utf8', cwd: root });
  const m = /spectra \(k=20, both\) ([0-9.]+) s; alignment best of 3: ([0-9.]+) s/.exec(out);
  if (!m) throw new Error(`cannot parse the native benchmark's output:\n${out}`);
  return { spectra: Number(m[1]), alignment: Number(m[2]) };
}

const srcBytes = fs.readFileSync(SRC), tgtBytes = fs.readFileSync(TGT);
async function runWasm(engine) {
  const s = await engine.loadMesh(srcBytes, 'off');
  const t = await engine.loadMesh(tgtBytes, 'off');
  const o = { constraints: pairs, k: 20, iterations: 20, samples: 200 };
  const first = await engine.align(s.id, t.id, o);
  let alignment = first.seconds, wall = Infinity, map = first.sourceToTarget;
  for (let i = 0; i < 2; ++i) {
    const t0 = performance.now();
    const r = await engine.align(s.id, t.id, o);
    wall = Math.min(wall, (performance.now() - t0) / 1000);
    alignment = Math.min(alignment, r.seconds);
    map = r.sourceToTarget;
  }
  await engine.freeMesh(s.id);
  await engine.freeMesh(t.id);
  return { spectra: first.spectraSeconds, alignment, wall, map };
}

const engines = [];
for (const b of builds) engines.push({ name: b, engine: await createEngine({ threads: b === 'mt' }), runs: [] });
const nativeRuns = [];
try {
  for (let rep = 0; rep < repeats; ++rep) {
    nativeRuns.push(runNative());
    for (const e of engines) e.runs.push(await runWasm(e.engine));
  }
} finally {
  for (const e of engines) e.engine.terminate();
}

const min = (a) => Math.min(...a);
const nat = { spectra: min(nativeRuns.map((r) => r.spectra)), alignment: min(nativeRuns.map((r) => r.alignment)) };
console.log(`native       alignment ${nat.alignment.toFixed(3)} s   spectra (both) ${nat.spectra.toFixed(2)} s`);
const json = { native: nat, wasm: {}, ratio: {} };
for (const e of engines) {
  const w = { spectra: min(e.runs.map((r) => r.spectra)), alignment: min(e.runs.map((r) => r.alignment)), wall: min(e.runs.map((r) => r.wall)) };
  json.wasm[e.name] = w;
  json.ratio[e.name] = { alignment: w.alignment / nat.alignment, spectra: w.spectra / nat.spectra };
  console.log(`wasm ${e.name}      alignment ${w.alignment.toFixed(3)} s   spectra (both) ${w.spectra.toFixed(2)} s   ` +
    `ratio wasm/native: alignment ${(w.alignment / nat.alignment).toFixed(2)}, spectra ${(w.spectra / nat.spectra).toFixed(2)}   ` +
    `(call wall ${w.wall.toFixed(3)} s)`);
}
if (check && fs.existsSync(cli)) {
  const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'meshmatch-bench-'));
  try {
    const cfile = path.join(dir, 'c.txt'), mfile = path.join(dir, 'map.txt');
    fs.writeFileSync(cfile, CONSTRAINTS.map((v) => `${v} ${v}`).join('\n') + '\n');
    execFileSync(cli, ['align', SRC, TGT, '--constraints', cfile, '--out', mfile], { stdio: ['ignore', 'ignore', 'inherit'] });
    const ref = fs.readFileSync(mfile, 'utf8').trim().split('\n').map(Number);
    for (const e of engines) {
      const map = e.runs.at(-1).map;
      let same = 0;
      for (let i = 0; i < ref.length; ++i) same += ref[i] === map[i];
      json.wasm[e.name].sameAsNative = same / ref.length;
      console.log(`wasm ${e.name} map = native CLI map on ${(100 * same / ref.length).toFixed(2)} % of the vertices`);
    }
  } finally {
    fs.rmSync(dir, { recursive: true, force: true });
  }
}
console.log('target: wasm alignment ≤ 1.5 × native');
console.log(JSON.stringify(json));
