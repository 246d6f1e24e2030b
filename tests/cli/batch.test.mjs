// scripts/batch_match.sh: per pair a map, a report and an exit status; a run killed with
// SIGKILL (no clean-up at all) leaves no partial file; rerunning resumes and skips what is
// done; the maps equal single `meshmatch match` runs; summary.csv has one row per pair.
import assert from 'node:assert/strict';
import { spawn, spawnSync } from 'node:child_process';
import { copyFileSync, existsSync, mkdtempSync, readdirSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { dirname, join, resolve } from 'node:path';
import { test } from 'node:test';
import { fileURLToPath } from 'node:url';

const root = resolve(dirname(fileURLToPath(import.meta.url)), '..', '..');
const bin = join(root, 'build', 'native', 'meshmatch');
const script = join(root, 'scripts', 'batch_match.sh');
const haveParallel = spawnSync('bash', ['-c', 'command -v parallel'], { encoding: 'utf8' }).status === 0;
const opts = ['--one-feature-set'];  // the same options for the batch and the single runs

function batch(dir, ...args) {
  return spawnSync('bash', [script, ...args], { cwd: dir, encoding: 'utf8', timeout: 300_000 });
}
function csvRows(file) {
  const [head, ...lines] = readFileSync(file, 'utf8').trim().split('\n');
  const cols = head.split(',');
  return lines.map((l) => {
    const cells = l.match(/("([^"]|"")*"|[^,]*)(,|$)/g).map((c) => c.replace(/,$/, '').replace(/^"|"$/g, '').replace(/""/g, '"'));
    return Object.fromEntries(cols.map((c, i) => [c, cells[i]]));
  });
}
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

test('batch_match.sh: kill mid-run, resume, outputs equal single runs', { skip: !haveParallel && 'GNU parallel is missing', timeout: 600_000 }, async () => {
  const dir = mkdtempSync(join(tmpdir(), 'meshmatch-batch-'));
  try {
    for (const [from, to] of [['default_a.glb', 'a.glb'], ['default_b.glb', 'b.glb'], ['default_a.glb', 'a2.glb'], ['default_b.glb', 'b2.glb']])
      copyFileSync(join(root, 'web', 'assets', from), join(dir, to));
    copyFileSync(join(root, 'tests', 'data', 'malformed', 'nan.off'), join(dir, 'nan.off'));
    writeFileSync(join(dir, 'pairs.txt'), '# source target\na.glb b.glb\nb.glb a.glb\n\na2.glb b2.glb\nb2.glb a2.glb\na.glb nan.off\n');
    // single runs, the reference
    const ref = {};
    for (const [s, t] of [['a.glb', 'b.glb'], ['b.glb', 'a.glb']]) {
      const r = spawnSync(bin, ['match', s, t, '--out', `ref_${s}_${t}.txt`, ...opts], { cwd: dir, encoding: 'utf8', timeout: 300_000 });
      assert.equal(r.status, 0, r.stderr);
      ref[`${s} ${t}`] = readFileSync(join(dir, `ref_${s}_${t}.txt`), 'utf8');
    }
    const refOf = (s, t) => ref[`${s.replace('2', '')} ${t.replace('2', '')}`];

    // 1. start on one job, SIGKILL the whole process group once the first pair is done
    const child = spawn('bash', [script, 'pairs.txt', 'out', '--jobs', '1', '--', ...opts], { cwd: dir, detached: true, stdio: 'ignore' });
    const statusDir = join(dir, 'out', 'status');
    for (let i = 0; i < 1200 && !(existsSync(statusDir) && readdirSync(statusDir).length >= 1); ++i) await sleep(50);
    await sleep(300);  // into the second pair
    process.kill(-child.pid, 'SIGKILL');
    await sleep(200);
    const done = readdirSync(statusDir);
    assert.ok(done.length >= 1 && done.length < 5, `killed after ${done.length} pairs`);
    // every file in place is complete: maps equal the single runs, reports parse
    const key2pair = (k) => readFileSync(join(statusDir, k), 'utf8').trim().split('\t').slice(2);
    for (const m of readdirSync(join(dir, 'out', 'maps'))) {
      const st = join(statusDir, m.replace(/\.txt$/, '.tsv'));
      if (!existsSync(st)) continue;  // renamed just before the kill; redone on resume
      const [s, t] = key2pair(m.replace(/\.txt$/, '.tsv'));
      assert.equal(readFileSync(join(dir, 'out', 'maps', m), 'utf8'), refOf(s, t), `${m} after the kill`);
    }
    for (const r of readdirSync(join(dir, 'out', 'reports'))) JSON.parse(readFileSync(join(dir, 'out', 'reports', r), 'utf8'));

    // 2. resume: finished pairs are skipped, the rest run
    const r2 = batch(dir, 'pairs.txt', 'out', '--jobs', '2', '--', ...opts);
    assert.equal(r2.status, 1, r2.stderr);  // nan.off fails, so not every pair is ok
    assert.match(r2.stderr, new RegExp(`5 pairs, ${done.length} already done, ${5 - done.length} to run`));
    assert.deepEqual(readdirSync(join(dir, 'out', 'tmp')), [], 'no temporary left');
    const rows = csvRows(join(dir, 'out', 'summary.csv'));
    assert.equal(rows.length, 5);
    for (const row of rows) {
      if (row.target === 'nan.off') {
        assert.equal(row.status, 'failed');
        assert.equal(row.exit, '3');
        assert.equal(row.kind, 'invalid_mesh');
        assert.ok(row.message.length > 5);
        continue;
      }
      assert.equal(row.status, 'ok', JSON.stringify(row));
      assert.equal(readFileSync(join(dir, 'out', 'maps', `${row.pair}.txt`), 'utf8'), refOf(row.source, row.target), row.pair);
      assert.equal(row.source_vertices, '3394');
      assert.ok(Number(row.seconds) > 0);
      assert.ok(Number(row.qap_gap) >= 0);
      assert.ok(row.chosen_hypothesis !== '');
    }
    // 3. a third run does nothing; --retry-failed reruns only the failed pair
    const r3 = batch(dir, 'pairs.txt', 'out', '--', ...opts);
    assert.match(r3.stderr, /5 pairs, 5 already done, 0 to run/);
    const r4 = batch(dir, 'pairs.txt', 'out', '--retry-failed', '--', ...opts);
    assert.match(r4.stderr, /5 pairs, 4 already done, 1 to run/);
  } finally {
    rmSync(dir, { recursive: true, force: true });
  }
});

test('batch_match.sh: --line runs one pair (a Slurm array task); bad input is a usage error', { skip: !haveParallel && 'GNU parallel is missing', timeout: 300_000 }, () => {
  const dir = mkdtempSync(join(tmpdir(), 'meshmatch-batch-'));
  try {
    copyFileSync(join(root, 'tests', 'data', 'malformed', 'nan.off'), join(dir, 'nan.off'));
    copyFileSync(join(root, 'web', 'assets', 'default_a.glb'), join(dir, 'a.glb'));
    writeFileSync(join(dir, 'pairs.txt'), 'a.glb nan.off\nnan.off a.glb\n');
    const one = batch(dir, 'pairs.txt', 'out', '--line', '2');
    assert.equal(one.status, 1, one.stderr);  // that pair fails (NaN), and says so
    const st = readdirSync(join(dir, 'out', 'status'));
    assert.equal(st.length, 1);
    assert.match(st[0], /^nan__a__/);
    assert.ok(!existsSync(join(dir, 'out', 'summary.csv')), 'an array task writes no summary');
    writeFileSync(join(dir, 'bad.txt'), 'a.glb\n');
    for (const args of [['bad.txt', 'o'], ['pairs.txt', 'o', '--jobs', '0'], ['pairs.txt', 'o', '--line', '3'],
      ['pairs.txt', 'o', '--', '--out', 'x'], ['missing.txt', 'o'], ['pairs.txt']]) {
      const r = batch(dir, ...args);
      assert.equal(r.status, 2, `${args.join(' ')}: ${r.status} ${r.stderr}`);
    }
  } finally {
    rmSync(dir, { recursive: true, force: true });
  }
});
