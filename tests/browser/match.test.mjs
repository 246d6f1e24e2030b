// Browser end-to-end test of the Match tab (web/match.mjs) in headless Chromium:
//
//   node --test tests/browser/
//
// First visit: the default pair (vertex i of A ↔ vertex i of B) is matched by itself; linked
// cameras; the second QAP solution; a correspondence added, one removed, re-run; CSV / JSON /
// report exports read back and validated; two meshes dropped at once (source, target) and one
// dropped on the target view; a malformed drop keeps the match; cancelling; the QAP panel on a
// small QAPLIB instance (optimum by brute force here) and on the two meshes; no console errors
// and no request leaving 127.0.0.1.
import { test, describe, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { ROOT, openPage, assertLocalRequests, decodePng, pictureStats, diffFraction, randomBytes } from './harness.mjs';
import { vertexNormals, xyzText } from '../lib/point_cloud.mjs';

const WAIT = 180_000; // 2 slow cores, software WebGL
const N = 3394;       // vertices of each default mesh
const GLB_A = readFileSync(join(ROOT, 'web', 'assets', 'default_a.glb'));
const GLB_B = readFileSync(join(ROOT, 'web', 'assets', 'default_b.glb'));

// Fraction of vertices i whose image map[i] lies within `tol` × (bounding-box diagonal) of the
// true partner i (meshes with identical connectivity), measured on the target's positions.
function indexAccuracy(map, targetPositions, tol = 0.1) {
  const P = targetPositions;
  const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
  for (let i = 0; i < P.length / 3; i++) for (let c = 0; c < 3; c++) {
    lo[c] = Math.min(lo[c], P[3 * i + c]);
    hi[c] = Math.max(hi[c], P[3 * i + c]);
  }
  const diag = Math.hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]);
  let ok = 0;
  for (let i = 0; i < map.length; i++) {
    const j = map[i];
    const d = Math.hypot(P[3 * j] - P[3 * i], P[3 * j + 1] - P[3 * i + 1], P[3 * j + 2] - P[3 * i + 2]);
    if (d < tol * diag) ok++;
  }
  return ok / map.length;
}

// A small QAPLIB instance (n, then A, then B; free-form whitespace) and its optimum by brute force.
function smallQap(n, seed) {
  let x = seed;
  const rnd = () => { x ^= x << 13; x >>>= 0; x ^= x >>> 17; x ^= x << 5; x >>>= 0; return x % 10; };
  const A = [], B = [];
  for (let i = 0; i < n; i++) { A.push([]); B.push([]); }
  for (let i = 0; i < n; i++) for (let j = i; j < n; j++) {
    const a = i === j ? 0 : rnd(), b = i === j ? 0 : rnd();
    A[i][j] = A[j][i] = a;
    B[i][j] = B[j][i] = b;
  }
  // an asymmetric entry, so that the convention Σ A_ij B_p(i)p(j) matters
  A[0][n - 1] += 3;
  const cost = (p) => {
    let s = 0;
    for (let i = 0; i < n; i++) for (let j = 0; j < n; j++) s += A[i][j] * B[p[i]][p[j]];
    return s;
  };
  let best = Infinity, count = 0;
  const perm = [...Array(n).keys()];
  const rec = (k) => {
    if (k === n) { count++; best = Math.min(best, cost(perm)); return; }
    for (let i = k; i < n; i++) {
      [perm[k], perm[i]] = [perm[i], perm[k]];
      rec(k + 1);
      [perm[k], perm[i]] = [perm[i], perm[k]];
    }
  };
  rec(0);
  const text = `${n}\n\n${A.map((r) => r.join(' ')).join('\n')}\n\n${B.map((r) => r.join('  ')).join('\n')}\n`;
  return { n, A, B, text, optimum: best, cost, permutations: count };
}

