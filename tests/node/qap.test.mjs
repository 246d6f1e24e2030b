// QAP in the WASM engine (thesis ch. 6): QAPLIB instances solved to certified optimality (the
// optimum of ../shared/data/qaplib/optimal_values.tsv), the permutation's cost recomputed here,
// progress events (valid lower bounds, monotone upper bounds, last = result), parse errors,
// cancellation (shared flag and worker recreation), and the shape QAP on the default pair —
// both builds.
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { after, before, describe, test } from 'node:test';

import { api, BUILDS, hasSharedData, root, sharedData, sharedMissing } from './helpers.mjs';

const { createEngine, createMatcher, MeshmatchError } = api;
const QAPLIB = path.join(sharedData, 'qaplib');
const noData = !hasSharedData && sharedMissing;
const DEFAULT_A = path.join(root, 'web', 'assets', 'default_a.glb');
const DEFAULT_B = path.join(root, 'web', 'assets', 'default_b.glb');

const isKind = (kind) => (e) => {
  assert.ok(e instanceof MeshmatchError, `expected a MeshmatchError, got ${e}`);
  assert.equal(e.kind, kind, `kind (message: ${e.message})`);
  return true;
};

/** The OPT column of optimal_values.tsv. */
function optimum(name) {
  for (const line of fs.readFileSync(path.join(QAPLIB, 'optimal_values.tsv'), 'utf8').split('\n')) {
    const c = line.split('\t');
    if (c[0] === 'QAPLIB' && c[1] === name) return Number(c[3]);
  }
  throw new Error(`${name} not in optimal_values.tsv`);
}

/** A QAPLIB .dat parsed here (n, A, B): independent of the engine's reader. */
function parseDat(text) {
  const v = text.split(/[\s,]+/).filter((t) => t.length > 0).map(Number);
  const n = v[0];
  const off = v.length === 2 * n * n + 2 ? 2 : 1;
  return { n, A: v.slice(off, off + n * n), B: v.slice(off + n * n, off + 2 * n * n) };
}
/** Σ_ij A_ij B_p(i)p(j). */
function cost({ n, A, B }, p) {
  let s = 0;
  for (let i = 0; i < n; ++i) for (let j = 0; j < n; ++j) s += A[i * n + j] * B[p[i] * n + p[j]];
  return s;
}
function isPermutation(p, n) {
  return p.length === n && new Set(p).size === n && [...p].every((x) => Number.isInteger(x) && x >= 0 && x < n);
}

/** The events' invariants: lower ≤ opt ≤ upper, upper non-increasing, phases ordered, last = result. */
function checkEvents(events, opt, r, what) {
  assert.ok(events.length >= 1, `${what}: no progress events`);
  let prevUpper = Infinity, searching = false, prevSeconds = 0;
  for (const [k, e] of events.entries()) {
    assert.ok(e.phase === 'relaxation' || e.phase === 'search', `${what}: phase ${e.phase}`);
    assert.ok(e.lowerBound <= opt, `${what}: event ${k}: lower bound ${e.lowerBound} > optimum ${opt}`);
    assert.ok(e.upperBound >= opt, `${what}: event ${k}: upper bound ${e.upperBound} < optimum ${opt}`);
    assert.ok(e.upperBound <= prevUpper, `${what}: event ${k}: upper bound rose ${prevUpper} → ${e.upperBound}`);
    assert.ok(e.seconds >= prevSeconds, `${what}: event ${k}: time went back`);
    if (e.phase === 'search') searching = true;
    else assert.ok(!searching, `${what}: relaxation event after the search started`);
    prevUpper = e.upperBound;
    prevSeconds = e.seconds;
  }
  const last = events.at(-1);
  assert.equal(last.lowerBound, r.lowerBound, `${what}: last event's lower bound`);
  assert.equal(last.upperBound, r.upperBound, `${what}: last event's upper bound`);
  // The history holds the same events.
  assert.equal(r.history.lower.length, events.length, `${what}: history length`);
  for (const key of ['iteration', 'nodes', 'lower', 'upper', 'seconds']) assert.equal(r.history[key].length, events.length);
  assert.ok(r.history.iteration instanceof Int32Array && r.history.lower instanceof Float64Array);
  for (let k = 0; k < events.length; ++k) {
    assert.equal(r.history.lower[k], events[k].lowerBound);
    assert.equal(r.history.upper[k], events[k].upperBound);
  }
}

