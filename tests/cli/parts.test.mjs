// The CLI contract of the part-based shape space (thesis §4.4): `meshmatch ensemble --parts`
// (reads MESH.parts next to each mesh; the files it writes, its summary, its errors) and
// `meshmatch synthesize` (an input's layout, a part swap, parameters, forbidden docks, bad files).
import assert from 'node:assert/strict';
import { spawnSync } from 'node:child_process';
import { existsSync, mkdtempSync, readdirSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { dirname, join, resolve } from 'node:path';
import { test } from 'node:test';
import { fileURLToPath } from 'node:url';
import { partAssembly } from '../shapes.mjs';

const root = resolve(dirname(fileURLToPath(import.meta.url)), '..', '..');
const bin = join(root, 'build', 'native', 'meshmatch');
const run = (...args) => spawnSync(bin, args, { encoding: 'utf8', timeout: 300_000 });
const lastError = (r) => JSON.parse(r.stderr.trim().split('\n').pop());

// Four assemblies: two with a leg at the bottom, two with a cap; each meshed its own way.
const params = [
  { rb: 1.0, Lb: 2.5, La: 2.0, Ll: 1.5, leg: true },
  { rb: 0.9, Lb: 2.2, La: 2.6, Ll: 1.2, leg: true },
  { rb: 1.1, Lb: 2.8, La: 1.7, leg: false },
  { rb: 0.85, Lb: 2.6, La: 2.2, leg: false },
];

function readOffCounts(text) {
  const [nv, nf] = text.split('\n')[1].split(/\s+/).map(Number);
  return { nv, nf };
}

test('meshmatch ensemble --parts and synthesize: outputs, layouts, swaps, errors', () => {
  const dir = mkdtempSync(join(tmpdir(), 'meshmatch-parts-'));
  try {
    const meshes = params.map((p, i) => {
      const a = partAssembly(p, 18 + 2 * i, 4 + (i % 2), 0.1 * i);
      const f = join(dir, `s${i}.off`);
      writeFileSync(f, a.off);
      writeFileSync(join(dir, `s${i}.parts`), a.parts);
      return f;
    });
    const out = join(dir, 'out');
    const ok = run('ensemble', ...meshes, '--parts', '--part-init', 'rigid', '--out', out, '--iterations', '6', '--boundary-rounds', '2');
    assert.equal(ok.status, 0, ok.stderr);
    const s = JSON.parse(ok.stdout);
    assert.equal(s.parts, true);
    assert.equal(s.shapes, 4);
    assert.equal(s.types, 4);
    assert.equal(s.docks, 3, 'body–arm, body–leg and body–cap');
    assert.deepEqual(s.relabeled, [0, 0, 0, 0]);
    assert.deepEqual(readdirSync(out).sort(), ['maps', 'model.glb', 'model.json', 'part_models', 'parts', 'parts_model.json', 'points']);
    assert.deepEqual(readdirSync(join(out, 'parts')).sort(), ['0.parts', '1.parts', '2.parts', '3.parts']);
    assert.deepEqual(readdirSync(join(out, 'part_models')).sort(), ['0.glb', '1.glb', '2.glb', '3.glb']);
    assert.deepEqual(readdirSync(dir).filter((f) => f.includes('partial')), [], 'no staging folder left');
    for (let i = 0; i < 4; ++i) {
      const lines = readFileSync(join(out, 'parts', `${i}.parts`), 'utf8').trim().split('\n');
      assert.equal(lines.length, readOffCounts(readFileSync(meshes[i], 'utf8')).nf);
      assert.ok(lines.every((l) => /^[0-3]$/.test(l)));
    }
    // maps from input 0 (a leg): its leg has no image on the cap inputs (−1), everything else does
    const n0 = readOffCounts(readFileSync(meshes[0], 'utf8')).nv;
    const labels0 = readFileSync(join(dir, 's0.parts'), 'utf8').trim().split('\n').map(Number);
    for (const j of [1, 2, 3]) {
      const map = readFileSync(join(out, 'maps', `${j}.txt`), 'utf8').trim().split('\n').map(Number);
      assert.equal(map.length, n0);
      const unmapped = map.filter((v) => v < 0).length;
      if (j === 1) assert.equal(unmapped, 0);
      else assert.ok(unmapped > 0 && unmapped < n0 / 2, `to input ${j}: ${unmapped} unmapped`);
    }
    assert.ok(labels0.includes(2));
    const model = JSON.parse(readFileSync(join(out, 'model.json'), 'utf8'));
    assert.equal(model.types.length, 4);
    const cap = model.types.find((t) => t.type === 3);
    assert.deepEqual(cap.shapes, [2, 3]);
    assert.equal(cap.source, 2);
    for (const t of model.types) {
      assert.equal(t.rigid_initialized.length, t.shapes.length);
      assert.equal(t.compactness.length, t.shapes.length - 1);
      assert.equal(t.initial.compactness.length, t.shapes.length - 1);
    }
    assert.equal(model.layouts.length, 4);
    assert.equal(model.layouts[0].parts.length, 3);

    // synthesize: an input's layout, then its leg swapped for the cap with the arm's first mode at +2σ
    const syn = (...args) => run('synthesize', out, ...args);
    const a = syn('--layout', 'input:1', '--out', join(dir, 'a.off'));
    assert.equal(a.status, 0, a.stderr);
    const ra = JSON.parse(a.stdout);
    assert.equal(ra.parts, 3);
    assert.equal(ra.t_junctions, 0, 'the three parts of input 0 share their seams');
    assert.ok(ra.welded > 0);
    assert.equal(readOffCounts(readFileSync(join(dir, 'a.off'), 'utf8')).nv, ra.vertices);
    const legPart = model.layouts[0].parts.findIndex((p) => p.type === 2);
    writeFileSync(join(dir, 'swap.json'), JSON.stringify({ input: 0, replace: [{ part: legPart, type: 3 }] }));
    const b = syn('--layout', join(dir, 'swap.json'), '--params', `${model.layouts[0].parts.findIndex((p) => p.type === 1)}:2`, '--out', join(dir, 'b.glb'));
    assert.equal(b.status, 0, b.stderr);
    const rb = JSON.parse(b.stdout);
    assert.ok(rb.t_junctions > 0, 'the cap comes from input 2: its seam lies on the body loop');
    assert.deepEqual(rb.layout.parts.map((p) => p.type).sort(), [0, 1, 3]);
    assert.equal(rb.blended_docks, 2, 'both seams blend toward their pair geometry');
    const nb = syn('--layout', join(dir, 'swap.json'), '--no-blend', '--out', join(dir, 'nb.off'));
    assert.equal(nb.status, 0, nb.stderr);
    assert.equal(JSON.parse(nb.stdout).blended_docks, 0);
    const glb = readFileSync(join(dir, 'b.glb'));
    assert.equal(glb.subarray(0, 4).toString(), 'glTF');
    // deterministic
    const b2 = syn('--layout', join(dir, 'swap.json'), '--params', `${model.layouts[0].parts.findIndex((p) => p.type === 1)}:2`, '--out', join(dir, 'b2.glb'));
    assert.deepEqual(readFileSync(join(dir, 'b2.glb')), glb);

    // synthesize errors: a dock never observed (the arm onto the leg), bad JSON, params out of range
    writeFileSync(join(dir, 'bad_dock.json'), JSON.stringify({ parts: [{ type: 1 }, { type: 2 }], docks: [{ a: 0, site_a: 0, b: 1, site_b: 0 }] }));
    writeFileSync(join(dir, 'bad.json'), '{"parts": [');
    const synCases = [
      [['--layout', join(dir, 'bad_dock.json'), '--out', join(dir, 'x.off')], 2, 'usage', /never docks/],
      [['--layout', join(dir, 'bad.json'), '--out', join(dir, 'x.off')], 3, 'parse', /not JSON/],
      [['--layout', 'input:9', '--out', join(dir, 'x.off')], 2, 'usage', /input:K/],
      [['--layout', 'input:0', '--params', '7:1', '--out', join(dir, 'x.off')], 2, 'usage', /params/],
      [['--layout', 'input:0', '--params', '0:1,2,3,4,5,6', '--out', join(dir, 'x.off')], 2, 'usage', /modes/],
      [['--layout', 'input:0'], 2, 'usage', /--out/],
    ];
    for (const [args, status, kind, re] of synCases) {
      const r = syn(...args);
      assert.equal(r.status, status, `${args.join(' ')}: ${r.stderr}`);
      const e = lastError(r);
      assert.equal(e.kind, kind, `${args.join(' ')}: ${JSON.stringify(e)}`);
      assert.match(e.error, re);
      assert.ok(!existsSync(join(dir, 'x.off')));
    }
    const noModel = run('synthesize', dir, '--layout', 'input:0', '--out', join(dir, 'x.off'));
    assert.equal(noModel.status, 3);
    assert.equal(lastError(noModel).kind, 'io');

    // ensemble --parts errors: a missing .parts (named), a wrong count, a type in two pieces,
    // --boundary-rounds without --parts; nothing written
    const none = join(dir, 'none');
    const m4 = join(dir, 's4.off');
    writeFileSync(m4, readFileSync(meshes[0]));
    const short = join(dir, 'short.off');
    writeFileSync(short, readFileSync(meshes[1]));
    writeFileSync(join(dir, 'short.parts'), '0\n1\n');
    const split = join(dir, 'split.off');
    writeFileSync(split, readFileSync(meshes[0]));
    const lab = readFileSync(join(dir, 's0.parts'), 'utf8').trim().split('\n');
    writeFileSync(join(dir, 'split.parts'), lab.map((l) => (l === '2' ? '1' : l)).join('\n') + '\n');
    const cases = [
      [[meshes[0], meshes[1], m4], 3, 'io', /input 2 .*s4\.off.*parts/],
      [[meshes[0], short, meshes[2]], 3, 'parse', /input 1 .*labels for a mesh of/],
      [[meshes[0], split, meshes[2]], 2, 'usage', /input 1: parts: type 1 is in separate pieces/],
    ];
    for (const [args, status, kind, re] of cases) {
      const r = run('ensemble', ...args, '--parts', '--part-init', 'rigid', '--out', none, '--iterations', '1');
      assert.equal(r.status, status, `${args.join(' ')}: ${r.stderr}`);
      const e = lastError(r);
      assert.equal(e.kind, kind);
      assert.match(e.error, re);
      assert.ok(!existsSync(none));
    }
    // landmarks: MESH.landmarks next to each mesh (the arm's tip: the last vertex; −1 for a second one input 3 lacks)
    meshes.forEach((f, i) => {
      const nv = readOffCounts(readFileSync(f, 'utf8')).nv;
      writeFileSync(f.replace(/\.off$/, '.landmarks'), `# arm tip, body vertex 30\n${nv - 1}\n${i === 3 ? -1 : 30}\n`);
    });
    const lm = run('ensemble', ...meshes, '--parts', '--landmarks', '--part-init', 'rigid', '--iterations', '2', '--boundary-rounds', '1', '--out', join(dir, 'lm'));
    assert.equal(lm.status, 0, lm.stderr);
    writeFileSync(join(dir, 's1.landmarks'), '5\n999999\n');
    const badLm = run('ensemble', ...meshes, '--parts', '--landmarks', '--part-init', 'rigid', '--iterations', '1', '--out', none);
    assert.equal(badLm.status, 3);
    assert.equal(lastError(badLm).kind, 'parse');
    assert.match(lastError(badLm).error, /input 1 .*s1\.landmarks' line 2 is not a vertex/);
    writeFileSync(join(dir, 's1.landmarks'), '5\n');
    const shortLm = run('ensemble', ...meshes, '--parts', '--landmarks', '--part-init', 'rigid', '--iterations', '1', '--out', none);
    assert.equal(shortLm.status, 2);
    assert.match(lastError(shortLm).error, /landmarks: input 1 has 1 landmarks, input 0 has 2/);
    assert.ok(!existsSync(none));
    const noParts = run('ensemble', ...meshes.slice(0, 3), '--boundary-rounds', '2', '--out', none);
    assert.equal(noParts.status, 2);
    assert.match(lastError(noParts).error, /need --parts/);

    // the matcher initialization runs too (three inputs, quick settings)
    // (by default with the ring: the hub's two matches and the one between inputs 1 and 2, the
    // maps synchronized in two rounds; --sync-neighbours 0: the hub's matches only)
    const m = run('ensemble', ...meshes.slice(0, 3), '--parts', '--out', join(dir, 'm'), '--iterations', '2', '--one-feature-set', '--no-refine');
    assert.equal(m.status, 0, m.stderr);
    const ms = JSON.parse(m.stdout);
    assert.equal(ms.types, 4);
    assert.equal(ms.matches, 3);
    assert.equal(ms.synchronization.length, 2);
    assert.ok(ms.synchronization.every((f) => f >= 0 && f <= 1), JSON.stringify(ms.synchronization));
    const mj = JSON.parse(readFileSync(join(dir, 'm', 'model.json'), 'utf8'));
    assert.equal(mj.matches, 3);
    const h = run('ensemble', ...meshes.slice(0, 3), '--parts', '--sync-neighbours', '0', '--out', join(dir, 'h'), '--iterations', '2', '--one-feature-set', '--no-refine');
    assert.equal(h.status, 0, h.stderr);
    const hs = JSON.parse(h.stdout);
    assert.equal(hs.matches, 2);
    assert.deepEqual(hs.synchronization, []);
    const auto = run('ensemble', ...meshes.slice(0, 3), '--parts', '--hub', 'auto', '--out', none);
    assert.equal(auto.status, 2);
    assert.match(lastError(auto).error, /--hub auto is not available with --parts/);
  } finally {
    rmSync(dir, { recursive: true, force: true });
  }
});
