// The match result is declared once, in docs/match_result.json: each field's CLI report name
// (snake_case) and JS Match name (camelCase). This test matches the default pair with the
// native CLI and with the engine (single-threaded build), then checks that every field of
// either side is in the table, that every shared field exists on both sides, and that the two
// front ends agree on its value (equal, or within 1e-9 relative where marked "close").
import assert from 'node:assert/strict';
import { spawnSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { after, before, test } from 'node:test';

import { api, DEFAULT_A, DEFAULT_B, nativeCli, root, tmpDir } from './helpers.mjs';

const table = JSON.parse(fs.readFileSync(path.join(root, 'docs', 'match_result.json'), 'utf8'));

// Flattened field names: nested objects joined by '.', arrays of objects as 'name[]'.
function fields(o, p = '', out = new Set()) {
  for (const [k, v] of Object.entries(o)) {
    const key = p ? `${p}.${k}` : k;
    if (v && typeof v === 'object' && !ArrayBuffer.isView(v) && !Array.isArray(v)) fields(v, key, out);
    else if (Array.isArray(v) && v.length && v[0] && typeof v[0] === 'object' && !Array.isArray(v[0]) && !ArrayBuffer.isView(v[0])) fields(v[0], `${key}[]`, out);
    else out.add(key);
  }
  return out;
}
// The value at a flattened name; 'a[].b' gives the array of every element's b.
function valueAt(o, name) {
  const [head, ...rest] = name.split('[].');
  let v = head.split('.').reduce((x, k) => (x == null ? undefined : x[k]), o);
  if (rest.length) v = v?.map((e) => valueAt(e, rest.join('[].')));
  return v;
}
const plain = (v) => (ArrayBuffer.isView(v) ? Array.from(v) : Array.isArray(v) ? v.map(plain) : v);
const num = (x) => (x === null ? NaN : x);  // the CLI's JSON writes NaN as null
function agree(a, b, mode, what) {
  a = plain(a), b = plain(b);
  if (Array.isArray(a) || Array.isArray(b)) {
    assert.ok(Array.isArray(a) && Array.isArray(b), `${what}: ${JSON.stringify(a)} vs ${JSON.stringify(b)}`);
    assert.equal(a.length, b.length, `${what}: lengths`);
    a.forEach((x, i) => agree(x, b[i], mode, `${what}[${i}]`));
    return;
  }
  if (mode === 'close' && typeof num(a) === 'number' && typeof num(b) === 'number') {
    const x = num(a), y = num(b);
    if (Number.isNaN(x) || Number.isNaN(y)) assert.ok(Number.isNaN(x) && Number.isNaN(y), `${what}: ${a} vs ${b}`);
    else assert.ok(Math.abs(x - y) <= 1e-9 * Math.max(1, Math.abs(x), Math.abs(y)), `${what}: ${a} vs ${b}`);
    return;
  }
  assert.deepEqual(a, b, what);
}
const snake = (s) => s.replace(/[A-Z]/g, (c) => `_${c.toLowerCase()}`);

let cliReport, js, tmp, cliMap;
before(async () => {
  tmp = tmpDir();
  cliMap = path.join(tmp, 'map.txt');
  const rep = path.join(tmp, 'report.json');
  const r = spawnSync(nativeCli, ['match', DEFAULT_A, DEFAULT_B, '--out', cliMap, '--report', rep], { encoding: 'utf8', timeout: 300000 });
  assert.equal(r.status, 0, r.stderr);
  cliReport = JSON.parse(fs.readFileSync(rep, 'utf8'));
  const engine = await api.createEngine({ threads: false });
  try {
    const a = await engine.loadMesh(fs.readFileSync(DEFAULT_A), 'glb'), b = await engine.loadMesh(fs.readFileSync(DEFAULT_B), 'glb');
    js = await engine.match(a.id, b.id);
  } finally {
    engine.terminate();
  }
});
after(() => fs.rmSync(tmp, { recursive: true, force: true }));

const inTable = (side, key) => table.shared.some((e) => e[side] === key) || table.shared_prefixes.some((e) => key.startsWith(e[side])) ||
  Object.hasOwn(table[`${side}_only`], key);

test('every field of the CLI report and of the JS Match is in docs/match_result.json', () => {
  for (const k of fields(cliReport)) assert.ok(inTable('cli', k), `CLI report field ${k} is not in docs/match_result.json`);
  for (const k of fields(js)) assert.ok(inTable('js', k), `JS Match field ${k} is not in docs/match_result.json`);
  const cli = fields(cliReport), jsf = fields(js);
  for (const k of Object.keys(table.cli_only)) assert.ok(cli.has(k), `cli_only ${k} is not in the report`);
  for (const k of Object.keys(table.js_only)) assert.ok(jsf.has(k), `js_only ${k} is not in the JS Match`);
});

test('both front ends give the same result on the default pair, field by field', () => {
  for (const e of table.shared) {
    const c = valueAt(cliReport, e.cli), j = valueAt(js, e.js);
    assert.ok(c !== undefined, `CLI ${e.cli} missing`);
    assert.ok(j !== undefined, `JS ${e.js} missing`);
    if (e.compare === 'none') continue;
    agree(e.cli === 'sparse' ? c.flat() : c, j, e.compare, `${e.cli} ↔ ${e.js}`);
  }
  for (const p of table.shared_prefixes) {
    for (const k of fields(js)) {
      if (!k.startsWith(p.js)) continue;
      const ck = p.cli + snake(k.slice(p.js.length));
      assert.ok(valueAt(cliReport, ck) !== undefined, `CLI ${ck} missing (for JS ${k})`);
      if (k.endsWith('seconds')) continue;
      agree(valueAt(cliReport, ck), valueAt(js, k), k.endsWith('areaMatched') ? 'close' : p.compare, `${ck} ↔ ${k}`);
    }
  }
  // and the maps themselves (the CLI's --out file against sourceToTarget)
  const map = fs.readFileSync(cliMap, 'utf8').trim().split('\n').map(Number);
  assert.deepEqual(map, Array.from(js.sourceToTarget));
});
