#!/usr/bin/env node
// meshmatch — end-to-end matcher benchmark (thesis ch. 7.1): native CLI vs WebAssembly (Node,
// st and mt builds), per stage, and the peak WebAssembly heap.
//
//   node bench/match_wasm_bench.mjs [--pairs 5k,12k,28k,50k,200k,qam] [--builds st,mt] [--repeats 1]
//        [--data DIR] [--out bench/out] [--quick] [--no-native] [--no-eval] [--finalists N] [--one-feature-set]
//        [--refine-compare]
//
// --refine-compare: every run also with the refine stage off (CLI --no-refine, refine: false),
// right after it on the same machine; the table gains those rows and the notes the ratios of
// the whole match's total and of the peak memory (issue "precise dense maps": ≤ 1.3× and ≤ 1.2×).
//
// Pairs (DIR = ../shared/data):
//   5k   tosca_5k_bcicp cat0 → cat1 (independently remeshed, ~5 000 vertices each)
//   12k  scape mesh000 → mesh004 (12 500 vertices, same vertex order: the largest size where
//        the finalists run, MatchOptions::finalists_max_vertices 15 000)
//   28k  tosca_hires cat0 → cat1 (27 894 vertices, same vertex order)
//   50k  tosca_hires michael0 (52 565 vertices) → a copy of it with the vertices randomly
//        reordered (faces renumbered and shuffled) and every coordinate jittered by Gaussian
//        noise of σ = 0.05 × the mean edge length (seeded, written to a temporary OFF file), so
//        that nothing can be matched by index.
//   200k that copy → michael0 subdivided at its edge midpoints (210 160 vertices): both above
//        MatchOptions::max_vertices, so both are matched as simplified copies of 50 000 vertices;
//        evaluated with heat-method geodesics (exact ones on 210k vertices take too long).
//        Not in the default list: --pairs 200k.
//   qam  shrec07_watertight 241 → 245 (birds, 3 478 → 6 475 vertices): the largest feature-QAP
//        search seen over 152 pairs (28M branch-and-bound nodes native, budget
//        ShapeQapOptions::max_nodes 50M), so the worst known case of the qap stage on a small
//        pair. Not in the default list: --pairs qam.
// Native: `build/native/meshmatch match SRC TGT --out MAP --report R.json`; the per-stage
// seconds come from the report's "seconds" (timed in C++), the wall time includes reading the
// meshes and process start; the peak resident set from /usr/bin/time -v where available.
// WASM: a fresh engine per pair and build (createEngine({ threads })), loadMesh of both files'
// bytes, then engine.match(a, b) with the default options (MatchOptions of core/include/meshmatch/matcher/matcher.h on both
// sides: neither the CLI nor the bindings override them); per-stage
// seconds from match.seconds, the call wall time around match(), and engine.memoryStats()
// after the run (WebAssembly memory only grows, so that is the peak of the engine).
// Accuracy: `meshmatch evaluate` on each map (Kim et al. protocol: geodesic distance on the
// target between the mapped and the true image ÷ √area, heat-method geodesics, 300 evenly spaced
// ground-truth pairs): mean error and fraction under 0.25, and for the 5k pair also allowing the
// symmetric flip (BCICP .sym.vts). Ground truth: the BCICP .vts files (5k), same vertex order
// (12k, 28k), the permutation (50k). Flip check: the mean error against the direct and against the
// left/right-flipped ground truth (5k: the BCICP .sym.vts; 28k and 50k: the TOSCA landmarks and
// their .sym.info pairs).
// Results: stdout and OUT/match_wasm.md. --quick: the 5k pair only.
import { execFileSync, spawnSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { argParser, root } from './cli_args.mjs';

const { opt, flag } = argParser();
const quick = flag('--quick');
const pairNames = opt('--pairs', quick ? '5k' : '5k,12k,28k,50k').split(',').filter(Boolean);
const builds = opt('--builds', 'st,mt').split(',').filter(Boolean);
const repeats = Number(opt('--repeats', '1'));
const native = !flag('--no-native');
const noEval = flag('--no-eval');
const oneFeatureSet = flag('--one-feature-set');
const refineCompare = flag('--refine-compare');  // MatchOptions::second_neighbourhood = 0 on both sides (one run)
const finalists = opt('--finalists', '');  // MatchOptions::finalists on both sides ('': the default)  // timings and heap only (evaluating the 50k maps takes minutes)
const data = path.resolve(opt('--data', path.join(root, '..', 'shared', 'data')));
const outDir = path.resolve(opt('--out', path.join(root, 'bench', 'out')));
const cli = path.join(root, 'build', 'native', 'meshmatch');
const dist = path.join(root, 'dist', 'meshmatch', 'meshmatch.mjs');
for (const [what, p] of [['native CLI', cli], ['dist/meshmatch', dist]]) {
  if (!fs.existsSync(p)) {
    console.error(`match_wasm_bench: ${what} not found: ${p}`);
    process.exit(1);
  }
}
const { createEngine } = await import(dist);
const STAGES = ['prepare', 'features', 'qap', 'pmf', 'align', 'refine'];

// --- OFF I/O (the research files are plain "OFF / nv nf ne / x y z … / 3 a b c …")
function readOff(file) {
  const tok = fs.readFileSync(file, 'utf8').replace(/#[^\n]*/g, '').trim().split(/\s+/);
  let k = 0;
  if (!/^OFF$/i.test(tok[k++])) throw new Error(`${file}: not an OFF file`);
  const nv = Number(tok[k++]), nf = Number(tok[k++]);
  k++;
  const V = new Float64Array(3 * nv), F = new Int32Array(3 * nf);
  for (let i = 0; i < 3 * nv; ++i) V[i] = Number(tok[k++]);
  for (let f = 0; f < nf; ++f) {
    if (Number(tok[k++]) !== 3) throw new Error(`${file}: non-triangle face`);
    for (let j = 0; j < 3; ++j) F[3 * f + j] = Number(tok[k++]);
  }
  return { V, F, nv, nf };
}
function writeOff(file, { V, F, nv, nf }) {
  const lines = ['OFF', `${nv} ${nf} 0`];
  for (let i = 0; i < nv; ++i) lines.push(`${V[3 * i]} ${V[3 * i + 1]} ${V[3 * i + 2]}`);
  for (let f = 0; f < nf; ++f) lines.push(`3 ${F[3 * f]} ${F[3 * f + 1]} ${F[3 * f + 2]}`);
  fs.writeFileSync(file, lines.join('\n') + '\n');
}
// splitmix64-ish seeded RNG (32-bit), Box–Muller normals.
function rng(seed) {
  let s = seed >>> 0;
  const u = () => {
    s = (s + 0x6d2b79f5) >>> 0;
    let t = s;
    t = Math.imul(t ^ (t >>> 15), t | 1);
    t ^= t + Math.imul(t ^ (t >>> 7), t | 61);
    return ((t ^ (t >>> 14)) >>> 0) / 4294967296;
  };
  return { u, normal: () => Math.sqrt(-2 * Math.log(u() + 1e-300)) * Math.cos(2 * Math.PI * u()) };
}
function shuffled(n, r) {
  const p = Int32Array.from({ length: n }, (_, i) => i);
  for (let i = n - 1; i > 0; --i) {
    const j = Math.floor(r.u() * (i + 1));
    [p[i], p[j]] = [p[j], p[i]];
  }
  return p;
}
// Target = source with vertex i moved to perm[i], faces renumbered and shuffled, coordinates jittered.
function jitteredCopy(m, seed) {
  const r = rng(seed);
  let edge = 0;
  for (let f = 0; f < m.nf; ++f)
    for (let j = 0; j < 3; ++j) {
      const a = m.F[3 * f + j], b = m.F[3 * f + ((j + 1) % 3)];
      edge += Math.hypot(m.V[3 * a] - m.V[3 * b], m.V[3 * a + 1] - m.V[3 * b + 1], m.V[3 * a + 2] - m.V[3 * b + 2]);
    }
  edge /= 3 * m.nf;
  const sigma = 0.05 * edge;
  const perm = shuffled(m.nv, r), fperm = shuffled(m.nf, r);
  const V = new Float64Array(3 * m.nv), F = new Int32Array(3 * m.nf);
  for (let i = 0; i < m.nv; ++i) for (let c = 0; c < 3; ++c) V[3 * perm[i] + c] = m.V[3 * i + c] + sigma * r.normal();
  for (let f = 0; f < m.nf; ++f) for (let j = 0; j < 3; ++j) F[3 * fperm[f] + j] = perm[m.F[3 * f + j]];
  return { mesh: { V, F, nv: m.nv, nf: m.nf }, perm, sigma, edge };
}

const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'meshmatch-matchbench-'));
// TOSCA landmarks (0-based .pid) and their left/right pairs (.sym.info) as evaluate arguments for a
// sparse direct and flipped ground truth; perm maps source vertex ids to target ids (null: same).
function landmarkGt(cls, perm) {
  const dir = path.join(data, 'tosca_hires', 'landmarks');
  const L = fs.readFileSync(path.join(dir, `${cls}.pid`), 'utf8').trim().split('\n').map((l) => Number(l.trim().split(/\s+/)[0]));
  const sym = L.map((_, k) => k);
  for (const line of fs.readFileSync(path.join(dir, `${cls}.sym.info`), 'utf8').split('\n')) {
    const t = line.trim().split(/\s+/).map(Number);
    if (t.length === 2 && t.every(Number.isInteger)) [sym[t[0]], sym[t[1]]] = [t[1], t[0]];
  }
  const to = (v) => (perm ? perm[v] : v);
  const f = (name, ids) => {
    const file = path.join(tmp, `${cls}_${name}.vts`);
    fs.writeFileSync(file, ids.join('\n') + '\n');
    return file;
  };
  return ['--gt-src', f('src', L), '--gt-tgt', f('tgt', L.map(to)), '--gt-sym-tgt', f('sym', L.map((_, k) => to(L[sym[k]]))),
    '--gt-base', '0', `(${L.length} landmarks)`];
}
const PAIRS = {
  '5k': () => {
    const dir = path.join(data, 'tosca_5k_bcicp');
    const src = path.join(dir, 'cat0.off'), tgt = path.join(dir, 'cat1.off');
    const S = readOff(src), T = readOff(tgt);
    const c = (f) => path.join(dir, 'corres', f);
    return { label: 'TOSCA 5k cat0 → cat1 (BCICP remeshed)', src, tgt, S, T,
      gt: ['--gt-src', c('cat0.vts'), '--gt-tgt', c('cat1.vts'), '--gt-sym-tgt', c('cat1.sym.vts'), '--gt-base', '1'] };
  },
  '12k': () => {
    const src = path.join(data, 'scape', 'mesh000.off'), tgt = path.join(data, 'scape', 'mesh004.off');
    const S = readOff(src), T = readOff(tgt);
    return { label: 'SCAPE mesh000 → mesh004 (finalists run)', src, tgt, S, T, gt: ['--gt', 'identity'] };
  },
  '28k': () => {
    const src = path.join(data, 'tosca_hires', 'cat0.off'), tgt = path.join(data, 'tosca_hires', 'cat1.off');
    const S = readOff(src), T = readOff(tgt);
    return { label: 'TOSCA hires cat0 → cat1', src, tgt, S, T, gt: ['--gt', 'identity'], flipGt: landmarkGt('cat', null) };
  },
  '50k': () => {
    const src = path.join(data, 'tosca_hires', 'michael0.off');
    const S = readOff(src);
    const j = jitteredCopy(S, 7);
    const tgt = path.join(tmp, 'michael0_jittered_reordered.off');
    writeOff(tgt, j.mesh);
    const gtMap = path.join(tmp, 'michael0_gt_map.txt');
    fs.writeFileSync(gtMap, Array.from(j.perm).join('\n') + '\n');
    return { label: `TOSCA michael0 → reordered copy, jitter σ = 0.05 × mean edge`, src, tgt, S, T: j.mesh, gt: ['--gt', gtMap],
      flipGt: landmarkGt('michael', j.perm) };
  },
  qam: () => {
    const dir = path.join(data, 'shrec07_watertight');
    const src = path.join(dir, '241.off'), tgt = path.join(dir, '245.off');
    const S = readOff(src), T = readOff(tgt);
    const c = (f) => path.join(dir, 'corres', f);
    return { label: "SHREC'07 241 → 245 (largest QAP search seen)", src, tgt, S, T,
      gt: ['--gt-src', c('241.vts'), '--gt-tgt', c('245.vts'), '--gt-base', 'auto'] };
  },
  '200k': () => {
    // Beyond MatchOptions::max_vertices (50 000): the target is michael0 subdivided once (every
    // triangle into four at its edge midpoints: 210 160 vertices, the first 52 565 the original
    // ones), the source the 50k pair's reordered, jittered copy. Both are matched as simplified
    // copies (core/include/meshmatch/mesh/mesh_simplify.h). Ground truth: copy vertex perm[i] ↔ original vertex i.
    const S0 = readOff(path.join(data, 'tosca_hires', 'michael0.off'));
    const j = jitteredCopy(S0, 7);
    const src = path.join(tmp, 'michael0_jittered_reordered.off');
    writeOff(src, j.mesh);
    const T = subdivided(S0);
    const tgt = path.join(tmp, 'michael0_subdivided.off');
    writeOff(tgt, T);
    const gt = new Int32Array(S0.nv);
    for (let i = 0; i < S0.nv; ++i) gt[j.perm[i]] = i;
    const gtMap = path.join(tmp, 'michael0_copy_to_subdivided_gt.txt');
    fs.writeFileSync(gtMap, Array.from(gt).join('\n') + '\n');
    return { label: 'TOSCA michael0 jittered copy (52 565) → michael0 subdivided (210 160), both simplified to 50 000', src, tgt, S: j.mesh, T,
      gt: ['--gt', gtMap], field: 'heat' };
  },
};

