// Geodesics in the WASM engine (thesis ch. 3): distance fields vs the native CLI, landmark
// bounds (bracketing, exactness at landmarks, boundPairs = bounds), solver reuse, threads,
// and the error kinds of bad calls — both builds.
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { after, before, describe, test } from 'node:test';

import { spawnSync } from 'node:child_process';

import { api, BUILDS, cli, hasSharedData, nativeCli, sharedData, sharedMissing, tmpDir, torusOff, utf8 } from './helpers.mjs';

const { createEngine, MeshmatchError } = api;
const FAUST = path.join(sharedData, 'faust_reg_6890', 'tr_reg_000.off');
const WOLF = path.join(sharedData, 'tosca_hires', 'wolf0.off');
const noData = !hasSharedData && sharedMissing;

const isKind = (kind) => (e) => {
  assert.ok(e instanceof MeshmatchError, `expected a MeshmatchError, got ${e}`);
  assert.equal(e.kind, kind, `kind (message: ${e.message})`);
  return true;
};

/** `meshmatch distance MESH --source V [--field F]` as numbers (inf for unreachable). */
function nativeDistance(mesh, source, field) {
  const r = spawnSync(nativeCli, ['distance', mesh, '--source', String(source), '--field', field],
    { encoding: 'utf8', maxBuffer: 1 << 28 });
  assert.equal(r.status, 0, r.stderr);
  return r.stdout.trim().split('\n').map((s) => (s === 'inf' ? Infinity : Number(s)));
}

/** |a − b| ≤ rel·|b| + abs per entry; the CLI prints 12 significant digits. */
function assertFieldsClose(got, want, rel, what) {
  assert.equal(got.length, want.length, `${what}: length`);
  let dmax = 0;
  for (const w of want) if (Number.isFinite(w)) dmax = Math.max(dmax, w);
  let worst = 0;
  for (let i = 0; i < want.length; ++i) {
    if (!Number.isFinite(want[i])) {
      assert.equal(got[i], want[i], `${what}[${i}]`);
      continue;
    }
    const d = Math.abs(got[i] - want[i]);
    worst = Math.max(worst, d / Math.max(Math.abs(want[i]), 1e-3 * dmax));
    assert.ok(d <= rel * Math.abs(want[i]) + 1e-12 * dmax, `${what}[${i}]: wasm ${got[i]} vs native ${want[i]}`);
  }
  return worst;
}

