// The matcher's refine stage in the WASM engine (match option refine, default true): on the
// default pair (vertex i of A ↔ vertex i of B), both builds —
//   * refine on: refinement.method 'spectral-upsampling', seconds.refine > 0 and in the total,
//     the vertex-to-point maps (faces n, barycentric 3n, faces in range, weights ≥ 0 summing to
//     1, each point on a triangle around its vertex image), the bijectivity proxy lower after,
//     the stage reported last in the progress, in order;
//   * refine off: method 'none', no seconds, NaN proxies, each point is its vertex image; the
//     same hypothesis as with refinement (the stage never changes the choice);
//   * rematch runs pmf, align and refine, and keeps a user-added pair as given;
//   * a non-boolean refine is a usage error.
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { after, before, describe, test } from 'node:test';

import { api, BUILDS, DEFAULT_A, DEFAULT_B, isKind, mirrorAboutZ, MATCH_STAGES as STAGES, root } from './helpers.mjs';

const { createEngine, MeshmatchError } = api;

/** Progress recorder: distinct stages in arrival order, and every event. */
function recorder() {
  const stages = [], events = [];
  return {
    stages, events,
    onProgress: (p) => {
      events.push({ ...p });
      if (stages.at(-1) !== p.stage) stages.push(p.stage);
    },
  };
}

/** Checks a vertex-to-point map of `n` vertices onto a mesh of triangles `I` (indices). */
function checkPoints(points, n, I, map, what) {
  assert.ok(points && points.faces instanceof Int32Array && points.barycentric instanceof Float32Array, `${what}: typed arrays`);
  assert.equal(points.faces.length, n, `${what}: one face per vertex`);
  assert.equal(points.barycentric.length, 3 * n, `${what}: three weights per vertex`);
  const nf = I.length / 3;
  let corner = 0;
  for (let i = 0; i < n; ++i) {
    const f = points.faces[i];
    assert.ok(Number.isInteger(f) && f >= 0 && f < nf, `${what}: face ${f} of vertex ${i} out of range (${nf} faces)`);
    const w = points.barycentric.subarray(3 * i, 3 * i + 3);
    assert.ok(w[0] >= 0 && w[1] >= 0 && w[2] >= 0, `${what}: weights of vertex ${i}: ${w}`);
    assert.ok(Math.abs(w[0] + w[1] + w[2] - 1) <= 1e-4, `${what}: weights of vertex ${i} sum to ${w[0] + w[1] + w[2]}`);
    if ([I[3 * f], I[3 * f + 1], I[3 * f + 2]].includes(map[i])) ++corner;
  }
  return corner;  // vertices whose point lies on a triangle around their vertex image
}

/** The point of vertex i: Σ_c w_c P(I[3f + c]). */
function pointOf(points, I, P, i) {
  const f = points.faces[i], w = points.barycentric;
  const out = [0, 0, 0];
  for (let c = 0; c < 3; ++c) for (let k = 0; k < 3; ++k) out[k] += w[3 * i + c] * P[3 * I[3 * f + c] + k];
  return out;
}