// Midpoint subdivision: each triangle into four; the input's vertices keep their indices.
function subdivided(m) {
  const mid = new Map();
  const V = Array.from(m.V), F = [];
  const at = (a, b) => {
    const key = a < b ? a * m.nv + b : b * m.nv + a;
    let k = mid.get(key);
    if (k === undefined) {
      k = V.length / 3;
      for (let c = 0; c < 3; ++c) V.push(0.5 * (m.V[3 * a + c] + m.V[3 * b + c]));
      mid.set(key, k);
    }
    return k;
  };
  for (let f = 0; f < m.nf; ++f) {
    const [a, b, c] = [m.F[3 * f], m.F[3 * f + 1], m.F[3 * f + 2]];
    const ab = at(a, b), bc = at(b, c), ca = at(c, a);
    F.push(a, ab, ca, ab, b, bc, ca, bc, c, ab, bc, ca);
  }
  return { V: Float64Array.from(V), F: Int32Array.from(F), nv: V.length / 3, nf: F.length / 3 };
}

// `meshmatch evaluate` of a map (array or file) against p.gt: { mean, under, meanSym, underSym,
// flip } where flip = errors against the direct / the flipped ground truth (p.flipGt if given:
// landmarks, else p.gt's own .sym.vts).
function evaluate(p, map) {
  if (noEval) return { mean: NaN, under: NaN };
  let file = map;
  if (typeof map !== 'string') {
    file = path.join(tmp, 'eval_map.txt');
    fs.writeFileSync(file, Array.from(map).join('\n') + '\n');
  }
  const ev = (gt) => JSON.parse(execFileSync(cli, ['evaluate', p.src, p.tgt, file, ...gt, '--field', p.field ?? 'exact', '--max-pairs', '300'],
    { encoding: 'utf8', maxBuffer: 1 << 26 }).trim().split('\n').at(-1));
  const j = ev(p.gt);
  const r = { mean: j.mean_error, under: j['fraction_under_0.25'], meanSym: j.with_symmetry?.mean_error, underSym: j.with_symmetry?.['fraction_under_0.25'] };
  if (p.flipGt) {
    const l = ev(p.flipGt.slice(0, -1));
    r.flip = `${l.mean_error.toFixed(3)} / ${l.symmetric.mean_error.toFixed(3)} ${p.flipGt.at(-1)}`;
  } else if (j.symmetric) {
    r.flip = `${j.mean_error.toFixed(3)} / ${j.symmetric.mean_error.toFixed(3)} (${j.pairs} points)`;
  }
  return r;
}

