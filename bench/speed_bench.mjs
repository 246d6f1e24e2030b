#!/usr/bin/env node
// meshmatch — the matcher's speed against a baseline build, side by side in one run (issue
// "speed"): per pair and build (native CLI, WASM single-threaded, WASM threaded) the wall time
// of today's and of the baseline's binary, alternately on the same machine; whether their maps
// are byte-identical; the peak memory; and today's per-sub-step profile (MatchResult::profile).
//
//   node bench/speed_bench.mjs --baseline DIR [--pairs faust,tosca,scape,...|all] [--builds native,st,mt]
//        [--repeats 1] [--fast] [--warm] [--data DIR] [--out bench/out] [--profile]
//
// DIR: a checkout of the baseline revision built like this one (DIR/build/native/meshmatch and
// DIR/dist/meshmatch/meshmatch.mjs): `bash scripts/build_baseline.sh REV DIR` makes one.
// --fast: today's binary also with the page's "fast" setting (one feature-set run:
// secondFeatureSet false; CLI --one-feature-set); its maps differ by
// design, so the table gives their time only (their accuracy: bench/README "Speed").
// --profile: print today's profile of every run.
// --warm: each WASM run's engine first matches the page's default pair (web/assets/default_{a,b}.glb,
// 3394 vertices, all defaults), as the page does by itself when it loads, and only then the timed
// pair. V8 compiles WebAssembly lazily and optimizes a function only once it has run a while, so
// the first match in a fresh engine also pays for compiling (about 0.6 s of a 5k pair in the
// threaded build on the 2-core VM, 25 Dec); on the page a user's pair is never that first match.
// Without --warm every run is an engine's first match (what a Node script calling createEngine()
// then match() once sees).
// Native wall time includes process start and reading the meshes; WASM: the match() call
// (a fresh engine per run; memoryStats().wasmHeapBytes after it is the engine's peak heap).
// Native peak: the resident set (/usr/bin/time -f %M). Maps: MD5 of both dense maps and the
// vertex-to-point map. Results: stdout and OUT/speed.md.
import { spawnSync } from 'node:child_process';
import { createHash } from 'node:crypto';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { argParser, root } from './cli_args.mjs';

const { opt, flag } = argParser();
const baseline = opt('--baseline', '');
if (!baseline) {
  console.error('speed_bench: --baseline DIR is required (bash scripts/build_baseline.sh REV DIR builds one)');
  process.exit(2);
}
const data = path.resolve(opt('--data', path.join(root, '..', 'shared', 'data')));
const outDir = path.resolve(opt('--out', path.join(root, 'bench', 'out')));
const builds = opt('--builds', 'native,st,mt').split(',').filter(Boolean);
const repeats = Number(opt('--repeats', '1'));
const fast = flag('--fast');
const warm = flag('--warm');
const warmPair = ['default_a.glb', 'default_b.glb'].map((f) => fs.readFileSync(path.join(root, 'web', 'assets', f)));
const showProfile = flag('--profile');

// The pairs: a 5k pair of each dataset the matcher is benchmarked on, and SCAPE's 12.5k.
const F = (a, b) => [`faust_5k_bcicp/${a}.off`, `faust_5k_bcicp/${b}.off`];
const T = (a, b) => [`tosca_5k_bcicp/${a}.off`, `tosca_5k_bcicp/${b}.off`];
const PAIRS = {
  faust: F('tr_reg_000', 'tr_reg_001'),
  faust2: F('tr_reg_010', 'tr_reg_012'),
  faust3: F('tr_reg_021', 'tr_reg_023'),
  tosca: T('cat0', 'cat1'),
  tosca2: T('michael0', 'michael2'),
  tosca3: T('horse0', 'horse5'),
  tosca4: T('wolf0', 'wolf1'),
  shrec: ['shrec07_watertight/381.off', 'shrec07_watertight/382.off'],
  shrec2: ['shrec07_watertight/241.off', 'shrec07_watertight/242.off'],
  scape: ['scape/mesh000.off', 'scape/mesh004.off'],
};
const pairNames = opt('--pairs', 'faust,tosca,scape').split(',').filter(Boolean);
const names = pairNames.includes('all') ? Object.keys(PAIRS) : pairNames;
for (const n of names) if (!PAIRS[n]) throw new Error(`unknown pair ${n} (${Object.keys(PAIRS).join(', ')}, all)`);

