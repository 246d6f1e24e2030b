// npm package smoke test: `npm pack` holds the engine (dist/meshmatch: st + mt builds, worker,
// types), README.md and LICENSE only — never test meshes, tests/ or ../shared; the tarball
// installs offline with zero dependencies into an empty folder, and examples/node-match.mjs
// runs the automatic matcher there through `import 'meshmatch'`, in both builds.
import assert from 'node:assert/strict';
import { spawnSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { after, before, test } from 'node:test';
import { fileURLToPath } from 'node:url';

const root = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..', '..');
const DEFAULT_A = path.join(root, 'web', 'assets', 'default_a.glb');
const DEFAULT_B = path.join(root, 'web', 'assets', 'default_b.glb');
const STAGES = ['prepare', 'features', 'qap', 'pmf', 'align', 'refine'];

function run(cmd, args, cwd, timeout = 120000) {
  const r = spawnSync(cmd, args, { cwd, encoding: 'utf8', timeout, maxBuffer: 1 << 26, env: { ...process.env, npm_config_update_notifier: 'false' } });
  assert.equal(r.status, 0, `${cmd} ${args.join(' ')} failed (status ${r.status}, signal ${r.signal}):\n${r.stdout}\n${r.stderr}`);
  return r.stdout;
}

let tmp, tarball, files;
before(() => {
  tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'meshmatch-pack-'));
  const packDir = path.join(tmp, 'pack');
  fs.mkdirSync(packDir);
  const out = JSON.parse(run('npm', ['pack', '--json', '--ignore-scripts', '--pack-destination', packDir], root));
  assert.equal(out.length, 1);
  tarball = path.join(packDir, out[0].filename);
  files = out[0].files.map((f) => f.path);
});
after(() => {
  if (tmp) fs.rmSync(tmp, { recursive: true, force: true });
});

test('npm pack: the engine, its types, README and LICENSE — nothing else', () => {
  assert.ok(fs.existsSync(tarball), tarball);
  const allowed = (p) => p.startsWith('dist/meshmatch/') || ['package.json', 'README.md', 'LICENSE'].includes(p);
  for (const p of files) {
    assert.ok(allowed(p), `unexpected file in the package: ${p}`);
    assert.ok(!/\.(off|ply|obj|glb|gltf)$/i.test(p), `a mesh in the package: ${p}`);
    assert.ok(!p.startsWith('tests/') && !p.includes('shared/') && !p.startsWith('web/'), p);
  }
  for (const want of ['package.json', 'README.md', 'LICENSE', 'dist/meshmatch/meshmatch.mjs', 'dist/meshmatch/worker.mjs',
    'dist/meshmatch/meshmatch.d.mts']) assert.ok(files.includes(want), `missing ${want}`);
  for (const build of ['st', 'mt'])
    for (const f of ['meshmatch_engine.mjs', 'meshmatch_engine.wasm', 'meshmatch_engine_node.cjs', 'meshmatch_engine_node.wasm'])
      assert.ok(files.includes(`dist/meshmatch/${build}/${f}`), `missing ${build}/${f}`);
  assert.ok(files.some((p) => /^dist\/meshmatch\/mt\/.*\.worker\.js$/.test(p)), 'the pthread worker scripts of the threaded build');
  const size = fs.statSync(tarball).size;
  assert.ok(size < 8 << 20, `tarball ${size} bytes`);
});