const hasTime = fs.existsSync('/usr/bin/time');
function runNative(p, refine = true) {
  const map = path.join(tmp, 'map.txt'), rep = path.join(tmp, 'report.json');
  const argv = ['match', p.src, p.tgt, '--out', map, '--report', rep, ...(finalists ? ['--finalists', finalists] : []), ...(oneFeatureSet ? ['--one-feature-set'] : []),
    ...(refine ? [] : ['--no-refine'])];
  const t0 = performance.now();
  const r = hasTime ? spawnSync('/usr/bin/time', ['-v', cli, ...argv], { encoding: 'utf8', maxBuffer: 1 << 26 })
    : spawnSync(cli, argv, { encoding: 'utf8', maxBuffer: 1 << 26 });
  const wall = (performance.now() - t0) / 1000;
  if (r.status !== 0) throw new Error(`native match failed (${r.status}): ${r.stdout}\n${r.stderr}`);
  const j = JSON.parse(fs.readFileSync(rep, 'utf8'));
  const rss = hasTime ? Number((/Maximum resident set size \(kbytes\): (\d+)/.exec(r.stderr) ?? [])[1]) * 1024 : NaN;
  const stages = Object.fromEntries(STAGES.map((s) => [s, j.seconds[s] ?? 0]));
  const total = STAGES.reduce((a, s) => a + stages[s], 0);
  return { stages, total, wall, rss, gap: j.qap.gap, certified: j.qap.certified_optimal, acc: evaluate(p, map) };
}

