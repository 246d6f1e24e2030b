// meshmatch from TypeScript (ESM, Node 20): the types come from the package's meshmatch.d.mts.
//
//   npx tsc -p examples/typescript && node examples/typescript/match.mjs SOURCE TARGET
//
// tests/package type-checks this file with `tsc --noEmit` against the packed npm package.
import { readFileSync } from 'node:fs';

import { createEngine, formatFromName, MeshmatchError } from 'meshmatch';
import type { Engine, Match, MatchOptions, MatchProgressEvent, SurfacePoints } from 'meshmatch';

function pointOf(points: SurfacePoints, vertex: number): { face: number; barycentric: [number, number, number] } {
  const b = points.barycentric;
  return { face: points.faces[vertex], barycentric: [b[3 * vertex], b[3 * vertex + 1], b[3 * vertex + 2]] };
}

async function main(source: string, target: string): Promise<void> {
  const engine: Engine = await createEngine({ threads: 'auto' });
  try {
    const a = await engine.loadMesh(readFileSync(source), formatFromName(source));
    const b = await engine.loadMesh(readFileSync(target), formatFromName(target));
    const options: MatchOptions = {
      kBest: 8,
      refine: true,
      finalistScore: 'guarded',
      onProgress: (p: MatchProgressEvent) => console.error(`${p.stage} ${(100 * p.fraction).toFixed(0)} %`),
    };
    const m: Match = await engine.match(a.id, b.id, options);
    const map: Int32Array = m.sourceToTarget;
    console.log(JSON.stringify({
      vertices: map.length,
      chosen: m.chosen,
      certified: m.qap.certified,
      firstPoint: pointOf(m.sourceToTargetPoints, 0),
      seconds: m.seconds,
    }));
  } catch (e) {
    if (e instanceof MeshmatchError) console.error(`${e.kind}: ${e.message}`);
    throw e;
  } finally {
    engine.terminate();
  }
}

const [source, target] = process.argv.slice(2);
if (!source || !target) throw new Error('usage: match.mjs SOURCE TARGET');
await main(source, target);
