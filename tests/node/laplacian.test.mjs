// The Laplace–Beltrami operator option (core/include/meshmatch/operators/laplacian.h) in the WASM engine: 'intrinsic'
// (default) and 'cotan' for spectrum, distance, landmarks and align, their reports, the same
// numbers as the native CLI, and usage errors — both builds.
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { spawnSync } from 'node:child_process';
import { after, before, describe, test } from 'node:test';

import { api, BUILDS, cli, nativeCli, planarError, sliverSquare, tmpDir } from './helpers.mjs';

const { createEngine, MeshmatchError } = api;
const isKind = (kind) => (e) => {
  assert.ok(e instanceof MeshmatchError, `expected a MeshmatchError, got ${e}`);
  assert.equal(e.kind, kind, `kind (message: ${e.message})`);
  return true;
};
const checkReport = (l, kind) => {
  assert.equal(l.kind, kind);
  assert.ok(Number.isInteger(l.flips) && l.flips >= 0);
  assert.equal(typeof l.tufted, 'boolean');
  assert.ok(l.seconds >= 0);
};

for (const build of BUILDS) {
  describe(`${build.name} build: laplacian option`, () => {
    let engine, dir, file;
    const sliver = sliverSquare(16, 8);  // 152° caps; Neumann square: λ₁ = λ₂ = π²
    let center = 0;
    before(async () => {
      engine = await createEngine({ threads: build.threads });
      dir = tmpDir();
      file = path.join(dir, 'sliver.off');
      fs.writeFileSync(file, sliver.off);
      sliver.positions.forEach(([x, y], i) => {
        const [cx, cy] = sliver.positions[center];
        if (Math.hypot(x - 0.5, y - 0.5) < Math.hypot(cx - 0.5, cy - 0.5)) center = i;
      });
    });
    after(() => {
      engine?.terminate();
      fs.rmSync(dir, { recursive: true, force: true });
    });

    test('spectrum: intrinsic is the default, converges on slivers, and equals `meshmatch spectrum --laplacian`', async () => {
      const { id } = await engine.loadMesh(fs.readFileSync(file), 'off');
      const def = await engine.spectrum(id, { k: 3, vectors: false });
      checkReport(def.laplacian, 'intrinsic');
      assert.ok(def.laplacian.flips > 100, `flips ${def.laplacian.flips}`);
      assert.equal(def.laplacian.tufted, true);  // a mesh with boundary: its tufted cover
      const pi2 = Math.PI ** 2;
      for (const i of [1, 2]) assert.ok(Math.abs(def.eigenvalues[i] - pi2) < 0.01 * pi2, `λ${i} = ${def.eigenvalues[i]}`);
      for (const laplacian of ['intrinsic', 'cotan']) {
        const r = await engine.spectrum(id, { k: 3, vectors: false, laplacian });
        checkReport(r.laplacian, laplacian);
        if (laplacian === 'cotan') assert.equal(r.laplacian.flips, 0);
        const native = cli('spectrum', file, '--k', '3', '--laplacian', laplacian);
        assert.equal(native.laplacian.kind, laplacian);
        assert.equal(native.laplacian.flips, r.laplacian.flips);
        for (let i = 1; i < 3; ++i)
          assert.ok(Math.abs(r.eigenvalues[i] - native.eigenvalues[i]) <= 1e-8 * native.eigenvalues[i], `${laplacian} λ${i}`);
      }
      await assert.rejects(engine.spectrum(id, { k: 3, laplacian: 'robust' }), isKind('usage'));
      await engine.freeMesh(id);
    });

    test('distance: the intrinsic heat method is within 3 % of exact on slivers, cotan is not; same as the CLI', async () => {
      const { id } = await engine.loadMesh(fs.readFileSync(file), 'off');
      const errors = {};
      for (const laplacian of ['intrinsic', 'cotan']) {
        const r = await engine.distance(id, { source: center, laplacian });
        checkReport(r.laplacian, laplacian);
        errors[laplacian] = planarError(sliver.positions, r.distances, center);
        const n = spawnSync(nativeCli, ['distance', file, '--source', String(center), '--laplacian', laplacian], { encoding: 'utf8' });
        assert.equal(n.status, 0, n.stderr);
        const nd = n.stdout.trim().split('\n').map(Number);
        for (let i = 0; i < nd.length; ++i) assert.ok(Math.abs(nd[i] - r.distances[i]) <= 1e-9 * Math.max(1, nd[i]), `${laplacian}[${i}]`);
      }
      assert.ok(errors.intrinsic < 0.03, `intrinsic ${errors.intrinsic}`);
      assert.ok(errors.cotan > 0.15, `cotan ${errors.cotan}`);
      // The default is the intrinsic operator, and the solver of each operator is cached apart.
      const again = await engine.distance(id, { source: center });
      assert.equal(again.laplacian.kind, 'intrinsic');
      assert.equal(again.setupSeconds, 0);
      const exact = await engine.distance(id, { source: center, method: 'exact' });
      assert.equal(exact.laplacian, null);
      const lm = await engine.landmarks(id, { count: 4, laplacian: 'cotan' });
      checkReport(lm.laplacian, 'cotan');
      await assert.rejects(engine.distance(id, { source: 0, laplacian: 'Cotan' }), isKind('usage'));
      await assert.rejects(engine.landmarks(id, { count: 4, laplacian: 3 }), isKind('usage'));
      await engine.freeMesh(id);
    });

    test('align reports both shapes\' operators; cotan is its default', async () => {
      const { id } = await engine.loadMesh(fs.readFileSync(file), 'off');
      const def = await engine.align(id, id, { constraints: Int32Array.of(0, 0, center, center, 5, 5), k: 6, iterations: 1 });
      assert.equal(def.laplacian.kind, 'cotan');
      for (const laplacian of ['intrinsic', 'cotan']) {
        const r = await engine.align(id, id, { constraints: Int32Array.of(0, 0, center, center, 5, 5), k: 6, iterations: 1, laplacian });
        assert.equal(r.laplacian.kind, laplacian);
        checkReport(r.laplacian.source, laplacian);
        checkReport(r.laplacian.target, laplacian);
        assert.equal(r.laplacian.flips, r.laplacian.source.flips + r.laplacian.target.flips);
      }
      await assert.rejects(engine.align(id, id, { constraints: Int32Array.of(0, 0), laplacian: 'x' }), isKind('usage'));
      await assert.rejects(engine.match(id, id, { laplacian: 'x' }), isKind('usage'));
      await engine.freeMesh(id);
    });
  });
}