test('createMatcher is createEngine', () => {
  assert.equal(createMatcher, createEngine);
});

for (const build of BUILDS) {
  describe(`${build.name} build: qap`, () => {
    let engine;
    before(async () => {
      engine = await createEngine({ threads: build.threads });
    });
    after(() => engine?.terminate());

    for (const name of ['nug12', 'chr12a']) {
      test(`${name}: certified optimum = optimal_values.tsv, cost recomputed, progress valid`, { skip: noData }, async () => {
        const text = fs.readFileSync(path.join(QAPLIB, `${name}.dat`), 'utf8');
        const opt = optimum(name);
        const P = parseDat(text);
        const events = [];
        // bytes for one, text for the other
        const input = name === 'nug12' ? fs.readFileSync(path.join(QAPLIB, `${name}.dat`)) : text;
        const r = await engine.qap(input, { kBest: 2, onProgress: (e) => events.push(e) });
        assert.equal(r.n, 12);
        assert.equal(r.exact, true, 'n ≤ 15: exact by default');
        assert.equal(r.certified, true);
        assert.equal(r.upperBound, opt);
        assert.equal(r.lowerBound, opt);
        assert.equal(r.gap, 0);
        assert.ok(r.permutation instanceof Int32Array && isPermutation(r.permutation, 12));
        assert.equal(cost(P, r.permutation), r.upperBound, 'the cost of the permutation, recomputed in JS');
        assert.equal(r.kBest.length, 2);
        assert.equal(r.kBest[0].cost, r.upperBound);
        assert.ok(r.kBest[1].cost >= r.kBest[0].cost);
        for (const s of r.kBest) assert.equal(cost(P, s.permutation), s.cost);
        assert.notDeepEqual([...r.kBest[0].permutation], [...r.kBest[1].permutation]);
        checkEvents(events, opt, r, name);
        assert.equal(events[0].phase, 'relaxation');
        assert.equal(events.at(-1).phase, 'search');
        assert.ok(r.seconds > 0 && r.iterations > 0);
      });
    }

    test('relaxation only (exact: false): valid bounds, no search events', { skip: noData }, async () => {
      const text = fs.readFileSync(path.join(QAPLIB, 'nug12.dat'), 'utf8');
      const opt = optimum('nug12');
      for (const relaxation of ['glb', 'lin']) {
        const events = [];
        const r = await engine.qap(text, { exact: false, relaxation, timeLimit: 5, onProgress: (e) => events.push(e) });
        assert.equal(r.exact, false);
        assert.equal(r.relaxation, relaxation);
        assert.ok(r.lowerBound <= opt && r.upperBound >= opt, `${relaxation}: ${r.lowerBound} ≤ ${opt} ≤ ${r.upperBound}`);
        assert.equal(cost(parseDat(text), r.permutation), r.upperBound);
        checkEvents(events, opt, r, relaxation);
        assert.ok(events.every((e) => e.phase === 'relaxation'));
        if (relaxation === 'lin') assert.ok(r.lowerBound > 493, `LIN beats the Gilmore–Lawler bound 493: ${r.lowerBound}`);
      }
    });

    test('malformed .dat → parse; bad options → usage', async () => {
      for (const bad of ['', 'garbage', '3\n1 2 3\n', '2\n1 2 3 4\n5 6 7 x\n', '-1\n', '2\n1 2 3 4\n5 6 7 nan\n']) {
        await assert.rejects(engine.qap(bad), isKind('parse'), JSON.stringify(bad));
      }
      await assert.rejects(engine.qap(new TextEncoder().encode('2\n1 2\n')), isKind('parse'));
      const ok = '2\n0 1 1 0\n0 2 2 0\n';
      await assert.rejects(engine.qap(ok, { relaxation: 'nope' }), isKind('usage'));
      await assert.rejects(engine.qap(ok, { kBest: 0 }), isKind('usage'));
      await assert.rejects(engine.qap(ok, { timeLimit: -1 }), isKind('usage'));
      await assert.rejects(engine.qap(ok, { exact: 'yes' }), isKind('usage'));
      await assert.rejects(engine.qap(ok, { signal: 42 }), isKind('usage'));
      await assert.rejects(engine.qap(12345), isKind('usage'));
      // n = 41 with a lifted relaxation: too_large; with glb it runs.
      const n = 41;
      const big = `${n}\n${Array(n * n).fill(1).join(' ')}\n${Array(n * n).fill(2).join(' ')}\n`;
      await assert.rejects(engine.qap(big, { relaxation: 'lin' }), isKind('too_large'));
      const r = await engine.qap(big, { relaxation: 'glb', exact: false });
      assert.equal(r.upperBound, 2 * n * n);
      // still fine afterwards
      const s = await engine.qap(ok);
      assert.equal(s.upperBound, 4);
      assert.equal(s.certified, true);
    });

    test('abort → cancelled promptly, queued calls complete, the engine still works', { skip: noData }, async () => {
      const nug20 = fs.readFileSync(path.join(QAPLIB, 'nug20.dat'));  // not solved in a few seconds
      const chr12a = fs.readFileSync(path.join(QAPLIB, 'chr12a.dat'), 'utf8');
      // Already aborted: rejected without running.
      await assert.rejects(engine.qap(nug20, { signal: AbortSignal.abort() }), isKind('cancelled'));
      const ac = new AbortController();
      const t0 = performance.now();
      const p = engine.qap(nug20, { exact: true, timeLimit: 120, signal: ac.signal });
      const queued = engine.qap(chr12a);
      setTimeout(() => ac.abort(), 400);
      await assert.rejects(p, isKind('cancelled'));
      const dt = performance.now() - t0;
      assert.ok(dt < 1400, `rejected ${dt.toFixed(0)} ms after the call (abort at 400 ms)`);
      const r = await queued;
      assert.equal(r.upperBound, optimum('chr12a'));
      assert.equal(r.certified, true);
      assert.equal(engine.restarts, 0, 'the shared flag cancelled it (no worker restart)');
      // Aborting a call that is still queued: it never runs.
      const ac2 = new AbortController();
      const first = engine.qap(chr12a);
      const second = engine.qap(nug20, { signal: ac2.signal });
      ac2.abort();
      await assert.rejects(second, isKind('cancelled'));
      assert.equal((await first).upperBound, optimum('chr12a'));
    });

    test('shapeQap on the default pair: certified, matched feature points close to the identity', async () => {
      const a = await engine.loadMesh(fs.readFileSync(DEFAULT_A), 'glb');
      const b = await engine.loadMesh(fs.readFileSync(DEFAULT_B), 'glb');
      const events = [];
      const r = await engine.shapeQap(a.id, b.id, { onProgress: (e) => events.push(e) });
      assert.equal(r.n, 10);
      assert.equal(r.certified, true);
      assert.ok(r.sourcePoints instanceof Int32Array && r.sourcePoints.length === 10);
      assert.ok(r.targetPoints instanceof Int32Array && r.targetPoints.length === 10);
      assert.ok(isPermutation(r.permutation, 10));
      assert.ok(Math.abs(r.lowerBound - r.upperBound) <= 1e-9 * Math.max(1, r.upperBound));
      assert.ok(events.length >= 1 && events.at(-1).upperBound === r.upperBound);
      // Vertex i of A ↔ vertex i of B. The true partner of source point s on B is vertex s;
      // the creature is left–right symmetric, so a point may also match its mirror image
      // (the vertex of A nearest to (x, y, −z), taken to B by its id).
      const gA = await engine.geometry(a.id), gB = await engine.geometry(b.id);
      const A = gA.positions, B = gB.positions;
      const nA = A.length / 3;
      const mirror = (i) => {
        let best = Infinity, bj = -1;
        for (let j = 0; j < nA; ++j) {
          const d = (A[3 * j] - A[3 * i]) ** 2 + (A[3 * j + 1] - A[3 * i + 1]) ** 2 + (A[3 * j + 2] + A[3 * i + 2]) ** 2;
          if (d < best) best = d, bj = j;
        }
        return bj;
      };
      const dB = (i, j) => Math.hypot(B[3 * i] - B[3 * j], B[3 * i + 1] - B[3 * j + 1], B[3 * i + 2] - B[3 * j + 2]);
      const diag = b.report.bbox_diagonal;
      let identity = 0;
      for (let i = 0; i < 10; ++i) {
        const s = r.sourcePoints[i], t = r.targetPoints[r.permutation[i]];
        const e = dB(t, s) / diag, em = dB(t, mirror(s)) / diag;
        identity += e / 10;
        // Measured: every pair within 0.032 of its partner or its mirror image.
        assert.ok(Math.min(e, em) < 0.06, `pair ${i} (${s} ↔ ${t}): ${e.toFixed(3)} from the partner, ${em.toFixed(3)} from the mirror`);
      }
      // Measured 0.042 (three of ten points take their mirror partner, ~0.1 each).
      assert.ok(identity < 0.07, `mean distance to the true partner ${identity.toFixed(3)} of the bbox diagonal`);
      // Again: the cached geodesics make it faster and the answer is the same.
      const again = await engine.shapeQap(a.id, b.id, { points: 10 });
      assert.deepEqual([...again.permutation], [...r.permutation]);
      assert.deepEqual([...again.sourcePoints], [...r.sourcePoints]);
      await assert.rejects(engine.shapeQap(a.id, b.id, { points: 2 }), isKind('usage'));
      await assert.rejects(engine.shapeQap(a.id, 9999), isKind('usage'));
      await engine.freeMesh(a.id);
      await engine.freeMesh(b.id);
    });
  });
}

