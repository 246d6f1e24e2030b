// The part-based half of the Ensemble tab in headless Chromium (thesis §4.4): meshes without part
// labels are a usage error; the demo assemblies come painted; the brush paints a part type on a
// mesh and Undo takes the stroke back; the build gives one model per part type and an assembly
// synthesized from input 0's layout; a slider per part and mode re-synthesizes it (the picture
// changes); the swap control at the body's bottom site puts a cap where the leg was; an input
// is shown with its optimized segmentation; the assembly GLB and the parts model are exported.
import { after, before, describe, test } from 'node:test';
import assert from 'node:assert/strict';
import { decodePng, diffFraction, openPage } from './harness.mjs';
import { partAssembly } from '../shapes.mjs';

const WAIT = 240_000;

describe('Ensemble tab, part-based, in Chromium', { timeout: 10 * 60_000 }, () => {
  let origin, page, close, pageErrors;
  before(async () => {
    ({ origin, page, pageErrors, close } = await openPage({ viewport: { width: 1280, height: 800 }, acceptDownloads: false }));
    await page.goto(origin + '/');
    await page.waitForFunction(() => window.__meshmatch?.ensemble && window.__meshmatch.threaded !== null, null, { timeout: WAIT });
    await page.waitForFunction(() => window.__meshmatch.match?.runs >= 1, null, { timeout: WAIT });
    await page.locator('[data-testid=view-ensemble]').click();
    await page.waitForFunction(() => window.__meshmatch.view === 'ensemble', null, { timeout: WAIT });
  });
  after(async () => { await close?.(); });

  const hook = () => page.evaluate(() => JSON.parse(JSON.stringify(window.__meshmatch.ensemble)));
  const frames = () => page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
  const shot = async () => decodePng(await page.locator('[data-testid=canvas]').screenshot());

  test('meshes without part labels: a usage error naming them', async () => {
    const files = [0, 1, 2].map((i) => ({ name: `bare${i}.off`, mimeType: 'application/octet-stream',
      buffer: Buffer.from(partAssembly({ rb: 1 + 0.1 * i }, 16, 4).off) }));
    await page.locator('[data-testid=ens-files]').setInputFiles(files);
    await page.waitForFunction(() => window.__meshmatch.ensemble.files === 3, null, { timeout: WAIT });
    await page.locator('[data-testid=ens-parts]').check();
    assert.ok(await page.locator('[data-testid=ens-parts-panel]').isVisible());
    assert.match(await page.locator('[data-testid=ens-parts-status]').textContent(), /no part labels yet: bare0\.off/);
    await page.locator('[data-testid=ens-run]').click();
    await page.waitForFunction(() => !document.querySelector('[data-testid=error-box]').hidden, null, { timeout: WAIT });
    assert.equal(await page.locator('[data-testid=error-kind]').textContent(), 'usage', await page.locator('[data-testid=error-message]').textContent());
    assert.match(await page.locator('[data-testid=error-message]').textContent(), /no part labels for bare0\.off, bare1\.off, bare2\.off/);
    await page.locator('[data-testid=error-close]').click();
  });

  test('demo assemblies, paint and undo, build, sliders, swap, segmentation, exports', async () => {
    await page.locator('[data-testid=ens-demo]').click();
    await page.waitForFunction(() => window.__meshmatch.ensemble.files === 6 && window.__meshmatch.ensemble.parts.labelled === 6, null, { timeout: WAIT });
    let h = await hook();
    assert.equal(h.parts.enabled, true, JSON.stringify(h));
    const before = h.parts.checksum[0];
    // paint type 7 across the middle of input 0, then undo the stroke
    await page.locator('[data-testid=ens-paint-input]').selectOption('0');
    await page.locator('[data-testid=ens-paint-type]').fill('7');
    await page.locator('[data-testid=ens-paint]').check();
    await page.waitForFunction(() => window.__meshmatch.ensemble.parts.shown === 'paint:0', null, { timeout: WAIT });
    await frames();
    const box = await page.locator('[data-testid=canvas]').boundingBox();
    const cx = box.x + box.width / 2, cy = box.y + box.height / 2;
    await page.mouse.move(cx, cy - 20);
    await page.mouse.down();
    for (let k = 0; k <= 8; ++k) await page.mouse.move(cx, cy - 20 + 5 * k);
    await page.mouse.up();
    await page.waitForFunction(() => window.__meshmatch.ensemble.parts.undo === 1, null, { timeout: WAIT });
    h = await hook();
    assert.ok(h.parts.checksum[0] > before, `painting raised the labels: ${before} → ${h.parts.checksum[0]}`);
    assert.ok(await page.locator('[data-testid=ens-export-labels]').getAttribute('href'));
    await page.locator('[data-testid=ens-undo]').click();
    await page.waitForFunction((b) => window.__meshmatch.ensemble.parts.checksum[0] === b, before, { timeout: WAIT });
    await page.locator('[data-testid=ens-paint]').uncheck();

    // build
    await page.locator('[data-testid=ens-iterations]').fill('4');
    await page.locator('[data-testid=ens-run]').click();
    await page.waitForFunction(() => ['ready', 'error'].includes(window.__meshmatch.ensemble.state), null, { timeout: WAIT });
    await page.waitForFunction(() => window.__meshmatch.ensemble.parts.synth >= 1, null, { timeout: WAIT });
    h = await hook();
    assert.equal(h.state, 'ready', JSON.stringify(h));
    // consistent initial maps by default: the hub's 5 matches and the ring's 10 (each of the other
    // five to its two next ones), synchronized in two rounds
    assert.match(await page.locator('[data-testid=ens-progress]').textContent(), /consistent, 15 matches/);
    assert.equal(h.synchronization.length, 2, JSON.stringify(h.synchronization));
    assert.equal(h.parts.types, 4);
    assert.equal(h.parts.docks, 3);
    assert.deepEqual(h.parts.assembly.types, [0, 1, 2]);
    assert.equal(h.parts.assembly.tJunctions, 0);
    assert.ok(h.parts.sliders >= 3, `sliders: ${h.parts.sliders}`);
    assert.match(await page.locator('[data-testid=ens-progress]').textContent(), /6 meshes, 4 part types, 3 docking rules/);
    for (const key of ['compactness', 'generalization', 'specificity'])
      assert.equal(await page.locator(`[data-testid^=ens-plot-parts-][data-testid$=-${key}-after]`).count(), 1, key);

    // a slider re-synthesizes: the picture changes
    await frames();
    const a = await shot();
    const synth = h.parts.synth;
    await page.locator('[data-testid=ens-part-1-mode-0]').fill('3');
    await page.waitForFunction((n) => window.__meshmatch.ensemble.parts.synth > n, synth, { timeout: WAIT });
    await frames();
    const b = await shot();
    assert.ok(diffFraction(a, b) > 0.002, `the slider shows: ${diffFraction(a, b)}`);

    // swap the leg at the body's bottom site for the cap
    const swaps = page.locator('[data-testid^=ens-swap-]');
    assert.equal(await swaps.count(), 1);
    await swaps.first().selectOption('3');
    await page.waitForFunction(() => window.__meshmatch.ensemble.parts.assembly?.types.includes(3), null, { timeout: WAIT });
    h = await hook();
    assert.deepEqual(h.parts.assembly.types, [0, 1, 3]);
    assert.ok(h.parts.assembly.tJunctions > 0);
    assert.equal(h.parts.assembly.blendedDocks, 2);

    // an input with its optimized segmentation
    await page.locator('[data-testid=ens-parts-show]').selectOption('input:4');
    await page.waitForFunction(() => window.__meshmatch.ensemble.parts.shown === 'input:4', null, { timeout: WAIT });

    // exports
    const magic = await page.evaluate(async () => {
      const r = await fetch(document.querySelector('[data-testid=ens-export-assembly]').href);
      return new TextDecoder().decode(new Uint8Array(await r.arrayBuffer()).subarray(0, 4));
    });
    assert.equal(magic, 'glTF');
    const format = await page.evaluate(async () => (await (await fetch(document.querySelector('[data-testid=ens-export-parts-model]').href)).json()).format);
    assert.equal(format, 'meshmatch-parts-1');
    assert.deepEqual(pageErrors, []);
  });
});