const sides = {
  today: { cli: path.join(root, 'build', 'native', 'meshmatch'), dist: path.join(root, 'dist', 'meshmatch', 'meshmatch.mjs') },
  baseline: { cli: path.join(baseline, 'build', 'native', 'meshmatch'), dist: path.join(baseline, 'dist', 'meshmatch', 'meshmatch.mjs') },
};
for (const [who, s] of Object.entries(sides))
  for (const p of builds.includes('native') ? [s.cli] : [])
    if (!fs.existsSync(p)) throw new Error(`${who}: ${p} not found`);
const engines = {};
for (const [who, s] of Object.entries(sides))
  if (builds.some((b) => b !== 'native')) engines[who] = (await import(s.dist)).createEngine;

const md5 = (buf) => createHash('md5').update(buf).digest('hex');
const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'meshmatch-speed-'));

function runNative(who, src, tgt, extra) {
  const out = path.join(tmp, `${who}.map`), rev = path.join(tmp, `${who}.rev`), pts = path.join(tmp, `${who}.pts`), rep = path.join(tmp, `${who}.json`);
  const args = ['-f', '%e %M', sides[who].cli, 'match', src, tgt, '--out', out, '--out-reverse', rev, '--out-points', pts, '--report', rep, ...extra];
  const r = spawnSync('/usr/bin/time', args, { encoding: 'utf8', maxBuffer: 1 << 26 });
  if (r.status !== 0) throw new Error(`${who} native: ${r.stderr}`);
  const [wall, kb] = r.stderr.trim().split('\n').pop().split(' ').map(Number);
  const j = JSON.parse(fs.readFileSync(rep, 'utf8'));
  const maps = md5(Buffer.concat([fs.readFileSync(out), fs.readFileSync(rev), fs.readFileSync(pts)]));
  return { wall, peakMB: kb / 1024, maps, profile: j.profile ?? [], seconds: j.seconds };
}

async function runWasm(who, build, src, tgt, options) {
  const engine = await engines[who]({ threads: build === 'mt' });
  try {
    if (warm) {  // the page's default match first (not timed), then its meshes and match freed
      const [wa, wb] = [await engine.loadMesh(warmPair[0], 'glb'), await engine.loadMesh(warmPair[1], 'glb')];
      const wm = await engine.match(wa.id, wb.id, {});
      await engine.freeMatch(wm.id);
      await engine.freeMesh(wa.id);
      await engine.freeMesh(wb.id);
    }
    const a = await engine.loadMesh(fs.readFileSync(src), 'off');
    const b = await engine.loadMesh(fs.readFileSync(tgt), 'off');
    const t0 = performance.now();
    const m = await engine.match(a.id, b.id, options);
    const wall = (performance.now() - t0) / 1000;
    const mem = await engine.memoryStats();
    const pts = m.sourceToTargetPoints;
    const bytes = (a) => Buffer.from(a.buffer, a.byteOffset, a.byteLength);
    const maps = md5(Buffer.concat([bytes(m.sourceToTarget), bytes(m.targetToSource), bytes(pts.faces), bytes(pts.barycentric)]));
    return { wall, peakMB: mem.wasmHeapBytes / 2 ** 20, maps, profile: m.profile ?? [], seconds: m.seconds };
  } finally {
    engine.terminate();
  }
}

const best = (runs) => runs.reduce((a, b) => (b.wall < a.wall ? b : a));
const rows = [];
console.log(`baseline ${baseline}; pairs ${names.join(', ')}; builds ${builds.join(', ')}; best of ${repeats}${fast ? '; with --fast' : ''}` +
  `${warm ? '; WASM: after the default pair in the same engine (--warm)' : '; WASM: an engine\'s first match'}`);
