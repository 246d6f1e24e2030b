// engine.ensemble (thesis ch. 4.3): three generated ellipsoid-like tori of different axes,
// meshed alike; the model's arrays have the documented shapes, the measures are consistent,
// the maps are complete, the GLB is a glTF with one morph target per mode, bad input is a
// usage error, and the CLI on the same files gives the same initial model.
import assert from 'node:assert/strict';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { after, before, describe, test } from 'node:test';

import { api, BUILDS, cli, tmpDir } from './helpers.mjs';
import { shapeOff } from '../shapes.mjs';

const { createEngine, MeshmatchError } = api;

const isUsage = (e) => e instanceof MeshmatchError && e.kind === 'usage';

for (const build of BUILDS) {
  describe(`${build.name} build: ensemble`, () => {
    let engine, dir, files;
    before(async () => {
      engine = await createEngine({ threads: build.threads });
      dir = tmpDir();
      files = [[1, 1, 1], [1.2, 0.9, 1], [0.9, 1.1, 1.2], [1.1, 1.15, 0.85]].map((abc, i) => {
        const f = path.join(dir, `s${i}.off`);
        fs.writeFileSync(f, shapeOff(40, 16, ...abc));
        return f;
      });
    });
    after(() => {
      engine?.terminate();
      fs.rmSync(dir, { recursive: true, force: true });
    });

    test('model, measures, maps and GLB; progress per stage', async () => {
      const ids = [];
      for (const f of files) ids.push((await engine.loadMesh(fs.readFileSync(f), 'off')).id);
      const stages = new Set();
      const m = await engine.ensemble(ids, { iterations: 5, secondFeatureSet: false, onProgress: ({ stage }) => stages.add(stage) });
      for (const s of ['match', 'optimize', 'model', 'maps']) assert.ok(stages.has(s), `progress for ${s}: ${[...stages]}`);
      const n = files.length, nv = 40 * 16;
      assert.equal(m.hub, 0);
      assert.equal(m.vertices, nv);
      assert.equal(m.modes, n - 1);
      assert.ok(m.mean instanceof Float32Array && m.mean.length === 3 * nv);
      assert.ok(m.faces instanceof Uint32Array && m.faces.length === 3 * 2 * nv);
      assert.equal(m.modeVectors.length, m.modes);
      for (const v of m.modeVectors) assert.equal(v.length, 3 * nv);
      assert.equal(m.sigma.length, m.modes);
      for (let k = 1; k < m.modes; ++k) assert.ok(m.sigma[k] <= m.sigma[k - 1] + 1e-12, 'σ descending');
      assert.equal(m.coefficients.length, n * m.modes);
      // coefficients in units of σ: each mode's coefficients have sample variance 1 (Σ c² = n − 1)
      for (let k = 0; k < m.modes; ++k) {
        let s = 0;
        for (let i = 0; i < n; ++i) s += m.coefficients[i * m.modes + k] ** 2;
        assert.ok(Math.abs(s - (n - 1)) < 1e-6, `mode ${k}: Σ c² = ${s}`);
      }
      for (const ms of [m, m.initial]) {
        assert.equal(ms.compactness.length, n - 1);
        for (let d = 1; d < n - 1; ++d) assert.ok(ms.compactness[d] >= ms.compactness[d - 1] - 1e-12);
        assert.ok(Math.abs(ms.compactness[n - 2] - 1) < 1e-9);
        assert.ok(ms.generalization.every((x) => x >= 0) && ms.specificity.every((x) => x > 0));
      }
      assert.equal(m.energy.length, 6);
      assert.ok(m.energy[5] < m.energy[0], `energy ${m.energy[0]} → ${m.energy[5]}`);
      assert.equal(m.maps.length, n);
      for (const map of m.maps) {
        assert.equal(map.length, nv);
        assert.ok(map.every((v) => v >= 0 && v < nv));
      }
      assert.equal(new TextDecoder().decode(m.glb.subarray(0, 4)), 'glTF');
      const json = JSON.parse(new TextDecoder().decode(m.glb.subarray(20, 20 + new DataView(m.glb.buffer, m.glb.byteOffset).getUint32(12, true))));
      assert.equal(json.meshes[0].primitives[0].targets.length, m.modes);
      assert.equal(json.meshes[0].extras.targetNames.length, m.modes);
      for (const k of ['match', 'optimize', 'model', 'maps', 'total']) assert.ok(m.seconds[k] >= 0);
    });

    test('the initial matches side by side (concurrentMatches) give the same maps as one after the other', async () => {
      const ids = [];
      for (const f of files) ids.push((await engine.loadMesh(fs.readFileSync(f), 'off')).id);
      const o = { iterations: 2, secondFeatureSet: false };
      const one = await engine.ensemble(ids, { ...o, concurrentMatches: 1 });
      const auto = await engine.ensemble(ids, o);
      assert.equal(one.concurrentMatches, 1);
      // the threaded engine: as many at once as it has compute threads (min(4, cores), worker.mjs)
      assert.equal(auto.matches, 6, 'the default consistent maps: 3 hub matches and the ring\'s 3');
      assert.equal(auto.concurrentMatches, build.threads ? Math.min(auto.matches, 4, os.availableParallelism()) : 1);
      assert.equal(auto.maps.length, one.maps.length);
      for (let j = 0; j < one.maps.length; ++j) assert.deepEqual(auto.maps[j], one.maps[j], `map to input ${j}`);
      assert.deepEqual(auto.mean, one.mean);
      for (const id of ids) await engine.freeMesh(id);
    });

    test("hub 'auto' with syncRounds: every pair matched, the maps synchronized, as the CLI does", async () => {
      const ids = [];
      for (const f of files.slice(0, 3)) ids.push((await engine.loadMesh(fs.readFileSync(f), 'off')).id);
      const m = await engine.ensemble(ids, { hub: 'auto', syncRounds: 2, iterations: 0, secondFeatureSet: false });
      assert.ok(m.synchronization instanceof Float64Array && m.synchronization.length === 2);
      for (const f of m.synchronization) assert.ok(f >= 0 && f <= 1);
      assert.ok(m.hub >= 0 && m.hub < 3);
      const plain = await engine.ensemble(ids, { syncNeighbours: 0, iterations: 0, secondFeatureSet: false });
      assert.equal(plain.synchronization.length, 0);
      assert.equal(plain.matches, 2);
      const dflt = await engine.ensemble(ids, { iterations: 0, secondFeatureSet: false });
      assert.equal(dflt.synchronization.length, 2, 'consistent maps by default');
      assert.equal(dflt.matches, 3);
      const out = path.join(dir, 'sync-cli');
      const r = cli('ensemble', ...files.slice(0, 3), '--out', out, '--hub', 'auto', '--sync-rounds', '2', '--iterations', '0', '--one-feature-set');
      assert.equal(r.hub, m.hub);
      for (const j of [1, 2]) {
        const lines = fs.readFileSync(path.join(out, 'maps', `${j}.txt`), 'utf8').trim().split('\n').map(Number);
        assert.deepEqual(Int32Array.from(lines), m.maps[j], `map to input ${j}: the CLI's`);
      }
      // a fixed hub with neighbours: synchronized too, the hub kept, the CLI's maps
      const near = await engine.ensemble(ids, { syncNeighbours: 2, ringMaxVertices: 300, iterations: 0, secondFeatureSet: false });
      assert.equal(near.hub, 0);
      assert.equal(near.synchronization.length, 2);
      const nout = path.join(dir, 'near-cli');
      const nr = cli('ensemble', ...files.slice(0, 3), '--out', nout, '--sync-neighbours', '2', '--ring-max-vertices', '300', '--iterations', '0', '--one-feature-set');
      assert.equal(nr.hub, 0);
      for (const j of [1, 2]) {
        const lines = fs.readFileSync(path.join(nout, 'maps', `${j}.txt`), 'utf8').trim().split('\n').map(Number);
        assert.deepEqual(Int32Array.from(lines), near.maps[j], `map to input ${j} (syncNeighbours): the CLI's`);
      }
      for (const id of ids) await engine.freeMesh(id);
    });

    test('bad input: fewer than 3, duplicates, unknown ids, bad options', async () => {
      const a = (await engine.loadMesh(fs.readFileSync(files[0]), 'off')).id;
      const b = (await engine.loadMesh(fs.readFileSync(files[1]), 'off')).id;
      const c = (await engine.loadMesh(fs.readFileSync(files[2]), 'off')).id;
      await assert.rejects(engine.ensemble([a, b]), isUsage);
      await assert.rejects(engine.ensemble([a, b, b]), isUsage);
      await assert.rejects(engine.ensemble([a, b, 987654]), isUsage);
      await assert.rejects(engine.ensemble([a, b, c], { hub: 3 }), isUsage);
      await assert.rejects(engine.ensemble([a, b, c], { syncNeighbours: 0, syncRounds: 2 }), isUsage);
      await assert.rejects(engine.ensemble([a, b, c], { syncNeighbours: 0, ringMaxVertices: 500 }), isUsage);
      await assert.rejects(engine.ensemble([a, b, c], { hub: 'auto', ringMaxVertices: 500 }), isUsage);
      await assert.rejects(engine.ensemble([a, b, c], { ringMaxVertices: 50 }), isUsage);
      await assert.rejects(engine.ensemble([a, b, c], { ringMaxVertices: -1 }), isUsage);
      await assert.rejects(engine.ensemble([a, b, c], { hub: 'auto', syncRounds: 21 }), isUsage);
      await assert.rejects(engine.ensemble([a, b, c], { hub: 'auto', syncNeighbours: 2 }), isUsage);
      await assert.rejects(engine.ensemble([a, b, c], { syncNeighbours: -1 }), isUsage);
      await assert.rejects(engine.ensemble([a, b, c], { modes: 3 }), isUsage);
      await assert.rejects(engine.ensemble([a, b, c], { iterations: -1 }), isUsage);
      await assert.rejects(engine.ensemble([a, b, c], { refine: 'yes' }), isUsage);
      await assert.rejects(engine.ensemble([a, b, c], { concurrentMatches: -1 }), isUsage);
      await assert.rejects(engine.ensemble([a, b, c], { concurrentMatches: 1.5 }), isUsage);
      await assert.rejects(engine.ensemble('abc'), isUsage);
    });
  });
}