async function runWasm(p, build, refine = true) {
  const engine = await createEngine({ threads: build === 'mt' });
  try {
    const a = await engine.loadMesh(fs.readFileSync(p.src), 'off');
    const b = await engine.loadMesh(fs.readFileSync(p.tgt), 'off');
    const t0 = performance.now();
    const m = await engine.match(a.id, b.id, { ...(finalists ? { finalists: Number(finalists) } : {}), ...(oneFeatureSet ? { secondFeatureSet: false } : {}), ...(refine ? {} : { refine: false }) });
    const wall = (performance.now() - t0) / 1000;
    const mem = await engine.memoryStats();
    const stages = Object.fromEntries(STAGES.map((s) => [s, m.seconds[s] ?? 0]));
    return { stages, total: m.seconds.total, wall, heap: mem.wasmHeapBytes, gap: m.qap.gap, certified: m.qap.certified,
      acc: evaluate(p, m.sourceToTarget) };
  } finally {
    engine.terminate();
  }
}

console.log(`pairs ${pairNames.join(', ')}; builds ${builds.join(', ')}; best of ${repeats}`);
console.log(`node ${process.version}, ${os.cpus()[0]?.model ?? 'cpu'} x${os.cpus().length}`);
const rows = [];
try {
  for (const name of pairNames) {
    if (!PAIRS[name]) throw new Error(`unknown pair ${name} (5k, 12k, 28k, 50k, 200k, qam)`);
    const p = PAIRS[name]();
    console.log(`${name}: ${p.label} (${p.S.nv} → ${p.T.nv} vertices)`);
    const runs = { native: [], ...Object.fromEntries(builds.map((b) => [b, []])) };
    if (refineCompare) for (const b of ['native', ...builds]) runs[`${b} no-refine`] = [];
    for (let rep = 0; rep < repeats; ++rep) {
      if (native) {
        const r = runNative(p);
        runs.native.push(r);
        console.log(`  native: total ${r.total.toFixed(2)} s (wall ${r.wall.toFixed(2)} s) ` + STAGES.map((s) => `${s} ${r.stages[s].toFixed(2)}`).join(', '));
        if (refineCompare) {
          const r0 = runNative(p, false);
          runs['native no-refine'].push(r0);
          console.log(`  native no-refine: total ${r0.total.toFixed(2)} s`);
        }
      }
      for (const b of builds) {
        const r = await runWasm(p, b);
        runs[b].push(r);
        console.log(`  wasm ${b}: total ${r.total.toFixed(2)} s (wall ${r.wall.toFixed(2)} s) ` + STAGES.map((s) => `${s} ${r.stages[s].toFixed(2)}`).join(', ') +
          `, heap ${(r.heap / 2 ** 20).toFixed(0)} MiB`);
        if (refineCompare) {
          const r0 = await runWasm(p, b, false);
          runs[`${b} no-refine`].push(r0);
          console.log(`  wasm ${b} no-refine: total ${r0.total.toFixed(2)} s, heap ${(r0.heap / 2 ** 20).toFixed(0)} MiB`);
        }
      }
    }
    rows.push({ name, p, runs });
  }
} finally {
  fs.rmSync(tmp, { recursive: true, force: true });
}