for (const build of BUILDS) {
  describe(`${build.name} build: refine stage`, () => {
    let engine, a, b, A, B, IA, IB, mirror, diag;
    before(async () => {
      engine = await createEngine({ threads: build.threads });
      a = await engine.loadMesh(fs.readFileSync(DEFAULT_A), 'glb');
      b = await engine.loadMesh(fs.readFileSync(DEFAULT_B), 'glb');
      ({ positions: A, indices: IA } = await engine.geometry(a.id));
      ({ positions: B, indices: IB } = await engine.geometry(b.id));
      diag = b.report.bbox_diagonal;
      mirror = mirrorAboutZ(A);  // a symmetric flip is as good a match here
    });
    after(() => engine?.terminate());

    // Mean distance of the source vertices' images (positions) from the truth, / B's diagonal:
    // the smaller of identity and mirror (decided on the vertex map, kept for the points).
    const errorOf = (m) => {
      const n = A.length / 3;
      const mean = (pos, truth) => {
        let s = 0;
        for (let i = 0; i < n; ++i) {
          const p = pos(i), t = truth(i);
          s += Math.hypot(p[0] - B[3 * t], p[1] - B[3 * t + 1], p[2] - B[3 * t + 2]);
        }
        return s / n / diag;
      };
      const vertex = (i) => [B[3 * m.sourceToTarget[i]], B[3 * m.sourceToTarget[i] + 1], B[3 * m.sourceToTarget[i] + 2]];
      const point = (i) => pointOf(m.sourceToTargetPoints, IB, B, i);
      const id = (i) => i, mi = (i) => mirror[i];
      const truth = mean(vertex, id) <= mean(vertex, mi) ? id : mi;
      return { vertices: mean(vertex, truth), points: mean(point, truth) };
    };

    test('refine (default) and refine: false: report, seconds, points, progress, the same hypothesis', async () => {
      const nS = A.length / 3, nT = B.length / 3;
      const rec = recorder();
      const m = await engine.match(a.id, b.id, { onProgress: rec.onProgress });
      // Reported last, after align, each stage once and in pipeline order; the stage ends at 1.
      assert.equal(rec.stages[0], 'prepare');
      assert.equal(rec.stages.at(-1), 'refine', `stages: ${rec.stages}`);
      for (let i = 1; i < rec.stages.length; ++i)
        assert.ok(STAGES.indexOf(rec.stages[i]) > STAGES.indexOf(rec.stages[i - 1]), `stages in order: ${rec.stages}`);
      const refineEvents = rec.events.filter((e) => e.stage === 'refine');
      assert.ok(refineEvents.length >= 2, `${refineEvents.length} refine events`);
      for (let i = 1; i < refineEvents.length; ++i) assert.ok(refineEvents[i].fraction >= refineEvents[i - 1].fraction, 'refine never goes back');
      assert.equal(refineEvents.at(-1).fraction, 1);
      assert.ok(rec.events.every((e) => e.fraction >= 0 && e.fraction <= 1));

      const rf = m.refinement;
      assert.equal(rf.method, 'spectral-upsampling');
      assert.ok(rf.seconds > 0 && rf.iterations > 0 && rf.k >= 10 && rf.k <= 150, JSON.stringify(rf));
      assert.ok(rf.moved > 0 && rf.moved <= 1, `moved ${rf.moved}`);
      assert.ok(Number.isFinite(rf.errorProxyBefore) && Number.isFinite(rf.errorProxyAfter), JSON.stringify(rf));
      assert.ok(rf.errorProxyAfter >= 0 && rf.errorProxyAfter < rf.errorProxyBefore, `bijectivity error ${rf.errorProxyBefore} → ${rf.errorProxyAfter}`);
      assert.ok(m.seconds.refine > 0, `seconds.refine ${m.seconds.refine}`);
      assert.equal(m.seconds.refine, rf.seconds);
      assert.ok(Math.abs(m.seconds.total - STAGES.reduce((s, k) => s + m.seconds[k], 0)) < 1e-9, 'total includes refine');

      // Vertex-to-point maps: one point per vertex, on a triangle around its vertex image.
      assert.equal(checkPoints(m.sourceToTargetPoints, nS, IB, m.sourceToTarget, 'source → target'), nS);
      assert.equal(checkPoints(m.targetToSourcePoints, nT, IA, m.targetToSource, 'target → source'), nT);
      // Some points lie between vertices (else the step would give nothing).
      const inner = [...Array(nS).keys()].filter((i) => Math.max(...m.sourceToTargetPoints.barycentric.subarray(3 * i, 3 * i + 3)) < 0.999).length;
      assert.ok(inner > 0.1 * nS, `${inner} of ${nS} points inside a triangle`);

      // Off: the align stage's maps, no report, each point its vertex image.
      const rec0 = recorder();
      const m0 = await engine.match(a.id, b.id, { refine: false, onProgress: rec0.onProgress });
      assert.equal(m0.refinement.method, 'none');
      assert.equal(m0.refinement.iterations, 0);
      assert.equal(m0.refinement.k, 0);
      assert.equal(m0.refinement.seconds, 0);
      assert.ok(Number.isNaN(m0.refinement.errorProxyBefore) && Number.isNaN(m0.refinement.errorProxyAfter), 'NaN proxies when off');
      assert.equal(m0.seconds.refine, 0);
      assert.ok(Math.abs(m0.seconds.total - STAGES.reduce((s, k) => s + m0.seconds[k], 0)) < 1e-9);
      assert.equal(rec0.stages.at(-1), 'refine', `refine still reports its end: ${rec0.stages}`);
      assert.deepEqual(rec0.events.filter((e) => e.stage === 'refine').map((e) => e.fraction), [1]);
      for (let i = 1; i < rec0.stages.length; ++i)
        assert.ok(STAGES.indexOf(rec0.stages[i]) > STAGES.indexOf(rec0.stages[i - 1]), `stages in order: ${rec0.stages}`);
      for (const [pts, map, I, n, what] of [[m0.sourceToTargetPoints, m0.sourceToTarget, IB, nS, 'source → target'],
        [m0.targetToSourcePoints, m0.targetToSource, IA, nT, 'target → source']]) {
        checkPoints(pts, n, I, map, what);
        for (let i = 0; i < n; ++i) {
          const f = pts.faces[i];
          const c = [0, 1, 2].find((k) => pts.barycentric[3 * i + k] === 1);
          assert.ok(c !== undefined, `${what}: vertex ${i} has weights ${pts.barycentric.subarray(3 * i, 3 * i + 3)} (expected a corner)`);
          assert.equal(I[3 * f + c], map[i], `${what}: the corner of vertex ${i} is its vertex image`);
          assert.equal(pts.barycentric[3 * i] + pts.barycentric[3 * i + 1] + pts.barycentric[3 * i + 2], 1);
        }
      }
      // The refinement polishes the chosen hypothesis, never another one.
      assert.equal(m.chosen, m0.chosen);
      assert.deepEqual(m.sparse, m0.sparse);
      assert.deepEqual(m.solutions.map((s) => s.cost), m0.solutions.map((s) => s.cost));
      // ... and it changed the maps, for the better against the ground truth (or its mirror).
      let changed = 0;
      for (let i = 0; i < nS; ++i) if (m.sourceToTarget[i] !== m0.sourceToTarget[i]) ++changed;
      assert.ok(changed > 0.05 * nS, `${changed} vertex images changed`);
      const e = errorOf(m), e0 = errorOf(m0);
      assert.ok(e.vertices < e0.vertices, `mean error ${e0.vertices.toFixed(4)} → ${e.vertices.toFixed(4)} (vertices)`);
      // The points: near the truth too (here the truth is a vertex, i ↔ i, so a point inside a
      // triangle cannot beat an exact vertex image; on meshes that differ it is the finer map).
      assert.ok(e.points < e0.vertices && e.points < 0.01, `points ${e.points.toFixed(4)} (vertex images ${e.vertices.toFixed(4)}, unrefined ${e0.vertices.toFixed(4)})`);
      // (for the record in the test log)
      console.log(`# ${build.name}: refine ${rf.seconds.toFixed(2)} s, ${rf.iterations} levels, k ${rf.k}, moved ${(100 * rf.moved).toFixed(1)} %, ` +
        `bijectivity ${rf.errorProxyBefore.toFixed(4)} → ${rf.errorProxyAfter.toFixed(4)}, mean error ${e0.vertices.toFixed(4)} → ${e.vertices.toFixed(4)} (points ${e.points.toFixed(4)})`);
      await engine.freeMatch(m0.id);

      // rematch: pmf, align and refine; a user-added pair stays as given (its point is the vertex).
      let v = 0;
      while (m.sourceFeatures.includes(v)) ++v;
      const rec2 = recorder();
      const r = await engine.rematch(m.id, { added: [v, v], onProgress: rec2.onProgress });
      assert.deepEqual(rec2.stages, ['pmf', 'align', 'refine']);
      assert.equal(r.refinement.method, 'spectral-upsampling');
      assert.ok(r.seconds.refine > 0);
      assert.equal(r.sourceToTarget[v], v);
      const f = r.sourceToTargetPoints.faces[v];
      const c = [0, 1, 2].find((k) => IB[3 * f + k] === v);
      assert.ok(c !== undefined && Math.abs(r.sourceToTargetPoints.barycentric[3 * v + c] - 1) < 1e-6, 'the added pair\'s point is its target vertex');
      assert.equal(checkPoints(r.sourceToTargetPoints, nS, IB, r.sourceToTarget, 'rematch source → target'), nS);
      checkPoints(r.targetToSourcePoints, nT, IA, r.targetToSource, 'rematch target → source');
      await engine.freeMatch(m.id);
    });

    test('refine must be a boolean', async () => {
      for (const bad of ['yes', 1, 0, {}, 'false'])
        await assert.rejects(engine.match(a.id, b.id, { refine: bad }), isKind('usage'), `refine: ${JSON.stringify(bad)}`);
      await assert.rejects(engine.match(a.id, b.id, { refine: 'yes' }), (e) => isKind('usage')(e) && /refine must be a boolean/.test(e.message));
    });
  });
}
