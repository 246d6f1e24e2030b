// engine.ensemble with parts and engine.synthesize (thesis §4.4): four generated assemblies
// (body + arm + leg or cap); the part model's arrays, docking rules and maps (−1 where a part is
// absent), synthesis of an input's layout (welded seams), a part swap and parameters, a model
// read back from its JSON (and from the CLI's parts_model.json), and typed errors.
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { after, before, describe, test } from 'node:test';

import { api, BUILDS, cli, tmpDir } from './helpers.mjs';
import { demoAssemblies } from '../shapes.mjs';

const { createEngine, MeshmatchError } = api;
const isKind = (kind) => (e) => e instanceof MeshmatchError && e.kind === kind;
const encoder = new TextEncoder();
const demo = demoAssemblies().filter((_, i) => [0, 1, 3, 4].includes(i));  // two legs, two caps

for (const build of BUILDS) {
  describe(`${build.name} build: part-based ensemble and synthesis`, () => {
    let engine, ids, model;
    before(async () => {
      engine = await createEngine({ threads: build.threads });
      ids = [];
      for (const a of demo) ids.push((await engine.loadMesh(encoder.encode(a.off), 'off')).id);
      model = await engine.ensemble(ids, { parts: demo.map((a) => a.labels), partInit: 'rigid', iterations: 6, boundaryRounds: 2 });
    });
    after(() => engine?.terminate());

    test('the part model: types, docks, layouts, segmentations, maps', () => {
      assert.equal(model.parts, true);
      // (the rigid initialization matches nothing, so there is nothing to synchronize)
      assert.equal(model.matches, 0);
      assert.ok(model.synchronization instanceof Float64Array && model.synchronization.length === 0);
      assert.equal(model.types.length, 4);
      const byType = Object.fromEntries(model.types.map((t) => [t.type, t]));
      assert.deepEqual([...byType[0].shapes], [0, 1, 2, 3]);
      assert.deepEqual([...byType[2].shapes], [0, 1]);
      assert.deepEqual([...byType[3].shapes], [2, 3]);
      assert.equal(byType[3].source, 2);
      for (const t of model.types) {
        assert.equal(t.compactness.length, t.shapes.length - 1);
        assert.equal(t.coefficients.length, t.shapes.length * t.modes);
        assert.equal(t.rigidInitialized.length, t.shapes.length);
        assert.equal(t.sigma.length, t.modes);
      }
      assert.equal(model.docks.length, 3);
      for (const d of model.docks) assert.equal(d.typeA, 0);
      assert.equal(model.layouts.length, 4);
      assert.equal(model.layouts[0].parts.length, 3);
      for (let i = 0; i < 4; ++i) {
        assert.equal(model.labels[i].length, demo[i].labels.length);
        assert.deepEqual([...model.labelsInitial[i]], demo[i].labels);
      }
      const nv0 = Number(demo[0].off.split('\n')[1].split(' ')[0]);
      assert.equal(model.maps[1].length, nv0);
      assert.ok(model.maps[1].every((v) => v >= 0), 'leg to leg: every vertex maps');
      const unmapped = model.maps[2].filter((v) => v < 0).length;
      assert.ok(unmapped > 0 && unmapped < nv0 / 2, `leg to cap: ${unmapped} vertices of the leg unmapped`);
      assert.equal(JSON.parse(model.model).format, 'meshmatch-parts-1');
      assert.ok(model.spaceId > 0);
    });

    test('synthesize: an input layout, a swap with parameters, read back from JSON, errors', async () => {
      const a = await engine.synthesize(model, 1, { glb: true });
      assert.equal(a.tJunctions, 0);
      assert.ok(a.welded > 0);
      assert.ok(a.positions.every(Number.isFinite));
      assert.equal(a.indices.length, 3 * a.faceType.length);
      assert.deepEqual([...new Set(a.faceType)].sort(), [0, 1, 2]);
      assert.equal(new TextDecoder().decode(a.glb.subarray(0, 4)), 'glTF');
      // the leg swapped for the cap (the body's bottom site accepts both); the arm's first mode at +2σ
      const leg = model.layouts[0].parts.findIndex((p) => p.type === 2);
      const arm = model.layouts[0].parts.findIndex((p) => p.type === 1);
      const b = await engine.synthesize(model, { input: 0, replace: [{ part: leg, type: 3 }] }, { params: { [arm]: [2] } });
      assert.deepEqual([...new Set(b.faceType)].sort(), [0, 1, 3]);
      assert.ok(b.tJunctions > 0);
      assert.deepEqual(b.layout.parts[arm].params, [2]);
      assert.equal(b.blendedDocks, 2);
      const plain = await engine.synthesize(model, { input: 0, replace: [{ part: leg, type: 3 }] }, { params: { [arm]: [2] }, blend: false });
      assert.equal(plain.blendedDocks, 0);
      assert.notDeepEqual(plain.positions, b.positions);
      await assert.rejects(engine.synthesize(model, 0, { blend: 'yes' }), isKind('usage'));
      // the same space read back from its JSON synthesizes the same assembly
      const again = await engine.loadPartModel(model.model);
      assert.notEqual(again.spaceId, model.spaceId);
      assert.equal(again.inputs, 4);
      const a2 = await engine.synthesize(again.spaceId, 1);
      assert.deepEqual(a2.positions, a.positions);
      await engine.freePartModel(again.spaceId);
      await assert.rejects(engine.synthesize(again.spaceId, 1), isKind('usage'));
      // errors: a dock never observed, a type the model lacks, bad JSON, bad params
      await assert.rejects(engine.synthesize(model, { parts: [{ type: 1 }, { type: 2 }], docks: [{ a: 0, site_a: 0, b: 1, site_b: 0 }] }),
        (e) => isKind('usage')(e) && /never docks/.test(e.message));
      await assert.rejects(engine.synthesize(model, { parts: [{ type: 9 }] }), isKind('usage'));
      await assert.rejects(engine.synthesize(model, { input: 0, replace: [{ part: arm, type: 2 }] }), isKind('usage'));
      await assert.rejects(engine.loadPartModel('{"format":'), isKind('parse'));
      await assert.rejects(engine.synthesize(model, 0, { params: { 0: [NaN] } }), isKind('usage'));
      await assert.rejects(engine.synthesize(model, 'zero'), isKind('usage'));
    });

    test('bad input: label arrays, options without parts', async () => {
      const labels = demo.map((a) => a.labels);
      await assert.rejects(engine.ensemble(ids, { parts: labels.slice(0, 3) }), isKind('usage'));
      await assert.rejects(engine.ensemble(ids, { parts: [labels[0].slice(1), ...labels.slice(1)] }),
        (e) => isKind('usage')(e) && /labels for/.test(e.message));
      await assert.rejects(engine.ensemble(ids, { parts: labels.map((l) => l.map(() => -1)) }), isKind('usage'));
      await assert.rejects(engine.ensemble(ids, { boundaryRounds: 2 }), isKind('usage'));
      await assert.rejects(engine.ensemble(ids, { parts: labels, partInit: 'magic' }), isKind('usage'));
      await assert.rejects(engine.ensemble(ids, { parts: labels, hub: 'auto' }), isKind('usage'));
      await assert.rejects(engine.ensemble(ids, { landmarks: labels.map(() => [0]) }), isKind('usage'));
      await assert.rejects(engine.ensemble(ids, { parts: labels, landmarks: [[0], [0], [0]] }), isKind('usage'));
      await assert.rejects(engine.ensemble(ids, { parts: labels, landmarks: [[0], [0, 1], [0], [0]] }), isKind('usage'));
      await assert.rejects(engine.ensemble(ids, { parts: labels, landmarks: [[0], [-2], [0], [0]] }), isKind('usage'));
      await assert.rejects(engine.ensemble(ids, { parts: labels, landmarks: [[0], [0], [99999], [0]], iterations: 1 }),
        (e) => isKind('usage')(e) && /out of range/.test(e.message));
      // accepted: the arm's tip (every assembly's last vertex)
      const tips = demo.map((a) => [Number(a.off.split('\n')[1].split(' ')[0]) - 1]);
      const lm = await engine.ensemble(ids, { parts: labels, landmarks: tips, partInit: 'rigid', iterations: 2, boundaryRounds: 1 });
      assert.equal(lm.types.length, 4);
    });
  });
}