const bestRun = (rs) => rs.reduce((a, b) => (b.total < a.total ? b : a));
let md = `# End-to-end matching: WebAssembly vs native CLI\n\n` +
  `${oneFeatureSet ? 'One feature set (--one-feature-set / secondFeatureSet: false), otherwise default' : 'Default'} options on both sides (MatchOptions of core/include/meshmatch/matcher/matcher.h). Seconds per stage ` +
  `timed in C++ (native: the \`--report\` JSON's "seconds"; WASM: \`match.seconds\`); total = sum of the stages; wall = ` +
  `process (native, incl. reading the meshes) or the \`match()\` call (WASM, incl. the worker round trip and the transfer ` +
  `of the maps); best of ${repeats} by total. Native geodesic batches use all cores (${os.cpus().length}); the WASM st build ` +
  `runs on one thread. Heap: WASM memory after the run (= its peak); native: peak RSS of the process. Accuracy ` +
  `(\`meshmatch evaluate\`, exact geodesics, 300 ground-truth pairs): mean normalized geodesic error and fraction under 0.25 ` +
  `(in parentheses: allowing the symmetric flip per point, where a dense flipped ground truth exists); last column: mean ` +
  `error against the direct and against the left/right-flipped ground truth (BCICP .sym.vts, or the TOSCA landmarks with ` +
  `their .sym.info pairs) — a map that is the symmetric flip has the second number small. ` +
  `node ${process.version}, ${os.cpus()[0]?.model ?? 'cpu'} ×${os.cpus().length}.\n\n`;
