// CLI contract of `meshmatch distance` and `meshmatch geodesic`.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { spawnSync } from 'node:child_process';
import { existsSync, mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';

const root = resolve(dirname(fileURLToPath(import.meta.url)), '..', '..');
const bin = join(root, 'build', 'native', 'meshmatch');
const shared = resolve(root, '..', 'shared', 'data');
const malformed = join(root, 'tests', 'data', 'malformed');
const haveShared = existsSync(join(shared, 'README.md'));

function run(...args) {
  const r = spawnSync(bin, args, { encoding: 'utf8', timeout: 120_000, maxBuffer: 64 << 20 });
  assert.equal(r.signal, null, `meshmatch ${args.join(' ')} died from signal ${r.signal}`);
  return r;
}
const lastError = (r) => JSON.parse(r.stderr.trim().split('\n').pop());
const lines = (s) => s.trim().split('\n').map(Number);

test('distance: one line per vertex, 0 at the source, same on all five formats', { skip: !haveShared && 'no ../shared/data' }, () => {
  const tmp = mkdtempSync(join(tmpdir(), 'meshmatch-geo-'));
  try {
    const src = join(shared, 'tosca_hires', 'wolf0.off');
    const exact = run('distance', src, '--source', '7', '--field', 'exact');
    assert.equal(exact.status, 0, exact.stderr);
    const d = lines(exact.stdout);
    assert.equal(d.length, 4344);
    assert.equal(d[7], 0);
    assert.ok(d.every((x) => Number.isFinite(x) && x >= 0));
    const heat = lines(run('distance', src, '--source', '7').stdout);  // heat is the default
    let rel = 0;
    for (let i = 0; i < d.length; i++) if (i !== 7) rel += Math.abs(heat[i] - d[i]) / d[i];
    rel /= d.length - 1;
    assert.ok(rel < 0.04, `heat mean relative error ${rel}`);
    for (const ext of ['ply', 'obj', 'gltf', 'glb']) {
      const out = join(tmp, `w.${ext}`);
      assert.equal(run('convert', src, out).status, 0);
      const e = lines(run('distance', out, '--source', '7', '--field', 'exact').stdout);
      assert.equal(e.length, d.length);
      for (let i = 0; i < d.length; i += 37) assert.ok(Math.abs(e[i] - d[i]) <= 1e-5 * Math.max(1, d[i]), `${ext} vertex ${i}`);
    }
  } finally {
    rmSync(tmp, { recursive: true, force: true });
  }
});

test('geodesic: bounds bracket exact distances, landmarks reproducible by seed', { skip: !haveShared && 'no ../shared/data' }, () => {
  const tmp = mkdtempSync(join(tmpdir(), 'meshmatch-geo-'));
  try {
    const src = join(shared, 'tosca_hires', 'wolf0.off');
    const pairs = [[3, 100], [3, 4000], [3, 3], [3, 2222]];
    const pf = join(tmp, 'pairs.txt');
    writeFileSync(pf, '# i j\n' + pairs.map((p) => p.join(' ')).join('\n') + '\n');
    const r = run('geodesic', src, '--landmarks', '24', '--field', 'exact', '--seed', '3', '--pairs', pf);
    assert.equal(r.status, 0, r.stderr);
    const j = JSON.parse(r.stdout);
    assert.equal(j.landmarks.length, 24);
    assert.equal(new Set(j.landmarks).size, 24);
    assert.equal(j.pairs.length, pairs.length);
    assert.ok(j.seconds.fields > 0 && j.seconds.queries >= 0);
    const d = lines(run('distance', src, '--source', '3', '--field', 'exact').stdout);
    j.pairs.forEach((p, k) => {
      assert.equal(p.i, pairs[k][0]);
      assert.equal(p.j, pairs[k][1]);
      assert.ok(p.lower <= d[p.j] * (1 + 1e-6) + 1e-6, `lower ${p.lower} > ${d[p.j]}`);
      assert.ok(p.upper >= d[p.j] * (1 - 1e-6) - 1e-6, `upper ${p.upper} < ${d[p.j]}`);
      assert.ok(j.landmarks.includes(p.lower_landmark) && j.landmarks.includes(p.upper_landmark));
    });
    const again = JSON.parse(run('geodesic', src, '--landmarks', '24', '--field', 'exact', '--seed', '3', '--pairs', pf).stdout);
    assert.deepEqual(again.landmarks, j.landmarks);
    const other = JSON.parse(run('geodesic', src, '--landmarks', '24', '--field', 'exact', '--seed', '4', '--pairs', pf).stdout);
    assert.notDeepEqual(other.landmarks, j.landmarks);
  } finally {
    rmSync(tmp, { recursive: true, force: true });
  }
});

test('distance/geodesic errors: usage 2, bad pairs 3/parse, malformed meshes 3 with their kind', () => {
  const tmp = mkdtempSync(join(tmpdir(), 'meshmatch-geo-'));
  try {
    const good = join(tmp, 'tet.off');
    writeFileSync(good, 'OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n');
    const badPairs = join(tmp, 'bad.txt');
    writeFileSync(badPairs, '0 1\n0 x\n');
    const farPairs = join(tmp, 'far.txt');
    writeFileSync(farPairs, '0 9\n');
    for (const args of [['distance', good], ['distance', good, '--source', '-1'], ['distance', good, '--source', '4'],
      ['distance', good, '--source', '0', '--field', 'magic'], ['geodesic', good, '--pairs', badPairs],
      ['geodesic', good, '--landmarks', '2'], ['geodesic', good, '--landmarks', '9', '--pairs', badPairs.replace('bad', 'none')],
      ['distance', good, '--source', '0', '--time-scale', '-1']]) {
      const r = run(...args);
      assert.ok(r.status === 2 || r.status === 3, `${args.join(' ')}: ${r.status}`);
      assert.ok(['usage', 'io'].includes(lastError(r).kind), `${args.join(' ')}: ${r.stderr}`);
    }
    for (const [file, kind] of [[badPairs, 'parse'], [farPairs, 'parse']]) {
      const r = run('geodesic', good, '--landmarks', '2', '--pairs', file);
      assert.equal(r.status, 3);
      assert.equal(lastError(r).kind, kind);
    }
    const ok = run('distance', good, '--source', '0', '--field', 'exact');
    assert.equal(ok.status, 0, ok.stderr);
    assert.deepEqual(lines(ok.stdout).map((x) => +x.toFixed(9)), [0, 1, 1, 1]);
    const rows = readFileSync(join(malformed, 'expected.tsv'), 'utf8').trim().split('\n').slice(1);
    for (const row of rows) {
      const [file, kind] = row.split('\t');
      const r = run('distance', join(malformed, file), '--source', '0');
      assert.equal(r.status, 3, file);
      assert.equal(lastError(r).kind, kind, file);
    }
  } finally {
    rmSync(tmp, { recursive: true, force: true });
  }
});
