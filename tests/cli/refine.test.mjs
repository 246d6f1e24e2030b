// CLI contract of the precise-maps stage: `meshmatch match` refines by default (--no-refine
// keeps the align stage's maps), writes vertex-to-point maps (--out-points), and `evaluate`
// reads them.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { spawnSync } from 'node:child_process';
import { existsSync, mkdtempSync, readFileSync, readdirSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';

const root = resolve(dirname(fileURLToPath(import.meta.url)), '..', '..');
const bin = join(root, 'build', 'native', 'meshmatch');
const tosca = resolve(root, '..', 'shared', 'data', 'tosca_hires');
const have = existsSync(join(tosca, 'wolf0.off'));
const run = (...args) => spawnSync(bin, args, { encoding: 'utf8', timeout: 300_000, maxBuffer: 16 << 20 });
const last = (r) => JSON.parse(r.stderr.trim().split('\n').pop());
// The faces of an OFF file (triangles: [a, b, c] per face).
const offFaces = (off) => {
  const lines = readFileSync(off, 'utf8').trim().split('\n').filter((l) => !l.startsWith('#'));
  const [nv, nf] = lines[1].trim().split(/\s+/).map(Number);
  return lines.slice(2 + nv, 2 + nv + nf).map((l) => l.trim().split(/\s+/).slice(1, 4).map(Number));
};
const faces = (off) => offFaces(off).length;

test('match refines by default: report, point maps both ways, evaluate reads them; --no-refine keeps the aligned maps', { skip: !have && 'no ../shared/data' }, () => {
  const tmp = mkdtempSync(join(tmpdir(), 'meshmatch-refine-'));
  try {
    const a = join(tosca, 'wolf0.off'), b = join(tosca, 'wolf1.off');
    const out = (n) => join(tmp, n);
    const r = run('match', a, b, '--out', out('map'), '--out-points', out('pts'), '--out-points-reverse', out('pts-rev'));
    assert.equal(r.status, 0, r.stderr);
    const j = JSON.parse(r.stdout);
    assert.ok(j.seconds.refine > 0, JSON.stringify(j.seconds));
    const f = j.refinement;
    assert.equal(f.method, 'spectral-upsampling');
    assert.equal(f.k, 150);
    assert.ok(f.iterations >= 10 && f.seconds > 0 && f.moved >= 0 && f.moved <= 1, JSON.stringify(f));
    // The error proxy (two-way bijectivity, no ground truth needed) goes down.
    assert.ok(f.error_proxy_after < f.error_proxy_before, JSON.stringify(f));
    const nf = faces(b);
    for (const [file, n, nfaces] of [[out('pts'), j.source_vertices, nf], [out('pts-rev'), j.target_vertices, faces(a)]]) {
      const lines = readFileSync(file, 'utf8').trim().split('\n');
      assert.equal(lines.length, n);
      for (const l of lines) {
        const [face, b0, b1, b2] = l.split(' ').map(Number);
        assert.ok(Number.isInteger(face) && face >= 0 && face < nfaces, l);
        assert.ok(b0 >= 0 && b1 >= 0 && b2 >= 0 && Math.abs(b0 + b1 + b2 - 1) < 1e-6, l);
      }
    }
    // The same vertex order: the identity is the ground truth; all 4344 points, exact errors.
    const ev = (map) => {
      const e = run('evaluate', a, b, map, '--gt', 'identity');
      assert.equal(e.status, 0, e.stderr);
      return JSON.parse(e.stdout);
    };
    const ep = ev(out('pts')), ev_ = ev(out('map'));
    assert.equal(ep.map, 'points');
    assert.equal(ev_.map, 'vertices');
    assert.equal(ep.pairs, j.source_vertices);
    // Without refinement (same hypothesis, the align stage's maps): less precise.
    const r0 = run('match', a, b, '--out', out('map0'), '--out-points', out('pts0'), '--no-refine');
    assert.equal(r0.status, 0, r0.stderr);
    const j0 = JSON.parse(r0.stdout);
    assert.equal(j0.refinement.method, 'none');
    assert.equal(j0.refinement.error_proxy_after, null);
    assert.equal(j0.seconds.refine, 0);
    assert.equal(j0.qap.chosen, j.qap.chosen);
    const e0 = ev(out('map0'));
    assert.ok(e0['fraction_under_0.25'] > 0.95, JSON.stringify(e0));
    // Measured: mean error 0.0255 → 0.0017 (vertices; the same connectivity), 0.0028 (points).
    assert.ok(ep.mean_error < 0.8 * e0.mean_error && ev_.mean_error < 0.8 * e0.mean_error, `${e0.mean_error} → ${ev_.mean_error} / ${ep.mean_error}`);
    assert.ok(ep['fraction_under_0.25'] >= e0['fraction_under_0.25']);
    // --no-refine's points are its vertex images.
    const v0 = readFileSync(out('map0'), 'utf8').trim().split('\n').map(Number);
    const p0 = readFileSync(out('pts0'), 'utf8').trim().split('\n').map((l) => l.split(' ').map(Number));
    const F = offFaces(b);
    for (let i = 0; i < p0.length; i += 97) {
      const [face, ...w] = p0[i];
      const c = w.indexOf(1);
      assert.ok(c >= 0, p0[i].join(' '));
      assert.equal(F[face][c], v0[i]);
    }
    // No temporary files are left beside the outputs.
    assert.deepEqual(readdirSync(tmp).filter((n) => n.includes('.part-')), []);
  } finally {
    rmSync(tmp, { recursive: true, force: true });
  }
});

test('point maps: a point-cloud target has no faces (usage), malformed point files are parse errors, failed runs write nothing', () => {
  const tmp = mkdtempSync(join(tmpdir(), 'meshmatch-refine-'));
  try {
    const tet = join(tmp, 'tet.off');
    writeFileSync(tet, 'OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n');
    const cloud = join(tmp, 'c.xyz');
    writeFileSync(cloud, '0 0 0\n1 0 0\n0 1 0\n0 0 1\n1 1 1\n');
    let r = run('match', tet, cloud, '--out', join(tmp, 'm'), '--out-points', join(tmp, 'p'));
    assert.equal(r.status, 2, r.stderr);
    assert.equal(last(r).kind, 'usage');
    assert.match(last(r).error, /--out-points needs a target with faces/);
    assert.ok(!existsSync(join(tmp, 'm')) && !existsSync(join(tmp, 'p')));
    // evaluate: a 4-column file is a point map; bad ones are refused with the line.
    const map = join(tmp, 'pts.txt');
    for (const [text, pattern] of [
      ['0 1 0 0\n9 1 0 0\n0 1 0 0\n0 1 0 0\n', /face 9 is out of range/],
      ['0 1 0 0\n0 0.5 0.6 0\n0 1 0 0\n0 1 0 0\n', /sum to 1/],
      ['0 1 0 0\n0 1 0 0\n0 1 0 0\n', /one line per source vertex/],
      ['0 1 0 0\n0 1 0 x\n0 1 0 0\n0 1 0 0\n', /finite/],
    ]) {
      writeFileSync(map, text);
      r = run('evaluate', tet, tet, map, '--gt', 'identity');
      assert.equal(r.status, 3, r.stderr);
      assert.equal(last(r).kind, 'parse');
      assert.match(last(r).error, pattern);
    }
    // A valid one: each vertex onto itself (face 0 = 0 2 1, face 1 = 0 1 3): zero error.
    writeFileSync(map, '0 1 0 0\n1 0 1 0\n0 0 1 0\n1 0 0 1\n');
    r = run('evaluate', tet, tet, map, '--gt', 'identity');
    assert.equal(r.status, 0, r.stderr);
    const j = JSON.parse(r.stdout);
    assert.equal(j.map, 'points');
    assert.equal(j.pairs, 4);
    assert.ok(j.max_error < 1e-12, JSON.stringify(j));
  } finally {
    rmSync(tmp, { recursive: true, force: true });
  }
});
