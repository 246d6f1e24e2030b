// CLI contract of `meshmatch align` and `meshmatch evaluate`.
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
const haveShared = existsSync(join(shared, 'README.md'));

function run(...args) {
  const r = spawnSync(bin, args, { encoding: 'utf8', timeout: 180_000, maxBuffer: 64 << 20 });
  assert.equal(r.signal, null, `meshmatch ${args.join(' ')} died from signal ${r.signal}`);
  return r;
}
const lastError = (r) => JSON.parse(r.stderr.trim().split('\n').pop());

test('align + evaluate on a FAUST pair (same connectivity): map file, energies, errors', { skip: !haveShared && 'no ../shared/data' }, () => {
  const tmp = mkdtempSync(join(tmpdir(), 'meshmatch-align-'));
  try {
    const a = join(shared, 'faust_reg_6890', 'tr_reg_000.off'), b = join(shared, 'faust_reg_6890', 'tr_reg_012.off');
    const pairs = join(tmp, 'c.txt');
    writeFileSync(pairs, '# src tgt\n0 0\n3000 3000\n5000 5000\n6000 6000\n100 100\n2000 2000\n');
    const map = join(tmp, 'map.txt'), rev = join(tmp, 'rev.txt');
    const r = run('align', a, b, '--constraints', pairs, '--out', map, '--out-reverse', rev);
    assert.equal(r.status, 0, r.stderr);
    const j = JSON.parse(r.stdout);
    assert.equal(j.k, 20);
    assert.equal(j.energy.length, 21);  // initial solve + 20 iterations
    assert.ok(j.seconds.alignment > 0);
    const m = readFileSync(map, 'utf8').trim().split('\n').map(Number);
    assert.equal(m.length, 6890);
    assert.ok(m.every((x) => Number.isInteger(x) && x >= 0 && x < 6890));
    assert.equal(readFileSync(rev, 'utf8').trim().split('\n').length, 6890);
    const e = JSON.parse(run('evaluate', a, b, map, '--gt', 'identity', '--field', 'heat', '--max-pairs', '300').stdout);
    assert.equal(e.pairs, 300);
    assert.ok(e.mean_error < 0.06, `mean error ${e.mean_error}`);
    assert.ok(e['fraction_under_0.25'] > 0.95);
    assert.equal(e.curve.thresholds.length, e.curve.fraction.length);
    for (let i = 1; i < e.curve.fraction.length; i++) assert.ok(e.curve.fraction[i] >= e.curve.fraction[i - 1]);
    // The identity map has zero error; a shuffled map a large one.
    const id = join(tmp, 'id.txt');
    writeFileSync(id, Array.from({ length: 6890 }, (_, i) => i).join('\n') + '\n');
    const z = JSON.parse(run('evaluate', a, b, id, '--gt', 'identity', '--field', 'heat', '--max-pairs', '100').stdout);
    assert.ok(z.mean_error < 1e-2, `identity error ${z.mean_error}`);
    const rnd = join(tmp, 'rnd.txt');
    writeFileSync(rnd, Array.from({ length: 6890 }, (_, i) => (i * 7919) % 6890).join('\n') + '\n');
    const w = JSON.parse(run('evaluate', a, b, rnd, '--gt', 'identity', '--field', 'heat', '--max-pairs', '100').stdout);
    assert.ok(w.mean_error > 0.2, `random map error ${w.mean_error}`);
  } finally {
    rmSync(tmp, { recursive: true, force: true });
  }
});

test('evaluate with .vts ground truth (1-based BCICP) and the symmetric flip', { skip: !haveShared && 'no ../shared/data' }, () => {
  const tmp = mkdtempSync(join(tmpdir(), 'meshmatch-align-'));
  try {
    const d = join(shared, 'tosca_5k_bcicp');
    const a = join(d, 'cat0.off'), b = join(d, 'cat2.off');
    const va = readFileSync(join(d, 'corres', 'cat0.vts'), 'utf8').trim().split('\n').map((x) => +x.trim().split(/\s+/)[0] - 1);
    const vb = readFileSync(join(d, 'corres', 'cat2.vts'), 'utf8').trim().split('\n').map((x) => +x.trim().split(/\s+/)[0] - 1);
    const pairs = join(tmp, 'c.txt');
    writeFileSync(pairs, [0, 900, 1800, 2700, 3600, 4500].map((k) => `${va[k]} ${vb[k]}`).join('\n') + '\n');
    const map = join(tmp, 'map.txt');
    assert.equal(run('align', a, b, '--constraints', pairs, '--out', map).status, 0);
    const e = JSON.parse(run('evaluate', a, b, map, '--gt-src', join(d, 'corres', 'cat0.vts'), '--gt-tgt', join(d, 'corres', 'cat2.vts'),
      '--gt-sym-tgt', join(d, 'corres', 'cat2.sym.vts'), '--field', 'heat', '--max-pairs', '200').stdout);
    assert.equal(e.pairs, 200);
    assert.ok(e.mean_error < 0.15, `mean error ${e.mean_error}`);
    assert.ok('symmetric' in e && 'with_symmetry' in e);
    assert.ok(e.with_symmetry.mean_error <= e.mean_error + 1e-12);
  } finally {
    rmSync(tmp, { recursive: true, force: true });
  }
});

test('align/evaluate errors: usage 2, bad files 3 with kind', () => {
  const tmp = mkdtempSync(join(tmpdir(), 'meshmatch-align-'));
  try {
    const tet = join(tmp, 'tet.off');
    writeFileSync(tet, 'OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n');
    const bad = join(tmp, 'bad.txt');
    writeFileSync(bad, '0 1\n2\n');
    for (const [args, code, kind] of [
      [['align', tet], 2, 'usage'],
      [['align', tet, tet, '--out', join(tmp, 'm')], 2, 'usage'],  // no constraints
      [['align', tet, tet, '--constraints', bad, '--out', join(tmp, 'm')], 3, 'parse'],
      [['align', tet, tet, '--constraints', join(tmp, 'none'), '--out', join(tmp, 'm')], 3, 'io'],
      [['align', tet, tet, '--alpha', '2', '--out', join(tmp, 'm')], 2, 'usage'],
      [['evaluate', tet, tet, bad, '--gt', 'identity'], 3, 'parse'],
      [['evaluate', tet, tet, bad], 2, 'usage'],
    ]) {
      const r = run(...args);
      assert.equal(r.status, code, `${args.join(' ')}: ${r.stderr}`);
      assert.equal(lastError(r).kind, kind, args.join(' '));
    }
  } finally {
    rmSync(tmp, { recursive: true, force: true });
  }
});
