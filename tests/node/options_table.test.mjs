// The match options are declared once, in docs/match_options.json; every front end is checked
// against it here: the d.mts MatchOptions (names and documented defaults), meshmatch.mjs's
// validation (a wrong value of each option is a 'usage' error naming it), wasm/bindings.cpp
// (each key read in match()), and the CLI (each flag in the usage text, parsed by the match
// command, a bad value refused with exit 2 naming it). The defaults against core's
// MatchOptions{}: tests/core/matcher/test_match_options_table.cpp.
import assert from 'node:assert/strict';
import { spawnSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { after, before, test } from 'node:test';

import { api, nativeCli, root } from './helpers.mjs';

const table = JSON.parse(fs.readFileSync(path.join(root, 'docs', 'match_options.json'), 'utf8'));
const options = table.options;
const read = (...p) => fs.readFileSync(path.join(root, ...p), 'utf8');

// The members of `interface NAME { ... }` of the d.mts with the doc comment before each.
function interfaceMembers(src, name) {
  const start = src.indexOf(`export interface ${name} {`);
  assert.ok(start >= 0, `interface ${name}`);
  const body = src.slice(start, src.indexOf('\n}\n', start));
  const members = new Map();
  const re = /((?:\s*\/\*\*[\s\S]*?\*\/)?)\s*\n  ([a-zA-Z]+)\?:/g;
  let m, lastDoc = '';
  while ((m = re.exec(body))) {
    lastDoc = m[1].trim() || lastDoc;  // a member without its own comment shares the one before it
    members.set(m[2], m[1].trim() ? m[1] : lastDoc);
  }
  return members;
}

test('the d.mts MatchOptions has exactly the table\'s options, each with its default documented', () => {
  const members = interfaceMembers(read('wasm', 'meshmatch.d.mts'), 'MatchOptions');
  const names = [...members.keys()].filter((k) => k !== 'onProgress' && k !== 'signal').sort();
  assert.deepEqual(names, options.map((o) => o.js).sort());
  for (const o of options) {
    const doc = members.get(o.js).replace(/\s*\*\s*/g, ' ').replace(/(\d) (\d{3})/g, '$1$2');
    const d = typeof o.default === 'string' ? `'${o.default}'` : String(o.default);
    assert.ok(new RegExp(`default:? ${d.replace('.', '\\.')}(?![\\w.])`, 'i').test(doc) || (o.js === 'symmetricFlipsAlways' && /`symmetricFlipsAlways` \(default true\)/.test(doc)),
      `${o.js}: the d.mts does not say "default ${d}":\n${doc}`);
  }
});

test('wasm/bindings.cpp reads every option of the table in match(), and no other', () => {
  const src = read('wasm', 'bindings.cpp');
  const body = src.slice(src.indexOf('val match(int source_id, int target_id, val o, val progress)'), src.indexOf('mo.progress = forward_match_progress'));
  const keys = new Set([...body.matchAll(/(?:o\[|_in\()"([a-zA-Z]+)"/g)].map((m) => m[1]));
  assert.deepEqual([...keys].sort(), options.map((o) => o.js).sort());
});

function badValues(o) {
  if (o.type === 'bool') return ['yes', 1];
  if (o.type === 'enum') return ['nope', 3];
  const out = ['3', o.max + 1, o.min - 1];
  if (o.type === 'int') out.push(o.min + 0.5);
  return out;
}

let engine;
before(async () => { engine = await api.createEngine({ threads: false }); });
after(() => engine?.terminate());

test('meshmatch.mjs refuses a wrong value of every option with a usage error naming it', async () => {
  for (const o of options) {
    for (const v of badValues(o)) {
      await assert.rejects(engine.match(0, 0, { [o.js]: v }), (e) => {
        assert.equal(e.kind, 'usage', `${o.js} = ${JSON.stringify(v)}: ${e.message}`);
        assert.ok(e.message.includes(o.js), `${o.js} = ${JSON.stringify(v)}: "${e.message}" does not name it`);
        return true;
      });
    }
  }
});

test('the CLI: every flag of the table is in the usage and parsed by match; bad values are usage errors', () => {
  const usage = spawnSync(nativeCli, ['--help'], { encoding: 'utf8' });
  const text = usage.stdout + usage.stderr;
  const src = read('cli', 'match_command.cpp');
  const parseList = src.slice(src.indexOf('parse(argc, argv,'), src.indexOf(');', src.indexOf('parse(argc, argv,')));
  const declared = new Set([...parseList.matchAll(/"(--[a-z-]+)"/g)].map((m) => m[1]));
  const flags = options.filter((o) => o.cli).map((o) => o.cli);
  assert.deepEqual([...declared].sort(), [...flags, ...table.cli_io].sort(), 'match_command.cpp parses exactly the table\'s flags');
  for (const f of flags) assert.ok(text.includes(f), `${f} not in the usage text`);
  for (const o of options.filter((x) => x.cli && x.type !== 'bool')) {
    const bad = o.type === 'enum' ? 'nope' : String(o.max + 1);
    const r = spawnSync(nativeCli, ['match', 'a.off', 'b.off', '--out', 'x.txt', o.cli, bad], { encoding: 'utf8' });
    assert.equal(r.status, 2, `${o.cli} ${bad}: status ${r.status}\n${r.stderr}`);
    const err = JSON.parse(r.stderr.trim().split('\n').pop());
    assert.equal(err.kind, 'usage');
    assert.ok(err.error.includes(o.cli.slice(2)), `${o.cli} ${bad}: "${err.error}" does not name it`);
  }
});
