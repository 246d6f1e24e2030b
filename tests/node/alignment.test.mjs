// Green's-function alignment in the WASM engine (thesis ch. 5): FAUST pair with 6 point
// constraints vs ground truth and vs the native CLI, progress, spectra cache, functional
// constraints (HKS, labels), and the error kinds of bad calls — both builds.
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { after, before, describe, test } from 'node:test';

import { api, BUILDS, cli, hasSharedData, sharedData, sharedMissing, tmpDir, torusOff, utf8 } from './helpers.mjs';

const { createEngine, MeshmatchError } = api;
const SRC = path.join(sharedData, 'faust_reg_6890', 'tr_reg_000.off');
const TGT = path.join(sharedData, 'faust_reg_6890', 'tr_reg_012.off');
const noData = !hasSharedData && sharedMissing;
// Measured: 0.031 (both builds, 6 heat-FPS constraints, k = 20, 20 iterations); the initial
// solve alone gives 0.072, one iteration 0.062, k = 5 0.060, the delta embedding 0.035.
const MAX_MEAN_ERROR = 0.05;

const isKind = (kind) => (e) => {
  assert.ok(e instanceof MeshmatchError, `expected a MeshmatchError, got ${e}`);
  assert.equal(e.kind, kind, `kind (message: ${e.message})`);
  return true;
};

/** Mean |y_T(i) − y_i| / √area over the source vertices (vertex i ↔ vertex i). */
function meanIdentityError(map, positions, area) {
  let s = 0;
  for (let i = 0; i < map.length; ++i) {
    const j = map[i];
    s += Math.hypot(positions[3 * j] - positions[3 * i], positions[3 * j + 1] - positions[3 * i + 1],
      positions[3 * j + 2] - positions[3 * i + 2]);
  }
  return s / map.length / Math.sqrt(area);
}