describe('cancellation without the shared flag: the worker is recreated, meshes reloaded under their ids', () => {
  let engine;
  before(async () => {
    engine = await createEngine({ threads: false, cancellation: 'terminate' });
  });
  after(() => engine?.terminate());

  test('abort → cancelled, meshes survive, the queued call completes', { skip: noData }, async () => {
    assert.equal(engine.sharedCancel, false);
    const a = await engine.loadMesh(fs.readFileSync(DEFAULT_A), 'glb');
    const before = await engine.geometry(a.id);
    const ac = new AbortController();
    const p = engine.qap(fs.readFileSync(path.join(QAPLIB, 'nug20.dat')), { exact: true, timeLimit: 120, signal: ac.signal });
    const queued = engine.qap(fs.readFileSync(path.join(QAPLIB, 'chr12a.dat')));
    setTimeout(() => ac.abort(), 300);
    const t0 = performance.now();
    await assert.rejects(p, isKind('cancelled'));
    assert.ok(performance.now() - t0 < 1000);
    assert.equal((await queued).upperBound, optimum('chr12a'));
    assert.equal(engine.restarts, 1);
    const after = await engine.geometry(a.id);
    assert.deepEqual(after.positions, before.positions, 'the mesh was reloaded under its id');
    const b = await engine.loadMesh(fs.readFileSync(DEFAULT_B), 'glb');
    assert.ok(b.id > a.id, 'ids are not reused');
    assert.equal((await engine.memoryStats()).wasmHeapBytes > 0, true);
  });
});