md += `| pair | vertices | run | ${STAGES.join(' | ')} | total (s) | wall (s) | ×native | QAP gap | certified | memory | mean err | < 0.25 | err direct / flipped GT |\n`;
md += `|---|---:|---|${STAGES.map(() => '---:|').join('')}---:|---:|---:|---:|---|---:|---:|\n`;
const notes = [];
for (const { name, p, runs } of rows) {
  const nat = runs.native.length ? bestRun(runs.native) : null;
  for (const run of Object.keys(runs)) {
    if (!runs[run].length) continue;
    const r = bestRun(runs[run]);
    const mem = run.startsWith('native') ? (Number.isFinite(r.rss) ? `${(r.rss / 2 ** 20).toFixed(0)} MiB RSS` : '–') : `${(r.heap / 2 ** 20).toFixed(0)} MiB heap`;
    md += `| ${name}: ${p.label} | ${p.S.nv} → ${p.T.nv} | ${run.startsWith('native') ? run.replace('native', 'native CLI') : `wasm ${run}`} | ` +
      STAGES.map((s) => r.stages[s].toFixed(2)).join(' | ') +
      ` | ${r.total.toFixed(2)} | ${r.wall.toFixed(2)} | ${nat && run !== 'native' ? (r.total / nat.total).toFixed(2) : ''} | ` +
      `${r.gap === 0 ? '0' : r.gap.toExponential(1)} | ${r.certified ? 'yes' : 'no'} | ${mem} | ` +
      `${r.acc.mean.toFixed(3)}${r.acc.meanSym !== undefined ? ` (${r.acc.meanSym.toFixed(3)})` : ''} | ` +
      `${(100 * r.acc.under).toFixed(1)} %${r.acc.underSym !== undefined ? ` (${(100 * r.acc.underSym).toFixed(1)} %)` : ''} | ${r.acc.flip ?? '–'} |\n`;
  }
  if (refineCompare)
    for (const b of ['native', ...builds]) {
      if (!runs[b].length || !runs[`${b} no-refine`].length) continue;
      const on = bestRun(runs[b]), off = bestRun(runs[`${b} no-refine`]);
      const mem = (r) => (b === 'native' ? r.rss : r.heap);
      const acc = Number.isFinite(on.acc.mean) ? `; mean error ${off.acc.mean.toFixed(4)} → ${on.acc.mean.toFixed(4)}` : '';
      notes.push(`- ${name} ${b}: refine on / off total ${on.total.toFixed(2)} / ${off.total.toFixed(2)} s = **${(on.total / off.total).toFixed(2)}×** ` +
        `(target ≤ 1.3×), peak ${b === 'native' ? 'RSS' : 'heap'} ${(mem(on) / 2 ** 20).toFixed(0)} / ${(mem(off) / 2 ** 20).toFixed(0)} MiB = **${(mem(on) / mem(off)).toFixed(2)}×** (target ≤ 1.2×)${acc}.`);
    }
  if (name === '5k')
    for (const b of builds)
      if (runs[b].length) notes.push(`- 5k pair in ≤ 10 s in WASM (${b}): ${bestRun(runs[b]).wall.toFixed(2)} s call wall — ${bestRun(runs[b]).wall <= 10 ? '**met**' : '**MISSED**'}.`);
  if (name === '50k')
    for (const b of builds)
      if (runs[b].length) {
        const h = bestRun(runs[b]).heap;
        notes.push(`- Peak WASM heap for the 50k pair ≤ 1 GB (${b}): ${(h / 1e9).toFixed(2)} GB = ${(h / 2 ** 20).toFixed(0)} MiB — ${h <= 1e9 ? '**met**' : '**MISSED**'}.`);
      }
}
md += '\n' + notes.join('\n') + '\n';
console.log('\n' + md);
fs.mkdirSync(outDir, { recursive: true });
fs.writeFileSync(path.join(outDir, 'match_wasm.md'), md);
console.log(`wrote ${path.relative(root, path.join(outDir, 'match_wasm.md'))}`);
