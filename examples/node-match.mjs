#!/usr/bin/env node
// meshmatch example: the automatic matcher in Node 20.
//
//   node examples/node-match.mjs SOURCE TARGET [--threads] [--k-best K]
//
// SOURCE / TARGET: meshes (.off .ply .obj .gltf .glb). Without them, the default pair of the
// meshmatch repository (web/assets/default_{a,b}.glb; not part of the npm package) is used.
// Prints a JSON summary: vertex counts, the QAP certificate and its k best solutions, the
// sparse and dense correspondence counts, seconds per stage and the engine's memory.
//
// In a project that installed the package: `import { createEngine } from 'meshmatch'`.
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

import { createEngine, formatFromName } from 'meshmatch';

const args = process.argv.slice(2);
const flag = (name) => {
  const i = args.indexOf(name);
  if (i < 0) return undefined;
  args.splice(i, 1);
  return true;
};
const option = (name) => {
  const i = args.indexOf(name);
  if (i < 0 || i + 1 >= args.length) return undefined;
  const [, v] = args.splice(i, 2);
  return v;
};
const threads = flag('--threads') ?? false;
const kBest = Number(option('--k-best') ?? 3);
const here = path.dirname(fileURLToPath(import.meta.url));
const [source = path.join(here, '..', 'web', 'assets', 'default_a.glb'),
  target = path.join(here, '..', 'web', 'assets', 'default_b.glb')] = args;

const engine = await createEngine({ threads });
try {
  const a = await engine.loadMesh(fs.readFileSync(source), formatFromName(source));
  const b = await engine.loadMesh(fs.readFileSync(target), formatFromName(target));
  const stages = [];
  const m = await engine.match(a.id, b.id, {
    kBest,
    onProgress: ({ stage }) => { if (stages.at(-1) !== stage) stages.push(stage); },
  });
  const { wasmHeapBytes } = await engine.memoryStats();
  console.log(JSON.stringify({
    source: { file: path.basename(source), vertices: a.report.vertices },
    target: { file: path.basename(target), vertices: b.report.vertices },
    threaded: engine.threaded,
    stages,
    featurePoints: m.sourceFeatures.length,
    qap: { lowerBound: m.qap.lowerBound, upperBound: m.qap.upperBound, gap: m.qap.gap, certified: m.qap.certified },
    // the k best QAP solutions' costs; symmetric flips of them (if the best was a mirror image) after them
    solutions: m.solutions.filter((s) => s.flippedFrom < 0).map((s) => s.cost),
    flips: m.solutions.filter((s) => s.flippedFrom >= 0).length,
    chosen: m.chosen,
    sparse: m.sparse.length / 2,
    dense: m.dense.length / 2,
    sourceToTarget: m.sourceToTarget.length,
    targetToSource: m.targetToSource.length,
    // the first few entries of the dense map (source vertex → target vertex)
    head: Array.from(m.sourceToTarget.slice(0, 5)),
    // the refine stage (precise maps) and the first source vertex's point on the target:
    // a face of the target and barycentric coordinates of its three corners
    refinement: m.refinement,
    firstPoint: m.sourceToTargetPoints
      ? { face: m.sourceToTargetPoints.faces[0], barycentric: Array.from(m.sourceToTargetPoints.barycentric.slice(0, 3)) }
      : null,
    seconds: m.seconds,
    wasmHeapBytes,
  }, null, 2));
} catch (e) {
  console.error(JSON.stringify({ error: e.message, kind: e.kind ?? (e.code === 'ENOENT' ? 'io' : 'internal') }));
  process.exitCode = 1;
} finally {
  engine.terminate();
}
