#!/usr/bin/env node
// meshmatch — QAP benchmark: native CLI vs WebAssembly (Node, st and mt builds), thesis ch. 6.
//
//   node bench/qap_wasm_bench.mjs [--instances nug12,had14,chr15a,nug15] [--relaxations lin,sdp-r3]
//        [--no-exact] [--repeats 1] [--builds st,mt] [--time-limit 60] [--exact-limit 120]
//        [--tolerance 1e-4] [--data DIR] [--out bench/out] [--quick]
//
// For every QAPLIB instance (DIR/qaplib, DIR = ../shared/data) and relaxation: the native CLI
// `build/native/meshmatch qap FILE --relaxation R --time-limit T` and the WASM engine's
// `engine.qap(bytes, { relaxation: R, exact: false, timeLimit: T })`, and, unless --no-exact, the
// exact search (`--exact` / `exact: true`, LIN root). Compared: the solver's own `seconds` (timed
// in C++ on both sides; parsing, process start and the worker round trip excluded; the call wall
// time is printed too), the ratio WASM / native (target ≤ 1.5), and the bounds: the largest
// relative difference of lower and upper bound to native, which must stay below --tolerance
// (default 1e-4). LIN and the exact search give bit-identical results; SDP-R3 runs thousands
// of L-BFGS iterations with dense eigendecompositions, where last-bit differences between the
// platforms' floating-point code (presumably libm and code generation) accumulate into ~1e-5
// relative differences of the final bound (both are valid bounds). A solve stopped by its time
// limit may differ more. Runs interleave (native, st, mt, native, …) so that load from other
// processes hits them alike; each time is the best of --repeats. A markdown table goes to
// stdout and OUT/qap_wasm.md.
// --quick: nug12 and had14 only, LIN and SDP-R3, no exact search.
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { argParser, root } from './cli_args.mjs';

const { opt, flag } = argParser();
const quick = flag('--quick');
const instances = opt('--instances', quick ? 'nug12,had14' : 'nug12,had14,chr15a,nug15').split(',').filter(Boolean);
const relaxations = opt('--relaxations', 'lin,sdp-r3').split(',').filter(Boolean);
const exact = !flag('--no-exact') && !quick;
const repeats = Number(opt('--repeats', '1'));
const builds = opt('--builds', 'st,mt').split(',').filter(Boolean);
const timeLimit = Number(opt('--time-limit', '60'));
const exactLimit = Number(opt('--exact-limit', '120'));
const tolerance = Number(opt('--tolerance', '1e-4'));
const data = path.resolve(opt('--data', path.join(root, '..', 'shared', 'data')));
const outDir = path.resolve(opt('--out', path.join(root, 'bench', 'out')));
const cli = path.join(root, 'build', 'native', 'meshmatch');
const dist = path.join(root, 'dist', 'meshmatch', 'meshmatch.mjs');
for (const [what, p] of [['native CLI', cli], ['dist/meshmatch', dist], ...instances.map((n) => [`QAPLIB ${n}`, path.join(data, 'qaplib', `${n}.dat`)])]) {
  if (!fs.existsSync(p)) {
    console.error(`qap_wasm_bench: ${what} not found: ${p}`);
    process.exit(1);
  }
}
const { createEngine } = await import(dist);

// One task = instance × mode (a relaxation alone, or the exact search).
const modes = [...relaxations.map((r) => ({ label: r, relaxation: r, exact: false, limit: timeLimit }))];
if (exact) modes.push({ label: 'exact (lin root)', relaxation: 'lin', exact: true, limit: exactLimit });

function runNative(file, m) {
  const argv = ['qap', file, '--relaxation', m.relaxation, '--time-limit', String(m.limit)];
  if (m.exact) argv.push('--exact');
  const t0 = performance.now();
  const out = execFileSync(cli, argv, { encoding: 'utf8', cwd: root, maxBuffer: 1 << 26 });
  const wall = (performance.now() - t0) / 1000;
  const j = JSON.parse(out.trim().split('\n').at(-1));
  return { seconds: j.seconds, wall, lower: j.lower_bound, upper: j.upper_bound, certified: j.certified_optimal, perm: j.permutation };
}

async function runWasm(engine, bytes, m) {
  const t0 = performance.now();
  const r = await engine.qap(bytes, { relaxation: m.relaxation, exact: m.exact, timeLimit: m.limit, seed: 1 });
  const wall = (performance.now() - t0) / 1000;
  return { seconds: r.seconds, wall, lower: r.lowerBound, upper: r.upperBound, certified: r.certified, perm: Array.from(r.permutation) };
}

