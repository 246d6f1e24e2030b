// WASM engine vs native CLI: spectrum, report, geometry, eigenvector sanity — both builds.
import assert from 'node:assert/strict';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { after, before, describe, test } from 'node:test';

import {
  api, assertEigenvaluesClose, BUILDS, cli, hasSharedData, lumpedMass, sharedData, sharedMissing, tmpDir, torusOff, utf8,
} from './helpers.mjs';

const { createEngine, formatFromName, MeshmatchError } = api;
const FAUST = path.join(sharedData, 'faust_reg_6890', 'tr_reg_000.off');
const K = 20;
const REL = 1e-8;

test('formatFromName', () => {
  assert.equal(formatFromName('a/b/c.OFF'), 'off');
  assert.equal(formatFromName('mesh.glb'), 'glb');
  assert.equal(formatFromName('x.gltf?download=1'), 'gltf');
  assert.equal(formatFromName('PLY'), 'ply');
  assert.equal(formatFromName('C:\\data\\m.obj'), 'obj');
  for (const bad of ['a.stl', 'noext', '', 'off.zip']) {
    assert.throws(() => formatFromName(bad), (e) => e instanceof MeshmatchError && e.kind === 'unsupported', bad);
  }
});

test('createEngine validates its options', async () => {
  await assert.rejects(createEngine({ threads: 'yes' }), (e) => e instanceof MeshmatchError && e.kind === 'usage');
  const e = await createEngine();  // Node: 'auto' = threaded on two or more cores
  assert.equal(e.threaded, os.availableParallelism() >= 2);
  e.terminate();
});

