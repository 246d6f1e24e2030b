// Behaviour stays the same: the maps of a few pairs (the page's default pair, and a FAUST and
// a TOSCA pair of ../shared/data when present) must be byte-identical to the ones recorded in
// tests/data/map_checksums.json. A change that moves any map is measured first (bench/), then
// the checksums are updated with it.
import assert from 'node:assert/strict';
import { spawnSync } from 'node:child_process';
import { createHash } from 'node:crypto';
import { existsSync, mkdtempSync, readFileSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { dirname, join, resolve } from 'node:path';
import { test } from 'node:test';
import { fileURLToPath } from 'node:url';

const root = resolve(dirname(fileURLToPath(import.meta.url)), '..', '..');
const bin = join(root, 'build', 'native', 'meshmatch');
const table = JSON.parse(readFileSync(join(root, 'tests', 'data', 'map_checksums.json'), 'utf8'));
const md5 = (f) => createHash('md5').update(readFileSync(f)).digest('hex');

for (const p of table.pairs) {
  const src = resolve(root, p.source), tgt = resolve(root, p.target);
  const have = existsSync(src) && existsSync(tgt);
  test(`the maps of ${p.source} → ${p.target} are unchanged`, { skip: !have && `${p.source} is not present` }, () => {
    const tmp = mkdtempSync(join(tmpdir(), 'meshmatch-checksum-'));
    try {
      const out = { map: join(tmp, 'map.txt'), reverse: join(tmp, 'rev.txt'), points: join(tmp, 'pts.txt') };
      const r = spawnSync(bin, ['match', src, tgt, '--out', out.map, '--out-reverse', out.reverse, '--out-points', out.points],
        { encoding: 'utf8', timeout: 300_000 });
      assert.equal(r.status, 0, r.stderr);
      for (const k of ['map', 'reverse', 'points']) assert.equal(md5(out[k]), p[k], `${k} of ${p.source} → ${p.target}`);
    } finally {
      rmSync(tmp, { recursive: true, force: true });
    }
  });
}