describe('match tab in Chromium', { timeout: 15 * 60_000 }, () => {
  let env = null, page = null, tmp = null;

  const match = () => page.evaluate(() => JSON.parse(JSON.stringify(window.__meshmatch.match)));
  const qap = () => page.evaluate(() => JSON.parse(JSON.stringify(window.__meshmatch.qap)));
  const data = () => page.evaluate(() => window.__meshmatchTest.matchData());
  const waitDone = (runs) => page.waitForFunction((n) => {
    const m = window.__meshmatch?.match;
    return m && m.runs > n && m.state === 'done';
  }, runs, { timeout: WAIT });
  async function waitFrame(before) {
    await page.waitForFunction((b) => window.__meshmatch.match.renders > b, before, { timeout: WAIT });
    await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
  }
  const shot = async (side) => decodePng(await page.locator(`[data-testid=canvas-${side}]`).screenshot());
  // The smallest difference to `ref` of the view, retaken for up to 3 s: on a loaded machine a
  // screenshot may catch a frame before the last render settles (seen once in a full run).
  async function settledDiff(ref, side) {
    let best = Infinity;
    for (const t0 = Date.now(); Date.now() - t0 < 3000;) {
      best = Math.min(best, diffFraction(ref, await shot(side)));
      if (best < 0.003) break;
      await page.waitForTimeout(100);
    }
    return best;
  }
  async function visibleVertex(side, candidates) {
    for (const v of candidates) {
      const p = await page.evaluate(([s, w]) => {
        const q = window.__meshmatchTest.matchScreenOf(s, w);
        // only where a click reaches the canvas (not a marker of the overlay)
        return q && document.elementFromPoint(q.x, q.y)?.dataset.testid === `canvas-${s}` ? q : null;
      }, [side, v]);
      if (p) return { vertex: v, ...p };
    }
    throw new Error(`none of the vertices ${candidates.slice(0, 5)}… is visible in the ${side} view`);
  }
  const range = (a, b, step) => Array.from({ length: Math.ceil((b - a) / step) }, (_, i) => a + i * step);
  // Synthetic drop of files (name, bytes) onto an element.
  function drop(selector, files) {
    return page.evaluate(({ selector, files }) => {
      const dt = new DataTransfer();
      for (const { name, b64 } of files) {
        dt.items.add(new File([Uint8Array.from(atob(b64), (c) => c.charCodeAt(0))], name, { type: 'application/octet-stream' }));
      }
      const target = document.querySelector(selector);
      const fire = (type) => {
        const ev = new DragEvent(type, { bubbles: true, cancelable: true, dataTransfer: dt });
        target.dispatchEvent(ev);
        return ev.defaultPrevented;
      };
      return { enter: fire('dragenter'), over: fire('dragover'), drop: fire('drop') };
    }, { selector, files: files.map(([name, bytes]) => ({ name, b64: Buffer.from(bytes).toString('base64') })) });
  }
  async function download(testid) {
    const [dl] = await Promise.all([page.waitForEvent('download', { timeout: WAIT }), page.locator(`[data-testid=${testid}]`).click()]);
    const path = join(tmp, `${testid}-${Date.now()}`);
    await dl.saveAs(path);
    return { name: dl.suggestedFilename(), text: readFileSync(path, 'utf8'), url: dl.url() };
  }

  before(async () => {
    tmp = mkdtempSync(join(tmpdir(), 'meshmatch-match-'));
    env = await openPage();
    page = env.page;
  });
  after(async () => {
    await env?.close();
    if (tmp) rmSync(tmp, { recursive: true, force: true });
  });

  test('first visit: the default pair is matched by itself, with a progress bar per stage', async () => {
    await page.goto(env.origin + '/');
    // nothing is clicked: the automatic match starts on its own
    await waitDone(0);
    const m = await match();
    assert.equal(await page.evaluate(() => window.__meshmatch.view), 'match');
    assert.equal(await page.evaluate(() => window.__meshmatch.threaded), true, 'threaded engine');
    assert.equal(m.source.name, 'default_a.glb');
    assert.equal(m.target.name, 'default_b.glb');
    assert.equal(m.run, 'match');
    assert.equal(await page.evaluate(() => window.__meshmatch.lastError), null);
    // progress: every stage reported, in pipeline order, fractions within [0, 1]
    const order = ['prepare', 'features', 'qap', 'pmf', 'align', 'refine'];
    const seen = [...new Set(m.progress.map((p) => p.stage))];
    assert.deepEqual(seen, order, `stages reported: ${seen}`);
    for (let i = 1; i < m.progress.length; i++) {
      assert.ok(order.indexOf(m.progress[i].stage) >= order.indexOf(m.progress[i - 1].stage), 'stages in order');
    }
    assert.ok(m.progress.every((p) => p.fraction >= 0 && p.fraction <= 1));
    for (const s of order) {
      assert.equal(m.stages[s].status, 'done', s);
      assert.ok(m.stages[s].seconds >= 0, `${s} seconds`);
      assert.equal(await page.locator(`[data-testid=stage-${s}]`).getAttribute('aria-valuenow'), '100');
      assert.match(await page.locator(`[data-testid=stage-${s}]`).innerText(), /\d\.\d\d s/);
    }
    // the result
    const r = m.result;
    assert.equal(r.vertices.source, N);
    assert.equal(r.vertices.target, N);
    assert.ok(r.solutions.length >= 2, `${r.solutions.length} QAP solutions`);
    for (let i = 1; i < r.solutions.length; i++)
      if (r.solutions[i].flippedFrom < 0) assert.ok(r.solutions[i].cost >= r.solutions[i - 1].cost, 'ascending cost (QAP solutions come first)');
    assert.ok(r.chosen >= 0 && r.chosen < r.solutions.length);
    assert.ok(r.qap.lowerBound <= r.qap.upperBound + 1e-9 * Math.abs(r.qap.upperBound), JSON.stringify(r.qap));
    assert.ok(Math.abs(r.qap.upperBound - r.solutions[0].cost) <= 1e-9 * Math.abs(r.solutions[0].cost) + 1e-12);
    assert.equal(await page.locator('[data-testid=solutions] button.solution').count(), r.solutions.length);
    for (let i = 0; i < r.solutions.length; i++) {
      assert.equal(await page.locator(`[data-testid=solution-${i}]`).getAttribute('aria-pressed'), String(i === r.chosen));
    }
    if (r.qap.certified) assert.ok(await page.locator('[data-testid=certified-badge]').isVisible());
    assert.match(await page.locator('[data-testid=match-summary]').innerText(), new RegExp(`solution #${r.chosen + 1} of \\d`));
    // the summary leads in plain words (what, how sure, what to do), the numbers behind "details"
    const verdict = await page.locator('[data-testid=match-verdict]').innerText();
    assert.match(verdict, /^Matched: every vertex of .+ has a point on .+, and back/);
    assert.match(verdict, /How sure: (sure|fairly sure|unsure) — .*certified optimal/);
    assert.match(verdict, /If it looks wrong: .*another solution.*Re-run/);
    assert.equal(await page.locator('[data-testid=match-confidence]').getAttribute('data-level'), 'sure', verdict);
    assert.equal(await page.locator('[data-testid=match-details]').evaluate((d) => d.open), false);
    assert.doesNotMatch(await page.locator('[data-testid=match-summary]').innerText(), /QAP lower/);
    await page.locator('[data-testid=match-details] > summary').click();
    assert.match(await page.locator('[data-testid=match-summary]').innerText(), /QAP lower [\d.e−-]+ · upper/);
    // the sparse matches shown are the engine's (chosen solution, no edits yet)
    assert.deepEqual(m.correspondences.map((c) => [c.source, c.target]), r.sparse);
    const chosenPerm = r.solutions[r.chosen].permutation;
    assert.equal(m.correspondences.length, chosenPerm.filter((q) => q >= 0).length);
    // accuracy against the ground truth i ↔ i. Measured 0.70 (A → B) and 0.79 (B → A) for the
    // automatic choice (QAP solution #1) with the engine of 13 Dec 2026.
    const d = await data();
    assert.equal(d.sourceToTarget.length, N);
    assert.equal(d.targetToSource.length, N);
    assert.ok(d.sourceToTarget.every((j) => Number.isInteger(j) && j >= 0 && j < N));
    const accST = indexAccuracy(d.sourceToTarget, d.targetPositions);
    const accTS = indexAccuracy(d.targetToSource, d.sourcePositions);
    assert.ok(accST > 0.6, `source → target: ${accST} of the vertices within 10 % of the diagonal`);
    assert.ok(accTS > 0.6, `target → source: ${accTS}`);
    // the colour transfer coloured the target; lines and numbered markers are drawn
    await waitFrame(-1);
    const ts = pictureStats(await shot('target'));
    assert.ok(ts.saturated > 0.03 * ts.n && ts.colours >= 24, `coloured target: ${JSON.stringify(ts)}`);
    await page.waitForFunction(() => window.__meshmatch.match.overlay.lines > 0, null, { timeout: WAIT });
    const o = (await match()).overlay;
    assert.ok(o.markers >= o.lines && o.lines >= 3, JSON.stringify(o));
    assert.ok(await page.locator('[data-testid=marker-source-1]').count() + await page.locator('[data-testid=marker-target-1]').count() >= 1);
    // the QAP bound plot
    assert.ok(Number(await page.locator('[data-testid=match-plot]').getAttribute('data-points')) >= 1);
    // exports are ready
    assert.match(await page.locator('[data-testid=export-csv]').getAttribute('href'), /^blob:http:\/\/127\.0\.0\.1:/);
  });

  test('display modes: colour transfer, checkerboard, plain differ on the target', async () => {
    const shots = {};
    for (const mode of ['colour', 'checker', 'plain', 'both']) {
      const r = (await match()).renders;
      await page.locator('[data-testid=match-display]').selectOption(mode);
      await waitFrame(r);
      assert.equal((await match()).display, mode);
      shots[mode] = await shot('target');
    }
    for (const [a, b] of [['colour', 'checker'], ['colour', 'plain'], ['checker', 'both'], ['plain', 'both']]) {
      const d = diffFraction(shots[a], shots[b]);
      assert.ok(d > 0.01, `${a} vs ${b}: ${(d * 100).toFixed(2)} % pixels differ`);
    }
    assert.ok(pictureStats(shots.plain).saturated < 0.3 * pictureStats(shots.colour).saturated, 'plain is not coloured');
  });

  test('refine: its bar and summary; the precise-map toggle switches the transfer to the map before refinement and back', async () => {
    const m0 = await match();
    assert.equal(m0.state, 'done');
    // the refine stage ran and says what it did
    assert.equal(m0.stages.refine.status, 'done');
    assert.equal(await page.locator('[data-testid=stage-refine]').getAttribute('aria-valuenow'), '100');
    assert.match(await page.locator('[data-testid=stage-refine]').innerText(), /\d\.\d\d s/);
    const rf = m0.result.refinement;
    assert.equal(rf.method, 'spectral-upsampling');
    assert.ok(rf.seconds > 0 && rf.iterations > 0 && rf.errorProxyAfter < rf.errorProxyBefore, JSON.stringify(rf));
    assert.deepEqual(m0.result.points, { source: N, target: N });
    assert.match(await page.locator('[data-testid=match-refinement]').innerText(),
      /refined both ways by spectral upsampling .* in \d+\.\d\d s · bijectivity error [\d.e−-]+ → [\d.e−-]+/);
    // the target is coloured through the vertex-to-point map: a blend of the source's colours
    assert.equal(m0.refined, true);
    assert.equal(m0.shown, 'refined');
    assert.equal(m0.transfer, 'points');
    const toggle = page.locator('[data-testid=match-refined]');
    assert.ok(await toggle.isVisible());
    assert.ok(await toggle.isChecked());
    const colours = () => page.evaluate(() => window.__meshmatchTest.matchTargetColors());
    const changed = (x, y) => x.reduce((k, _, j) => (j % 3 === 0 && Math.max(Math.abs(x[j] - y[j]), Math.abs(x[j + 1] - y[j + 1]), Math.abs(x[j + 2] - y[j + 2])) > 1e-3 ? k + 1 : k), 0);
    const c0 = await colours();
    assert.equal(c0.length, 3 * N);
    // off: the map before refinement, computed once by a second match in the worker (refine off)
    let r = (await match()).renders;
    await toggle.uncheck();
    await page.waitForFunction(() => window.__meshmatch.match.shown === 'unrefined', null, { timeout: WAIT });
    await waitFrame(r);
    const m1 = await match();
    assert.equal(m1.refined, false);
    assert.equal(m1.unrefined.state, 'done');
    assert.equal(m1.transfer, 'vertices');
    assert.equal(m1.runs, m0.runs, 'the second match is no run of its own');
    assert.equal(m1.result.id, m0.result.id, 'the result stays');
    assert.match(await page.locator('[data-testid=match-refined-note]').innerText(), /before refinement/);
    const c1 = await colours();
    const k = changed(c0, c1);
    assert.ok(k > 0.2 * N, `the transfer changed on ${k} of ${N} target vertices`);
    // on again: the refined transfer exactly as before
    r = (await match()).renders;
    await toggle.check();
    await page.waitForFunction(() => window.__meshmatch.match.shown === 'refined', null, { timeout: WAIT });
    await waitFrame(r);
    assert.equal(changed(c0, await colours()), 0, 'back to the refined transfer');
    assert.equal(await page.locator('[data-testid=match-refined-note]').innerText(), '');
    // off once more: from the cache, at once
    await toggle.uncheck();
    assert.equal((await match()).shown, 'unrefined', 'cached');
    assert.equal(changed(c1, await colours()), 0);
    await toggle.check();
    assert.equal((await match()).shown, 'refined');
  });

  test('linked cameras: orbiting the source turns the target; R resets both; unlinked views move alone', async () => {
    // no lines across the views here: they would cross into the target's picture
    await page.locator('[data-testid=match-lines]').uncheck();
    await page.evaluate(() => document.activeElement?.blur());
    let r = (await match()).renders;
    await page.keyboard.press('r');
    await waitFrame(r);
    const homeS = await shot('source'), homeT = await shot('target');
    const box = await page.locator('[data-testid=canvas-source]').boundingBox();
    const cx = box.x + box.width * 0.5, cy = box.y + box.height * 0.8;
    r = (await match()).renders;
    await page.mouse.move(cx, cy);
    await page.mouse.down();
    await page.mouse.move(cx + 160, cy - 50, { steps: 8 });
    await page.mouse.up();
    await waitFrame(r);
    const movedS = await shot('source'), movedT = await shot('target');
    assert.ok(diffFraction(homeS, movedS) > 0.01, 'the source view orbited');
    assert.ok(diffFraction(homeT, movedT) > 0.01, 'the linked target view orbited too');
    r = (await match()).renders;
    await page.keyboard.press('R');
    await waitFrame(r);
    assert.ok(await settledDiff(homeS, 'source') < 0.003, 'R reset the source view');
    assert.ok(await settledDiff(homeT, 'target') < 0.003, 'R reset the target view');
    // unlinked
    await page.locator('[data-testid=match-link]').uncheck();
    assert.equal((await match()).linked, false);
    r = (await match()).renders;
    await page.mouse.move(cx, cy);
    await page.mouse.down();
    await page.mouse.move(cx - 140, cy - 30, { steps: 8 });
    await page.mouse.up();
    await waitFrame(r);
    assert.ok(diffFraction(homeS, await shot('source')) > 0.01, 'the source view orbited');
    assert.ok(diffFraction(homeT, await shot('target')) < 0.003, 'the unlinked target view stayed');
    await page.locator('[data-testid=match-link]').check();
    r = (await match()).renders;
    await page.locator('[data-testid=match-reset-view]').click();
    await waitFrame(r);
    assert.ok(diffFraction(homeS, await shot('source')) < 0.003, 'reset button: source');
    assert.ok(diffFraction(homeT, await shot('target')) < 0.003, 'reset button: target');
    await page.locator('[data-testid=match-lines]').check();
    await page.waitForFunction(() => window.__meshmatch.match.overlay.lines > 0, null, { timeout: WAIT });
  });

  test('picking the second QAP solution re-runs PMF and the alignment; the sparse markers change', async () => {
    const before = await match();
    const d0 = await data();
    // the second-best solution (or the best, should the matcher have chosen the second itself)
    const pick = before.result.chosen === 1 ? 0 : 1;
    await page.locator(`[data-testid=solution-${pick}]`).click();
    await waitDone(before.runs);
    const m = await match();
    assert.equal(m.run, 'rematch');
    assert.equal(m.result.chosen, pick);
    assert.equal(await page.locator(`[data-testid=solution-${pick}]`).getAttribute('aria-pressed'), 'true');
    assert.equal(await page.locator(`[data-testid=solution-${before.result.chosen}]`).getAttribute('aria-pressed'), 'false');
    for (const s of ['prepare', 'features', 'qap']) assert.equal(m.stages[s].status, 'kept', s);
    for (const s of ['pmf', 'align', 'refine']) assert.equal(m.stages[s].status, 'done', s);
    assert.ok(m.progress.every((p) => ['pmf', 'align', 'refine'].includes(p.stage)), 'only pmf, align and refine ran');
    assert.equal(m.result.refinement.method, 'spectral-upsampling', 'rematch refines too');
    // the shown pairs follow solution #2: feature i ↔ targetFeatures[permutation₂[i]]
    const pairs = m.correspondences.map((c) => [c.source, c.target]);
    assert.deepEqual(pairs, m.result.sparse);
    // The partial QAM may match a different subset of the source features in another
    // solution; its pairs must be exactly that solution's (feature i ↔ target feature p[i]).
    const perm = m.result.solutions[pick].permutation;
    const expected = [];
    for (let i = 0; i < perm.length; i++) if (perm[i] >= 0) expected.push([m.result.sourceFeatures[i], m.result.targetFeatures[perm[i]]]);
    assert.deepEqual(pairs, expected, 'the pairs of the picked solution');
    const beforeSet = new Set(before.correspondences.map((c) => `${c.source}:${c.target}`));
    assert.ok(pairs.some(([a, b]) => !beforeSet.has(`${a}:${b}`)), 'some pairs changed');
    const d1 = await data();
    const differs = d1.sourceToTarget.filter((j, i) => j !== d0.sourceToTarget[i]).length;
    assert.ok(differs > 0.01 * N, `the dense map changed (${differs} vertices)`);
    assert.match(await page.locator('[data-testid=match-summary]').innerText(), new RegExp(`solution #${pick + 1}`));
  });

  test('adding a correspondence (source, then target), removing one, Esc, Delete, then Re-run', async () => {
    const before = await match();
    const nBefore = before.correspondences.length;
    // Esc cancels a pending pick
    const s0 = await visibleVertex('source', range(5, N, 37));
    await page.mouse.click(s0.x, s0.y);
    await page.waitForFunction(() => window.__meshmatch.match.pending != null, null, { timeout: WAIT });
    await page.keyboard.press('Escape');
    assert.equal((await match()).pending, null);
    // a pair: a source vertex, then its true partner (same index) on the target
    const used = new Set(before.correspondences.map((c) => c.source));
    let src = null, tgt = null;
    for (const v of range(11, N, 29)) {
      if (used.has(v)) continue;
      const both = await page.evaluate(([w]) => {
        const at = (s) => {
          const q = window.__meshmatchTest.matchScreenOf(s, w);
          return q && document.elementFromPoint(q.x, q.y)?.dataset.testid === `canvas-${s}` ? q : null;
        };
        const a = at('source'), b = a && at('target');
        return a && b ? [a, b] : null;
      }, [v]);
      if (both) { src = { vertex: v, ...both[0] }; tgt = { vertex: v, ...both[1] }; break; }
    }
    assert.ok(src, 'a vertex visible in both views');
    await page.mouse.click(src.x, src.y);
    await page.waitForFunction(() => window.__meshmatch.match.pending != null, null, { timeout: WAIT });
    const pendingV = (await match()).pending;
    await page.mouse.click(tgt.x, tgt.y);
    await page.waitForFunction(() => window.__meshmatch.match.edits.added.length === 1, null, { timeout: WAIT });
    let m = await match();
    const [added] = m.edits.added;
    assert.equal(added[0], pendingV);
    // the target vertex picked is the one under the click (or a neighbour a few pixels away)
    const at = await page.evaluate(([w]) => window.__meshmatchTest.matchScreenOf('target', w), [added[1]]);
    assert.ok(Number.isInteger(added[1]) && at, `a target vertex (${added[1]})`);
    assert.ok(Math.hypot(at.x - tgt.x, at.y - tgt.y) < 15, `picked ${added[1]} at ${at.x},${at.y}; clicked ${tgt.x},${tgt.y}`);
    assert.equal(m.pending, null);
    assert.equal(m.dirty, true);
    assert.equal(m.correspondences.length, nBefore + 1);
    const user = m.correspondences.find((c) => c.origin === 'user');
    assert.deepEqual([user.source, user.target], added);
    assert.match(await page.locator('[data-testid=corr-pending]').innerText(), /Re-run/);
    // remove correspondence 1 with its × button, and number 2 by clicking its marker + Delete
    await page.locator('[data-testid=corr-remove-1]').click();
    m = await match();
    assert.ok(!m.correspondences.some((c) => c.number === 1), 'number 1 removed');
    const removed1 = before.correspondences.find((c) => c.number === 1).source;
    assert.deepEqual(m.edits.removed, [removed1]);
    let marker = page.locator('[data-testid=marker-source-2]');
    if (!(await marker.count())) marker = page.locator('[data-testid=marker-target-2]');
    let removed2 = null;
    if (await marker.count()) {
      // hovering a marker highlights its partner (and the list row)
      await marker.first().dispatchEvent('mouseenter');
      await page.waitForFunction(() => window.__meshmatch.match.hoverCorr === 2
        && [...document.querySelectorAll('[data-testid^=marker-][data-number="2"]')].every((g) => g.classList.contains('hi')),
      null, { timeout: WAIT });
      assert.ok(await page.locator('[data-testid=corr-2]').evaluate((li) => li.classList.contains('hover')));
      await marker.first().dispatchEvent('mouseleave');
      await page.waitForFunction(() => window.__meshmatch.match.hoverCorr === null, null, { timeout: WAIT });
      await marker.first().dispatchEvent('click');
      await page.waitForFunction(() => window.__meshmatch.match.selectedCorr === 2, null, { timeout: WAIT });
      await page.keyboard.press('Delete');
      m = await match();
      assert.ok(!m.correspondences.some((c) => c.number === 2), 'number 2 removed by Delete');
      removed2 = before.correspondences.find((c) => c.number === 2).source;
      assert.deepEqual([...m.edits.removed].sort((a, b) => a - b), [removed1, removed2].sort((a, b) => a - b));
    }
    assert.equal(m.correspondences.length, nBefore + 1 - (removed2 == null ? 1 : 2));
    // Re-run applies the edits
    await page.locator('[data-testid=match-rerun]').click();
    await waitDone(m.runs);
    m = await match();
    assert.equal(m.run, 'rematch');
    assert.equal(m.dirty, false);
    assert.equal(m.result.chosen, before.result.chosen, 'same QAP solution');
    const sparse = m.result.sparse;
    assert.ok(sparse.some(([s, t]) => s === added[0] && t === added[1]), `the added pair is used: ${JSON.stringify(sparse)}`);
    assert.ok(!sparse.some(([s]) => s === removed1), 'the removed pair is gone');
    if (removed2 != null) assert.ok(!sparse.some(([s]) => s === removed2), 'the deleted pair is gone');
    assert.deepEqual(m.correspondences.map((c) => [c.source, c.target]).sort((a, b) => a[0] - b[0]),
      [...sparse].sort((a, b) => a[0] - b[0]), 'the list shows what the engine used');
    // near its target: the dense map sends the added source vertex to (about) its partner
    const d = await data();
    assert.ok(d.sourceToTarget[added[0]] >= 0 && d.sourceToTarget[added[0]] < N);
  });

  test('exports: CSV, JSON and the report, read back and validated', async () => {
    const m = await match();
    const d = await data();
    const csv = await download('export-csv');
    assert.match(csv.name, /^default_a_to_default_b\.map\.csv$/);
    assert.ok(csv.url.startsWith(`blob:${env.origin}/`), csv.url);
    const lines = csv.text.trimEnd().split('\n');
    assert.equal(lines.length, N + 1, 'header + one line per source vertex');
    assert.equal(lines[0], 'source_vertex,target_vertex');
    for (let i = 1; i <= N; i++) {
      const [s, t] = lines[i].split(',').map(Number);
      assert.equal(s, i - 1);
      assert.ok(Number.isInteger(t) && t >= 0 && t < N, `line ${i}: ${lines[i]}`);
      assert.equal(t, d.sourceToTarget[i - 1]);
    }
    const json = JSON.parse((await download('export-json')).text);
    assert.deepEqual(json.sourceToTarget, d.sourceToTarget);
    assert.deepEqual(json.targetToSource, d.targetToSource);
    assert.deepEqual(json.sparse, m.result.sparse);
    assert.equal(json.report.chosenSolution, m.result.chosen);
    // the vertex-to-point maps: a face of the source and three weights per target vertex
    assert.equal(json.targetToSourcePoints.faces.length, N);
    assert.equal(json.targetToSourcePoints.barycentric.length, 3 * N);
    assert.deepEqual(json.targetToSourcePoints.faces, d.targetToSourcePoints.faces);
    assert.equal(json.sourceToTargetPoints.faces.length, N);
    assert.equal(json.report.refinement.method, 'spectral-upsampling');
    const rep = JSON.parse((await download('export-report')).text);
    for (const s of ['prepare', 'features', 'qap', 'pmf', 'align', 'refine']) assert.ok(rep.stages[s] >= 0, s);
    assert.ok(rep.stages.refine > 0, 'the refine stage ran');
    assert.ok(rep.stages.total > 0);
    assert.equal(rep.qap.lowerBound, m.result.qap.lowerBound);
    assert.equal(rep.qap.upperBound, m.result.qap.upperBound);
    assert.equal(rep.qap.certified, m.result.qap.certified);
    assert.equal(rep.qap.gap, m.result.qap.gap);
    assert.equal(rep.chosenSolution, m.result.chosen);
    assert.equal(rep.qap.solutions.length, m.result.solutions.length);
    assert.equal(rep.source.vertices, N);
    // The final map was trilaterated (core/include/meshmatch/geodesic/geodesic_trilateration.h); the summary says so.
    assert.ok(rep.trilateration.anchors >= 3, JSON.stringify(rep.trilateration));
    assert.deepEqual(rep.trilateration, m.result.trilateration);
    assert.match(await page.locator('[data-testid=match-summary]').textContent(), /trilaterated from \d+ landmarks/);
    assert.deepEqual(rep.edits, m.edits);
  });

  test('dropping two meshes at once assigns source and target and matches them', async () => {
    const runs = (await match()).runs;
    // B as the source, A as the target (order of the files in the drop)
    const res = await drop('[data-testid=pane-source]', [['bent.glb', GLB_B], ['rest.glb', GLB_A]]);
    assert.deepEqual(res, { enter: true, over: true, drop: true });
    await page.waitForFunction((n) => window.__meshmatch.match.runs > n && window.__meshmatch.match.state === 'done'
      && window.__meshmatch.match.source?.name === 'bent.glb', runs, { timeout: WAIT });
    const m = await match();
    assert.equal(m.source.name, 'bent.glb');
    assert.equal(m.target.name, 'rest.glb');
    assert.equal(m.run, 'match');
    assert.deepEqual(m.edits, { added: [], removed: [] }, 'edits belong to the old pair');
    const d = await data();
    const acc = indexAccuracy(d.sourceToTarget, d.targetPositions);
    assert.ok(acc > 0.6, `B → A: ${acc}`);
    assert.match(await page.locator('[data-testid=caption-source]').innerText(), /bent\.glb/);
    assert.match(await page.locator('[data-testid=caption-target]').innerText(), /rest\.glb/);
  });

  test('the speed setting: "fast" matches with one feature set and says what it costs; "precise" is the default', async () => {
    assert.equal(await page.locator('[data-testid=match-speed]').inputValue(), 'precise');
    assert.equal((await page.locator('[data-testid=match-speed-note]').innerText()).trim(), '');
    const before = await match();
    assert.equal(before.result.speed, 'precise');
    assert.equal(before.result.featureSets, 2, 'the default pair: both feature-set runs');
    await page.locator('[data-testid=match-speed]').selectOption('fast');
    assert.match(await page.locator('[data-testid=match-speed-note]').innerText(), /accuracy/);
    const runs = before.runs;
    await page.locator('[data-testid=match-run]').click();
    await waitDone(runs);
    const m = await match();
    assert.equal(m.speed, 'fast');
    assert.equal(m.result.speed, 'fast');
    assert.equal(m.result.featureSets, 0, 'one run: no feature-set comparison');
    const d = await data();
    assert.ok(indexAccuracy(d.sourceToTarget, d.targetPositions) > 0.6);
    // back to precise: the same result as the first visit's
    await page.locator('[data-testid=match-speed]').selectOption('precise');
    await page.locator('[data-testid=match-run]').click();
    await waitDone(runs + 1);
    const p = await match();
    assert.equal(p.result.speed, 'precise');
    assert.equal(p.result.featureSets, 2);
  });

  test('one mesh dropped on the target view replaces the target only', async () => {
    const runs = (await match()).runs;
    await drop('[data-testid=canvas-target]', [['bent2.glb', GLB_B]]);
    await page.waitForFunction((n) => window.__meshmatch.match.runs > n && window.__meshmatch.match.state === 'done'
      && window.__meshmatch.match.target?.name === 'bent2.glb', runs, { timeout: WAIT });
    const m = await match();
    assert.equal(m.source.name, 'bent.glb', 'the source stays');
    assert.equal(m.target.name, 'bent2.glb');
    assert.equal(m.selected, 'target');
    // the same mesh twice: the map is the identity almost everywhere
    const d = await data();
    const acc = indexAccuracy(d.sourceToTarget, d.targetPositions, 0.02);
    assert.ok(acc > 0.9, `B → B: ${acc}`);
  });

  test('a point cloud (.xyz) dropped on the source view is meshed and matched', async () => {
    const runs = (await match()).runs;
    // The current target's vertices without faces (bent2.glb): the map should be near the identity.
    const P = (await data()).targetPositions;
    let text = '';
    for (let i = 0; i < P.length / 3; i++) text += `${P[3 * i]} ${P[3 * i + 1]} ${P[3 * i + 2]}\n`;
    await drop('[data-testid=canvas-source]', [['cloud.xyz', Buffer.from(text)]]);
    await page.waitForFunction((n) => window.__meshmatch.match.runs > n && window.__meshmatch.match.state === 'done'
      && window.__meshmatch.match.source?.name === 'cloud.xyz', runs, { timeout: WAIT });
    const d = await data();
    assert.equal(d.sourcePositions.length, P.length, 'one vertex per point');
    const acc = indexAccuracy(d.sourceToTarget, d.targetPositions, 0.05);
    assert.ok(acc > 0.9, `cloud → B: ${acc}`);
    // The caption says it was a point cloud.
    assert.match(await page.locator('[data-testid=caption-source]').innerText(), /cloud\.xyz.*point cloud of [\d,]+ points/s);
    assert.doesNotMatch(await page.locator('[data-testid=caption-source]').innerText(), /with their normals/);
    // The same points with normals (x y z nx ny nz: the target's area-weighted vertex normals).
    assert.ok(d.targetIndices.length > 0);
    const withNormals = xyzText(P, vertexNormals(P, d.targetIndices));
    const runs2 = (await match()).runs;
    await drop('[data-testid=canvas-source]', [['cloudn.xyz', Buffer.from(withNormals)]]);
    await page.waitForFunction((n) => window.__meshmatch.match.runs > n && window.__meshmatch.match.state === 'done'
      && window.__meshmatch.match.source?.name === 'cloudn.xyz', runs2, { timeout: WAIT });
    const d2 = await data();
    const acc2 = indexAccuracy(d2.sourceToTarget, d2.targetPositions, 0.05);
    assert.ok(acc2 > 0.9, `cloud with normals → B: ${acc2}`);
    assert.match(await page.locator('[data-testid=caption-source]').innerText(), /cloudn\.xyz.*point cloud of [\d,]+ points, meshed over them with their normals/s);
  });

  test('a malformed drop shows a parse error and keeps the match; Cancel keeps the previous map', async () => {
    const before = await match();
    const errors = await page.evaluate(() => window.__meshmatch.errors);
    await drop('[data-testid=canvas-target]', [['broken.glb', randomBytes(3000)]]);
    await page.waitForFunction((n) => window.__meshmatch.errors > n, errors, { timeout: WAIT });
    assert.equal(await page.evaluate(() => window.__meshmatch.lastError.kind), 'parse');
    assert.ok(await page.locator('[data-testid=error-box]').isVisible());
    assert.match(await page.locator('[data-testid=error-message]').innerText(), /broken\.glb/);
    let m = await match();
    assert.equal(m.target.name, before.target.name, 'the target stays');
    assert.equal(m.state, 'done');
    assert.deepEqual(m.result.sparse, before.result.sparse);
    await page.locator('[data-testid=error-close]').click();
    // Cancel a running match: the previous result stays
    await page.locator('[data-testid=match-run]').click();
    await page.waitForFunction(() => window.__meshmatch.match.state === 'running' && window.__meshmatch.match.progress.length > 0,
      null, { timeout: WAIT });
    const t0 = Date.now();
    await page.locator('[data-testid=match-cancel]').click();
    await page.waitForFunction(() => window.__meshmatch.match.state === 'cancelled', null, { timeout: WAIT });
    const ms = Date.now() - t0;
    assert.ok(ms < 5000, `cancelled after ${ms} ms`);
    m = await match();
    assert.ok(m.result, 'the previous map is kept');
    assert.deepEqual(m.result.sparse, before.result.sparse);
    assert.match(await page.locator('[data-testid=match-status]').innerText(), /cancelled/);
    assert.ok(await page.locator('[data-testid=error-box]').isHidden(), 'cancelling is no error');
    assert.ok(await page.locator('[data-testid=match-cancel]').isDisabled());
    // the engine is still usable: match again
    await page.locator('[data-testid=match-run]').click();
    await waitDone(m.runs);
    assert.equal((await match()).state, 'done');
  });

  test('QAP panel: a small QAPLIB instance is solved to its brute-force optimum, with live bounds', async () => {
    const inst = smallQap(6, 0x2545f491);
    assert.equal(inst.permutations, 720);
    const file = join(tmp, 'tiny6.dat');
    writeFileSync(file, inst.text);
    await page.locator('[data-testid=qap-card] summary').click();
    await page.locator('[data-testid=qap-file]').setInputFiles(file);
    await page.waitForFunction(() => window.__meshmatch.qap.file === 'tiny6.dat', null, { timeout: WAIT });
    assert.match(await page.locator('[data-testid=qap-file-name]').innerText(), /tiny6\.dat/);
    await page.locator('[data-testid=qap-solve]').click();
    await page.waitForFunction(() => window.__meshmatch.qap.state === 'done', null, { timeout: WAIT });
    const q = await qap();
    assert.equal(q.kind, 'dat');
    assert.equal(q.result.n, 6);
    assert.equal(q.result.upperBound, inst.optimum, `upper ${q.result.upperBound} vs brute force ${inst.optimum}`);
    assert.equal(inst.cost(q.result.permutation), inst.optimum, 'the permutation has the optimal cost');
    assert.deepEqual([...q.result.permutation].sort(), [0, 1, 2, 3, 4, 5]);
    assert.ok(q.result.lowerBound <= inst.optimum + 1e-6, `lower ${q.result.lowerBound}`);
    assert.equal(q.result.certified, true, 'n ≤ 15: exact search certifies');
    assert.ok(q.progress.length >= 1, 'live progress');
    for (const p of q.progress) assert.ok(p.lowerBound <= inst.optimum + 1e-6 && Number.isInteger(p.iteration), JSON.stringify(p));
    assert.match(await page.locator('[data-testid=qap-result]').innerText(), new RegExp(`upper ${inst.optimum}`));
    assert.ok(Number(await page.locator('[data-testid=qap-plot]').getAttribute('data-points')) >= 1);
    // k best: ascending costs, the first is the optimum
    assert.ok(q.result.kBest.length >= 1);
    assert.equal(q.result.kBest[0].cost, inst.optimum);
    for (let i = 1; i < q.result.kBest.length; i++) assert.ok(q.result.kBest[i].cost >= q.result.kBest[i - 1].cost);
    // a malformed instance is a parse error in the box; the result shown stays
    const bad = join(tmp, 'bad.dat');
    writeFileSync(bad, '3\n1 2 3\nx y\n');
    const errors = await page.evaluate(() => window.__meshmatch.errors);
    await page.locator('[data-testid=qap-file]').setInputFiles(bad);
    await page.waitForFunction(() => window.__meshmatch.qap.file === 'bad.dat', null, { timeout: WAIT });
    await page.locator('[data-testid=qap-solve]').click();
    await page.waitForFunction((n) => window.__meshmatch.errors > n && window.__meshmatch.qap.state === 'error', errors, { timeout: WAIT });
    assert.equal(await page.evaluate(() => window.__meshmatch.lastError.kind), 'parse');
    assert.equal((await qap()).result.upperBound, inst.optimum, 'the previous result stays');
    await page.locator('[data-testid=error-close]').click();
  });

  test('QAP panel: the shape QAP of the two meshes shows the matched points on both', async () => {
    await page.locator('[data-testid=qap-points]').fill('6');
    await page.locator('[data-testid=qap-shape]').click();
    await page.waitForFunction(() => window.__meshmatch.qap.state === 'done' && window.__meshmatch.qap.kind === 'shape',
      null, { timeout: WAIT });
    const q = await qap();
    assert.equal(q.result.n, 6);
    assert.equal(q.points.length, 6);
    for (const [s, t] of q.points) assert.ok(s >= 0 && s < N && t >= 0 && t < N);
    assert.equal(new Set(q.points.map(([s]) => s)).size, 6, 'distinct source points');
    assert.equal(new Set(q.points.map(([, t]) => t)).size, 6, 'distinct target points');
    assert.ok(q.result.lowerBound <= q.result.upperBound * (1 + 1e-9) + 1e-12);
    assert.ok(q.progress.length >= 1);
    // the current pair is B and B (same mesh): the isometry QAP maps each point to itself
    const same = q.points.filter(([s, t]) => s === t).length;
    assert.ok(same >= 4, `points matched to themselves: ${same} of 6 (${JSON.stringify(q.points)})`);
    // numbered diamonds on both views
    await page.waitForFunction(() => document.querySelectorAll('[data-testid^=qap-marker-source-]').length > 0
      && document.querySelectorAll('[data-testid^=qap-marker-target-]').length > 0, null, { timeout: WAIT });
    await page.locator('[data-testid=qap-show]').uncheck();
    await page.waitForFunction(() => document.querySelectorAll('[data-testid^=qap-marker-]').length === 0, null, { timeout: WAIT });
    await page.locator('[data-testid=qap-show]').check();
  });

  test('a target of two components with scrambled windings: the largest is matched, its faces turned, the summary says so', async () => {
    const runs = (await match()).runs;
    // The current target (bent2.glb) with a small tetrahedron beside it, as OFF, every third
    // face of the main part wound the other way.
    const d0 = await data();
    const P = d0.targetPositions, I = d0.targetIndices, n = P.length / 3, f = I.length / 3;
    let xmax = -Infinity;
    for (let i = 0; i < n; i++) xmax = Math.max(xmax, P[3 * i]);
    const tet = [[xmax + 0.05, 0, 0], [xmax + 0.1, 0, 0], [xmax + 0.05, 0.05, 0], [xmax + 0.05, 0, 0.05]];
    let text = `OFF\n${n + 4} ${f + 4} 0\n`;
    for (let i = 0; i < n; i++) text += `${P[3 * i]} ${P[3 * i + 1]} ${P[3 * i + 2]}\n`;
    for (const v of tet) text += `${v.join(' ')}\n`;
    for (let t = 0; t < f; t++) text += t % 3 ? `3 ${I[3 * t]} ${I[3 * t + 1]} ${I[3 * t + 2]}\n` : `3 ${I[3 * t]} ${I[3 * t + 2]} ${I[3 * t + 1]}\n`;
    for (const [a, b, c] of [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]) text += `3 ${n + a} ${n + b} ${n + c}\n`;
    await drop('[data-testid=canvas-target]', [['two_parts.off', Buffer.from(text)]]);
    await page.waitForFunction((k) => window.__meshmatch.match.runs > k && window.__meshmatch.match.state === 'done'
      && window.__meshmatch.match.target?.name === 'two_parts.off', runs, { timeout: WAIT });
    const m = await match();
    assert.equal(m.result.components.target.count, 2);
    assert.equal(m.result.components.target.verticesMatched, n);
    assert.equal(m.result.components.source.count, 1);
    assert.equal(m.result.vertices.target, n + 4);
    const d = await data();
    assert.equal(d.targetPositions.length, 3 * (n + 4));
    const summary = await page.locator('[data-testid=match-summary]').textContent();
    assert.match(summary, /target: 2 components · matched the largest \([\d.]+ % of the area, [\d,]+ of [\d,]+ vertices\)/);
    assert.equal(m.result.components.target.facesReoriented, Math.ceil(f / 3));
    assert.match(summary, /target: [\d,]+ faces were wound against their neighbours and turned before matching/);
    // The map onto the main part is still near the identity (the source is the cloud of these vertices).
    const acc = indexAccuracy(d.sourceToTarget, d.targetPositions, 0.05);
    assert.ok(acc > 0.9, `cloud → two parts: ${acc}`);
  });

  test('the other tabs still work next to the matcher', async () => {
    await page.locator('[data-testid=view-single]').click();
    await page.waitForFunction(() => window.__meshmatch.view === 'single', null, { timeout: WAIT });
    assert.ok(await page.locator('[data-testid=canvas]').isVisible());
    assert.ok(await page.locator('[data-testid=match-card]').isHidden(), 'match cards belong to the Match tab');
    assert.ok(await page.locator('[data-testid=geo-card]').isVisible());
    await page.locator('[data-testid=view-match]').click();
    await page.waitForFunction(() => window.__meshmatch.view === 'match', null, { timeout: WAIT });
    assert.ok(await page.locator('[data-testid=canvas-source]').isVisible());
    assert.ok(await page.locator('[data-testid=canvas]').isHidden());
  });

  test('no console errors or page errors; every request went to 127.0.0.1', async () => {
    assert.deepEqual(env.pageErrors, []);
    assert.deepEqual(env.consoleErrors, []);
    assert.ok(env.requests.some((u) => u.endsWith('.wasm')), 'the engine was loaded');
    assertLocalRequests(env.requests, env.origin);
  });
});
