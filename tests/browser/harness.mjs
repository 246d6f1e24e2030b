// Shared setup of the browser tests: scripts/serve.mjs on a random port, headless Chromium
// (playwright-core, /usr/bin/chromium or $CHROMIUM) with software WebGL, recording of console
// errors, page errors and every request; a small PNG decoder for canvas screenshots.
import assert from 'node:assert/strict';
import { spawn, execFileSync } from 'node:child_process';
import { existsSync } from 'node:fs';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import { inflateSync } from 'node:zlib';
import { chromium } from 'playwright-core';

export const ROOT = resolve(dirname(fileURLToPath(import.meta.url)), '..', '..');
export const CHROMIUM = process.env.CHROMIUM ?? '/usr/bin/chromium';

/**
 * Starts the server and a browser page. Returns { origin, page, context, requests, consoleErrors, pageErrors, close }.
 * `viewport` and `acceptDownloads` go to the browser context.
 */
export async function openPage({ viewport = { width: 1400, height: 860 }, acceptDownloads = true } = {}) {
  if (!existsSync(join(ROOT, 'dist', 'index.html'))) {
    execFileSync('bash', [join(ROOT, 'scripts', 'build_web.sh')], { cwd: ROOT, stdio: 'inherit' });
  }
  assert.ok(existsSync(join(ROOT, 'dist', 'meshmatch', 'meshmatch.mjs')),
    'dist/meshmatch/meshmatch.mjs is missing: run scripts/build_wasm.sh');
  assert.ok(existsSync(CHROMIUM), `${CHROMIUM} is missing`);
  const server = spawn(process.execPath, [join(ROOT, 'scripts', 'serve.mjs'), '0'], {
    cwd: ROOT, stdio: ['ignore', 'pipe', 'pipe'],
  });
  const killServer = () => { if (server.exitCode === null) server.kill('SIGTERM'); };
  process.on('exit', killServer);
  const origin = await new Promise((res, rej) => {
    let out = '', err = '';
    const timer = setTimeout(() => rej(new Error(`serve.mjs did not start: ${out} ${err}`)), 15_000);
    server.stderr.on('data', (d) => { err += d; });
    server.stdout.on('data', (d) => {
      out += d;
      const m = /meshmatch: serving (http:\/\/127\.0\.0\.1:\d+)\/\n/.exec(out);
      if (m) { clearTimeout(timer); res(m[1]); }
    });
    server.on('exit', (code) => { clearTimeout(timer); rej(new Error(`serve.mjs exited (${code}): ${err}`)); });
  });
  const browser = await chromium.launch({
    executablePath: CHROMIUM,
    headless: true,
    args: ['--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
      '--disable-background-networking', '--disable-component-update', '--disable-sync',
      '--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
  });
  // chromium.launch gives the browser a fresh temporary user data dir (removed on close).
  const context = await browser.newContext({ viewport, deviceScaleFactor: 1, acceptDownloads });
  const requests = [], consoleErrors = [], pageErrors = [];
  const onConsole = (where) => (msg) => {
    if (msg.type() === 'error') consoleErrors.push(`${where}: ${msg.text()}`);
  };
  context.on('request', (r) => requests.push(r.url()));
  context.on('console', onConsole('context'));
  context.on('weberror', (e) => pageErrors.push(`weberror: ${e.error()?.message ?? e}`));
  const page = await context.newPage();
  page.setDefaultTimeout(120_000); // actions never wait forever
  page.on('pageerror', (e) => pageErrors.push(`pageerror: ${e.message}`));
  page.on('worker', (w) => w.on('console', onConsole(`worker ${w.url()}`)));
  page.on('crash', () => pageErrors.push('page crashed'));
  async function close() {
    try { await context.close(); } catch { /* ignore */ }
    try { await browser.close(); } catch { /* ignore */ }
    if (server.exitCode === null) {
      const exited = new Promise((r) => server.once('exit', r));
      server.kill('SIGTERM');
      await Promise.race([exited, new Promise((r) => setTimeout(r, 3000))]);
      if (server.exitCode === null) server.kill('SIGKILL');
    }
    process.off('exit', killServer);
  }
  return { origin, page, context, requests, consoleErrors, pageErrors, close };
}

/** Asserts that every recorded request stayed on the test server (or blob:/data: URLs of it). */
export function assertLocalRequests(requests, origin) {
  assert.ok(requests.length > 5, 'requests were recorded');
  const bad = requests.filter((u) => !(u.startsWith(origin + '/') || u.startsWith(`blob:${origin}/`) || u.startsWith('data:')));
  assert.deepEqual(bad, []);
  assert.ok(origin.startsWith('http://127.0.0.1:'), origin);
}

// ------------------------------------------------------------------ PNG decoding (8-bit, no interlace)
export function decodePng(buf) {
  const sig = [137, 80, 78, 71, 13, 10, 26, 10];
  assert.ok(sig.every((b, i) => buf[i] === b), 'not a PNG');
  let off = 8, width = 0, height = 0, depth = 0, ctype = 0, interlace = 0;
  const idat = [];
  while (off < buf.length) {
    const len = buf.readUInt32BE(off);
    const type = buf.toString('latin1', off + 4, off + 8);
    const data = buf.subarray(off + 8, off + 8 + len);
    if (type === 'IHDR') {
      width = data.readUInt32BE(0); height = data.readUInt32BE(4);
      depth = data[8]; ctype = data[9]; interlace = data[12];
    } else if (type === 'IDAT') idat.push(data);
    else if (type === 'IEND') break;
    off += 12 + len;
  }
  assert.equal(depth, 8, 'PNG bit depth');
  assert.equal(interlace, 0, 'PNG interlace');
  const channels = { 0: 1, 2: 3, 4: 2, 6: 4 }[ctype];
  assert.ok(channels, `PNG color type ${ctype}`);
  const raw = inflateSync(Buffer.concat(idat));
  const stride = width * channels;
  const px = Buffer.alloc(height * stride);
  for (let y = 0; y < height; y++) {
    const f = raw[y * (stride + 1)];
    const src = raw.subarray(y * (stride + 1) + 1, (y + 1) * (stride + 1));
    const dst = px.subarray(y * stride, (y + 1) * stride);
    const up = y > 0 ? px.subarray((y - 1) * stride, y * stride) : null;
    for (let x = 0; x < stride; x++) {
      const a = x >= channels ? dst[x - channels] : 0;
      const b = up ? up[x] : 0;
      const c = up && x >= channels ? up[x - channels] : 0;
      let v = src[x];
      if (f === 1) v += a;
      else if (f === 2) v += b;
      else if (f === 3) v += (a + b) >> 1;
      else if (f === 4) {
        const p = a + b - c, pa = Math.abs(p - a), pb = Math.abs(p - b), pc = Math.abs(p - c);
        v += pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
      } else if (f !== 0) throw new Error(`PNG filter ${f}`);
      dst[x] = v & 255;
    }
  }
  const rgb = new Uint8Array(width * height * 3);
  for (let i = 0; i < width * height; i++) {
    for (let c = 0; c < 3; c++) rgb[i * 3 + c] = channels >= 3 ? px[i * channels + c] : px[i * channels];
  }
  return { width, height, rgb };
}

/** Saturated (coloured) pixels and distinct colour buckets of a picture. */
export function pictureStats(img) {
  const n = img.width * img.height;
  let saturated = 0;
  const buckets = new Set();
  for (let i = 0; i < n; i++) {
    const r = img.rgb[i * 3], g = img.rgb[i * 3 + 1], b = img.rgb[i * 3 + 2];
    const sat = Math.max(r, g, b) - Math.min(r, g, b);
    if (sat > 70) saturated++;
    if (sat > 40 || Math.max(r, g, b) > 120) buckets.add((r >> 4) << 8 | (g >> 4) << 4 | (b >> 4));
  }
  return { n, saturated, colours: buckets.size };
}

export function diffFraction(a, b) {
  assert.equal(a.width, b.width);
  assert.equal(a.height, b.height);
  let d = 0;
  const n = a.width * a.height;
  for (let i = 0; i < n; i++) {
    const e = Math.abs(a.rgb[i * 3] - b.rgb[i * 3]) + Math.abs(a.rgb[i * 3 + 1] - b.rgb[i * 3 + 1]) +
      Math.abs(a.rgb[i * 3 + 2] - b.rgb[i * 3 + 2]);
    if (e > 30) d++;
  }
  return d / n;
}

/** Deterministic pseudo-random bytes (xorshift32). */
export function randomBytes(n, seed = 0x1234567) {
  const out = Buffer.alloc(n);
  let x = seed;
  for (let i = 0; i < n; i++) {
    x ^= x << 13; x >>>= 0; x ^= x >>> 17; x ^= x << 5; x >>>= 0;
    out[i] = x & 255;
  }
  return out;
}