console.log(`node ${process.version}, ${os.cpus()[0]?.model ?? 'cpu'} x${os.cpus().length}, load ${os.loadavg()[0].toFixed(2)}`);
try {
  for (const name of names) {
    const [s, t] = PAIRS[name].map((f) => path.join(data, f));
    if (!fs.existsSync(s) || !fs.existsSync(t)) {
      console.log(`${name}: not in ${data}, skipped`);
      continue;
    }
    for (const build of builds) {
      const run = (who, variant) =>
        build === 'native'
          ? runNative(who, s, t, variant === 'fast' ? ['--one-feature-set'] : [])
          : runWasm(who, build, s, t, variant === 'fast' ? { secondFeatureSet: false } : {});
      const res = { baseline: [], today: [], fast: [] };
      for (let k = 0; k < repeats; ++k) {
        res.baseline.push(await run('baseline'));
        res.today.push(await run('today'));
        if (fast) res.fast.push(await run('today', 'fast'));
      }
      const b = best(res.baseline), d = best(res.today), f = fast ? best(res.fast) : null;
      const row = { pair: name, build, baseline: b.wall, today: d.wall, ratio: d.wall / b.wall, same: b.maps === d.maps,
        peakBaseline: b.peakMB, peakToday: d.peakMB, fast: f?.wall ?? null, profile: d.profile };
      rows.push(row);
      console.log(`${name.padEnd(7)} ${build.padEnd(6)} baseline ${b.wall.toFixed(2)} s  today ${d.wall.toFixed(2)} s  ×${row.ratio.toFixed(2)}` +
        `  maps ${row.same ? 'identical' : 'DIFFER'}  peak ${b.peakMB.toFixed(0)} → ${d.peakMB.toFixed(0)} MB` + (f ? `  fast ${f.wall.toFixed(2)} s` : ''));
      if (showProfile) for (const e of d.profile) console.log(`    ${e.name.padEnd(36)} ${e.seconds.toFixed(3)} s ×${e.count}`);
    }
  }
} finally {
  fs.rmSync(tmp, { recursive: true, force: true });
}
fs.mkdirSync(outDir, { recursive: true });
const md = ['| pair | build | baseline s | today s | today ÷ baseline | maps | peak MB (baseline → today) |' + (fast ? ' fast s |' : ''),
  '|---|---|---|---|---|---|---|' + (fast ? '---|' : '')];
for (const r of rows)
  md.push(`| ${r.pair} | ${r.build} | ${r.baseline.toFixed(2)} | ${r.today.toFixed(2)} | ${r.ratio.toFixed(2)} | ${r.same ? 'identical' : '**differ**'} | ` +
    `${r.peakBaseline.toFixed(0)} → ${r.peakToday.toFixed(0)} |` + (fast ? ` ${r.fast.toFixed(2)} |` : ''));
// Today's profile per pair, one column per build (MatchResult::profile: wall seconds per
// sub-step; steps that ran concurrently each count their own seconds).
for (const name of [...new Set(rows.map((r) => r.pair))]) {
  const rs = rows.filter((r) => r.pair === name);
  const steps = [...new Set(rs.flatMap((r) => r.profile.map((e) => e.name)))];
  md.push('', `Profile of today's ${name} run (seconds; ×N: times the step ran):`, '',
    `| step | ${rs.map((r) => r.build).join(' | ')} |`, `|---|${rs.map(() => '---:').join('|')}|`);
  for (const step of steps)
    md.push(`| ${step} | ${rs.map((r) => { const e = r.profile.find((x) => x.name === step); return e ? `${e.seconds.toFixed(3)}${e.count > 1 ? ` ×${e.count}` : ''}` : '–'; }).join(' | ')} |`);
  md.push(`| **wall** | ${rs.map((r) => `**${r.today.toFixed(2)}**`).join(' | ')} |`);
}
fs.writeFileSync(path.join(outDir, 'speed.md'), md.join('\n') + '\n');
fs.writeFileSync(path.join(outDir, 'speed.json'), JSON.stringify(rows, null, 1));
console.log(md.join('\n'));
if (rows.some((r) => !r.same)) {
  console.log('speed_bench: some maps differ from the baseline');
  process.exitCode = 1;
}
