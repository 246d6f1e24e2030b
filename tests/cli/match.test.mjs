// CLI contract of `meshmatch match` (the automatic pipeline, thesis ch. 7.1).
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { spawnSync } from 'node:child_process';
import { existsSync, mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import { vertexNormals, xyzText } from '../lib/point_cloud.mjs';

const root = resolve(dirname(fileURLToPath(import.meta.url)), '..', '..');
const bin = join(root, 'build', 'native', 'meshmatch');
const tosca = resolve(root, '..', 'shared', 'data', 'tosca_hires');
const have = existsSync(join(tosca, 'wolf0.off'));
const run = (...args) => spawnSync(bin, args, { encoding: 'utf8', timeout: 300_000, maxBuffer: 16 << 20 });

test('match wolf0 → wolf1 (same vertex order): map, report, certified QAP, accurate map', { skip: !have && 'no ../shared/data' }, () => {
  const tmp = mkdtempSync(join(tmpdir(), 'meshmatch-match-'));
  try {
    const a = join(tosca, 'wolf0.off'), b = join(tosca, 'wolf1.off');
    const map = join(tmp, 'map.txt'), rep = join(tmp, 'report.json');
    const r = run('match', a, b, '--out', map, '--report', rep, '--k-best', '3');
    assert.equal(r.status, 0, r.stderr);
    const j = JSON.parse(r.stdout);
    for (const s of ['prepare', 'features', 'qap', 'pmf', 'align']) assert.ok(j.seconds[s] >= 0, s);
    // The operator of the spectra: the matcher's default is the mesh's own cotan operator (measured).
    assert.equal(j.laplacian.kind, 'cotan');
    for (const side of ['source', 'target']) {
      assert.equal(j.laplacian[side].kind, 'cotan');
      assert.equal(j.laplacian[side].flips, 0);
      assert.ok(j.laplacian[side].seconds > 0, JSON.stringify(j.laplacian));
    }
    // k best distinct hypotheses (fewer when the QAM has fewer distinct ones)
    // (then any symmetric flips of them: flipped_from ≥ 0)
    const qam = j.qap.solutions.filter((s) => s.flipped_from < 0);
    assert.ok(qam.length >= 2 && qam.length <= 3, `${qam.length} solutions`);
    for (let i = 1; i < qam.length; i++) assert.ok(qam[i].cost >= qam[i - 1].cost);
    for (let i = 0; i < j.qap.solutions.length; i++) assert.equal(j.qap.solutions[i].flipped_from < 0, i < qam.length);
    assert.ok(j.qap.lower_bound <= j.qap.upper_bound + 1e-9);
    assert.equal(typeof j.qap.certified_optimal, 'boolean');
    assert.ok(Number.isInteger(j.qap.nodes) && j.qap.nodes > 0);
    assert.ok(j.qap.search_seconds >= 0 && j.qap.search_seconds <= j.seconds.qap);
    // Per solution: distortion, orientation and curvature agreement of its verification map.
    for (const key of ['distortion', 'orientation', 'curvature']) assert.equal(j.qap[key].length, j.qap.solutions.length, key);
    // (null: not verified, its QAP cost is above twice the cheapest)
    assert.ok(j.qap.curvature.every((h, i) => (h === null) === (j.qap.distortion[i] === null) && (h === null || (h >= -1 && h <= 1))));
    assert.notEqual(j.qap.curvature[j.qap.chosen], null);
    // The final map was trilaterated (core/include/meshmatch/geodesic/geodesic_trilateration.h).
    assert.ok(j.trilateration.anchors >= 3 && j.trilateration.moved >= 0 && j.trilateration.moved <= 1 && j.trilateration.fields >= 48, JSON.stringify(j.trilateration));
    const report = JSON.parse(readFileSync(rep, 'utf8'));
    // Two runs on meshes ≤ 15k vertices (feature points spaced at 0.2, then 0.1 of the diameter);
    // the result is the kept one's.
    assert.equal(j.feature_sets.length, 2);
    assert.deepEqual(j.feature_sets.map((f) => f.neighbourhood), [0.2, 0.1]);
    assert.ok(j.feature_set === 0 || j.feature_set === 1);
    assert.equal(j.qap.chosen, j.feature_sets[j.feature_set].chosen);
    for (const f of j.feature_sets) assert.ok(f.distortion > 0 && Math.abs(f.curvature) <= 2 && Math.abs(f.orientation) <= 1 && f.seconds > 0, JSON.stringify(f));
    if (j.feature_set === 1) {  // kept only where it dominates
      const [f0, f1] = j.feature_sets;
      assert.ok(f1.curvature > f0.curvature && f1.distortion <= f0.distortion, JSON.stringify(j.feature_sets));
    }
    assert.deepEqual(report.feature_sets, j.feature_sets);
    // The partial QAM matches a subset of the source features (−1 = not matched).
    const perm = j.qap.solutions[j.qap.chosen].permutation;
    assert.equal(perm.length, j.source_features.length);
    assert.equal(report.sparse.length, perm.filter((q) => q >= 0).length);
    for (let i = 0; i < perm.length; i++)
      if (perm[i] >= 0) assert.ok(report.sparse.some(([s, t]) => s === j.source_features[i] && t === j.target_features[perm[i]]));
    const m = readFileSync(map, 'utf8').trim().split('\n').map(Number);
    assert.equal(m.length, 4344);
    // Kim protocol against the dense ground truth and its left/right-flipped version (the
    // TOSCA 5k correspondence files cover the same wolf meshes, vertex for vertex): an intrinsic
    // matcher cannot tell a symmetric flip from the truth. Measured: 99.8 % under 0.25.
    const c5k = resolve(tosca, '..', 'tosca_5k_bcicp', 'corres');
    const e = JSON.parse(run('evaluate', a, b, map, '--gt-src', join(c5k, 'wolf0.vts'), '--gt-tgt', join(c5k, 'wolf1.vts'),
      '--gt-sym-tgt', join(c5k, 'wolf1.sym.vts'), '--field', 'heat', '--max-pairs', '300').stdout);
    const best = Math.max(e['fraction_under_0.25'], e.symmetric['fraction_under_0.25']);
    assert.ok(best > 0.95, `fraction under 0.25: ${e['fraction_under_0.25']} (flipped ${e.symmetric['fraction_under_0.25']})`);
    // Picking another QAP solution re-runs from the PMF stage.
    const r2 = run('match', a, b, '--out', join(tmp, 'm2.txt'), '--k-best', '3', '--solution', '1');
    assert.equal(r2.status, 0, r2.stderr);
    assert.equal(JSON.parse(r2.stdout).qap.chosen, 1);
    // --no-trilaterate: the Green's alignment's map as it is.
    const r3 = run('match', a, b, '--out', join(tmp, 'm3.txt'), '--k-best', '3', '--no-trilaterate', '--finalists', '1', '--one-feature-set');
    assert.equal(r3.status, 0, r3.stderr);
    assert.deepEqual(JSON.parse(r3.stdout).feature_sets, []);  // --one-feature-set: one run
    assert.equal(JSON.parse(r3.stdout).feature_set, 0);
    assert.deepEqual(JSON.parse(r3.stdout).trilateration, { anchors: 0, moved: 0, fields: 0 });
    assert.deepEqual(JSON.parse(r3.stdout).qap.final_distortion, []);  // --finalists 1: off
    // --finalists 3 on cat4 → cat0 (several hypotheses within the margin, 17 Dec): the
    // finalists' final-map scores (null for the others), the winner among them.
    const r4 = run('match', resolve(c5k, '..', 'cat4.off'), resolve(c5k, '..', 'cat0.off'), '--out', join(tmp, 'm4.txt'), '--finalists', '3');
    assert.equal(r4.status, 0, r4.stderr);
    const q4 = JSON.parse(r4.stdout).qap;
    assert.equal(q4.final_distortion.length, q4.solutions.length);
    assert.equal(q4.final_curvature.length, q4.solutions.length);
    const n4 = q4.final_distortion.filter((d) => d !== null).length;
    assert.ok(n4 >= 2 && n4 <= 3, `${n4} finalists`);
    assert.notEqual(q4.final_distortion[q4.chosen], null);
    assert.ok(q4.final_cycle[q4.chosen] >= 0 && q4.final_orientation[q4.chosen] >= 0.5);
    assert.ok(q4.finalist_fields > 0);
    assert.equal(q4.early_cycle.length, q4.solutions.length);  // after the alignment, before the trilateration
    assert.ok(q4.early_cycle[q4.chosen] > 0);
    q4.final_cycle.forEach((c, q) => { if (c !== null) assert.notEqual(q4.early_cycle[q], null); });
    // The target → source map's scores (the guarded curvature rule reads both directions).
    assert.equal(q4.final_distortion_back.length, q4.solutions.length);
    assert.equal(q4.final_curvature_back.length, q4.solutions.length);
    q4.final_cycle.forEach((c, q) => {
      assert.equal(c === null, q4.final_distortion_back[q] === null, `finalist ${q}: back distortion`);
      if (c !== null) assert.ok(q4.final_distortion_back[q] > 0 && Math.abs(q4.final_curvature_back[q]) <= 1);
    });
    const r5 = run('match', a, b, '--out', join(tmp, 'm5.txt'), '--finalists', '0');
    assert.equal(r5.status, 2);
    const r6 = run('match', a, b, '--out', join(tmp, 'm6.txt'), '--finalist-score', 'best');
    assert.equal(r6.status, 2);
    assert.match(r6.stderr, /--finalist-score must be guarded, cycle or curvature/);
  } finally {
    rmSync(tmp, { recursive: true, force: true });
  }
});

test('match a point cloud (.xyz of wolf0\'s vertices) → wolf1: meshed, per-point map, accurate', { skip: !have && 'no ../shared/data' }, () => {
  const tmp = mkdtempSync(join(tmpdir(), 'meshmatch-match-'));
  try {
    const a = join(tosca, 'wolf0.off'), b = join(tosca, 'wolf1.off');
    // wolf0 without its faces: the vertex lines of the OFF file.
    const lines = readFileSync(a, 'utf8').trim().split('\n');
    const n = Number(lines[1].trim().split(/\s+/)[0]);
    const xyz = join(tmp, 'wolf0.xyz'), map = join(tmp, 'map.txt');
    writeFileSync(xyz, lines.slice(2, 2 + n).join('\n') + '\n');
    // `info` reports the mesh built over the points.
    const info = JSON.parse(run('info', xyz).stdout);
    assert.equal(info.point_cloud, true);
    assert.equal(info.point_cloud_normals, false);
    assert.equal(info.vertices, n);
    assert.equal(JSON.parse(run('info', a).stdout).point_cloud, false);
    // With normals (x y z nx ny nz; wolf0's area-weighted vertex normals) `info` says they were used.
    {
      const P = lines.slice(2, 2 + n).flatMap((l) => l.trim().split(/\s+/).map(Number));
      const F = lines.slice(2 + n).map((l) => l.trim().split(/\s+/).map(Number)).filter((f) => f[0] === 3).flatMap((f) => f.slice(1, 4));
      const xyzn = join(tmp, 'wolf0n.xyz');
      writeFileSync(xyzn, xyzText(P, vertexNormals(P, F)));
      const infoN = JSON.parse(run('info', xyzn).stdout);
      assert.equal(infoN.point_cloud, true);
      assert.equal(infoN.point_cloud_normals, true);
      assert.equal(infoN.components, 1);
      assert.equal(infoN.inconsistent_edges, 0);
      assert.ok(Math.abs(infoN.area / info.area - 1) < 0.05, `area ${infoN.area} with normals, ${info.area} without`);
    }
    const r = run('match', xyz, b, '--out', map);
    assert.equal(r.status, 0, r.stderr);
    const j = JSON.parse(r.stdout);
    assert.equal(j.source_point_cloud_faces, info.faces);
    assert.equal(j.source_vertices, n);
    // Meshed over its points (a closed surface: about 2n − 4 triangles); the target is a mesh.
    assert.ok(j.source_point_cloud_faces > 1.8 * n && j.source_point_cloud_faces < 2.1 * n, `${j.source_point_cloud_faces} faces`);
    assert.equal(j.target_point_cloud_faces, 0);
    const m = readFileSync(map, 'utf8').trim().split('\n').map(Number);
    assert.equal(m.length, n);
    // The same ground truth as the mesh (same vertices, same order). Measured: 100 % under 0.25.
    const c5k = resolve(tosca, '..', 'tosca_5k_bcicp', 'corres');
    const e = JSON.parse(run('evaluate', a, b, map, '--gt-src', join(c5k, 'wolf0.vts'), '--gt-tgt', join(c5k, 'wolf1.vts'),
      '--gt-sym-tgt', join(c5k, 'wolf1.sym.vts'), '--field', 'heat', '--max-pairs', '300').stdout);
    const best = Math.max(e['fraction_under_0.25'], e.symmetric['fraction_under_0.25']);
    assert.ok(best > 0.9, `fraction under 0.25: ${e['fraction_under_0.25']} (flipped ${e.symmetric['fraction_under_0.25']})`);
    // A cloud too small to mesh: invalid input (exit 3), naming the source.
    writeFileSync(xyz, '0 0 0\n1 0 0\n0 1 0\n0 0 1\n');
    const bad = run('match', xyz, b, '--out', map);
    assert.equal(bad.status, 3);
    const last = JSON.parse(bad.stderr.trim().split('\n').pop());
    assert.equal(last.kind, 'invalid_mesh');
    assert.match(last.error, /source point cloud/);
  } finally {
    rmSync(tmp, { recursive: true, force: true });
  }
});

test('match errors: usage 2 and bad constraints 3/parse', () => {
  const tmp = mkdtempSync(join(tmpdir(), 'meshmatch-match-'));
  try {
    const tet = join(tmp, 'tet.off');
    writeFileSync(tet, 'OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n');
    const bad = join(tmp, 'c.txt');
    writeFileSync(bad, '0 99\n');
    const last = (r) => JSON.parse(r.stderr.trim().split('\n').pop());
    let r = run('match', tet);
    assert.equal(r.status, 2);
    assert.equal(last(r).kind, 'usage');
    r = run('match', tet, tet, '--out', join(tmp, 'm'), '--constraints', bad);
    assert.equal(r.status, 3);
    assert.equal(last(r).kind, 'parse');
  } finally {
    rmSync(tmp, { recursive: true, force: true });
  }
});

test('match a mesh of two components: the largest is matched, the rest follows; --whole makes it an error', () => {
  const tmp = mkdtempSync(join(tmpdir(), 'meshmatch-match-'));
  try {
    // The default pair (web/assets), the target with a small tetrahedron added after its vertices.
    const a = join(root, 'web', 'assets', 'default_a.glb'), b = join(root, 'web', 'assets', 'default_b.glb');
    const off = join(tmp, 'b.off'), two = join(tmp, 'b2.off');
    assert.equal(run('convert', b, off).status, 0);
    const lines = readFileSync(off, 'utf8').trim().split('\n').filter((l) => !l.startsWith('#'));
    const [n, f] = lines[1].trim().split(/\s+/).map(Number);
    const P = lines.slice(2, 2 + n).map((l) => l.trim().split(/\s+/).map(Number));
    const x = Math.max(...P.map((p) => p[0])) + 0.05;
    const tet = [[x, 0, 0], [x + 0.05, 0, 0], [x, 0.05, 0], [x, 0, 0.05]];
    writeFileSync(two, ['OFF', `${n + 4} ${f + 4} 0`, ...lines.slice(2, 2 + n), ...tet.map((v) => v.join(' ')), ...lines.slice(2 + n, 2 + n + f),
      ...[[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]].map((t) => `3 ${t.map((k) => n + k).join(' ')}`)].join('\n') + '\n');
    const read = (p) => readFileSync(p, 'utf8').trim().split('\n').map(Number);
    const r1 = run('match', a, off, '--out', join(tmp, 'm1'), '--out-reverse', join(tmp, 'r1'));
    assert.equal(r1.status, 0, r1.stderr);
    const r2 = run('match', a, two, '--out', join(tmp, 'm2'), '--out-reverse', join(tmp, 'r2'));
    assert.equal(r2.status, 0, r2.stderr);
    const j = JSON.parse(r2.stdout);
    assert.equal(j.components.source.count, 1);
    assert.equal(j.components.target.count, 2);
    assert.equal(j.components.target.vertices_matched, n);
    assert.ok(j.components.target.area_matched > 0.99 && j.components.target.area_matched < 1, `${j.components.target.area_matched}`);
    assert.deepEqual(JSON.parse(r1.stdout).components.target, { count: 1, vertices_matched: n, area_matched: 1, faces_reoriented: 0, vertices_welded: 0, simplified_from: 0, upsampled: 0 });
    // The same map on the target's main component; the tetrahedron takes its nearest vertex's image.
    assert.deepEqual(read(join(tmp, 'm2')), read(join(tmp, 'm1')));
    const back1 = read(join(tmp, 'r1')), back2 = read(join(tmp, 'r2'));
    assert.equal(back2.length, n + 4);
    assert.deepEqual(back2.slice(0, n), back1);
    for (let k = 0; k < 4; ++k) {
      let near = 0;
      for (let i = 1; i < n; ++i)
        if (P[i].reduce((s, c, d) => s + (c - tet[k][d]) ** 2, 0) < P[near].reduce((s, c, d) => s + (c - tet[k][d]) ** 2, 0)) near = i;
      assert.equal(back2[n + k], back1[near], `tetrahedron vertex ${k}`);
    }
    const strict = run('match', a, two, '--out', join(tmp, 'm3'), '--whole');
    assert.equal(strict.status, 3);
    const last = JSON.parse(strict.stderr.trim().split('\n').pop());
    assert.equal(last.kind, 'invalid_mesh');
    assert.match(last.error, /target.*2 connected components/);
    // Every third face reversed: turned back before matching, the same map.
    const flipped = join(tmp, 'b3.off');
    writeFileSync(flipped, ['OFF', `${n} ${f} 0`, ...lines.slice(2, 2 + n),
      ...lines.slice(2 + n, 2 + n + f).map((l, t) => { const [k, p, q, r] = l.trim().split(/\s+/); return t % 3 ? l : `${k} ${p} ${r} ${q}`; })].join('\n') + '\n');
    const r4 = run('match', a, flipped, '--out', join(tmp, 'm4'));
    assert.equal(r4.status, 0, r4.stderr);
    assert.equal(JSON.parse(r4.stdout).components.target.faces_reoriented, Math.ceil(f / 3));
    assert.deepEqual(read(join(tmp, 'm4')), read(join(tmp, 'm1')));
    // --max-vertices: matched as a simplified copy, the map still has one entry per vertex.
    const r6 = run('match', a, off, '--out', join(tmp, 'm6'), '--out-reverse', join(tmp, 'r6'), '--max-vertices', '1000');
    assert.equal(r6.status, 0, r6.stderr);
    const j6 = JSON.parse(r6.stdout).components.target;
    assert.equal(j6.simplified_from, n);
    assert.ok(j6.vertices_matched <= 1000, `${j6.vertices_matched}`);
    // The map back from the removed target vertices is interpolated over the simplified copy;
    // with --no-upsample they take their kept vertex's image, onto fewer source vertices.
    assert.ok(j6.upsampled > 0, `${j6.upsampled}`);
    const r6p = run('match', a, off, '--out', join(tmp, 'm6p'), '--out-reverse', join(tmp, 'r6p'), '--max-vertices', '1000', '--no-upsample');
    assert.equal(r6p.status, 0, r6p.stderr);
    assert.equal(JSON.parse(r6p.stdout).components.target.upsampled, 0);
    const distinct = (m) => new Set(m).size;
    assert.ok(distinct(read(join(tmp, 'r6p'))) <= j6.vertices_matched);
    assert.ok(distinct(read(join(tmp, 'r6'))) > distinct(read(join(tmp, 'r6p'))), `${distinct(read(join(tmp, 'r6')))}`);
    assert.equal(read(join(tmp, 'm6')).length, read(join(tmp, 'm1')).length);
    assert.ok(read(join(tmp, 'm6')).every((t) => Number.isInteger(t) && t >= 0 && t < n));
    assert.equal(run('match', a, off, '--out', join(tmp, 'm7'), '--max-vertices', '50').status, 2);
    // A tetrahedron is too small to match: invalid input (exit 3), not bad usage.
    const tiny = join(tmp, 'tet.off');
    writeFileSync(tiny, 'OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n');
    const r5 = run('match', a, tiny, '--out', join(tmp, 'm5'));
    assert.equal(r5.status, 3);
    assert.equal(JSON.parse(r5.stderr.trim().split('\n').pop()).kind, 'invalid_mesh');
  } finally {
    rmSync(tmp, { recursive: true, force: true });
  }
});