test('installs offline with zero dependencies; the example matches the default pair (st and mt)', () => {
  const app = path.join(tmp, 'app');
  fs.mkdirSync(app);
  fs.writeFileSync(path.join(app, 'package.json'), JSON.stringify({ name: 'meshmatch-smoke', version: '1.0.0', private: true }));
  run('npm', ['install', '--offline', '--no-audit', '--no-fund', '--ignore-scripts', tarball], app);
  const nm = path.join(app, 'node_modules');
  const installed = fs.readdirSync(nm).filter((d) => !d.startsWith('.'));
  assert.deepEqual(installed, ['meshmatch'], 'zero dependencies');
  const pkg = JSON.parse(fs.readFileSync(path.join(nm, 'meshmatch', 'package.json'), 'utf8'));
  assert.equal(pkg.dependencies, undefined);
  assert.ok(fs.existsSync(path.join(nm, 'meshmatch', pkg.exports['.'].types)), 'types');
  assert.ok(fs.existsSync(path.join(nm, 'meshmatch', pkg.exports['.'].import)), 'import');
  fs.copyFileSync(path.join(root, 'examples', 'node-match.mjs'), path.join(app, 'node-match.mjs'));
  for (const threads of [false, true]) {
    const out = run('node', ['node-match.mjs', DEFAULT_A, DEFAULT_B, ...(threads ? ['--threads'] : [])], app, 180000);
    const s = JSON.parse(out);
    assert.equal(s.threaded, threads);
    assert.equal(s.source.vertices, 3394);
    assert.equal(s.target.vertices, 3394);
    assert.deepEqual(s.stages, STAGES);
    assert.ok(s.featurePoints >= 3, `${s.featurePoints} feature points`);
    assert.equal(s.qap.certified, true);
    assert.ok(s.qap.lowerBound <= s.qap.upperBound + 1e-9);
    assert.ok(s.solutions.length >= 1 && s.solutions.length <= 3, 'at most --k-best 3 solutions');
    for (let k = 1; k < s.solutions.length; ++k) assert.ok(s.solutions[k] >= s.solutions[k - 1]);
    assert.ok(s.chosen >= 0 && s.chosen < s.solutions.length + s.flips);
    assert.ok(s.sparse >= 3 && s.dense >= s.sparse, `${s.sparse} sparse, ${s.dense} dense`);
    assert.equal(s.sourceToTarget, 3394);
    assert.equal(s.targetToSource, 3394);
    assert.ok(s.head.every((v) => Number.isInteger(v) && v >= 0 && v < 3394));
    // The refine stage ran; the first vertex's point is on a target face, weights summing to 1.
    assert.equal(s.refinement.method, 'spectral-upsampling');
    assert.ok(s.refinement.errorProxyAfter < s.refinement.errorProxyBefore, JSON.stringify(s.refinement));
    assert.ok(Number.isInteger(s.firstPoint.face) && s.firstPoint.face >= 0);
    assert.ok(Math.abs(s.firstPoint.barycentric.reduce((a, b) => a + b, 0) - 1) < 1e-4 && s.firstPoint.barycentric.every((w) => w >= 0));
    assert.ok(s.seconds.total > 0 && s.wasmHeapBytes >= 64 << 20);
  }
  // Missing file → the documented {"error","kind"} line and exit status 1.
  const r = spawnSync('node', ['node-match.mjs', path.join(app, 'nope.off'), DEFAULT_B], { cwd: app, encoding: 'utf8' });
  assert.equal(r.status, 1);
  assert.equal(JSON.parse(r.stderr.trim().split('\n').pop()).kind, 'io');
});

// TypeScript (ESM, moduleResolution nodenext) reads the installed package's types as ESM and
// type-checks examples/typescript/match.mts; a wrongly typed option must fail the same check.
test('the types: tsc --noEmit accepts the TypeScript example and rejects a wrongly typed option', () => {
  const app = path.join(tmp, 'ts');
  fs.mkdirSync(app);
  fs.writeFileSync(path.join(app, 'package.json'), JSON.stringify({ name: 'meshmatch-ts', version: '1.0.0', private: true, type: 'module' }));
  run('npm', ['install', '--offline', '--no-audit', '--no-fund', '--ignore-scripts', tarball], app);
  const pkg = JSON.parse(fs.readFileSync(path.join(app, 'node_modules', 'meshmatch', 'package.json'), 'utf8'));
  assert.equal(pkg.exports['.'].types, './dist/meshmatch/meshmatch.d.mts');
  assert.equal(pkg.exports['./worker'], './dist/meshmatch/worker.mjs');
  fs.copyFileSync(path.join(root, 'examples', 'typescript', 'match.mts'), path.join(app, 'match.mts'));
  fs.writeFileSync(path.join(app, 'bad.mts'), [
    "import { createEngine } from 'meshmatch';",
    'const engine = await createEngine();',
    "await engine.match(0, 1, { kBest: 'eight' });", ''].join('\n'));
  const tsc = path.join(root, 'node_modules', 'typescript', 'bin', 'tsc');
  const check = (file) => spawnSync('node', [tsc, '--noEmit', '--strict', '--target', 'es2022', '--module', 'nodenext',
    '--moduleResolution', 'nodenext', '--typeRoots', path.join(root, 'node_modules', '@types'), '--types', 'node', file],
  { cwd: app, encoding: 'utf8', timeout: 120000 });
  const good = check('match.mts');
  assert.equal(good.status, 0, `tsc on the example:\n${good.stdout}${good.stderr}`);
  const bad = check('bad.mts');
  assert.notEqual(bad.status, 0, 'tsc accepted a string for kBest');
  assert.match(bad.stdout, /bad\.mts\(3,\d+\): error TS2322/);
});
