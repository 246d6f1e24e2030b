// The repository's layout rules (README "Layout"), checked so they cannot erode: the core's
// public headers live under core/include/meshmatch/<area>/ and its sources mirror them; nothing
// includes a core header by a bare quoted name; the core has no Emscripten include; no page
// module is over ~800 lines.
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { test } from 'node:test';

import { root } from './helpers.mjs';

function files(dir, ext) {
  const out = [];
  for (const e of fs.readdirSync(path.join(root, dir), { withFileTypes: true })) {
    const p = path.join(dir, e.name);
    if (e.isDirectory()) out.push(...files(p, ext));
    else if (ext.some((x) => e.name.endsWith(x))) out.push(p);
  }
  return out;
}

test('core: public headers by area, sources mirroring them, no Emscripten', () => {
  const headers = files('core/include/meshmatch', ['.h']);
  assert.ok(headers.length > 30, `${headers.length} headers`);
  const areas = new Set(headers.map((h) => path.basename(path.dirname(h))));
  for (const a of ['util', 'io', 'mesh', 'operators', 'geodesic', 'spectral', 'qap', 'maps', 'matcher']) assert.ok(areas.has(a), a);
  for (const src of files('core/src', ['.cpp'])) {
    const area = path.basename(path.dirname(src));
    assert.ok(areas.has(area), `${src}: no include/meshmatch/${area}/`);
  }
  for (const f of files('core', ['.h', '.cpp'])) assert.doesNotMatch(fs.readFileSync(path.join(root, f), 'utf8'), /#include\s*[<"]emscripten/, f);
});

test('consumers include core headers as <meshmatch/<area>/x.h>', () => {
  const core = new Set(files('core/include/meshmatch', ['.h']).map((h) => path.basename(h)));
  for (const dir of ['cli', 'wasm', 'bench', 'tests/core', 'core']) {
    for (const f of files(dir, ['.h', '.cpp'])) {
      for (const m of fs.readFileSync(path.join(root, f), 'utf8').matchAll(/#include "([^"]+)"/g))
        assert.ok(!core.has(path.basename(m[1])), `${f}: #include "${m[1]}" (use <meshmatch/…>)`);
    }
  }
});

test('no page module is over ~800 lines', () => {
  for (const f of files('web', ['.mjs'])) {
    const n = fs.readFileSync(path.join(root, f), 'utf8').split('\n').length;
    assert.ok(n <= 850, `${f}: ${n} lines`);
  }
});