for (const build of BUILDS) {
  describe(`${build.name} build: geodesics`, () => {
    let engine;
    before(async () => {
      engine = await createEngine({ threads: build.threads });
    });
    after(() => engine?.terminate());

    test('distance() equals `meshmatch distance` (FAUST, heat and exact); the solver is reused', { skip: noData }, async () => {
      const { id, report } = await engine.loadMesh(fs.readFileSync(FAUST), 'off');
      for (const method of ['heat', 'exact']) {
        for (const [i, source] of [123, 4567].entries()) {
          const r = await engine.distance(id, { source, method });
          assert.ok(r.distances instanceof Float64Array);
          assert.equal(r.distances.length, report.vertices);
          assert.ok(r.seconds > 0);
          // The first call builds the solver (heat: factorizations); later calls reuse it.
          if (i === 0) assert.ok(r.setupSeconds > 0, `${method}: setup timed on the first call`);
          else assert.equal(r.setupSeconds, 0, `${method}: solver reused`);
          assertFieldsClose(r.distances, nativeDistance(FAUST, source, method), 1e-9, `${method} from ${source}`);
          if (method === 'exact') assert.equal(r.distances[source], 0);
        }
      }
      await engine.freeMesh(id);
    });

    test('landmarks() and boundPairs() equal `meshmatch geodesic` (FAUST, heat, seed 3)', { skip: noData }, async () => {
      const dir = tmpDir();
      try {
        const pairs = [[0, 1], [10, 6000], [123, 4567], [6889, 17], [3000, 3001]];
        const file = path.join(dir, 'pairs.txt');
        fs.writeFileSync(file, pairs.map(([a, b]) => `${a} ${b}`).join('\n') + '\n');
        const native = cli('geodesic', FAUST, '--landmarks', '16', '--pairs', file, '--seed', '3');
        assert.equal(native.field, 'heat');
        const { id } = await engine.loadMesh(fs.readFileSync(FAUST), 'off');
        const fractions = [];
        const L = await engine.landmarks(id, { count: 16, seed: 3, onProgress: (f) => fractions.push(f) });
        assert.ok(L.landmarks instanceof Int32Array);
        assert.deepEqual([...L.landmarks], native.landmarks);
        assert.equal(L.method, 'heat');
        assert.ok(fractions.length >= 2 && fractions.at(-1) === 1, `progress: ${fractions}`);
        for (let i = 1; i < fractions.length; ++i) assert.ok(fractions[i] >= fractions[i - 1]);
        const b = await engine.boundPairs(id, Int32Array.from(pairs.flat()));
        assert.ok(b.lower instanceof Float32Array && b.upper instanceof Float32Array);
        for (let i = 0; i < pairs.length; ++i) {
          const w = native.pairs[i];
          assert.ok(Math.abs(b.lower[i] - w.lower) <= 1e-6 * w.upper, `lower ${i}: ${b.lower[i]} vs ${w.lower}`);
          assert.ok(Math.abs(b.upper[i] - w.upper) <= 1e-6 * w.upper, `upper ${i}: ${b.upper[i]} vs ${w.upper}`);
        }
        // bounds(): the inducing landmarks as vertex ids, as the CLI prints them.
        const from = await engine.bounds(id, { from: 123 });
        assert.equal(from.lowerLandmark[4567], native.pairs[2].lower_landmark);
        assert.equal(from.upperLandmark[4567], native.pairs[2].upper_landmark);
        await engine.freeMesh(id);
      } finally {
        fs.rmSync(dir, { recursive: true, force: true });
      }
    });

    test('exact landmark bounds bracket exact distances and are exact from a landmark (wolf0)', { skip: noData }, async () => {
      const { id, report } = await engine.loadMesh(fs.readFileSync(WOLF), 'off');
      const n = report.vertices;
      const L = await engine.landmarks(id, { count: 16, method: 'exact', seed: 1 });
      assert.equal(L.landmarks.length, 16);
      assert.equal(new Set(L.landmarks).size, 16, 'distinct landmarks');
      const landmarkSet = new Set(L.landmarks);
      let gapSum = 0;
      for (const p of [7, 1234, 4000, L.landmarks[5]]) {
        const { distances: d } = await engine.distance(id, { source: p, method: 'exact' });
        // The landmark fields are stored as float32 (relative rounding 2^-24 of values up to
        // the diameter), so a bound may miss by a few 1e-8 of the diameter.
        const diam = d.reduce((a, b) => Math.max(a, b), 0);
        const tol = (x) => 1e-6 * x + 1e-6 * diam;
        const b = await engine.bounds(id, { from: p });
        assert.equal(b.lower.length, n);
        for (let q = 0; q < n; ++q) {
          assert.ok(b.lower[q] <= d[q] + tol(d[q]), `lower(${p},${q}) = ${b.lower[q]} > d = ${d[q]}`);
          assert.ok(b.upper[q] >= d[q] - tol(d[q]), `upper(${p},${q}) = ${b.upper[q]} < d = ${d[q]}`);
          assert.ok(landmarkSet.has(b.lowerLandmark[q]) && landmarkSet.has(b.upperLandmark[q]));
          if (landmarkSet.has(p) || landmarkSet.has(q)) {
            // Eq. 3.12: d_min = d_max = d when one end is a landmark.
            assert.ok(Math.abs(b.lower[q] - d[q]) <= tol(d[q]), `lower exact at a landmark: ${b.lower[q]} vs ${d[q]}`);
            assert.ok(Math.abs(b.upper[q] - d[q]) <= tol(d[q]), `upper exact at a landmark: ${b.upper[q]} vs ${d[q]}`);
          }
          gapSum += b.upper[q] - b.lower[q];
        }
      }
      assert.ok(gapSum > 0, 'the bounds are not trivially equal everywhere');
      await engine.freeMesh(id);
    });

    test('boundPairs() equals bounds(); explicit landmarks on 1 and 2 threads agree', async () => {
      const { id, report } = await engine.loadMesh(utf8(torusOff(40, 20)), 'off');
      const n = report.vertices;
      const given = Int32Array.from({ length: 12 }, (_, i) => (i * 67) % n);
      const one = await engine.landmarks(id, { landmarks: given, threads: 1 });
      assert.deepEqual([...one.landmarks], [...given]);
      const from = 5;
      const b = await engine.bounds(id, { from });
      const all = new Int32Array(2 * n);
      for (let q = 0; q < n; ++q) { all[2 * q] = from; all[2 * q + 1] = q; }
      const p1 = await engine.boundPairs(id, all);
      assert.deepEqual(p1.lower, b.lower);
      assert.deepEqual(p1.upper, b.upper);
      // Random pairs against bounds() of their first vertex (and symmetry).
      let s = 99;
      const rnd = () => ((s = (s * 1103515245 + 12345) >>> 0) >>> 8) % n;
      const pairs = Int32Array.from({ length: 200 }, rnd);
      const pp = await engine.boundPairs(id, pairs);
      for (let i = 0; i < 100; ++i) {
        const bp = await engine.bounds(id, { from: pairs[2 * i] });
        assert.equal(pp.lower[i], bp.lower[pairs[2 * i + 1]]);
        assert.equal(pp.upper[i], bp.upper[pairs[2 * i + 1]]);
      }
      const swapped = pairs.slice();
      for (let i = 0; i < 100; ++i) [swapped[2 * i], swapped[2 * i + 1]] = [pairs[2 * i + 1], pairs[2 * i]];
      const ps = await engine.boundPairs(id, swapped);
      assert.deepEqual(ps.lower, pp.lower);
      assert.deepEqual(ps.upper, pp.upper);
      // The same fields on two threads (mt build: in parallel) give the same bounds.
      await engine.landmarks(id, { landmarks: given, threads: 2 });
      const p2 = await engine.boundPairs(id, all);
      assert.deepEqual(p2.lower, p1.lower);
      assert.deepEqual(p2.upper, p1.upper);
      const empty = await engine.boundPairs(id, new Int32Array(0));
      assert.equal(empty.lower.length, 0);
      assert.equal(empty.upper.length, 0);
      await engine.freeMesh(id);
    });

    test('timeScale changes the heat field; a new time scale gets its own solver', async () => {
      const { id } = await engine.loadMesh(utf8(torusOff(30, 16)), 'off');
      const a = await engine.distance(id, { source: 0 });
      const b = await engine.distance(id, { source: 0, timeScale: 10 });
      assert.ok(b.setupSeconds > 0);
      let diff = 0;
      for (let i = 0; i < a.distances.length; ++i) diff = Math.max(diff, Math.abs(a.distances[i] - b.distances[i]));
      assert.ok(diff > 1e-4, `timeScale had no effect (${diff})`);
      const c = await engine.distance(id, { source: 3, timeScale: 1 });
      assert.equal(c.setupSeconds, 0, 'the timeScale 1 solver is still cached');
      await engine.freeMesh(id);
    });

    test('bad calls reject with the right kind', async () => {
      const { id, report } = await engine.loadMesh(utf8(torusOff(20, 10)), 'off');
      const n = report.vertices;
      // Bounds need landmarks first.
      await assert.rejects(engine.bounds(id, { from: 0 }), isKind('usage'));
      await assert.rejects(engine.boundPairs(id, Int32Array.of(0, 1)), isKind('usage'));
      // Vertex ids out of range (checked in C++ and in JS).
      await assert.rejects(engine.distance(id, { source: n }), isKind('usage'));
      await assert.rejects(engine.distance(id, { source: -1 }), isKind('usage'));
      await assert.rejects(engine.distance(id, { source: 1.5 }), isKind('usage'));
      await assert.rejects(engine.distance(id, {}), isKind('usage'));
      await assert.rejects(engine.distance(id, { source: 0, method: 'dijkstra' }), isKind('usage'));
      await assert.rejects(engine.distance(id, { source: 0, timeScale: 0 }), isKind('usage'));
      await assert.rejects(engine.distance(id + 1000, { source: 0 }), isKind('usage'));
      await assert.rejects(engine.landmarks(id, { count: n + 1 }), isKind('usage'));
      await assert.rejects(engine.landmarks(id, { count: 0 }), isKind('usage'));
      await assert.rejects(engine.landmarks(id, { landmarks: Int32Array.of(0, n) }), isKind('usage'));
      await assert.rejects(engine.landmarks(id, { landmarks: [] }), isKind('usage'));
      await assert.rejects(engine.landmarks(id, { method: 'geodesic' }), isKind('usage'));
      await engine.landmarks(id, { count: 4 });
      await assert.rejects(engine.bounds(id, { from: n }), isKind('usage'));
      await assert.rejects(engine.boundPairs(id, Int32Array.of(0, 1, 2)), isKind('usage'));
      await assert.rejects(engine.boundPairs(id, Int32Array.of(0, n)), isKind('usage'));
      await assert.rejects(engine.boundPairs(id, 'nope'), isKind('usage'));
      // A failed call leaves the previous landmarks in place.
      await assert.rejects(engine.landmarks(id, { landmarks: Int32Array.of(-3) }), isKind('usage'));
      assert.equal((await engine.bounds(id, { from: 0 })).lower.length, n);
      // The engine stays usable after errors.
      assert.equal((await engine.distance(id, { source: n - 1 })).distances.length, n);
      await engine.freeMesh(id);
      await assert.rejects(engine.bounds(id, { from: 0 }), isKind('usage'));
    });
  });
}