test('the CLI on the same meshes: the same initial model (no optimization), files written', () => {
  const dir = tmpDir();
  try {
    const files = [[1, 1, 1], [1.2, 0.9, 1], [0.9, 1.1, 1.2]].map((abc, i) => {
      const f = path.join(dir, `s${i}.off`);
      fs.writeFileSync(f, shapeOff(40, 16, ...abc));
      return f;
    });
    const out = path.join(dir, 'out');
    const r = cli('ensemble', ...files, '--out', out, '--iterations', '0', '--one-feature-set');
    assert.equal(r.hub, 0);
    const model = JSON.parse(fs.readFileSync(path.join(out, 'model.json'), 'utf8'));
    assert.deepEqual(model.shapes, files);
    assert.equal(model.energy.length, 1);
    for (const j of [1, 2]) {
      assert.equal(fs.readFileSync(path.join(out, 'maps', `${j}.txt`), 'utf8').trim().split('\n').length, 640);
      assert.equal(fs.readFileSync(path.join(out, 'points', `${j}.txt`), 'utf8').trim().split('\n').length, 640);
    }
    assert.equal(fs.readFileSync(path.join(out, 'model.glb')).subarray(0, 4).toString(), 'glTF');
    assert.ok(Math.abs(model.initial.compactness[0] - model.compactness[0]) < 1e-12, 'no optimization: the same model');
  } finally {
    fs.rmSync(dir, { recursive: true, force: true });
  }
});
