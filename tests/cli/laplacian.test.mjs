// CLI contract of --laplacian cotan|intrinsic on spectrum, distance, geodesic, align and the
// laplacian: {kind, flips, tufted, seconds} report in their JSON.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { spawnSync } from 'node:child_process';
import { mkdtempSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';

import { planarError, sliverSquare } from '../lib/sliver_square.mjs';

const root = resolve(dirname(fileURLToPath(import.meta.url)), '..', '..');
const bin = join(root, 'build', 'native', 'meshmatch');

function run(...args) {
  const r = spawnSync(bin, args, { encoding: 'utf8', timeout: 120_000, maxBuffer: 64 << 20 });
  assert.equal(r.signal, null, `meshmatch ${args.join(' ')} died from signal ${r.signal}`);
  return r;
}
const lastError = (r) => JSON.parse(r.stderr.trim().split('\n').pop());
const report = (l, kind) => {
  assert.deepEqual(Object.keys(l).sort(), ['flips', 'kind', 'seconds', 'tufted']);
  assert.equal(l.kind, kind);
  assert.ok(Number.isInteger(l.flips) && l.flips >= 0 && l.seconds >= 0);
};

const sliver = sliverSquare(20, 8);
let center = 0;
sliver.positions.forEach(([x, y], i) => {
  const [cx, cy] = sliver.positions[center];
  if (Math.hypot(x - 0.5, y - 0.5) < Math.hypot(cx - 0.5, cy - 0.5)) center = i;
});

test('distance --laplacian: intrinsic within 3 % of exact on slivers, cotan > 15 % off; intrinsic is the default', () => {
  const tmp = mkdtempSync(join(tmpdir(), 'meshmatch-lap-'));
  try {
    const f = join(tmp, 's.off');
    writeFileSync(f, sliver.off);
    const field = (...extra) => {
      const r = run('distance', f, '--source', String(center), ...extra);
      assert.equal(r.status, 0, r.stderr);
      return r.stdout.trim().split('\n').map(Number);
    };
    const ei = planarError(sliver.positions, field('--laplacian', 'intrinsic'), center);
    const ec = planarError(sliver.positions, field('--laplacian', 'cotan'), center);
    assert.ok(ei < 0.03, `intrinsic ${ei}`);
    assert.ok(ec > 0.15, `cotan ${ec}`);
    assert.deepEqual(field(), field('--laplacian', 'intrinsic'));
    const bad = run('distance', f, '--source', '0', '--laplacian', 'robust');
    assert.equal(bad.status, 2);
    assert.equal(lastError(bad).kind, 'usage');
    assert.match(lastError(bad).error, /cotan or intrinsic/);
  } finally {
    rmSync(tmp, { recursive: true, force: true });
  }
});

test('spectrum, geodesic and align report the operator: laplacian {kind, flips, tufted, seconds}', () => {
  const tmp = mkdtempSync(join(tmpdir(), 'meshmatch-lap-'));
  try {
    const f = join(tmp, 's.off');
    writeFileSync(f, sliver.off);
    const pi2 = Math.PI ** 2;
    for (const kind of ['intrinsic', 'cotan']) {
      const r = run('spectrum', f, '--k', '3', '--laplacian', kind);
      assert.equal(r.status, 0, r.stderr);
      const j = JSON.parse(r.stdout);
      report(j.laplacian, kind);
      if (kind === 'intrinsic') {
        assert.ok(j.laplacian.flips > 1000 && j.laplacian.tufted);  // a square: boundary, so the tufted cover
        for (const i of [1, 2]) assert.ok(Math.abs(j.eigenvalues[i] - pi2) < 0.01 * pi2, `λ${i} ${j.eigenvalues[i]}`);
      } else {
        assert.equal(j.laplacian.flips, 0);
      }
    }
    const pairs = join(tmp, 'pairs.txt');
    writeFileSync(pairs, `0 ${center}\n`);
    const g = JSON.parse(run('geodesic', f, '--landmarks', '8', '--pairs', pairs, '--laplacian', 'cotan').stdout);
    report(g.laplacian, 'cotan');
    const ge = JSON.parse(run('geodesic', f, '--landmarks', '8', '--pairs', pairs, '--field', 'exact').stdout);
    assert.equal(ge.laplacian, null);  // exact fields use no operator
    const cons = join(tmp, 'c.txt');
    writeFileSync(cons, `0 0\n${center} ${center}\n5 5\n`);
    // align: cotan by default (measured), intrinsic on request.
    for (const [extra, kind] of [[[], 'cotan'], [['--laplacian', 'intrinsic'], 'intrinsic']]) {
      const a = run('align', f, f, '--out', join(tmp, 'map.txt'), '--constraints', cons, '--k', '6', '--iterations', '1', ...extra);
      assert.equal(a.status, 0, a.stderr);
      const aj = JSON.parse(a.stdout);
      assert.equal(aj.laplacian.kind, kind);
      report(aj.laplacian.source, kind);
      report(aj.laplacian.target, kind);
      assert.equal(aj.laplacian.flips, aj.laplacian.source.flips + aj.laplacian.target.flips);
      if (kind === 'intrinsic') assert.ok(aj.laplacian.flips > 0);
    }
    const bad = run('match', f, f, '--out', join(tmp, 'm.txt'), '--laplacian', 'x');
    assert.equal(bad.status, 2);
    assert.equal(lastError(bad).kind, 'usage');
  } finally {
    rmSync(tmp, { recursive: true, force: true });
  }
});
