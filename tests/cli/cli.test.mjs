// The CLI contract of `meshmatch info|spectrum` (JSON on stdout, exit codes 0/2/3, last
// stderr line {"error","kind"}), checked from outside against the native binary.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { spawnSync } from 'node:child_process';
import { existsSync, mkdtempSync, readFileSync, rmSync, statSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';

const root = resolve(dirname(fileURLToPath(import.meta.url)), '..', '..');
const bin = join(root, 'build', 'native', 'meshmatch');
const shared = resolve(root, '..', 'shared', 'data');
const malformed = join(root, 'tests', 'data', 'malformed');

function run(...args) {
  const r = spawnSync(bin, args, { encoding: 'utf8', timeout: 60_000, maxBuffer: 64 << 20 });
  assert.equal(r.signal, null, `meshmatch ${args.join(' ')} died from signal ${r.signal}`);
  assert.notEqual(r.error?.code, 'ETIMEDOUT', `meshmatch ${args.join(' ')} hung`);
  return r;
}
function lastErrorLine(r) {
  const lines = r.stderr.trim().split('\n');
  return JSON.parse(lines[lines.length - 1]);
}

test('binary exists', () => assert.ok(existsSync(bin), `${bin} missing: build first`));

test('every malformed file: exit 3 and the expected kind as the last stderr line', () => {
  const rows = readFileSync(join(malformed, 'expected.tsv'), 'utf8').trim().split('\n').slice(1);
  assert.ok(rows.length >= 15);
  for (const row of rows) {
    const [file, kind] = row.split('\t');
    for (const cmd of ['info', 'spectrum']) {
      const r = run(cmd, join(malformed, file), ...(cmd === 'spectrum' ? ['--k', '3'] : []));
      assert.equal(r.status, 3, `${cmd} ${file}: exit ${r.status}`);
      assert.equal(r.stdout, '', `${cmd} ${file}: printed to stdout`);
      const e = lastErrorLine(r);
      assert.equal(e.kind, kind, `${cmd} ${file}: ${JSON.stringify(e)}`);
      assert.equal(typeof e.error, 'string');
      assert.ok(e.error.length > 5);
    }
  }
});

// Hostile claims (10^9 faces, a 2 GiB buffer, 10^5-deep JSON) must be refused without
// allocating what they claim: each file is read again with the address space limited to
// 1 GiB, where allocating the claim would fail as out_of_memory or crash.
test('every malformed file, read with 1 GiB of address space: the same kind', () => {
  const rows = readFileSync(join(malformed, 'expected.tsv'), 'utf8').trim().split('\n').slice(1);
  for (const row of rows) {
    const [file, kind] = row.split('\t');
    const r = spawnSync('bash', ['-c', 'ulimit -v 1048576 && exec "$0" info "$1"', bin, join(malformed, file)],
      { encoding: 'utf8', timeout: 60_000 });
    assert.equal(r.signal, null, `${file}: died from signal ${r.signal}`);
    assert.equal(r.status, 3, `${file}: exit ${r.status} ${r.stderr}`);
    assert.equal(lastErrorLine(r).kind, kind, `${file}: ${r.stderr}`);
  }
});

test('bad usage exits 2 with kind usage', () => {
  const mesh = join(malformed, 'nan.off');
  for (const args of [[], ['frobnicate'], ['info'], ['info', mesh, mesh], ['info', mesh, '--bogus', '1'],
    ['spectrum', mesh, '--k'], ['spectrum', mesh, '--k', 'ten'], ['spectrum', mesh, '--k', '0'],
    ['info', mesh, '--weld', 'sometimes']]) {
    const r = run(...args);
    assert.equal(r.status, 2, `${args.join(' ')}: exit ${r.status}`);
    assert.equal(lastErrorLine(r).kind, 'usage');
  }
  const io = run('info', join(root, 'no-such-file.off'));
  assert.equal(io.status, 3);
  assert.equal(lastErrorLine(io).kind, 'io');
});

const haveShared = existsSync(join(shared, 'README.md'));

test('info: contract keys and known values on a TOSCA mesh', { skip: !haveShared && '../shared/data absent' }, () => {
  const r = run('info', join(shared, 'tosca_hires', 'cat0.off'));
  assert.equal(r.status, 0, r.stderr);
  const j = JSON.parse(r.stdout);
  for (const key of ['vertices', 'faces', 'components', 'boundary_loops', 'non_manifold_edges',
    'non_manifold_vertices', 'degenerate_faces', 'area', 'euler_characteristic'])
    assert.ok(key in j, `missing ${key}`);
  assert.equal(j.vertices, 27894);
  assert.equal(j.components, 1);
  assert.equal(j.euler_characteristic, j.vertices - j.edges + j.faces);
  assert.equal(j.non_manifold_edges, 0);
});

test('spectrum: K ascending eigenvalues, vectors file n×k float64, same in all five formats',
  { skip: !haveShared && '../shared/data absent' }, () => {
    const tmp = mkdtempSync(join(tmpdir(), 'meshmatch-cli-'));
    try {
      const src = join(shared, 'faust_reg_6890', 'tr_reg_000.off');
      const k = 12;
      const vec = join(tmp, 'v.bin');
      const r = run('spectrum', src, '--k', String(k), '--vectors', vec);
      assert.equal(r.status, 0, r.stderr);
      const j = JSON.parse(r.stdout);
      assert.equal(j.eigenvalues.length, k);
      assert.equal(typeof j.seconds, 'number');
      assert.ok(Math.abs(j.eigenvalues[0]) < 1e-8);
      for (let i = 1; i < k; i++) assert.ok(j.eigenvalues[i] >= j.eigenvalues[i - 1]);
      assert.ok(j.eigenvalues[1] > 1e-3);
      assert.equal(statSync(vec).size, 6890 * k * 8);
      const phi = new Float64Array(readFileSync(vec).buffer.slice(0));
      // Column 0 (entries i*k) is constant on a connected mesh.
      const c0 = phi[0];
      for (let i = 0; i < 6890; i++) assert.ok(Math.abs(phi[i * k] - c0) < 1e-7 * Math.abs(c0));
      // The same shape written in every format gives the same mesh and spectrum (glTF
      // stores float32 positions, hence the tolerance).
      const ref = JSON.parse(run('info', src).stdout);
      for (const ext of ['ply', 'obj', 'gltf', 'glb', 'off']) {
        const out = join(tmp, `m.${ext}`);
        assert.equal(run('convert', src, out).status, 0);
        const info = JSON.parse(run('info', out).stdout);
        for (const key of ['vertices', 'faces', 'components', 'boundary_loops', 'euler_characteristic'])
          assert.equal(info[key], ref[key], `${ext}: ${key}`);
        assert.ok(Math.abs(info.area - ref.area) < 1e-6 * ref.area);
        const s = JSON.parse(run('spectrum', out, '--k', String(k)).stdout);
        for (let i = 1; i < k; i++)
          assert.ok(Math.abs(s.eigenvalues[i] - j.eigenvalues[i]) < 1e-5 * j.eigenvalues[i], `${ext}: λ${i}`);
      }
    } finally {
      rmSync(tmp, { recursive: true, force: true });
    }
  });