for (const build of BUILDS) {
  describe(`${build.name} build: alignment`, () => {
    let engine;
    before(async () => {
      engine = await createEngine({ threads: build.threads });
    });
    after(() => engine?.terminate());

    test('FAUST 000 → 012, 6 constraints i ↔ i: small error, equals the native CLI map', { skip: noData }, async () => {
      const { id: s } = await engine.loadMesh(fs.readFileSync(SRC), 'off');
      const { id: t, report } = await engine.loadMesh(fs.readFileSync(TGT), 'off');
      // 6 farthest-point vertices (geodesic, heat) of the source, mapped by index.
      const { landmarks } = await engine.landmarks(s, { count: 6, seed: 0 });
      const constraints = new Int32Array(12);
      landmarks.forEach((v, i) => { constraints[2 * i] = v; constraints[2 * i + 1] = v; });
      const progress = [];
      const r = await engine.align(s, t, { constraints, onProgress: (p) => progress.push(p) });
      const n = report.vertices;
      assert.ok(r.sourceToTarget instanceof Int32Array && r.sourceToTarget.length === n);
      assert.ok(r.targetToSource instanceof Int32Array && r.targetToSource.length === n);
      assert.ok(r.sourceToTarget.every((j) => j >= 0 && j < n));
      assert.ok(r.targetToSource.every((j) => j >= 0 && j < n));
      assert.ok(r.energy instanceof Float64Array && r.energy.length === 21, 'initial solve + 20 iterations');
      assert.ok(r.energy.every(Number.isFinite));
      assert.ok(r.F instanceof Float64Array && r.F.length === 20 * 20);
      assert.equal(r.k, 20);
      assert.equal(r.constraints, 6);
      assert.equal(r.functionalConstraints, 0);
      assert.ok(r.seconds > 0 && r.spectraSeconds > 0);
      // Progress: iterations 0 … 20 in order, with the energies of the result.
      assert.deepEqual(progress.map((p) => p.iteration), Array.from({ length: 21 }, (_, i) => i));
      assert.deepEqual(progress.map((p) => p.energy), [...r.energy]);
      // Ground truth: vertex i ↔ vertex i.
      const { positions } = await engine.geometry(t);
      const err = meanIdentityError(r.sourceToTarget, positions, report.area);
      assert.ok(err < MAX_MEAN_ERROR, `mean error ${err}`);
      const back = meanIdentityError(r.targetToSource, (await engine.geometry(s)).positions, report.area);
      assert.ok(back < 2 * MAX_MEAN_ERROR, `mean error of targetToSource ${back}`);
      // Native CLI, same constraints and defaults.
      const dir = tmpDir();
      try {
        const cfile = path.join(dir, 'c.txt'), mfile = path.join(dir, 'map.txt');
        fs.writeFileSync(cfile, [...landmarks].map((v) => `${v} ${v}`).join('\n') + '\n');
        const native = cli('align', SRC, TGT, '--constraints', cfile, '--out', mfile);
        assert.equal(native.constraints, 6, JSON.stringify(native));
        const map = fs.readFileSync(mfile, 'utf8').trim().split('\n').map(Number);
        assert.equal(map.length, n);
        let same = 0;
        for (let i = 0; i < n; ++i) same += map[i] === r.sourceToTarget[i];
        assert.ok(same >= 0.99 * n, `only ${same} of ${n} vertices map as in the native CLI`);
        for (let i = 0; i < native.energy.length; ++i)
          assert.ok(Math.abs(native.energy[i] - r.energy[i]) <= 1e-6 * Math.abs(native.energy[i]) + 1e-15,
            `energy ${i}: ${r.energy[i]} vs native ${native.energy[i]}`);
      } finally {
        fs.rmSync(dir, { recursive: true, force: true });
      }
      // The spectra are cached per mesh and k: a second run computes none.
      const again = await engine.align(s, t, { constraints, iterations: 2 });
      assert.equal(again.spectraSeconds, 0);
      assert.equal(again.energy.length, 3);
      // The delta embedding is a different method (the functional-map baseline).
      const delta = await engine.align(s, t, { constraints, embedding: 'delta' });
      let differ = 0;
      for (let i = 0; i < n; ++i) differ += delta.sourceToTarget[i] !== r.sourceToTarget[i];
      assert.ok(differ > 0.05 * n, `delta embedding gave nearly the same map (${differ})`);
      await engine.freeMesh(s);
      await engine.freeMesh(t);
    });

    test('functional constraints: HKS + 1 point, labels', async () => {
      // Two tori of the same connectivity, the second one scaled and twisted a little.
      const a = await engine.loadMesh(utf8(torusOff(40, 16)), 'off');
      const b = await engine.loadMesh(utf8(torusOff(40, 16, 1.1, 0.36)), 'off');
      const n = a.report.vertices;
      const hks = await engine.align(a.id, b.id, { constraints: Int32Array.of(0, 0), hks: true, k: 12, iterations: 3 });
      assert.equal(hks.functionalConstraints, 16);
      assert.equal(hks.sourceToTarget.length, n);
      // Labels: the outer and inner halves of the torus (by the index j around the tube).
      const labels = Int32Array.from({ length: n }, (_, i) => ((i % 16) < 4 || (i % 16) >= 12 ? 1 : 2));
      const lab = await engine.align(a.id, b.id, { labelsSource: labels, labelsTarget: labels, k: 12, iterations: 3 });
      assert.equal(lab.functionalConstraints, 2);
      assert.equal(lab.constraints, 0);
      await engine.freeMesh(a.id);
      await engine.freeMesh(b.id);
    });

    test('bad calls reject with the right kind', async () => {
      const a = await engine.loadMesh(utf8(torusOff(24, 12)), 'off');
      const b = await engine.loadMesh(utf8(torusOff(24, 12)), 'off');
      const n = a.report.vertices;
      const ok = Int32Array.of(0, 0, 5, 5);
      await assert.rejects(engine.align(a.id, b.id), isKind('usage'));
      await assert.rejects(engine.align(a.id, b.id, { constraints: new Int32Array(0) }), isKind('usage'));
      await assert.rejects(engine.align(a.id, b.id, { constraints: Int32Array.of(0, 1, 2) }), isKind('usage'));
      await assert.rejects(engine.align(a.id, b.id, { constraints: Int32Array.of(0, n) }), isKind('usage'));
      await assert.rejects(engine.align(a.id, b.id, { constraints: Int32Array.of(-1, 0) }), isKind('usage'));
      await assert.rejects(engine.align(a.id, b.id, { constraints: ok, k: 2 }), isKind('usage'));
      await assert.rejects(engine.align(a.id, b.id, { constraints: ok, k: 20.5 }), isKind('usage'));
      await assert.rejects(engine.align(a.id, b.id, { constraints: ok, alpha: 2 }), isKind('usage'));
      await assert.rejects(engine.align(a.id, b.id, { constraints: ok, embedding: 'spectral' }), isKind('usage'));
      await assert.rejects(engine.align(a.id, b.id, { constraints: ok, iterations: -1 }), isKind('usage'));
      await assert.rejects(engine.align(a.id, b.id, { constraints: ok, samples: 0 }), isKind('usage'));
      await assert.rejects(engine.align(a.id, b.id, { constraints: ok, labelsSource: new Int32Array(n) }), isKind('usage'));
      await assert.rejects(engine.align(a.id, b.id, {
        constraints: ok, labelsSource: new Int32Array(n - 1), labelsTarget: new Int32Array(n),
      }), isKind('usage'));
      await assert.rejects(engine.align(a.id, 9999, { constraints: ok }), isKind('usage'));
      // k above the vertex count of a tiny mesh.
      const tet = await engine.loadMesh(utf8('OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n'), 'off');
      await assert.rejects(engine.align(tet.id, tet.id, { constraints: Int32Array.of(0, 0), k: 5 }), isKind('usage'));
      // Two components: Green's functions need a connected shape.
      const two = torusOff(12, 8).split('\n');
      const nv = 96, nf = 192;
      const verts = two.slice(2, 2 + nv), faces = two.slice(2 + nv, 2 + nv + nf);
      const shifted = verts.map((l) => l.split(' ').map((x, c) => (c === 0 ? Number(x) + 5 : Number(x))).join(' '));
      const moreFaces = faces.map((l) => l.split(' ').map((x, c) => (c === 0 ? x : String(Number(x) + nv))).join(' '));
      const off = ['OFF', `${2 * nv} ${2 * nf} 0`, ...verts, ...shifted, ...faces, ...moreFaces].join('\n') + '\n';
      const c2 = await engine.loadMesh(utf8(off), 'off');
      assert.equal(c2.report.components, 2);
      await assert.rejects(engine.align(c2.id, c2.id, { constraints: Int32Array.of(0, 0) }), isKind('invalid_mesh'));
      // Still usable.
      const r = await engine.align(a.id, b.id, { constraints: ok, k: 10, iterations: 2 });
      assert.equal(r.sourceToTarget.length, n);
      for (const m of [a, b, tet, c2]) await engine.freeMesh(m.id);
    });
  });
}
