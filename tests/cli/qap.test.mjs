// CLI contract of `meshmatch qap` (thesis ch. 6): JSON keys, upper_bound = the QAPLIB cost of
// the returned permutation, lower ≤ optimum ≤ upper, exact search certificate, error kinds.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { spawnSync } from 'node:child_process';
import { existsSync, mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';

const root = resolve(dirname(fileURLToPath(import.meta.url)), '..', '..');
const bin = join(root, 'build', 'native', 'meshmatch');
const qaplib = resolve(root, '..', 'shared', 'data', 'qaplib');
const have = existsSync(join(qaplib, 'nug12.dat'));

function run(...args) {
  const r = spawnSync(bin, args, { encoding: 'utf8', timeout: 300_000, maxBuffer: 16 << 20 });
  assert.equal(r.signal, null, `meshmatch ${args.join(' ')} died from signal ${r.signal}`);
  return r;
}
// Σ_ij A_ij B_p(i)p(j) with A, B as read from a standard QAPLIB .dat.
function qaplibCost(file, p) {
  const t = readFileSync(file, 'utf8').trim().split(/[\s,]+/).map(Number);
  const n = t[0];
  const A = t.slice(1, 1 + n * n), B = t.slice(1 + n * n, 1 + 2 * n * n);
  let c = 0;
  for (let i = 0; i < n; i++) for (let j = 0; j < n; j++) c += A[i * n + j] * B[p[i] * n + p[j]];
  return c;
}

test('qap nug12 with every relaxation: valid bounds, upper_bound = cost of the permutation', { skip: !have && 'no ../shared/data' }, () => {
  const file = join(qaplib, 'nug12.dat');
  for (const relax of ['glb', 'lin', 'fastbqp']) {
    const r = run('qap', file, '--relaxation', relax, '--time-limit', '20');
    assert.equal(r.status, 0, r.stderr);
    const j = JSON.parse(r.stdout);
    for (const key of ['n', 'lower_bound', 'upper_bound', 'permutation', 'gap', 'certified_optimal', 'seconds', 'iterations'])
      assert.ok(key in j, `${relax}: missing ${key}`);
    assert.equal(j.n, 12);
    assert.deepEqual([...j.permutation].sort((a, b) => a - b), [...Array(12).keys()]);
    assert.equal(j.upper_bound, qaplibCost(file, j.permutation), relax);
    assert.ok(j.lower_bound <= 578 + 1e-9 && 578 <= j.upper_bound, `${relax}: ${j.lower_bound} ≤ 578 ≤ ${j.upper_bound}`);
  }
});

test('qap --exact certifies the optimum and --k-best lists distinct ascending solutions', { skip: !have && 'no ../shared/data' }, () => {
  const file = join(qaplib, 'chr12a.dat');
  const j = JSON.parse(run('qap', file, '--relaxation', 'lin', '--exact', '--k-best', '3').stdout);
  assert.equal(j.upper_bound, 9552);
  assert.equal(j.certified_optimal, true);
  assert.equal(j.k_best.length, 3);
  for (let i = 0; i < 3; i++) assert.equal(j.k_best[i].cost, qaplibCost(file, j.k_best[i].permutation));
  for (let i = 1; i < 3; i++) assert.ok(j.k_best[i].cost >= j.k_best[i - 1].cost);
  assert.equal(new Set(j.k_best.map((s) => s.permutation.join(','))).size, 3);
});

test('qap errors: usage 2, malformed .dat 3/parse, missing file 3/io', () => {
  const tmp = mkdtempSync(join(tmpdir(), 'meshmatch-qap-'));
  try {
    const bad = join(tmp, 'bad.dat');
    writeFileSync(bad, '3\n1 2 3\n4 5\n');
    const last = (r) => JSON.parse(r.stderr.trim().split('\n').pop());
    let r = run('qap', bad);
    assert.equal(r.status, 3);
    assert.equal(last(r).kind, 'parse');
    r = run('qap', join(tmp, 'none.dat'));
    assert.equal(r.status, 3);
    assert.equal(last(r).kind, 'io');
    r = run('qap', bad, '--relaxation', 'magic');
    assert.equal(r.status, 2);
    assert.equal(last(r).kind, 'usage');
  } finally {
    rmSync(tmp, { recursive: true, force: true });
  }
});