for (const build of BUILDS) {
  describe(`${build.name} build`, () => {
    let engine;
    before(async () => {
      engine = await createEngine({ threads: build.threads });
      assert.equal(engine.threaded, build.threads);
    });
    after(() => engine?.terminate());

    test('eigenvalues equal the native CLI (faust tr_reg_000, k=20)', { skip: !hasSharedData && sharedMissing }, async () => {
      const bytes = fs.readFileSync(FAUST);
      const { id, report } = await engine.loadMesh(bytes, formatFromName(FAUST));
      assert.equal(report.vertices, 6890);
      const native = cli('spectrum', FAUST, '--k', String(K));
      const s = await engine.spectrum(id, { k: K, vectors: false });
      assert.ok(s.eigenvalues instanceof Float64Array);
      assert.equal(s.eigenvectors, null);
      assert.equal(s.k, K);
      assert.equal(s.n, 6890);
      assert.equal(s.components, native.components);
      assertEigenvaluesClose(assert, s.eigenvalues, native.eigenvalues, REL, build.name);
      for (let j = 1; j < K; ++j) assert.ok(s.eigenvalues[j] >= s.eigenvalues[j - 1], 'ascending');
      await engine.freeMesh(id);
    });

    test('report equals `meshmatch info`', { skip: !hasSharedData && sharedMissing }, async () => {
      const files = [FAUST, path.join(sharedData, 'tosca_hires', 'cat0.off')].filter((f) => fs.existsSync(f));
      for (const file of files) {
        const native = cli('info', file);
        const { id, report } = await engine.loadMesh(fs.readFileSync(file), formatFromName(file));
        assert.deepEqual(Object.keys(report).sort(), Object.keys(native).sort(), `${file}: keys`);
        for (const [key, want] of Object.entries(native)) {
          if (typeof want === 'number' && !Number.isInteger(want))
            assert.ok(Math.abs(report[key] - want) <= 1e-12 * Math.abs(want), `${file}: ${key} ${report[key]} vs ${want}`);
          else assert.equal(report[key], want, `${file}: ${key}`);
        }
        await engine.freeMesh(id);
      }
    });

    test('report and spectrum of a generated torus equal the CLI (also glb, welded)', async () => {
      const dir = tmpDir();
      try {
        const off = path.join(dir, 'torus.off');
        fs.writeFileSync(off, torusOff(48, 30));  // 1440 vertices: sparse (Lanczos) path
        const glb = path.join(dir, 'torus.glb');
        cli('convert', off, glb);
        for (const file of [off, glb]) {
          const native = cli('info', file);
          const { id, report } = await engine.loadMesh(fs.readFileSync(file), formatFromName(file));
          assert.equal(report.genus, 1);
          for (const [key, want] of Object.entries(native)) {
            if (typeof want === 'number' && !Number.isInteger(want))
              assert.ok(Math.abs(report[key] - want) <= 1e-12 * Math.abs(want), `${key}`);
            else assert.equal(report[key], want, key);
          }
          const s = await engine.spectrum(id, { k: 12 });
          assertEigenvaluesClose(assert, s.eigenvalues, cli('spectrum', file, '--k', '12').eigenvalues, REL, file);
          await engine.freeMesh(id);
        }
      } finally {
        fs.rmSync(dir, { recursive: true, force: true });
      }
    });

    test('geometry', async () => {
      const { id, report } = await engine.loadMesh(utf8(torusOff(20, 10)), 'off');
      const g = await engine.geometry(id);
      assert.ok(g.positions instanceof Float32Array);
      assert.ok(g.indices instanceof Uint32Array);
      assert.equal(g.positions.length, 3 * report.vertices);
      assert.equal(g.indices.length, 3 * report.faces);
      assert.ok(g.indices.every((i) => i < report.vertices));
      // Vertex 0 of the torus is (R + r, 0, 0).
      assert.ok(Math.abs(g.positions[0] - 1.35) < 1e-6 && Math.abs(g.positions[1]) < 1e-6);
      await engine.freeMesh(id);
    });

    test('eigenvectors: constant first vector, W-orthonormal, vertex-major', async () => {
      const { id } = await engine.loadMesh(utf8(torusOff(50, 30)), 'off');  // 1500 vertices
      const k = 10;
      const fractions = [];
      const s = await engine.spectrum(id, { k, onProgress: (f) => fractions.push(f) });
      const { positions, indices } = await engine.geometry(id);
      const n = positions.length / 3;
      assert.equal(s.n, n);
      assert.ok(s.eigenvectors instanceof Float64Array);
      assert.equal(s.eigenvectors.length, n * k);
      const W = lumpedMass(positions, indices);
      const area = W.reduce((a, b) => a + b, 0);
      const phi = (i, j) => s.eigenvectors[i * k + j];
      // φ₀ of a connected mesh is constant 1/√area (sign: largest entry positive).
      for (let i = 0; i < n; ++i) assert.ok(Math.abs(phi(i, 0) - 1 / Math.sqrt(area)) < 1e-5, `phi0[${i}] = ${phi(i, 0)}`);
      for (let a = 0; a < k; ++a)
        for (let b = a; b < k; ++b) {
          let dot = 0;
          for (let i = 0; i < n; ++i) dot += phi(i, a) * W[i] * phi(i, b);
          assert.ok(Math.abs(dot - (a === b ? 1 : 0)) < 1e-5, `φ${a}ᵀWφ${b} = ${dot}`);
        }
      assert.ok(Math.abs(s.eigenvalues[0]) < 1e-8);
      assert.ok(fractions.length > 0 && fractions.at(-1) === 1, 'progress ends at 1');
      for (let i = 1; i < fractions.length; ++i) assert.ok(fractions[i] >= fractions[i - 1], 'progress is monotone');
      await engine.freeMesh(id);
    });

    test('several meshes side by side; ids are independent', async () => {
      const a = await engine.loadMesh(utf8(torusOff(12, 8)), 'off');
      const b = await engine.loadMesh(utf8(torusOff(16, 8)), 'off');
      assert.notEqual(a.id, b.id);
      assert.equal(a.report.vertices, 96);
      assert.equal(b.report.vertices, 128);
      await engine.freeMesh(a.id);
      assert.equal((await engine.geometry(b.id)).positions.length, 3 * 128);
      await assert.rejects(engine.geometry(a.id), (e) => e instanceof MeshmatchError && e.kind === 'usage');
      await engine.freeMesh(b.id);
    });

    test('the caller keeps its input buffer', async () => {
      const bytes = utf8(torusOff(10, 6));
      const copy = bytes.slice();
      await engine.loadMesh(bytes, 'off').then(({ id }) => engine.freeMesh(id));
      assert.equal(bytes.byteLength, copy.byteLength);
      assert.deepEqual(bytes, copy);
      const buf = fs.readFileSync(path.join(tmpDirWith('t.off', torusOff(10, 6)), 't.off'));  // a pooled Node Buffer
      await engine.loadMesh(buf, 'off').then(({ id }) => engine.freeMesh(id));
      assert.ok(buf.length > 0 && buf.toString('latin1', 0, 3) === 'OFF');
    });
  });
}

function tmpDirWith(name, text) {
  const dir = tmpDir();
  fs.writeFileSync(path.join(dir, name), text);
  process.on('exit', () => fs.rmSync(dir, { recursive: true, force: true }));
  return dir;
}