test('the CLI\'s parts_model.json synthesizes in the engine like the CLI does', async () => {
  const dir = tmpDir();
  const engine = await createEngine({ threads: false });
  try {
    const files = demo.map((a, i) => {
      const f = path.join(dir, `s${i}.off`);
      fs.writeFileSync(f, a.off);
      fs.writeFileSync(path.join(dir, `s${i}.parts`), a.parts);
      return f;
    });
    const out = path.join(dir, 'out');
    cli('ensemble', ...files, '--parts', '--part-init', 'rigid', '--iterations', '6', '--boundary-rounds', '2', '--out', out);
    const syn = cli('synthesize', out, '--layout', 'input:2', '--out', path.join(dir, 'a.off'));
    const m = await engine.loadPartModel(fs.readFileSync(path.join(out, 'parts_model.json'), 'utf8'));
    const a = await engine.synthesize(m.spaceId, 2);
    assert.equal(a.positions.length / 3, syn.vertices);
    assert.equal(a.tJunctions, syn.t_junctions);
    const off = fs.readFileSync(path.join(dir, 'a.off'), 'utf8').split('\n');
    const first = off[2].split(' ').map(Number);
    for (let c = 0; c < 3; ++c) assert.ok(Math.abs(first[c] - a.positions[c]) < 1e-4 * (1 + Math.abs(first[c])), `vertex 0: ${first} vs ${a.positions.subarray(0, 3)}`);
  } finally {
    engine.terminate();
    fs.rmSync(dir, { recursive: true, force: true });
  }
});
