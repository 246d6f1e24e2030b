// Bad input and cancellation: every failure is a rejected promise with the CLI's kind.
import assert from 'node:assert/strict';
import { spawnSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { after, before, describe, test } from 'node:test';

import { api, apiUrl, BUILDS, cli, root, tmpDir, torusOff, utf8 } from './helpers.mjs';

const { createEngine, MeshmatchError } = api;

const isKind = (kind) => (e) => {
  assert.ok(e instanceof MeshmatchError, `expected a MeshmatchError, got ${e}`);
  assert.equal(e.kind, kind, `kind (message: ${e.message})`);
  assert.ok(typeof e.message === 'string' && e.message.length > 0);
  return true;
};

const NAN_OFF = 'OFF\n3 1 0\n0 0 0\nnan 0 0\n0 1 0\n3 0 1 2\n';

for (const build of BUILDS) {
  describe(`${build.name} build: bad input`, () => {
    let engine, dir, glb;
    before(async () => {
      engine = await createEngine({ threads: build.threads });
      dir = tmpDir();
      const off = path.join(dir, 'torus.off');
      fs.writeFileSync(off, torusOff(30, 20));
      glb = path.join(dir, 'torus.glb');
      cli('convert', off, glb);
    });
    after(() => {
      engine?.terminate();
      fs.rmSync(dir, { recursive: true, force: true });
    });

    test('truncated GLB -> parse (as the CLI)', async () => {
      const bytes = fs.readFileSync(glb);
      const cut = bytes.subarray(0, Math.floor(bytes.length / 2));
      const truncated = path.join(dir, 'truncated.glb');
      fs.writeFileSync(truncated, cut);
      assert.equal(cli('info', truncated).kind, 'parse');
      await assert.rejects(engine.loadMesh(cut, 'glb'), isKind('parse'));
      await assert.rejects(engine.loadMesh(bytes.subarray(0, 10), 'glb'), isKind('parse'));
      await assert.rejects(engine.loadMesh(new Uint8Array(0), 'glb'), isKind('parse'));
    });

    // Deterministic pseudo-random bytes.
    let seed = 12345;
    const garbage = new Uint8Array(4096).map(() => ((seed = (seed * 1103515245 + 12345) >>> 0) >>> 16) & 255);

    test('garbage bytes -> parse (off, ply, glb, gltf), invalid_mesh (obj), as the CLI', async () => {
      for (const format of ['off', 'ply', 'glb', 'gltf']) {
        await assert.rejects(engine.loadMesh(garbage, format), isKind('parse'), format);
      }
      // OBJ ignores unknown lines: garbage is a mesh without triangles.
      await assert.rejects(engine.loadMesh(garbage, 'obj'), isKind('invalid_mesh'));
      for (const format of ['off', 'ply', 'glb', 'obj']) {
        const file = path.join(dir, `garbage.${format}`);
        fs.writeFileSync(file, garbage);
        assert.equal(cli('info', file).kind, format === 'obj' ? 'invalid_mesh' : 'parse', `CLI on garbage .${format}`);
      }
    });

    // The glTF parser quotes invalid UTF-8 from the input in its message; the CLI must still
    // print a valid error line (it once died in std::terminate here).
    test('CLI on garbage .gltf reports kind parse', () => {
      const file = path.join(dir, 'garbage.gltf');
      fs.writeFileSync(file, garbage);
      assert.equal(cli('info', file).kind, 'parse');
    });

    test('NaN coordinates -> invalid_mesh', async () => {
      const file = path.join(dir, 'nan.off');
      fs.writeFileSync(file, NAN_OFF);
      assert.equal(cli('info', file).kind, 'invalid_mesh');
      await assert.rejects(engine.loadMesh(utf8(NAN_OFF), 'off'), isKind('invalid_mesh'));
    });

    test('k larger than n -> usage; bad k / id / format / weld -> usage or unsupported', async () => {
      const { id, report } = await engine.loadMesh(utf8(torusOff(8, 5)), 'off');
      await assert.rejects(engine.spectrum(id, { k: report.vertices + 1 }), isKind('usage'));
      await assert.rejects(engine.spectrum(id, { k: 0 }), isKind('usage'));
      await assert.rejects(engine.spectrum(id, { k: 2.5 }), isKind('usage'));
      await assert.rejects(engine.spectrum(id + 1000, { k: 3 }), isKind('usage'));
      await assert.rejects(engine.geometry('x'), isKind('usage'));
      await assert.rejects(engine.loadMesh(utf8(NAN_OFF), 'stl'), isKind('unsupported'));
      await assert.rejects(engine.loadMesh(utf8(NAN_OFF), 'off', { weld: 'sometimes' }), isKind('usage'));
      await assert.rejects(engine.loadMesh('not bytes', 'off'), isKind('usage'));
      // k = n works on a small (dense) mesh.
      const s = await engine.spectrum(id, { k: report.vertices, vectors: false });
      assert.equal(s.eigenvalues.length, report.vertices);
      await engine.freeMesh(id);
      await assert.rejects(engine.freeMesh(id), isKind('usage'));
    });

    test('k too close to n on a large component -> too_large (as the CLI)', async () => {
      const text = torusOff(80, 70);  // 5600 vertices: above the dense-solver size
      const file = path.join(dir, 'torus5600.off');
      fs.writeFileSync(file, text);
      assert.equal(cli('spectrum', file, '--k', '2801').kind, 'too_large');
      const { id } = await engine.loadMesh(utf8(text), 'off');
      await assert.rejects(engine.spectrum(id, { k: 2801, vectors: false }), isKind('too_large'));
      await engine.freeMesh(id);
    });

    test('the engine still works after errors', async () => {
      await assert.rejects(engine.loadMesh(utf8('garbage'), 'off'), isKind('parse'));
      const { id } = await engine.loadMesh(utf8(torusOff(12, 8)), 'off');
      const s = await engine.spectrum(id, { k: 5 });
      assert.equal(s.eigenvalues.length, 5);
      await engine.freeMesh(id);
    });
  });

  describe(`${build.name} build: terminate`, () => {
    test('terminate() rejects pending calls with cancelled, and later calls too', async () => {
      const engine = await createEngine({ threads: build.threads });
      const { id } = await engine.loadMesh(utf8(torusOff(160, 100)), 'off');  // 16000 vertices
      let progressed = false;
      const pending = engine.spectrum(id, { k: 100, onProgress: () => { progressed = true; } });
      const queued = engine.geometry(id);
      await new Promise((r) => setTimeout(r, 50));
      engine.terminate();
      await assert.rejects(pending, isKind('cancelled'));
      await assert.rejects(queued, isKind('cancelled'));
      await assert.rejects(engine.geometry(id), isKind('cancelled'));
      await assert.rejects(engine.loadMesh(utf8(NAN_OFF), 'off'), isKind('cancelled'));
      engine.terminate();  // idempotent
      void progressed;
    });

    test('node exits by itself after terminate() and when the engine is idle', () => {
      const script = (terminate) => `
        import { createEngine } from ${JSON.stringify(apiUrl)};
        const e = await createEngine({ threads: ${build.threads} });
        const { id } = await e.loadMesh(new TextEncoder().encode(${JSON.stringify(torusOff(30, 20))}), 'off');
        const s = await e.spectrum(id, { k: 10 });
        console.log('ok', s.eigenvalues.length, e.threaded);
        ${terminate ? 'e.terminate();' : ''}
      `;
      for (const terminate of [true, false]) {
        const t0 = Date.now();
        const r = spawnSync(process.execPath, ['--input-type=module', '-e', script(terminate)],
          { cwd: root, encoding: 'utf8', timeout: 60_000 });
        assert.equal(r.error, undefined, `node did not exit (terminate=${terminate}): ${r.error}`);
        assert.equal(r.status, 0, r.stderr);
        assert.equal(r.stdout.trim(), `ok 10 ${build.threads}`);
        assert.ok(Date.now() - t0 < 30_000);
      }
    });
  });
}

// The heap ceiling (issue 34): work whose estimated peak does not fit under the ceiling is
// refused with too_large before it allocates (the heap does not grow), and the engine goes on.
for (const build of BUILDS) {
  describe(`${build.name} build: heap ceiling`, () => {
    const limit = 48 << 20;
    let engine;
    before(async () => { engine = await createEngine({ threads: build.threads, heapLimit: limit }); });
    after(() => engine?.terminate());

    test('a match over the ceiling is refused before it allocates; smaller work still runs', async () => {
      const s0 = await engine.memoryStats();
      assert.equal(s0.wasmHeapLimitBytes, limit);
      assert.ok(s0.wasmHeapInUseBytes > 0 && s0.wasmHeapInUseBytes < s0.wasmHeapBytes);
      const a = await engine.loadMesh(fs.readFileSync(path.join(root, 'web', 'assets', 'default_a.glb')), 'glb');
      const b = await engine.loadMesh(fs.readFileSync(path.join(root, 'web', 'assets', 'default_b.glb')), 'glb');
      const c = await engine.loadMesh(fs.readFileSync(path.join(root, 'web', 'assets', 'default_a.glb')), 'glb');
      const before = await engine.memoryStats();
      await assert.rejects(engine.match(a.id, b.id), (e) => {
        isKind('too_large')(e);
        assert.match(e.message, /needs about \d+ MB of WebAssembly memory; \d+ MB are in use and the heap is limited to 48 MB/);
        return true;
      });
      await assert.rejects(engine.spectrum(a.id, { k: 1000 }), isKind('too_large'));
      // an ensemble (larger than its matches): the message counts the matches and names the leaner way
      await assert.rejects(engine.ensemble([a.id, b.id, c.id]), (e) => {
        isKind('too_large')(e);
        assert.match(e.message, /an ensemble of 3 meshes \(3 matches; syncNeighbours: 0 matches from the hub only, with less memory\) needs about/);
        return true;
      });
      await assert.rejects(engine.ensemble([a.id, b.id, c.id], { syncNeighbours: 0 }), (e) => {
        isKind('too_large')(e);
        assert.match(e.message, /an ensemble of 3 meshes \(2 matches\) needs about/);
        return true;
      });
      const afterRefusal = await engine.memoryStats();
      assert.equal(afterRefusal.wasmHeapBytes, before.wasmHeapBytes, 'the heap did not grow');
      assert.ok(afterRefusal.wasmHeapInUseBytes <= before.wasmHeapInUseBytes + 4096, 'nothing was kept');
      const sp = await engine.spectrum(a.id, { k: 10, vectors: false });  // fits: it runs
      assert.equal(sp.eigenvalues.length, 10);
    });

    test('heapLimit must be a non-negative integer; the default ceiling is the build maximum', async () => {
      await assert.rejects(createEngine({ threads: build.threads, heapLimit: -1 }), isKind('usage'));
      await assert.rejects(createEngine({ threads: build.threads, heapLimit: 1.5 }), isKind('usage'));
      const e = await createEngine({ threads: build.threads });
      try {
        const s = await e.memoryStats();
        assert.ok(s.wasmHeapLimitBytes >= 4 * 1024 ** 3 - 65536, `default ceiling ${s.wasmHeapLimitBytes}`);
      } finally {
        e.terminate();
      }
    });
  });
}

// Every file of the malformed corpus (tests/data/malformed/expected.tsv), hostile claims
// included (2 GiB buffers, 1e9 faces, 10^5-deep JSON), is refused by loadMesh with the CLI's
// kind, without growing the heap towards what it claims.
for (const build of BUILDS) {
  describe(`${build.name} build: the malformed corpus`, () => {
    let engine;
    before(async () => { engine = await createEngine({ threads: build.threads }); });
    after(() => engine?.terminate());

    test('each file: the expected kind; the heap grows by less than 32 MB over all of them', async () => {
      const dir = path.join(root, 'tests', 'data', 'malformed');
      const rows = fs.readFileSync(path.join(dir, 'expected.tsv'), 'utf8').trim().split('\n').slice(1);
      assert.ok(rows.length >= 40);
      const s0 = await engine.memoryStats();
      for (const row of rows) {
        const [file, kind] = row.split('\t');
        if (file.endsWith('.stl')) {  // not a format: refused in JS before the worker
          assert.throws(() => api.formatFromName(file), isKind(kind));
          continue;
        }
        await assert.rejects(engine.loadMesh(fs.readFileSync(path.join(dir, file)), api.formatFromName(file)),
          (e) => { assert.equal(e.kind, kind, `${file}: ${e.message}`); return true; });
      }
      const s1 = await engine.memoryStats();
      assert.ok(s1.wasmHeapBytes - s0.wasmHeapBytes < 32 << 20, `heap grew from ${s0.wasmHeapBytes} to ${s1.wasmHeapBytes}`);
    });
  });
}
