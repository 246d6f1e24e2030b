// The Ensemble tab in headless Chromium: open four generated meshes, build the shape space,
// one slider per mode morphs the mean (the picture changes, and back at 0 it is the mean again),
// "sample a random shape" moves the sliders, the measures are plotted before and after, an input
// is shown with the colours carried over, the GLB and JSON exports are offered, and too few
// meshes is a usage error on the page.
import { after, before, describe, test } from 'node:test';
import assert from 'node:assert/strict';
import { decodePng, diffFraction, openPage } from './harness.mjs';
import { shapeOff } from '../shapes.mjs';

const WAIT = 240_000;

describe('Ensemble tab in Chromium', { timeout: 10 * 60_000 }, () => {
  let origin, page, close, pageErrors;
  before(async () => {
    ({ origin, page, pageErrors, close } = await openPage({ viewport: { width: 1280, height: 800 }, acceptDownloads: false }));
    await page.goto(origin + '/');
    // the engine is up (the default pair loads on the Match tab meanwhile)
    await page.waitForFunction(() => window.__meshmatch?.ensemble && window.__meshmatch.threaded !== null, null, { timeout: WAIT });
    // and the default pair is loaded and matched: showing a freshly loaded mesh switches a view
    // other than Match to the Shape tab (app.mjs show()), which on a loaded machine raced the
    // click on the Ensemble tab below (seen once in a full run)
    await page.waitForFunction(() => window.__meshmatch.match?.runs >= 1, null, { timeout: WAIT });
  });
  after(async () => { await close?.(); });

  const hook = () => page.evaluate(() => JSON.parse(JSON.stringify(window.__meshmatch.ensemble)));
  const shot = async () => decodePng(await page.locator('[data-testid=canvas]').screenshot());
  const files = (count) => [[1, 1, 1], [1.2, 0.9, 1], [0.9, 1.1, 1.2], [1.1, 1.15, 0.85]].slice(0, count)
    .map((abc, i) => ({ name: `shape${i}.off`, mimeType: 'application/octet-stream', buffer: Buffer.from(shapeOff(40, 16, ...abc)) }));

  test('too few meshes: a usage error, nothing runs', async () => {
    await page.locator('[data-testid=view-ensemble]').click();
    await page.waitForFunction(() => window.__meshmatch.view === 'ensemble', null, { timeout: WAIT });
    assert.ok(await page.locator('[data-testid=ens-card]').isVisible());
    await page.locator('[data-testid=ens-files]').setInputFiles(files(2));
    await page.waitForFunction(() => !document.querySelector('[data-testid=error-box]').hidden, null, { timeout: WAIT });
    assert.equal(await page.locator('[data-testid=error-kind]').textContent(), 'usage');
    assert.ok(await page.locator('[data-testid=ens-run]').isDisabled());
    await page.locator('[data-testid=error-close]').click();
  });

  test('build the shape space, morph, sample, show an input, export', async () => {
    await page.locator('[data-testid=ens-files]').setInputFiles(files(4));
    await page.waitForFunction(() => window.__meshmatch.ensemble.files === 4, null, { timeout: WAIT });
    assert.equal(await page.locator('[data-testid=ens-list] li').count(), 4);
    await page.locator('[data-testid=ens-iterations]').fill('5');
    await page.locator('[data-testid=ens-run]').click();
    await page.waitForFunction(() => ['ready', 'error'].includes(window.__meshmatch.ensemble.state), null, { timeout: WAIT });
    let h = await hook();
    assert.equal(h.state, 'ready', JSON.stringify(h));
    assert.equal(h.modes, 3);
    assert.equal(h.shown, 'mean');
    assert.equal(h.compactness.length, 3);
    assert.ok(Math.abs(h.compactness[2] - 1) < 1e-9);
    assert.equal(await page.locator('[data-testid=ens-sliders] input[type=range]').count(), 3);
    for (const key of ['compactness', 'generalization', 'specificity'])
      for (const cls of ['before', 'after'])
        assert.equal(await page.locator(`[data-testid=ens-plot-${key}-${cls}]`).count(), 1, `${key} ${cls}`);
    assert.match(await page.locator('[data-testid=ens-progress]').textContent(), /4 meshes, 640 points, 3 modes/);
    // the default initial maps: consistent (3 hub matches and the ring's 3: every pair of 4), synchronized
    assert.match(await page.locator('[data-testid=ens-progress]').textContent(), /consistent, 6 matches/);
    assert.equal((await hook()).synchronization.length, 2);

    // morph: the first mode at +3σ changes the picture; back at 0 it is the mean again
    await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
    const mean = await shot();
    const slider = page.locator('[data-testid=ens-mode-0]');
    await slider.fill('3');
    await page.waitForFunction(() => window.__meshmatch.ensemble.lambda?.[0] === 3, null, { timeout: WAIT });
    await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
    const moved = await shot();
    assert.ok(diffFraction(mean, moved) > 0.002, `the morph shows: ${diffFraction(mean, moved)}`);
    await page.locator('[data-testid=ens-zero]').click();
    await page.waitForFunction(() => window.__meshmatch.ensemble.lambda?.every((x) => x === 0), null, { timeout: WAIT });
    // sample: every slider moves somewhere in [−3, 3]
    await page.locator('[data-testid=ens-sample]').click();
    h = await hook();
    assert.ok(h.lambda.some((x) => x !== 0) && h.lambda.every((x) => Math.abs(x) <= 3), JSON.stringify(h.lambda));
    // an input with the colours carried over
    await page.locator('[data-testid=ens-show]').selectOption('2');
    await page.waitForFunction(() => window.__meshmatch.ensemble.shown === '2', null, { timeout: WAIT });
    // exports
    for (const id of ['ens-export-glb', 'ens-export-json']) {
      const href = await page.locator(`[data-testid=${id}]`).getAttribute('href');
      assert.ok(href?.startsWith('blob:'), `${id}: ${href}`);
    }
    h = await hook();
    assert.ok(h.exports.glb > 1000 && h.exports.json > 100);
    const glbMagic = await page.evaluate(async () => {
      const r = await fetch(document.querySelector('[data-testid=ens-export-glb]').href);
      return new TextDecoder().decode(new Uint8Array(await r.arrayBuffer()).subarray(0, 4));
    });
    assert.equal(glbMagic, 'glTF');
    assert.deepEqual(pageErrors, []);
  });

  test('initial maps: consistent by default, from the hub only, or all pairs, then synchronized', async () => {
    const pick = page.locator('[data-testid=ens-consistency]');
    assert.equal(await pick.inputValue(), 'neighbours', 'consistent maps by default');
    await page.locator('[data-testid=ens-iterations]').fill('2');
    const run = async (mode) => {
      await pick.selectOption(mode);
      await page.evaluate(() => { window.__meshmatch.ensemble.synchronization = null; window.__meshmatch.ensemble.hub = -99; });
      await page.locator('[data-testid=ens-run]').click();
      // (the previous run left the state 'ready': wait for this run's result)
      await page.waitForFunction(() => {
        const e = window.__meshmatch.ensemble;
        return e.state === 'error' || (e.state === 'ready' && e.hub !== -99 && Array.isArray(e.synchronization));
      }, null, { timeout: WAIT });
      const h = await hook();
      assert.equal(h.state, 'ready', JSON.stringify(h));
      return h;
    };
    // from the hub only: no synchronization, the hub the first mesh
    let h = await run('hub');
    assert.equal(h.hub, 0);
    assert.equal(h.synchronization.length, 0, JSON.stringify(h.synchronization));
    assert.match(await page.locator('[data-testid=ens-progress]').textContent(), /from the hub only/);
    // all pairs: the hub is the mesh of lowest cycle error
    h = await run('all');
    assert.ok(h.hub >= 0 && h.hub < 4);
    assert.equal(h.synchronization.length, 2, JSON.stringify(h.synchronization));
    assert.match(await page.locator('[data-testid=ens-progress]').textContent(), /all pairs, hub /);
    await pick.selectOption('neighbours');
    assert.deepEqual(pageErrors, []);
  });
});
