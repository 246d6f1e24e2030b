// The automatic matcher in the WASM engine (thesis ch. 7.1) on the default pair (vertex i of A ↔
// vertex i of B): accuracy of the dense map against that ground truth (or its left–right
// mirror), k best solutions, rematch with another solution and with an added correspondence,
// progress stages in order, cancellation, freeMesh freeing matches, a point cloud source — both builds.
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { after, before, describe, test } from 'node:test';

import { api, BUILDS, DEFAULT_A, DEFAULT_B, isKind, mirrorAboutZ, MATCH_STAGES as STAGES, root } from './helpers.mjs';
import { vertexNormals, xyzText } from '../lib/point_cloud.mjs';

const { createEngine, MeshmatchError } = api;

for (const build of BUILDS) {
  describe(`${build.name} build: match`, () => {
    let engine, a, b, A, B, mirror, diag;
    before(async () => {
      engine = await createEngine({ threads: build.threads });
      a = await engine.loadMesh(fs.readFileSync(DEFAULT_A), 'glb');
      b = await engine.loadMesh(fs.readFileSync(DEFAULT_B), 'glb');
      A = (await engine.geometry(a.id)).positions;
      B = (await engine.geometry(b.id)).positions;
      diag = b.report.bbox_diagonal;
      mirror = mirrorAboutZ(A);  // a symmetric flip is as good a match here
    });
    after(() => engine?.terminate());

    /** Mean |B[map[i]] − B[truth(i)]| / bbox diagonal over the source vertices. */
    const meanError = (map, truth = (i) => i) => {
      let s = 0;
      for (let i = 0; i < map.length; ++i) {
        const j = map[i], t = truth(i);
        s += Math.hypot(B[3 * j] - B[3 * t], B[3 * j + 1] - B[3 * t + 1], B[3 * j + 2] - B[3 * t + 2]);
      }
      return s / map.length / diag;
    };
    const pairsOf = (flat) => Array.from({ length: flat.length / 2 }, (_, i) => [flat[2 * i], flat[2 * i + 1]]);

    // Source feature i ↔ target feature permutation[i] (−1: unmatched, a partial QAM).
    const solutionPairs = (m, k) => [...m.sourceFeatures]
      .map((s, i) => [s, m.solutions[k].permutation[i]])
      .filter(([, p]) => p >= 0)
      .map(([s, p]) => [s, m.targetFeatures[p]]);

    test('match → rematch (other solutions, added correspondence) → freeMesh frees the match', async () => {
      const stages = [];
      const lastFraction = {};
      const K = 3;
      // Engine defaults except kBest (the matcher's defaults are tuned in core/include/meshmatch/matcher/matcher.h).
      const m = await engine.match(a.id, b.id, {
        kBest: K,
        onProgress: (p) => {
          assert.ok(STAGES.includes(p.stage), p.stage);
          assert.ok(p.fraction >= 0 && p.fraction <= 1, `fraction ${p.fraction}`);
          if (stages.at(-1) !== p.stage) stages.push(p.stage);
          lastFraction[p.stage] = p.fraction;
        },
      });
      assert.equal(stages[0], 'prepare');
      assert.equal(stages.at(-1), 'refine');  // (the refine stage: tests/node/refine.test.mjs)
      // The matcher's default operator is the mesh's own cotan one (measured; core/include/meshmatch/matcher/matcher.h).
      assert.equal(m.laplacian.kind, 'cotan');
      for (const side of ['source', 'target']) assert.ok(m.laplacian[side].kind === 'cotan' && m.laplacian[side].flips === 0);
      // In pipeline order, also with two runs (the second feature set): the bindings forward a
      // stage's events only until a later stage has reported.
      for (let i = 1; i < stages.length; ++i)
        assert.ok(STAGES.indexOf(stages[i]) > STAGES.indexOf(stages[i - 1]), `stages in order: ${stages}`);
      // Two runs on this small pair (MatchOptions::second_neighbourhood): feature points at 0.2
      // and at 0.1 of the diameter; the result is the kept run's.
      assert.equal(m.featureSets.length, 2);
      assert.deepEqual(m.featureSets.map((f) => f.neighbourhood), [0.2, 0.1]);
      assert.ok(m.featureSet === 0 || m.featureSet === 1);
      assert.equal(m.chosen, m.featureSets[m.featureSet].chosen);
      for (const f of m.featureSets) assert.ok(f.distortion > 0 && f.seconds > 0 && Math.abs(f.orientation) <= 1, JSON.stringify(f));
      for (const st of ['prepare', 'features', 'qap', 'align', 'refine']) assert.ok(stages.includes(st), `${st} reported: ${stages}`);
      assert.equal(lastFraction.align, 1);
      assert.equal(lastFraction.refine, 1);
      const n = A.length / 3;
      assert.equal(m.sourceId, a.id);
      assert.equal(m.targetId, b.id);
      assert.ok(Number.isInteger(m.id) && m.id > 0);
      assert.ok(m.sourceToTarget instanceof Int32Array && m.sourceToTarget.length === n);
      assert.ok(m.targetToSource instanceof Int32Array && m.targetToSource.length === B.length / 3);
      assert.ok(m.sourceToTarget.every((t) => t >= 0 && t < B.length / 3));
      const nf = m.sourceFeatures.length, nt = m.targetFeatures.length;
      assert.ok(nf >= 3 && nt >= 3, `${nf} / ${nt} feature points`);
      // The k best QAP solutions (ascending cost), then any symmetric flips of them.
      const nq = m.solutions.filter((s) => s.flippedFrom < 0).length;
      assert.equal(nq, K, 'QAP solutions === kBest');
      for (let k = 0; k < m.solutions.length; ++k) assert.equal(m.solutions[k].flippedFrom < 0, k < K, 'flips come after the QAP solutions');
      for (let k = K; k < m.solutions.length; ++k) assert.ok(m.solutions[k].flippedFrom >= 0 && m.solutions[k].flippedFrom < K);
      for (let k = 1; k < K; ++k) assert.ok(m.solutions[k].cost >= m.solutions[k - 1].cost, 'ascending cost');
      assert.ok(m.distortion instanceof Float64Array && m.distortion.length === m.solutions.length);
      assert.ok(m.orientation instanceof Float64Array && m.orientation.length === m.solutions.length);
      assert.ok(m.curvature instanceof Float64Array && m.curvature.length === m.solutions.length);
      // Only the competing hypotheses (QAP cost ≤ 2× the cheapest; a flip: if its origin
      // competes) are verified; the others have NaN scores.
      const competes = (k) => {
        const base = m.solutions[k].flippedFrom >= 0 ? m.solutions[k].flippedFrom : k;
        return base === 0 || m.solutions[base].cost <= 2 * m.solutions[0].cost + 1e-12;
      };
      for (let k = 0; k < m.solutions.length; ++k) {
        for (const [key, a] of [['distortion', m.distortion], ['orientation', m.orientation], ['curvature', m.curvature]])
          assert.equal(Number.isFinite(a[k]), competes(k), `${key}[${k}] verified iff competing`);
        if (competes(k)) {
          assert.ok(m.distortion[k] >= 0);
          assert.ok(m.orientation[k] >= -1 && m.orientation[k] <= 1);
          assert.ok(m.curvature[k] >= -1 && m.curvature[k] <= 1);
        }
      }
      assert.ok(competes(m.chosen), 'the chosen solution competes');
      for (const s of m.solutions) {
        assert.ok(s.permutation instanceof Int32Array && s.permutation.length === nf);
        const used = [...s.permutation].filter((p) => p >= 0);
        assert.ok(used.length >= 3 && used.every((p) => p < nt) && new Set(used).size === used.length);
      }
      // The matcher may pick another of the k best than the cheapest (core/include/meshmatch/matcher/matcher.h).
      assert.ok(Number.isInteger(m.chosen) && m.chosen >= 0 && m.chosen < m.solutions.length);
      assert.equal(m.qap.certified, true);
      assert.ok(Number.isInteger(m.qap.nodes) && m.qap.nodes > 0, `nodes ${m.qap.nodes}`);
      assert.ok(m.qap.searchSeconds >= 0 && m.qap.searchSeconds <= m.seconds.qap, `search ${m.qap.searchSeconds} s of ${m.seconds.qap} s`);
      assert.ok(m.qap.lowerBound <= m.qap.upperBound + 1e-9);
      assert.equal(m.qap.upperBound, m.solutions[0].cost);
      assert.ok(m.qap.history.lower instanceof Float64Array);
      const h = m.qap.history;
      for (let k = 0; k < h.lower.length; ++k) assert.ok(h.lower[k] <= m.qap.upperBound + 1e-9 && h.upper[k] >= m.qap.upperBound - 1e-9);
      // sparse = the chosen solution's feature pairs
      assert.deepEqual(pairsOf(m.sparse), solutionPairs(m, m.chosen));
      assert.ok(m.dense.length >= m.sparse.length);
      for (const k of [...STAGES, 'total']) assert.ok(m.seconds[k] >= 0, k);
      assert.ok(Math.abs(m.seconds.total - STAGES.reduce((s, k) => s + m.seconds[k], 0)) < 1e-9);
      // The profile: every stage's sub-steps once by name, with their seconds and counts.
      const names = m.profile.map((e) => e.name);
      assert.equal(new Set(names).size, names.length, 'each sub-step once');
      for (const n of ['prepare.source.landmark_fields', 'prepare.target.spectrum', 'prepare.aligner', 'run1.features', 'run1.qap.search',
        'run1.final.align', 'run1.final.trilateration_fields', 'refine.spectra', 'refine.levels', 'publish'])
        assert.ok(names.includes(n), `profile has ${n}: ${names.join(', ')}`);
      for (const e of m.profile) assert.ok(e.seconds >= 0 && Number.isInteger(e.count) && e.count >= 1, JSON.stringify(e));
      const sum = (p) => m.profile.filter((e) => e.name.startsWith(p)).reduce((s, e) => s + e.seconds, 0);
      assert.ok(sum('refine.spectra') + sum('refine.levels') <= m.seconds.refine + 1e-9);
      // The final map was trilaterated from the 70 % most consistent of the landmarks.
      assert.ok(m.trilateration.anchors >= 3, `${m.trilateration.anchors} anchors`);
      assert.ok(m.trilateration.moved >= 0 && m.trilateration.moved <= 1);
      assert.ok(m.trilateration.fields >= m.trilateration.anchors, `${m.trilateration.fields} fields`);

      // Accuracy: small against the ground truth or against its mirror image (symmetric flip).
      const eId = meanError(m.sourceToTarget), eMirror = meanError(m.sourceToTarget, (i) => mirror[i]);
      assert.ok(Math.min(eId, eMirror) < 0.09, `mean error ${eId.toFixed(3)} (identity), ${eMirror.toFixed(3)} (mirror)`);

      // The other solutions → sparse follows each; one of the k best is the identity.
      const errors = { [m.chosen]: eId };
      let r1;
      for (let k = 0; k < K; ++k) {
        if (k === m.chosen) continue;
        const r = await engine.rematch(m.id, { solution: k });
        assert.equal(r.id, m.id);
        assert.equal(r.chosen, k);
        assert.deepEqual(pairsOf(r.sparse), solutionPairs(m, k));
        assert.deepEqual(r.solutions.map((s) => s.cost), m.solutions.map((s) => s.cost));
        errors[k] = meanError(r.sourceToTarget);
        if (k === 1 || !r1) r1 = r;
      }
      const best = Math.min(...Object.values(errors));
      assert.ok(best < 0.05, `the best of the 3 solutions is ${best.toFixed(3)} from the identity (${JSON.stringify(errors)})`);
      const other = r1.chosen;

      // An added correspondence (a vertex that is no feature point, with its true partner).
      let v = 0;
      while (m.sourceFeatures.includes(v)) ++v;
      const stages2 = [];
      const r2 = await engine.rematch(m.id, {
        solution: other, added: [v, v],
        onProgress: (p) => { if (stages2.at(-1) !== p.stage) stages2.push(p.stage); },
      });
      assert.deepEqual(stages2, ['pmf', 'align', 'refine'], 'rematch re-runs pmf + align + refine only');
      assert.equal(r2.sparse.length, r1.sparse.length + 2);
      assert.deepEqual(pairsOf(r2.sparse).at(-1), [v, v]);
      // Removing a feature correspondence drops it.
      const s0 = pairsOf(r1.sparse)[0][0];
      const r3 = await engine.rematch(m.id, { solution: other, added: [v, v], removed: [s0] });
      assert.equal(r3.sparse.length, r2.sparse.length - 2);
      assert.ok(!pairsOf(r3.sparse).some(([s]) => s === s0));
      await assert.rejects(engine.rematch(m.id, { solution: m.solutions.length }), isKind('usage'));
      await assert.rejects(engine.rematch(m.id, { added: [0] }), isKind('usage'));
      await assert.rejects(engine.rematch(m.id, { added: [0, 1e7] }), isKind('usage'));

      // freeMesh frees the match: rematch afterwards → usage.
      const c = await engine.loadMesh(fs.readFileSync(DEFAULT_A), 'glb');
      const m2 = await engine.match(c.id, b.id, { pmf: false, iterations: 2, kBest: 1 });
      assert.equal(m2.solutions.length, 1);
      assert.equal(m2.chosen, 0);
      assert.equal(m2.dense.length, m2.sparse.length, 'without PMF the alignment uses the sparse pairs');
      await engine.freeMesh(c.id);
      await assert.rejects(engine.rematch(m2.id, { solution: 0 }), isKind('usage'));
      await assert.rejects(engine.freeMatch(m2.id), isKind('usage'));
      await engine.freeMatch(m.id);
      await assert.rejects(engine.rematch(m.id, {}), isKind('usage'));
    });

    test('a point cloud (.xyz: A\'s vertices, no faces) is meshed on load and matched like a mesh', async () => {
      const n = A.length / 3;
      let text = '# A without its faces\n';
      for (let i = 0; i < n; ++i) text += `${A[3 * i]} ${A[3 * i + 1]} ${A[3 * i + 2]}\n`;
      const c = await engine.loadMesh(new TextEncoder().encode(text), 'xyz');
      assert.equal(c.report.point_cloud, true);
      assert.equal(c.report.point_cloud_normals, false);
      assert.equal(a.report.point_cloud, false);
      assert.equal(a.report.point_cloud_normals, false);
      assert.equal(c.report.vertices, n);
      // Meshed over the same points, in order: a closed surface has 2n − 4 triangles.
      assert.ok(c.report.faces > 0.95 * (2 * n - 4) && c.report.faces <= 2 * n + 50, `${c.report.faces} faces for ${n} points`);
      assert.equal(c.report.components, 1);
      assert.ok(Math.abs(c.report.area / a.report.area - 1) < 0.05, `area ${c.report.area} vs the mesh's ${a.report.area}`);
      assert.deepEqual((await engine.geometry(c.id)).positions, A);
      const m = await engine.match(c.id, b.id, {});
      assert.equal(m.sourceToTarget.length, n);
      const eId = meanError(m.sourceToTarget), eMirror = meanError(m.sourceToTarget, (i) => mirror[i]);
      assert.ok(Math.min(eId, eMirror) < 0.09, `mean error ${eId.toFixed(3)} (identity), ${eMirror.toFixed(3)} (mirror)`);
      await engine.freeMesh(c.id);
      // With normals (x y z nx ny nz: A's area-weighted vertex normals) they are used.
      const withNormals = xyzText(A, vertexNormals(A, (await engine.geometry(a.id)).indices));
      const cn = await engine.loadMesh(new TextEncoder().encode(withNormals), 'xyz');
      assert.equal(cn.report.point_cloud, true);
      assert.equal(cn.report.point_cloud_normals, true);
      assert.equal(cn.report.components, 1);
      assert.equal(cn.report.inconsistent_edges, 0);
      assert.ok(Math.abs(cn.report.area / a.report.area - 1) < 0.05, `area ${cn.report.area} vs the mesh's ${a.report.area}`);
      const mn = await engine.match(cn.id, b.id, {});
      const en = Math.min(meanError(mn.sourceToTarget), meanError(mn.sourceToTarget, (i) => mirror[i]));
      assert.ok(en < 0.09, `mean error with normals ${en.toFixed(3)}`);
      await engine.freeMesh(cn.id);
      // Too few points, and points on a line, are invalid meshes (typed errors, the engine goes on).
      await assert.rejects(engine.loadMesh(new TextEncoder().encode('0 0 0\n1 0 0\n0 1 0\n0 0 1\n1 1 1\n'), 'xyz'), isKind('invalid_mesh'));
      let line = '';
      for (let i = 0; i < 40; ++i) line += `${i} ${2 * i} ${3 * i}\n`;
      await assert.rejects(engine.loadMesh(new TextEncoder().encode(line), 'xyz'), isKind('invalid_mesh'));
    });

    test('a mesh of two components is matched by its largest one, the other follows its nearest points', async () => {
      // B plus a small tetrahedron beside it (its vertices last): the map on B's vertices must be
      // the one of B alone; the tetrahedron's vertices take their nearest B vertex's image.
      const { positions: P, indices: I } = await engine.geometry(b.id);
      const n = P.length / 3, f = I.length / 3;
      let xmax = -Infinity;
      for (let i = 0; i < n; ++i) xmax = Math.max(xmax, P[3 * i]);
      const tet = [[xmax + 0.05 * diag, 0, 0], [xmax + 0.1 * diag, 0, 0], [xmax + 0.05 * diag, 0.05 * diag, 0], [xmax + 0.05 * diag, 0, 0.05 * diag]];
      let text = `OFF\n${n + 4} ${f + 4} 0\n`;
      for (let i = 0; i < n; ++i) text += `${P[3 * i]} ${P[3 * i + 1]} ${P[3 * i + 2]}\n`;
      for (const v of tet) text += `${v.join(' ')}\n`;
      for (let t = 0; t < f; ++t) text += `3 ${I[3 * t]} ${I[3 * t + 1]} ${I[3 * t + 2]}\n`;
      for (const [p, q, r] of [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]) text += `3 ${n + p} ${n + q} ${n + r}\n`;
      const b2 = await engine.loadMesh(new TextEncoder().encode(text), 'off');
      assert.equal(b2.report.components, 2);
      assert.equal(b2.report.vertices, n + 4);
      const plain = await engine.match(a.id, b.id, {});
      const m = await engine.match(a.id, b2.id, {});
      assert.deepEqual(plain.components.target, { count: 1, verticesMatched: n, areaMatched: 1, facesReoriented: 0, verticesWelded: 0, simplifiedFrom: 0, upsampled: 0 });
      assert.equal(m.components.source.count, 1);
      assert.equal(m.components.target.count, 2);
      assert.equal(m.components.target.verticesMatched, n);
      assert.ok(m.components.target.areaMatched > 0.95 && m.components.target.areaMatched < 1, `${m.components.target.areaMatched}`);
      assert.deepEqual(m.sourceToTarget, plain.sourceToTarget);
      assert.equal(m.targetToSource.length, n + 4);
      assert.deepEqual(m.targetToSource.subarray(0, n), plain.targetToSource);
      for (let k = 0; k < 4; ++k) {
        let best = Infinity, near = -1;
        for (let i = 0; i < n; ++i) {
          const d = (P[3 * i] - tet[k][0]) ** 2 + (P[3 * i + 1] - tet[k][1]) ** 2 + (P[3 * i + 2] - tet[k][2]) ** 2;
          if (d < best) best = d, near = i;
        }
        assert.equal(m.targetToSource[n + k], plain.targetToSource[near], `tetrahedron vertex ${k}`);
      }
      // Off: a typed error, and the engine goes on.
      await assert.rejects(engine.match(a.id, b2.id, { largestComponent: false }), isKind('invalid_mesh'));
      await assert.rejects(engine.match(a.id, b2.id, { largestComponent: 1 }), isKind('usage'));
      await engine.freeMatch(m.id);
      await engine.freeMatch(plain.id);
      await engine.freeMesh(b2.id);
    });

    test('faces wound against their neighbours are turned, a triangle soup is welded: the same maps; a tetrahedron is too small', async () => {
      // B as OFF (same vertices, same order) with every third face reversed: mean curvature and
      // the orientation test would see noise; the matcher must give B's own map.
      const { positions: P, indices: I } = await engine.geometry(b.id);
      const n = P.length / 3, f = I.length / 3;
      let text = `OFF\n${n} ${f} 0\n`;
      for (let i = 0; i < n; ++i) text += `${P[3 * i]} ${P[3 * i + 1]} ${P[3 * i + 2]}\n`;
      for (let t = 0; t < f; ++t) text += t % 3 ? `3 ${I[3 * t]} ${I[3 * t + 1]} ${I[3 * t + 2]}\n` : `3 ${I[3 * t]} ${I[3 * t + 2]} ${I[3 * t + 1]}\n`;
      const b2 = await engine.loadMesh(new TextEncoder().encode(text), 'off');
      assert.ok(b2.report.inconsistent_edges > 0, 'the scrambled mesh has inconsistent edges');
      const plain = await engine.match(a.id, b.id, {});
      const m = await engine.match(a.id, b2.id, {});
      assert.equal(plain.components.target.facesReoriented, 0);
      assert.equal(m.components.target.facesReoriented, Math.ceil(f / 3));
      assert.equal(m.components.source.facesReoriented, 0);
      assert.deepEqual(m.sourceToTarget, plain.sourceToTarget);
      assert.deepEqual(m.targetToSource, plain.targetToSource);
      // B as a triangle soup (every face its own three vertices, as OFF keeps them): welded back
      // into B's mesh with its vertices renumbered by first use, so the map is B's up to the
      // matcher's dependence on vertex order (landmark seeds, ties): as accurate, not the same.
      let soup = `OFF\n${3 * f} ${f} 0\n`;
      for (let t = 0; t < 3 * f; ++t) soup += `${P[3 * I[t]]} ${P[3 * I[t] + 1]} ${P[3 * I[t] + 2]}\n`;
      for (let t = 0; t < f; ++t) soup += `3 ${3 * t} ${3 * t + 1} ${3 * t + 2}\n`;
      const b3 = await engine.loadMesh(new TextEncoder().encode(soup), 'off');
      assert.equal(b3.report.components, f);
      const ms = await engine.match(a.id, b3.id, {});
      assert.equal(ms.components.target.verticesWelded, 3 * f - n);
      assert.equal(ms.components.target.count, 1);
      assert.equal(ms.sourceToTarget.length, plain.sourceToTarget.length);
      assert.equal(ms.targetToSource.length, 3 * f);
      const inB = ms.sourceToTarget.map((t) => I[t]);
      const eSoup = Math.min(meanError(inB), meanError(inB, (i) => mirror[i]));
      assert.ok(eSoup < 0.09, `soup: mean error ${eSoup.toFixed(3)}`);
      // Copies of one vertex share its image.
      for (let t = 0; t < 3 * f; ++t)
        if (I[t] === I[0]) assert.equal(ms.targetToSource[t], ms.targetToSource[0], `copies of vertex ${I[0]}`);
      await engine.freeMatch(ms.id);
      await engine.freeMesh(b3.id);
      await engine.freeMatch(m.id);
      await engine.freeMatch(plain.id);
      await engine.freeMesh(b2.id);
      const tet = await engine.loadMesh(new TextEncoder().encode('OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n'), 'off');
      await assert.rejects(engine.match(a.id, tet.id, {}), (e) => isKind('invalid_mesh')(e) && /target mesh is too small to match: 4 vertices/.test(e.message));
      await engine.freeMesh(tet.id);
    });

    test('maxVertices: both meshes matched as simplified copies, the map still covers and fits every vertex', async () => {
      const n = A.length / 3;
      const m = await engine.match(a.id, b.id, { maxVertices: 1200 });
      assert.equal(m.components.source.simplifiedFrom, n);
      assert.equal(m.components.target.simplifiedFrom, B.length / 3);
      assert.ok(m.components.source.verticesMatched <= 1200, `${m.components.source.verticesMatched}`);
      assert.equal(m.sourceToTarget.length, n);
      assert.equal(m.targetToSource.length, B.length / 3);
      const e = Math.min(meanError(m.sourceToTarget), meanError(m.sourceToTarget, (i) => mirror[i]));
      assert.ok(e < 0.09, `simplified: mean error ${e.toFixed(3)}`);
      // The final maps are interpolated over the simplified copies (upsampleMaps, default true):
      // against each removed vertex taking its kept vertex's image, closer and onto more vertices.
      assert.ok(m.components.source.upsampled > 0 && m.components.target.upsampled > 0, JSON.stringify(m.components));
      const pc = await engine.match(a.id, b.id, { maxVertices: 1200, upsampleMaps: false });
      assert.equal(pc.components.source.upsampled, 0);
      const distinct = (map) => new Set(map).size;
      assert.ok(distinct(pc.sourceToTarget) <= m.components.target.verticesMatched, `${distinct(pc.sourceToTarget)}`);
      assert.ok(distinct(m.sourceToTarget) > distinct(pc.sourceToTarget), `${distinct(m.sourceToTarget)} vs ${distinct(pc.sourceToTarget)}`);
      const epc = Math.min(meanError(pc.sourceToTarget), meanError(pc.sourceToTarget, (i) => mirror[i]));
      assert.ok(e < epc, `upsampled ${e.toFixed(4)} vs piecewise constant ${epc.toFixed(4)}`);
      await engine.freeMatch(pc.id);
      await assert.rejects(engine.match(a.id, b.id, { upsampleMaps: 1 }), isKind('usage'));
      await engine.freeMatch(m.id);
      await assert.rejects(engine.match(a.id, b.id, { maxVertices: 50 }), isKind('usage'));
      await assert.rejects(engine.match(a.id, b.id, { maxVertices: 1.5 }), isKind('usage'));
      const plain = await engine.match(a.id, b.id, { maxVertices: 0 });
      assert.equal(plain.components.source.simplifiedFrom, 0);
      await engine.freeMatch(plain.id);
    });

    test('laplacian: \'intrinsic\' runs the matcher on intrinsic Delaunay spectra and says so', async () => {
      const m = await engine.match(a.id, b.id, { laplacian: 'intrinsic', secondFeatureSet: false });
      assert.equal(m.laplacian.kind, 'intrinsic');
      for (const side of ['source', 'target']) {
        assert.equal(m.laplacian[side].kind, 'intrinsic');
        assert.ok(Number.isInteger(m.laplacian[side].flips) && m.laplacian[side].flips >= 0);
      }
      assert.equal(m.laplacian.flips, m.laplacian.source.flips + m.laplacian.target.flips);
      assert.equal(m.sourceToTarget.length, A.length / 3);
      await engine.freeMatch(m.id);
    });

    test('abort → cancelled, the engine still matches afterwards; bad options → usage', async () => {
      const ac = new AbortController();
      let t0;
      const p = engine.match(a.id, b.id, {
        signal: ac.signal, pmf: false,
        onProgress: (e) => {
          if (e.stage === 'features' && !ac.signal.aborted) {
            t0 = performance.now();
            ac.abort();
          }
        },
      });
      await assert.rejects(p, isKind('cancelled'));
      assert.ok(t0 !== undefined && performance.now() - t0 < 1000, 'rejected promptly after the abort');
      // During prepare (in the threaded build the target is prepared on a second thread).
      const ac2 = new AbortController();
      let t1;
      const p2 = engine.match(a.id, b.id, {
        signal: ac2.signal,
        onProgress: (e) => {
          if (e.stage === 'prepare' && e.fraction > 0 && !ac2.signal.aborted) {
            t1 = performance.now();
            ac2.abort();
          }
        },
      });
      await assert.rejects(p2, isKind('cancelled'));
      assert.ok(t1 !== undefined && performance.now() - t1 < 1000, 'rejected promptly after an abort during prepare');
      const m = await engine.match(a.id, b.id, { pmf: false, iterations: 5, kBest: 2, symmetricFlips: false, verifyAll: true });
      assert.equal(m.solutions.length, 2, 'no symmetric flips when symmetricFlips is false');
      assert.ok(m.solutions.every((s) => s.flippedFrom === -1));
      assert.ok([...m.distortion, ...m.orientation, ...m.curvature].every(Number.isFinite), 'verifyAll verifies every solution');
      const m1 = await engine.match(a.id, b.id, { pmf: false, iterations: 5, kBest: 2, finalists: 1 });
      for (const key of ['finalDistortion', 'finalCurvature', 'finalDistortionBack', 'finalCurvatureBack', 'finalCycle', 'finalOrientation', 'earlyCycle', 'earlyOrientation'])
        assert.ok(m1[key] instanceof Float64Array && m1[key].length === 0, `finalists: 1 turns them off (${key})`);
      await engine.freeMatch(m1.id);
      const mf = await engine.match(a.id, b.id, { pmf: false, iterations: 5, kBest: 3, finalists: 3 });
      assert.ok(mf.finalDistortion instanceof Float64Array && mf.finalCurvature instanceof Float64Array);
      assert.ok(mf.finalCycle instanceof Float64Array && mf.finalOrientation instanceof Float64Array);
      assert.equal(mf.finalCycle.length, mf.finalDistortion.length);
      assert.ok(mf.finalDistortion.length === 0 || mf.finalDistortion.length === mf.solutions.length);
      if (mf.finalDistortion.length) {
        const n = [...mf.finalDistortion].filter(Number.isFinite).length;
        assert.ok(n >= 2 && n <= 3, `${n} finalists`);
        assert.ok(Number.isFinite(mf.finalDistortion[mf.chosen]) && Number.isFinite(mf.finalCurvature[mf.chosen]));
        assert.ok(mf.finalCycle[mf.chosen] >= 0 && Math.abs(mf.finalOrientation[mf.chosen]) <= 1);
        // Each finalist was scored after its alignment; a final score implies an early one.
        assert.equal(mf.earlyCycle.length, mf.solutions.length);
        assert.ok(Number.isFinite(mf.earlyCycle[mf.chosen]) && Math.abs(mf.earlyOrientation[mf.chosen]) <= 1);
        for (let q = 0; q < mf.solutions.length; q++) if (Number.isFinite(mf.finalCycle[q])) assert.ok(Number.isFinite(mf.earlyCycle[q]), `early score of ${q}`);
        // Both directions' scores of each finalist (finalistScore 'guarded' reads them).
        assert.ok(mf.finalDistortionBack instanceof Float64Array && mf.finalCurvatureBack instanceof Float64Array);
        assert.equal(mf.finalDistortionBack.length, mf.solutions.length);
        for (let q = 0; q < mf.solutions.length; q++)
          assert.equal(Number.isFinite(mf.finalCycle[q]), Number.isFinite(mf.finalDistortionBack[q]) && Number.isFinite(mf.finalCurvatureBack[q]), `back scores of ${q}`);
      }
      await engine.freeMatch(mf.id);
      await assert.rejects(engine.match(a.id, b.id, { finalists: 0 }), isKind('usage'));
      await assert.rejects(engine.match(a.id, b.id, { finalists: 1.5 }), isKind('usage'));
      await assert.rejects(engine.match(a.id, b.id, { finalistScore: 'best' }), isKind('usage'));
      await assert.rejects(engine.match(a.id, b.id, { symmetricFlips: 1 }), isKind('usage'));
      await assert.rejects(engine.match(a.id, b.id, { verifyAll: 'yes' }), isKind('usage'));
      await assert.rejects(engine.match(a.id, b.id, { trilaterate: 1 }), isKind('usage'));
      await assert.rejects(engine.match(a.id, b.id, { selectByCurvature: 0 }), isKind('usage'));
      await assert.rejects(engine.match(a.id, b.id, { orientationWeight: -1 }), isKind('usage'));
      assert.ok((await engine.memoryStats()).wasmHeapBytes >= 64 << 20);
      await engine.freeMatch(m.id);
      await assert.rejects(engine.match(a.id, 9999), isKind('usage'));
      await assert.rejects(engine.match(a.id, b.id, { featurePoints: 2 }), isKind('usage'));
      await assert.rejects(engine.match(a.id, b.id, { kBest: 0 }), isKind('usage'));
      await assert.rejects(engine.match(a.id, b.id, { pmf: 'no' }), isKind('usage'));
      await assert.rejects(engine.match(a.id, b.id, { onProgress: 1 }), isKind('usage'));
    });
  });
}
