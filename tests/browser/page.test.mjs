// Browser test of the web page (dist/), in headless Debian Chromium driven by playwright-core.
//
//   node --test tests/browser/
//
// Needs: dist/meshmatch (scripts/build_wasm.sh), build/native/meshmatch (for the dropped GLB; that
// test is skipped when the CLI or the FAUST data are absent), node_modules (three, playwright-core),
// /usr/bin/chromium (or $CHROMIUM). Builds dist/index.html with scripts/build_web.sh if missing.
// Starts scripts/serve.mjs on a random port; everything is closed again even when a test fails.
import { test, describe, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import { existsSync, mkdtempSync, readFileSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import http from 'node:http';
import { decodePng, diffFraction, openPage, randomBytes } from './harness.mjs';

const ROOT = resolve(dirname(fileURLToPath(import.meta.url)), '..', '..');
const CLI = join(ROOT, 'build', 'native', 'meshmatch');
const FAUST = resolve(ROOT, '..', 'shared', 'data', 'faust_reg_6890', 'tr_reg_000.off');
const WAIT = 90_000; // generous: 2 slow cores, software WebGL


// Statistics of a canvas picture: colormapped pixels are strongly saturated, the page background
// behind the (transparent) canvas is a dark, nearly gray gradient.
function pictureStats(img) {
  const n = img.width * img.height;
  let saturated = 0, reddish = 0, bluish = 0;
  const buckets = new Set();
  for (let i = 0; i < n; i++) {
    const r = img.rgb[i * 3], g = img.rgb[i * 3 + 1], b = img.rgb[i * 3 + 2];
    const sat = Math.max(r, g, b) - Math.min(r, g, b);
    if (sat > 70) {
      saturated++;
      if (r > b + 60) reddish++;
      if (b > r + 60) bluish++;
    }
    if (sat > 40 || Math.max(r, g, b) > 120) buckets.add((r >> 4) << 8 | (g >> 4) << 4 | (b >> 4));
  }
  return { n, saturated, reddish, bluish, colours: buckets.size };
}


// ------------------------------------------------------------------ helpers
function httpGet(url) {
  return new Promise((res, rej) => {
    http.get(url, (r) => {
      const chunks = [];
      r.on('data', (c) => chunks.push(c));
      r.on('end', () => res({ status: r.statusCode, headers: r.headers, body: Buffer.concat(chunks) }));
    }).on('error', rej);
  });
}


// ------------------------------------------------------------------ the suite
describe('web page in Chromium', { timeout: 10 * 60_000 }, () => {
  let origin = null;
  let context = null;
  let page = null;
  let closePage = null;
  let tmp = null;
  let requests = [];
  let consoleErrors = [];
  let pageErrors = [];

  const hook = () => page.evaluate(() => {
    const h = window.__meshmatch;
    return h ? { ...h, eigenvalues: [...h.eigenvalues] } : null;
  });
  const waitReady = (name) => page.waitForFunction((n) => {
    const h = window.__meshmatch;
    return h && h.state === 'ready' && (!n || h.meshName === n);
  }, name, { timeout: WAIT });
  // Waits until a frame was drawn after `before` and then presented.
  async function waitFrame(before) {
    await page.waitForFunction((b) => window.__meshmatch.renders > b, before, { timeout: WAIT });
    await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
  }
  const shot = async () => decodePng(await page.locator('[data-testid=canvas]').screenshot());
  async function dropFile(name, bytes) {
    return page.evaluate(({ name, b64 }) => {
      const bin = Uint8Array.from(atob(b64), (c) => c.charCodeAt(0));
      const file = new File([bin], name, { type: 'application/octet-stream' });
      const dt = new DataTransfer();
      dt.items.add(file);
      const target = document.querySelector('[data-testid=canvas]');
      const fire = (type) => {
        const ev = new DragEvent(type, { bubbles: true, cancelable: true, dataTransfer: dt });
        target.dispatchEvent(ev);
        return ev.defaultPrevented;
      };
      const entered = fire('dragenter');
      const overlay = !document.querySelector('[data-testid=drop-overlay]').hidden;
      const over = fire('dragover');
      const dropped = fire('drop');
      return { entered, overlay, over, dropped };
    }, { name, b64: Buffer.from(bytes).toString('base64') });
  }

  before(async () => {
    tmp = mkdtempSync(join(tmpdir(), 'meshmatch-browser-'));
    ({ origin, page, context, requests, consoleErrors, pageErrors, close: closePage } =
      await openPage({ viewport: { width: 1280, height: 800 }, acceptDownloads: false }));
  });

  after(async () => {
    await closePage?.();
    if (tmp) rmSync(tmp, { recursive: true, force: true });
  });

  test('server: isolation headers, MIME types, 404, no traversal', async () => {
    const cases = [
      ['/', 'text/html'], ['/app.mjs', 'text/javascript'], ['/style.css', 'text/css'],
      ['/meshmatch/meshmatch.mjs', 'text/javascript'], ['/assets/default_a.glb', 'model/gltf-binary'],
      ['/vendor/three/build/three.module.js', 'text/javascript'],
      ['/vendor/three/examples/jsm/controls/OrbitControls.js', 'text/javascript'],
    ];
    for (const [path, type] of cases) {
      const r = await httpGet(origin + path);
      assert.equal(r.status, 200, path);
      assert.ok(r.headers['content-type'].startsWith(type), `${path}: ${r.headers['content-type']}`);
      assert.equal(r.headers['cross-origin-opener-policy'], 'same-origin', path);
      assert.equal(r.headers['cross-origin-embedder-policy'], 'require-corp', path);
      assert.equal(r.headers['cross-origin-resource-policy'], 'same-origin', path);
    }
    const wasm = ['mt', 'st'].map((d) => `/meshmatch/${d}/meshmatch_engine.wasm`)
      .filter((p) => existsSync(join(ROOT, 'dist', p)));
    for (const p of wasm) {
      const r = await httpGet(origin + p);
      assert.equal(r.status, 200, p);
      assert.equal(r.headers['content-type'], 'application/wasm', p);
    }
    const missing = await httpGet(origin + '/no/such/file.js');
    assert.equal(missing.status, 404);
    assert.equal(missing.headers['cross-origin-embedder-policy'], 'require-corp');
    for (const p of ['/..%2f..%2fpackage.json', '/%2e%2e/package.json', '/assets/..%5c..%5cpackage.json',
      '/..%2F..%2F..%2Fetc%2Fpasswd']) {
      const r = await httpGet(origin + p);
      assert.ok(r.status === 400 || r.status === 404, `${p}: ${r.status}`);
      assert.ok(!r.body.toString().includes('"name": "meshmatch"'), `${p} leaked a file`);
    }
  });

  test('default mesh loads, eigenvalues appear, threaded build runs', async () => {
    await page.goto(origin + '/');
    await waitReady('default_a.glb');
    // The page opens on the Match tab; the shape tools are on the Shape tab.
    assert.equal((await hook()).view, 'match');
    await page.locator('[data-testid=view-single]').click();
    await page.waitForFunction(() => window.__meshmatch.view === 'single', null, { timeout: WAIT });
    assert.ok(await page.locator('[data-testid=canvas]').isVisible(), 'the shape view is shown');
    const h = await hook();
    assert.equal(await page.evaluate(() => crossOriginIsolated), true, 'crossOriginIsolated');
    assert.equal(h.threaded, true, 'threaded engine');
    assert.equal(h.lastError, null);
    assert.equal(h.k, 30);
    assert.equal(h.eigenvalues.length, 30);
    assert.ok(Math.abs(h.eigenvalues[0]) < 1e-6 * h.eigenvalues[1], `lambda0 = ${h.eigenvalues[0]}`);
    for (let i = 1; i < 30; i++) assert.ok(h.eigenvalues[i] >= h.eigenvalues[i - 1] - 1e-9, 'ascending');
    assert.ok(h.eigenvalues[1] > 0);
    assert.equal(h.report.vertices, 3394);
    assert.equal(h.report.manifold, true);
    assert.equal(h.report.boundary_edges, 0);
    assert.equal(h.report.genus, 0);
    assert.equal(await page.locator('[data-testid=eigenvalues] li').count(), 30);
    assert.match(await page.locator('[data-testid=report-vertices]').innerText(), /3,394/);
    const build = await page.locator('[data-testid=build]').innerText();
    assert.match(build, /threaded/i);
    assert.doesNotMatch(build, /single/i);
    assert.match(await page.locator('[data-testid=timing]').innerText(), /spectrum k=30.*\d\.\d\d s/);
    assert.ok(await page.locator('[data-testid=error-box]').isHidden());
    assert.ok(await page.locator('[data-testid=progress]').isHidden(), 'progress bar hidden when done');
    const opts = await page.locator('[data-testid=shape-select] option').allInnerTexts();
    assert.equal(opts.length, 2);
  });

  test('the canvas shows a colored mesh; the eigenfunction slider changes it', async () => {
    await waitFrame(-1);
    const a = await shot();
    const s = pictureStats(a);
    assert.ok(s.saturated > 0.02 * s.n, `too few colormapped pixels: ${JSON.stringify(s)}`);
    assert.ok(s.reddish > 0.003 * s.n && s.bluish > 0.003 * s.n, `both signs of phi1 visible: ${JSON.stringify(s)}`);
    assert.ok(s.colours >= 24, `distinct colours: ${s.colours}`);

    const before = (await hook()).renders;
    await page.locator('[data-testid=eigen-slider]').fill('7');
    await waitFrame(before);
    assert.equal((await hook()).eigenIndex, 7);
    assert.match(await page.locator('[data-testid=eigen-label]').innerText(), /λ7 = /);
    const b = await shot();
    const d = diffFraction(a, b);
    assert.ok(d > 0.01, `slider did not change the picture (${(d * 100).toFixed(2)} % pixels differ)`);
  });

  test('orbit drag moves the camera, R resets the view', async () => {
    await page.locator('[data-testid=eigen-slider]').fill('1');
    await waitFrame((await hook()).renders - 1);
    await page.evaluate(() => document.activeElement?.blur());
    let r = (await hook()).renders;
    await page.keyboard.press('r');
    await waitFrame(r);
    const home = await shot();
    const box = await page.locator('[data-testid=canvas]').boundingBox();
    const cx = box.x + box.width / 2, cy = box.y + box.height / 2;
    r = (await hook()).renders;
    await page.mouse.move(cx, cy);
    await page.mouse.down();
    await page.mouse.move(cx + 180, cy + 60, { steps: 10 });
    await page.mouse.up();
    await waitFrame(r);
    const moved = await shot();
    assert.ok(diffFraction(home, moved) > 0.01, 'dragging did not orbit');
    r = (await hook()).renders;
    await page.keyboard.press('R');
    await waitFrame(r);
    const back = await shot();
    assert.ok(diffFraction(home, back) < 0.002, `R did not restore the view (${diffFraction(home, back)})`);
    // and the button
    await page.mouse.move(cx, cy);
    await page.mouse.down();
    await page.mouse.move(cx - 120, cy - 40, { steps: 6 });
    await page.mouse.up();
    r = (await hook()).renders;
    await page.locator('[data-testid=reset-view]').click();
    await page.mouse.move(5, box.y + 5); // off the button (its hover style is inside the canvas box)
    await waitFrame(r);
    assert.ok(diffFraction(home, await shot()) < 0.002, 'reset view button');
  });

  test('k control recomputes the spectrum', async () => {
    const k30 = (await hook()).eigenvalues;
    await page.locator('[data-testid=k-input]').fill('12');
    await page.locator('[data-testid=k-input]').press('Enter');
    await page.waitForFunction(() => window.__meshmatch.state === 'ready' && window.__meshmatch.eigenvalues.length === 12,
      null, { timeout: WAIT });
    const h = await hook();
    assert.equal(h.k, 12);
    assert.equal(await page.locator('[data-testid=eigen-slider]').getAttribute('max'), '11');
    for (let i = 1; i < 12; i++) {
      assert.ok(Math.abs(h.eigenvalues[i] - k30[i]) <= 1e-6 * k30[i], `lambda${i}: ${h.eigenvalues[i]} vs ${k30[i]}`);
    }
    await page.locator('[data-testid=k-input]').fill('30');
    await page.locator('[data-testid=k-input]').press('Enter');
    await page.waitForFunction(() => window.__meshmatch.state === 'ready' && window.__meshmatch.eigenvalues.length === 30,
      null, { timeout: WAIT });
  });

  test('the operator selector recomputes the spectrum on the cotan operator and back', async () => {
    const timing = () => page.locator('[data-testid=timing]').innerText();
    assert.match(await timing(), /intrinsic Delaunay, [\d,]+ flips/);  // the default operator
    const intrinsic = (await hook()).eigenvalues;
    await page.locator('[data-testid=laplacian]').selectOption('cotan');
    await page.waitForFunction(() => window.__meshmatch.state === 'ready' && window.__meshmatch.laplacian === 'cotan' &&
      document.querySelector('[data-testid=timing]').textContent.includes('· cotan'), null, { timeout: WAIT });
    const cotan = (await hook()).eigenvalues;
    assert.equal(cotan.length, intrinsic.length);
    // The same surface: the two operators' low eigenvalues agree closely on the default mesh.
    for (let i = 1; i < 10; i++) assert.ok(Math.abs(cotan[i] - intrinsic[i]) <= 0.05 * intrinsic[i], `lambda${i}`);
    await page.locator('[data-testid=laplacian]').selectOption('intrinsic');
    await page.waitForFunction(() => window.__meshmatch.state === 'ready' && window.__meshmatch.laplacian === 'intrinsic' &&
      document.querySelector('[data-testid=timing]').textContent.includes('intrinsic Delaunay'), null, { timeout: WAIT });
    const back = (await hook()).eigenvalues;
    for (let i = 1; i < 10; i++) assert.equal(back[i], intrinsic[i], `cached intrinsic lambda${i}`);
  });

  test('shape selector switches to B, a near-isometric pose of A', async () => {
    const a = (await hook()).eigenvalues;
    await page.locator('[data-testid=shape-select]').selectOption('B');
    await waitReady('default_b.glb');
    const b = (await hook()).eigenvalues;
    assert.equal(b.length, 30);
    for (let i = 1; i <= 10; i++) {
      const rel = Math.abs(a[i] - b[i]) / a[i];
      assert.ok(rel < 0.15, `lambda${i}: A ${a[i]} vs B ${b[i]}`);
    }
    await page.locator('[data-testid=shape-select]').selectOption('A');
    await waitReady('default_a.glb');
  });

  test('dropping a GLB file loads it and shows its spectrum', async (t) => {
    if (!existsSync(CLI) || !existsSync(FAUST)) {
      t.skip(`needs ${CLI} and ${FAUST}`);
      return;
    }
    const glb = join(tmp, 'x.glb');
    execFileSync(CLI, ['convert', FAUST, glb], { stdio: ['ignore', 'ignore', 'inherit'] });
    const res = await dropFile('x.glb', readFileSync(glb));
    assert.deepEqual(res, { entered: true, overlay: true, over: true, dropped: true },
      'drag events handled (overlay shown, default prevented)');
    await waitReady('x.glb');
    const h = await hook();
    assert.equal(h.report.vertices, 6890);
    assert.equal(h.report.faces, 13776);
    assert.equal(h.eigenvalues.length, 30);
    assert.ok(Math.abs(h.eigenvalues[0]) < 1e-6 * h.eigenvalues[1], `lambda0 = ${h.eigenvalues[0]}`);
    assert.match(await page.locator('[data-testid=report-vertices]').innerText(), /6,890/);
    assert.match(await page.locator('[data-testid=mesh-caption]').innerText(), /x\.glb/);
    assert.equal(await page.locator('[data-testid=shape-select]').inputValue(), 'file-1');
    assert.ok(await page.locator('[data-testid=drop-overlay]').isHidden());
    await waitFrame(-1);
    const s = pictureStats(await shot());
    assert.ok(s.saturated > 0.01 * s.n && s.colours >= 24, `dropped mesh rendered: ${JSON.stringify(s)}`);
  });

  test('a malformed file shows a parse error and keeps the previous mesh usable', async () => {
    const prev = await hook();
    const prevShot = await shot();
    const res = await dropFile('bad.glb', randomBytes(4096));
    assert.equal(res.dropped, true);
    await page.waitForFunction((n) => window.__meshmatch.state === 'error' && window.__meshmatch.errors > n,
      prev.errors, { timeout: WAIT });
    const h = await hook();
    assert.equal(h.lastError.kind, 'parse', JSON.stringify(h.lastError));
    assert.ok(await page.locator('[data-testid=error-box]').isVisible(), 'error box visible');
    assert.equal((await page.locator('[data-testid=error-kind]').textContent()).trim(), 'parse');
    assert.match(await page.locator('[data-testid=error-message]').innerText(), /bad\.glb/);
    assert.equal(h.meshName, prev.meshName);
    assert.deepEqual(h.eigenvalues, prev.eigenvalues);
    assert.equal(h.report.vertices, prev.report.vertices);
    assert.match(await page.locator('[data-testid=mesh-caption]').innerText(), new RegExp(prev.meshName.replace('.', '\\.')));
    assert.ok(diffFraction(prevShot, await shot()) < 0.002, 'the picture is unchanged');
    // still usable: the slider recolors the previous mesh
    const r = h.renders;
    await page.locator('[data-testid=eigen-slider]').fill('4');
    await waitFrame(r);
    assert.ok(diffFraction(prevShot, await shot()) > 0.01, 'slider works after the error');
    // an unsupported extension is reported as such
    await dropFile('notes.txt', Buffer.from('hello'));
    await page.waitForFunction(() => window.__meshmatch.lastError?.kind === 'unsupported', null, { timeout: WAIT });
    assert.match(await page.locator('[data-testid=error-message]').innerText(), /notes\.txt/);
    // dismissing the error box
    await page.locator('[data-testid=error-close]').click();
    assert.ok(await page.locator('[data-testid=error-box]').isHidden());
    assert.equal((await hook()).state, 'ready');
  });

  test('the file input opens an OFF mesh; k is limited by a tiny mesh', async () => {
    const off = 'OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n';
    await page.locator('[data-testid=file-input]').setInputFiles({
      name: 'tetra.off', mimeType: 'application/octet-stream', buffer: Buffer.from(off),
    });
    await waitReady('tetra.off');
    const h = await hook();
    assert.equal(h.report.vertices, 4);
    assert.equal(h.report.faces, 4);
    assert.equal(h.report.manifold, true);
    assert.equal(h.eigenvalues.length, 4);
    assert.ok(Math.abs(h.eigenvalues[0]) < 1e-9, `lambda0 = ${h.eigenvalues[0]}`);
    assert.equal(await page.locator('[data-testid=eigen-slider]').getAttribute('max'), '3');
    assert.match(await page.locator('[data-testid=timing]').innerText(), /limited/);
    assert.ok(await page.locator('[data-testid=error-box]').isHidden());
    const opts = await page.locator('[data-testid=shape-select] option').allInnerTexts();
    assert.deepEqual(opts.slice(2), ['file: x.glb', 'file: tetra.off'].slice(existsSync(CLI) && existsSync(FAUST) ? 0 : 1));
    // The alignment card lists every loaded mesh.
    const alignOpts = await page.locator('[data-testid=align-source] option').allInnerTexts();
    assert.deepEqual(alignOpts, opts);
  });

  // ---------------------------------------------------------------- geodesics (thesis ch. 3)
  // Client position of a visible vertex of a shown mesh (slot 0: single mesh / source, 1: target).
  async function visibleVertex(slot, candidates) {
    for (const v of candidates) {
      const p = await page.evaluate(([s, w]) => window.__meshmatchTest.screenOf(s, w), [slot, v]);
      if (p) return { vertex: v, ...p };
    }
    throw new Error(`none of the vertices ${candidates} is visible in slot ${slot}`);
  }
  const geo = () => page.evaluate(() => JSON.parse(JSON.stringify(window.__meshmatch.geodesic)));
  const align = () => page.evaluate(() => JSON.parse(JSON.stringify(window.__meshmatch.align)));
  const range = (a, b, step) => Array.from({ length: Math.ceil((b - a) / step) }, (_, i) => a + i * step);

  test('geodesics: landmarks, a clicked vertex shows its field, lower/upper/gap recolor', async () => {
    await page.locator('[data-testid=shape-select]').selectOption('A');
    await waitReady('default_a.glb');
    await page.evaluate(() => document.activeElement?.blur());
    let r = (await hook()).renders;
    await page.keyboard.press('r');
    await waitFrame(r);
    const eigenShot = await shot();
    assert.equal(await page.locator('[data-testid=geo-count]').inputValue(), '64');
    assert.equal(await page.locator('[data-testid=geo-method]').inputValue(), 'heat');
    assert.equal(await page.locator('[data-testid=geo-mode] option[value=gap]').isDisabled(), true, 'gap needs landmarks');

    r = (await hook()).renders;
    await page.locator('[data-testid=geo-landmarks]').click();
    await page.waitForFunction(() => window.__meshmatch.geodesic.state === 'ready' && window.__meshmatch.geodesic.landmarks === 64,
      null, { timeout: WAIT });
    let g = await geo();
    assert.equal(g.landmarkMethod, 'heat');
    assert.ok(g.progress.length >= 8 && g.progress.at(-1) === 1, `per-field progress: ${g.progress}`);
    assert.match(await page.locator('[data-testid=geo-info]').innerText(), /64 landmarks \(heat/);
    assert.ok(await page.locator('[data-testid=geo-progress]').isHidden(), 'progress bar hidden when done');
    assert.equal(await page.locator('[data-testid=geo-mode] option[value=gap]').isDisabled(), false);
    await waitFrame(r);
    const dotsShot = await shot();
    const dots = diffFraction(eigenShot, dotsShot);
    assert.ok(dots > 0.0005 && dots < 0.05, `landmark dots (${(dots * 100).toFixed(3)} % pixels changed)`);

    // Click a vertex: raycast picking, its heat field.
    const src = await visibleVertex(0, range(3000, 3394, 7));
    r = (await hook()).renders;
    await page.mouse.click(src.x, src.y);
    await page.waitForFunction((v) => window.__meshmatch.geodesic.source === v && window.__meshmatch.colorMode === 'geodesic',
      src.vertex, { timeout: WAIT });
    g = await geo();
    assert.equal(g.method, 'heat');
    assert.equal(g.mode, 'field');
    assert.ok(g.scale > 0);
    await waitFrame(r);
    const fieldShot = await shot();
    assert.ok(diffFraction(dotsShot, fieldShot) > 0.05, 'the distance field recolored the mesh');
    assert.ok(pictureStats(fieldShot).colours >= 24, 'many colours');
    assert.match(await page.locator('[data-testid=geo-readout]').innerText(), new RegExp(`source v${src.vertex}`));

    // Hover a second point: its distance and bounds.
    const q = await visibleVertex(0, range(100, 3394, 97).filter((v) => v !== src.vertex));
    await page.mouse.move(q.x, q.y);
    await page.waitForFunction((v) => window.__meshmatch.geodesic.probe?.vertex === v, q.vertex, { timeout: WAIT });
    g = await geo();
    assert.ok(g.probe.distance > 0 && Number.isFinite(g.probe.distance), JSON.stringify(g.probe));
    // (Heat fields are no metric: their bounds need not bracket, nor even be ordered; the exact
    // case is checked below.)
    assert.ok(g.probe.lower >= 0 && g.probe.upper > 0 && Number.isFinite(g.probe.upper), JSON.stringify(g.probe));
    const readout = await page.locator('[data-testid=geo-readout]').innerText();
    assert.match(readout, new RegExp(`v${q.vertex}: distance`));
    assert.match(readout, /lower [\d.]+ · upper [\d.]+ · gap/);

    // The colouring switches between the field and the bounds.
    const shots = { field: fieldShot };
    for (const mode of ['gap', 'lower', 'upper']) {
      r = (await hook()).renders;
      await page.locator('[data-testid=geo-mode]').selectOption(mode);
      await waitFrame(r);
      assert.equal((await geo()).mode, mode);
      shots[mode] = await shot();
    }
    for (const [a, b, min] of [['field', 'gap', 0.05], ['gap', 'lower', 0.05], ['lower', 'upper', 0.005], ['field', 'upper', 0.005]]) {
      const d = diffFraction(shots[a], shots[b]);
      assert.ok(d > min, `${a} vs ${b}: only ${(d * 100).toFixed(2)} % pixels differ`);
    }
    await page.locator('[data-testid=geo-mode]').selectOption('field');
  });

  test('geodesics: exact fields and exact landmarks bracket the distance at the hovered point', async () => {
    await page.locator('[data-testid=geo-method]').selectOption('exact');
    const before = (await geo()).source;
    await page.waitForFunction(() => window.__meshmatch.geodesic.method === 'exact' && window.__meshmatch.geodesic.state === 'ready',
      null, { timeout: WAIT });
    assert.equal((await geo()).source, before, 'same source, exact field');
    await page.locator('[data-testid=geo-count]').fill('16');
    await page.locator('[data-testid=geo-landmarks]').click();
    await page.waitForFunction(() => window.__meshmatch.geodesic.state === 'ready' && window.__meshmatch.geodesic.landmarkMethod === 'exact',
      null, { timeout: WAIT });
    assert.equal((await geo()).landmarks, 16);
    for (const cand of [range(200, 3394, 131), range(50, 3394, 173)]) {
      const q = await visibleVertex(0, cand.filter((v) => v !== before));
      await page.mouse.move(q.x, q.y);
      await page.waitForFunction((v) => window.__meshmatch.geodesic.probe?.vertex === v, q.vertex, { timeout: WAIT });
      const { probe } = await geo();
      const tol = 1e-5 * probe.distance + 1e-6;
      assert.ok(probe.lower <= probe.distance + tol && probe.distance <= probe.upper + tol, JSON.stringify(probe));
    }
    // Shift-click pins the second point; moving the mouse away keeps it.
    const pin = await visibleVertex(0, range(1000, 3394, 59));
    await page.keyboard.down('Shift');
    await page.mouse.click(pin.x, pin.y);
    await page.keyboard.up('Shift');
    await page.waitForFunction((v) => window.__meshmatch.geodesic.pinned && window.__meshmatch.geodesic.probe?.vertex === v,
      pin.vertex, { timeout: WAIT });
    await page.mouse.move(5, 5);
    assert.equal((await geo()).probe.vertex, pin.vertex);
    assert.match(await page.locator('[data-testid=geo-readout]').innerText(), /pinned/);
    // The eigenfunction slider brings the eigenfunction colouring back.
    const r = (await hook()).renders;
    await page.locator('[data-testid=eigen-slider]').fill('2');
    await waitFrame(r);
    assert.equal((await hook()).colorMode, 'eigen');
    await page.locator('[data-testid=geo-method]').selectOption('heat');
    await page.locator('[data-testid=geo-count]').fill('64');
  });

  // ---------------------------------------------------------------- alignment (thesis ch. 5)
  test('align A → B: picked and example constraints, progress, colour transfer, blend slider', async () => {
    let r = (await hook()).renders;
    await page.locator('[data-testid=view-pair]').click();
    await page.waitForFunction(() => window.__meshmatch.view === 'pair', null, { timeout: WAIT });
    await waitFrame(r);
    const pairShot = await shot();
    let a = await align();
    assert.equal(a.source, 'A');
    assert.equal(a.target, 'B');
    assert.deepEqual(a.constraints, []);
    assert.match(await page.locator('[data-testid=mesh-caption]').innerText(), /default_a\.glb → default_b\.glb/);

    // Aligning without constraints is a usage error in the error box.
    const errorsBefore = (await hook()).errors;
    await page.locator('[data-testid=align-run]').click();
    await page.waitForFunction(() => window.__meshmatch.lastError?.kind === 'usage', null, { timeout: WAIT });
    assert.ok(await page.locator('[data-testid=error-box]').isVisible());
    await page.locator('[data-testid=error-close]').click();

    // Click a point on the source, then its partner on the target (vertices correspond by index).
    const s = await visibleVertex(0, range(0, 3394, 53));
    await page.mouse.click(s.x, s.y);
    await page.waitForFunction(() => window.__meshmatch.align.pending?.side === 'source', null, { timeout: WAIT });
    const t = await visibleVertex(1, [s.vertex, ...range(0, 3394, 61)]);
    await page.mouse.click(t.x, t.y);
    await page.waitForFunction(() => window.__meshmatch.align.constraints.length === 1, null, { timeout: WAIT });
    a = await align();
    assert.deepEqual(a.constraints, [[s.vertex, t.vertex]]);
    assert.equal(a.pending, null);
    assert.match(await page.locator('[data-testid=align-constraints]').innerText(), /1 constraint/);
    await page.locator('[data-testid=align-clear]').click();
    assert.deepEqual((await align()).constraints, []);

    // The example constraints: 6 farthest points i ↔ i.
    await page.locator('[data-testid=align-example]').click();
    a = await align();
    assert.equal(a.constraints.length, 6);
    assert.ok(a.constraints.every(([i, j]) => i === j), JSON.stringify(a.constraints));
    assert.equal(new Set(a.constraints.map(([i]) => i)).size, 6);

    await page.locator('[data-testid=align-run]').click();
    await page.waitForFunction(() => window.__meshmatch.align.state === 'done', null, { timeout: WAIT });
    a = await align();
    assert.deepEqual(a.progress.map((p) => p.iteration), range(0, 21, 1), 'one progress message per iteration');
    assert.deepEqual(a.progress.map((p) => p.energy), a.result.energy);
    assert.equal(a.result.k, 20);
    assert.equal(a.result.vertices, 3394);
    // Measured 0.029 (default pair, k = 20, 20 iterations).
    assert.ok(a.result.meanError < 0.05, `mean error ${a.result.meanError}`);
    assert.ok(await page.locator('[data-testid=align-progress]').isHidden(), 'progress bar hidden when done');
    assert.match(await page.locator('[data-testid=align-result]').innerText(), /mean error if vertex i ↔ i: 0\.0\d+/);
    await waitFrame(-1);
    const transferShot = await shot();
    const d0 = diffFraction(pairShot, transferShot);
    assert.ok(d0 > 0.01, `colour transfer changed the target (${(d0 * 100).toFixed(2)} %)`);
    assert.ok(pictureStats(transferShot).saturated > 0.02 * pictureStats(transferShot).n, 'coloured target');

    // The blend slider: λ = 0 (source), 0.5, 1 (the source triangulation on the target).
    const blend = {};
    for (const l of ['0', '0.5', '1']) {
      r = (await hook()).renders;
      await page.locator('[data-testid=align-lambda]').fill(l);
      await waitFrame(r);
      a = await align();
      assert.equal(a.view, 'blend');
      assert.equal(a.lambda, Number(l));
      blend[l] = await shot();
    }
    assert.equal(await page.locator('[data-testid=align-lambda-out]').innerText(), '1.00');
    for (const [x, y] of [['0', '0.5'], ['0.5', '1'], ['0', '1']]) {
      const d = diffFraction(blend[x], blend[y]);
      assert.ok(d > 0.01, `λ ${x} vs ${y}: only ${(d * 100).toFixed(2)} % pixels differ`);
    }
    r = (await hook()).renders;
    await page.locator('[data-testid=align-view]').selectOption('transfer');
    await waitFrame(r);
    assert.equal((await align()).view, 'transfer');
    assert.ok(diffFraction(transferShot, await shot()) < 0.002, 'back to the side-by-side transfer');

    // Back to the single shape.
    await page.locator('[data-testid=view-single]').click();
    await page.waitForFunction(() => window.__meshmatch.view === 'single', null, { timeout: WAIT });
    assert.equal((await hook()).errors, errorsBefore + 1, 'no other error was shown');
    assert.ok(await page.locator('[data-testid=error-box]').isHidden());
  });

  test('no console errors or page errors; every request went to 127.0.0.1', async () => {
    assert.deepEqual(pageErrors, []);
    assert.deepEqual(consoleErrors, []);
    assert.ok(requests.length > 5, 'requests were recorded');
    assert.ok(requests.some((u) => u.endsWith('.wasm')), `worker requests recorded (the .wasm): ${requests.join(' ')}`);
    const bad = requests.filter((u) => !(u.startsWith(origin + '/') || u.startsWith(`blob:${origin}/`) || u.startsWith('data:')));
    assert.deepEqual(bad, []);
  });
});
