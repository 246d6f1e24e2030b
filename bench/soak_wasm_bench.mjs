#!/usr/bin/env node
// Soak benchmark (issue 34 item 5), WebAssembly: many mixed jobs in one engine, as a page that
// stays open sees them, and whether memory grows. The native counterpart is bench/soak_bench.cpp
// (meshmatch_bench_soak), with the same cycle.
//
//   node bench/soak_wasm_bench.mjs [--jobs 200] [--max-vertices 1500] [--builds st,mt] [SOURCE TARGET]
//
// A cycle of five jobs, repeated until --jobs jobs ran: load (both meshes), spectrum (k = 30 of
// the source), geodesics (16 landmark heat fields on the target), match (simplified to
// --max-vertices), free (the match and the older pair of meshes; one pair stays loaded). After
// every cycle: the engine's heap in use (malloc's count, memoryStats().wasmHeapInUseBytes), the
// WebAssembly memory size (wasmHeapBytes: it only grows) and this process's RSS (Node, the
// worker and its heap; sampled after a full garbage collection of this thread, --no-gc: not,
// so it includes the results not yet collected). Printed: the samples and the growth from the end of the warm-up
// (cycle 4) to the last cycle, target ≤ 5 %. Needs dist/meshmatch (scripts/build_wasm.sh).
import fs from 'node:fs';
import v8 from 'node:v8';
import vm from 'node:vm';
import path from 'node:path';
import { argParser, root } from './cli_args.mjs';

const { args, opt } = argParser();
const jobs = Number(opt('--jobs', '200'));
const maxVertices = Number(opt('--max-vertices', '1500'));
const builds = opt('--builds', 'st,mt').split(',').filter(Boolean);
// --expose-gc on the command line is refused by worker_threads (execArgv): set it at run time.
let gc = null;
if (!args.includes('--no-gc')) {
  v8.setFlagsFromString('--expose-gc');
  gc = vm.runInNewContext('gc');
}
const positional = args.filter((a) => a !== '--no-gc');
const files = positional.length === 2 ? positional.map((a) => path.resolve(a))
  : [path.join(root, 'web', 'assets', 'default_a.glb'), path.join(root, 'web', 'assets', 'default_b.glb')];
const { createEngine, formatFromName } = await import(path.join(root, 'dist', 'meshmatch', 'meshmatch.mjs'));
const bytes = files.map((f) => fs.readFileSync(f));
const formats = files.map((f) => formatFromName(f));
const MB = (b) => (b / 1e6).toFixed(2).padStart(9);
let worst = 0, failedAll = 0;

for (const build of builds) {
  const engine = await createEngine({ threads: build === 'mt' });
  const live = [];
  const heap = [], size = [], rss = [];
  let done = 0, failed = 0, match = null;
  const t0 = performance.now();
  console.log(`\n${build} build (${engine.threaded ? 'threaded' : 'single-threaded'}): ${jobs} jobs`);
  console.log('cycle  jobs  heap in use MB  wasm memory MB  RSS MB');
  while (done < jobs) {
    for (let step = 0; step < 5 && done < jobs; ++step, ++done) {
      try {
        if (step === 0) {
          live.push([await engine.loadMesh(bytes[0], formats[0]), await engine.loadMesh(bytes[1], formats[1])]);
        } else if (step === 1) {
          const r = await engine.spectrum(live.at(-1)[0].id, { k: 30, vectors: true });
          if (r.eigenvalues.length !== 30) failed++;
        } else if (step === 2) {
          const r = await engine.landmarks(live.at(-1)[1].id, { count: 16 });
          if (r.landmarks.length !== 16) failed++;
        } else if (step === 3) {
          match = await engine.match(live.at(-1)[0].id, live.at(-1)[1].id, { maxVertices });
          if (match.sourceToTarget.length !== live.at(-1)[0].report.vertices) failed++;
        } else {
          if (match) await engine.freeMatch(match.id);
          match = null;
          if (live.length > 1) for (const m of live.shift()) await engine.freeMesh(m.id);
        }
      } catch (e) {
        console.error(`job ${done} failed: ${e.kind}: ${e.message}`);
        failed++;
      }
    }
    gc?.();
    const s = await engine.memoryStats();
    heap.push(s.wasmHeapInUseBytes);
    size.push(s.wasmHeapBytes);
    rss.push(process.memoryUsage().rss);
    console.log(`${String(heap.length).padStart(5)}  ${String(done).padStart(4)}  ${MB(heap.at(-1)).padStart(14)}  ${MB(size.at(-1)).padStart(14)}  ${MB(rss.at(-1)).padStart(6)}`);
  }
  engine.terminate();
  const w = Math.min(3, heap.length - 1);
  const g = (a) => ((a.at(-1) - a[w]) / a[w]) * 100;
  const secs = (performance.now() - t0) / 1000;
  console.log(`${build}: ${done} jobs in ${secs.toFixed(1)} s, ${failed} failed; from cycle ${w + 1} to ${heap.length}: ` +
    `heap in use ${g(heap) >= 0 ? '+' : ''}${g(heap).toFixed(2)} %, wasm memory ${g(size) >= 0 ? '+' : ''}${g(size).toFixed(2)} %, ` +
    `RSS ${g(rss) >= 0 ? '+' : ''}${g(rss).toFixed(2)} % (target <= 5 %)`);
  worst = Math.max(worst, g(heap), g(size));
  failedAll += failed;
}
process.exit(failedAll === 0 && worst <= 5 ? 0 : 1);