console.log(`QAPLIB ${instances.join(', ')}; ${modes.map((m) => m.label).join(', ')}; best of ${repeats}; time limit ${timeLimit} s (exact ${exactLimit} s)`);
console.log(`node ${process.version}, ${os.cpus()[0]?.model ?? 'cpu'} x${os.cpus().length}`);
const engines = [];
for (const b of builds) engines.push({ name: b, engine: await createEngine({ threads: b === 'mt' }) });
const results = []; // { instance, n, mode, native: [...], wasm: { st: [...], mt: [...] } }
try {
  // Warm-up: V8 compiles WebAssembly with its baseline tier first; one small solve per engine.
  const warm = fs.readFileSync(path.join(data, 'qaplib', 'chr12a.dat'));
  for (const e of engines) await e.engine.qap(warm, { relaxation: 'lin', exact: false, timeLimit: 5 });
  for (const name of instances) {
    const file = path.join(data, 'qaplib', `${name}.dat`);
    const bytes = fs.readFileSync(file);
    const n = Number(fs.readFileSync(file, 'utf8').trim().split(/\s+/)[0]);
    for (const m of modes) {
      const res = { instance: name, n, mode: m.label, native: [], wasm: Object.fromEntries(builds.map((b) => [b, []])) };
      for (let rep = 0; rep < repeats; ++rep) {
        res.native.push(runNative(file, m));
        for (const e of engines) res.wasm[e.name].push(await runWasm(e.engine, bytes, m));
      }
      results.push(res);
      const best = (runs) => runs.reduce((a, b) => (b.seconds < a.seconds ? b : a));
      const nb = best(res.native);
      console.log(`  ${name} ${m.label}: native ${nb.seconds.toFixed(3)} s` +
        engines.map((e) => `, ${e.name} ${best(res.wasm[e.name]).seconds.toFixed(3)} s`).join(''));
    }
  }
} finally {
  for (const e of engines) e.engine.terminate();
}

// Table.
const rel = (a, b) => Math.abs(a - b) / Math.max(1, Math.abs(a), Math.abs(b));
const best = (runs) => runs.reduce((a, b) => (b.seconds < a.seconds ? b : a));
let md = `# QAP: WebAssembly vs native CLI (QAPLIB)\n\n` +
  `Solver seconds as reported by the C++ code (\`seconds\` of \`meshmatch qap\` / of \`engine.qap()\`), best of ${repeats}; ` +
  `ratio = WASM / native (target ≤ 1.5). Relaxation time limit ${timeLimit} s, exact search ${exactLimit} s. ` +
  `Δ bounds = largest relative difference of lower and upper bound to native (tolerance ${tolerance}; see the script's header ` +
  `for why SDP-R3 is not bit-identical). node ${process.version}, ${os.cpus()[0]?.model ?? 'cpu'} ×${os.cpus().length}.\n\n`;
md += `| instance | n | mode | native c⁻ | native c⁺ | certified | native (s) |` +
  builds.map((b) => ` ${b} (s) | ${b}/native | ${b} Δ bounds |`).join('') + ` ${builds.map((b) => `${b} call wall (s)`).join(' | ')} |\n`;
md += `|---|---:|---|---:|---:|---|---:|` + builds.map(() => '---:|---:|---:|').join('') + builds.map(() => '---:|').join('') + '\n';
const ratios = Object.fromEntries(builds.map((b) => [b, []]));
let mismatches = 0;
const maxDelta = {};
for (const r of results) {
  const nb = best(r.native);
  md += `| ${r.instance} | ${r.n} | ${r.mode} | ${nb.lower.toFixed(1)} | ${nb.upper} | ${nb.certified ? 'yes' : 'no'} | ${nb.seconds.toFixed(3)} |`;
  const walls = [];
  for (const b of builds) {
    const wb = best(r.wasm[b]);
    const ratio = wb.seconds / nb.seconds;
    ratios[b].push(ratio);
    const d = Math.max(rel(wb.lower, nb.lower), rel(wb.upper, nb.upper));
    if (d > tolerance) ++mismatches;
    maxDelta[r.mode] = Math.max(maxDelta[r.mode] ?? 0, d);
    md += ` ${wb.seconds.toFixed(3)} | ${ratio.toFixed(2)} | ${d === 0 ? '0' : d.toExponential(1)}${d > tolerance ? ' **≠**' : ''} |`;
    walls.push(wb.wall.toFixed(3));
  }
  md += ` ${walls.join(' | ')} |\n`;
}
md += '\n';
for (const b of builds) {
  const g = Math.exp(ratios[b].reduce((a, x) => a + Math.log(x), 0) / Math.max(1, ratios[b].length));
  const mx = Math.max(...ratios[b]);
  md += `- ${b}: geometric mean ratio ${g.toFixed(2)}, worst ${mx.toFixed(2)} — target ≤ 1.5 × native: ${mx <= 1.5 ? '**met**' : (g <= 1.5 ? '**met on average, not on every instance**' : '**MISSED**')}.\n`;
}
md += `- Bounds equal to native within ${tolerance}: ${mismatches === 0 ? '**yes**' : `**no** (${mismatches} cases)`}; largest Δ per mode: ` +
  Object.entries(maxDelta).map(([m, d]) => `${m} ${d === 0 ? '0 (identical)' : d.toExponential(1)}`).join(', ') + '.\n';
console.log('\n' + md);
fs.mkdirSync(outDir, { recursive: true });
fs.writeFileSync(path.join(outDir, 'qap_wasm.md'), md);
console.log(`wrote ${path.relative(root, path.join(outDir, 'qap_wasm.md'))}`);
