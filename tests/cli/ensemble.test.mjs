// The CLI contract of `meshmatch ensemble`: the files it writes (and nothing half-written or
// left over), its JSON summary, and its errors: fewer than 3 meshes, an unreadable mesh (named),
// bad options, an --out that is a file.
import assert from 'node:assert/strict';
import { spawnSync } from 'node:child_process';
import { existsSync, mkdtempSync, readdirSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { dirname, join, resolve } from 'node:path';
import { test } from 'node:test';
import { fileURLToPath } from 'node:url';
import { shapeOff } from '../shapes.mjs';

const root = resolve(dirname(fileURLToPath(import.meta.url)), '..', '..');
const bin = join(root, 'build', 'native', 'meshmatch');
const run = (...args) => spawnSync(bin, ['ensemble', ...args], { encoding: 'utf8', timeout: 300_000 });
const lastError = (r) => JSON.parse(r.stderr.trim().split('\n').pop());

test('meshmatch ensemble: outputs, summary, errors', () => {
  const dir = mkdtempSync(join(tmpdir(), 'meshmatch-ensemble-'));
  try {
    const meshes = [[1, 1, 1], [1.2, 0.9, 1], [0.9, 1.1, 1.2]].map((abc, i) => {
      const f = join(dir, `s${i}.off`);
      writeFileSync(f, shapeOff(40, 16, ...abc));
      return f;
    });
    const out = join(dir, 'out');
    const ok = run(...meshes, '--out', out, '--iterations', '3', '--one-feature-set', '--seed', '7');
    assert.equal(ok.status, 0, ok.stderr);
    const s = JSON.parse(ok.stdout);
    assert.equal(s.shapes, 3);
    assert.equal(s.hub, 0);
    assert.equal(s.vertices, 640);
    assert.equal(s.modes, 2);
    assert.equal(s.iterations, 3);
    for (const k of ['initial', 'optimized']) {
      assert.ok(s.compactness[k] > 0 && s.compactness[k] <= 1 + 1e-12);
      assert.ok(s.generalization[k] >= 0 && s.specificity[k] > 0);
    }
    assert.deepEqual(readdirSync(out).sort(), ['maps', 'model.glb', 'model.json', 'points']);
    assert.deepEqual(readdirSync(join(out, 'maps')).sort(), ['1.txt', '2.txt']);
    assert.deepEqual(readdirSync(join(out, 'points')).sort(), ['1.txt', '2.txt']);
    assert.deepEqual(readdirSync(dir).filter((f) => f.includes('partial')), [], 'no staging folder left');
    const model = JSON.parse(readFileSync(join(out, 'model.json'), 'utf8'));
    assert.equal(model.sigma.length, 2);
    assert.equal(model.coefficients.length, 3);
    assert.equal(model.energy.length, 4);
    assert.equal(model.initial.compactness.length, 2);
    for (const j of [1, 2]) {
      const lines = readFileSync(join(out, 'points', `${j}.txt`), 'utf8').trim().split('\n');
      assert.equal(lines.length, 640);
      const [f, ...b] = lines[0].split(/\s+/).map(Number);
      assert.ok(Number.isInteger(f) && f >= 0 && Math.abs(b[0] + b[1] + b[2] - 1) < 1e-6);
    }
    // rerun into the existing folder: files replaced one by one, still nothing left over
    const again = run(...meshes, '--out', out, '--iterations', '3', '--one-feature-set', '--seed', '7');
    assert.equal(again.status, 0, again.stderr);
    assert.deepEqual(readdirSync(dir).filter((f) => f.includes('partial')), []);
    assert.equal(readFileSync(join(out, 'maps', '1.txt'), 'utf8').split('\n').length, 641);
    // the default: consistent maps (the hub's 2 matches and the ring's 1: every pair of 3), synchronized in 2 rounds
    assert.equal(model.synchronization.length, 2, 'consistent maps by default');
    assert.equal(model.matches, 3);
    assert.equal(s.matches, 3);
    // --sync-neighbours 0: the hub's matches only, no synchronization
    const hubOnly = join(dir, 'hub');
    const ho = run(...meshes, '--out', hubOnly, '--sync-neighbours', '0', '--iterations', '3', '--one-feature-set', '--seed', '7');
    assert.equal(ho.status, 0, ho.stderr);
    assert.equal(JSON.parse(ho.stdout).matches, 2);
    assert.deepEqual(JSON.parse(readFileSync(join(hubOnly, 'model.json'), 'utf8')).synchronization, [], 'the hub only: no synchronization');

    // every pair matched, then the maps synchronized (map_synchronization.h): one entry per round
    const all = join(dir, 'all');
    const sync = run(...meshes, '--out', all, '--hub', 'auto', '--sync-rounds', '3', '--iterations', '2', '--one-feature-set');
    assert.equal(sync.status, 0, sync.stderr);
    const ms = JSON.parse(readFileSync(join(all, 'model.json'), 'utf8'));
    assert.equal(ms.synchronization.length, 3);
    for (const f of ms.synchronization) assert.ok(f >= 0 && f <= 1, `changed fraction ${f}`);
    assert.ok(JSON.parse(sync.stdout).hub >= 0 && JSON.parse(sync.stdout).hub < 3);
    // a fixed hub and its neighbours (here the other two matched too), then synchronized: the hub stays
    const near = join(dir, 'near');
    const nr = run(...meshes, '--out', near, '--sync-neighbours', '2', '--ring-max-vertices', '300', '--iterations', '2', '--one-feature-set');
    assert.equal(nr.status, 0, nr.stderr);
    assert.equal(JSON.parse(nr.stdout).hub, 0);
    assert.equal(JSON.parse(readFileSync(join(near, 'model.json'), 'utf8')).synchronization.length, 2, 'the default 2 rounds');

    // errors: exit 2 for usage, 3 for the input; an unreadable mesh is named; nothing written
    const bad = join(dir, 'bad.off');
    writeFileSync(bad, 'OFF\n3 1 0\n0 0 0\nnan 0 0\n0 1 0\n3 0 1 2\n');
    const none = join(dir, 'none');
    const cases = [
      [[meshes[0], meshes[1], '--out', none], 2, 'usage'],
      [[...meshes, '--out', none, '--hub', '3'], 2, 'usage'],
      [[...meshes, '--out', none, '--sync-neighbours', '0', '--sync-rounds', '2'], 2, 'usage'],
      [[...meshes, '--out', none, '--sync-neighbours', '0', '--ring-max-vertices', '500'], 2, 'usage'],
      [[...meshes, '--out', none, '--hub', 'auto', '--ring-max-vertices', '500'], 2, 'usage'],
      [[...meshes, '--out', none, '--ring-max-vertices', '-1'], 2, 'usage'],
      [[...meshes, '--out', none, '--hub', 'auto', '--sync-rounds', '-1'], 2, 'usage'],
      [[...meshes, '--out', none, '--hub', 'auto', '--sync-neighbours', '2'], 2, 'usage'],
      [[...meshes, '--out', none, '--sync-neighbours', '-1'], 2, 'usage'],
      [[...meshes, '--out', none, '--sync-neighbours', '2', '--maps', dir], 2, 'usage'],
      [[...meshes, '--out', none, '--modes', '3'], 2, 'usage'],
      [[...meshes, '--out', none, '--iterations', '-1'], 2, 'usage'],
      [[...meshes], 2, 'usage'],
      [[...meshes, '--out', meshes[0]], 2, 'usage'],
      [[meshes[0], bad, meshes[2], '--out', none], 3, 'invalid_mesh'],
      [[meshes[0], meshes[1], join(dir, 'missing.off'), '--out', none], 3, 'io'],
    ];
    for (const [args, status, kind] of cases) {
      const r = run(...args);
      assert.equal(r.status, status, `${args.join(' ')}: ${r.stderr}`);
      const e = lastError(r);
      assert.equal(e.kind, kind, `${args.join(' ')}: ${JSON.stringify(e)}`);
      assert.ok(!existsSync(none), `${args.join(' ')}: wrote ${none}`);
    }
    const named = lastError(run(meshes[0], bad, meshes[2], '--out', none));
    assert.match(named.error, /input 1 \('.*bad\.off'\)/);
  } finally {
    rmSync(dir, { recursive: true, force: true });
  }
});
