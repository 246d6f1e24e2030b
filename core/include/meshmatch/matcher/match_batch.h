// meshmatch — several independent matcher runs (an ensemble's hub → input matches, thesis
// ch. 4.3 / ch. 7) at once, one thread each.
//
// A single match keeps two cores busy only part of the time (its prepare stage, the finalists'
// phases and the feature fields run in parallel, the QAM search, the trilaterations and most
// of the refine stage do not: 7.5 s CPU in 4.5 s wall for a FAUST 5k pair natively). Matches
// of different pairs share nothing, so running them side by side, each on one thread, fills the
// cores. Each match is deterministic and the same on one thread as on several
// (tests/core/matcher/test_matcher.cpp), so the results do not depend on how the jobs are
// spread.
//
// With T threads, count mod T jobs run first, one after the other with every thread (run side
// by side at the end they would leave threads idle), the rest in rounds of T, one thread each.
//
// Progress and cancellation are reported from the calling thread only (the WASM build's
// progress callback is JavaScript, callable from the worker's own thread only): it waits, polling
// the jobs' progress every 50 ms. A job's error is rethrown here after every thread has
// stopped; with several, the one of the lowest job index (the error a run one after the other
// would have met first): jobs after it are cancelled, jobs before it run to their end.
#pragma once

#include <cstddef>
#include <functional>

#include <meshmatch/matcher/matcher.h>

namespace meshmatch {

struct MatchBatchOptions {
  // Jobs at once, each on one thread: 0 = the threads MatchOptions::threads allows (0: the
  // hardware's), within parallel.h's caps; at most the job count. 1: one after the other on the
  // calling thread, each match with MatchOptions::threads.
  int concurrent = 0;
  // One at a time where a job's meshes have more vertices than this (the memory of several
  // matches at once: a 28k pair's threaded WASM heap is ~0.5 GB).
  int concurrent_max_vertices = 30000;
};

// Runs job(k, options) for k in [0, count): the job builds its Matcher with `options` (the
// given ones, with threads and progress set by the batch) and runs it; it must touch only its
// own outputs. vertices(k): the larger vertex count of job k's meshes (concurrent_max_vertices).
// progress(fraction of all jobs) is called from the calling thread; false cancels (Error
// Cancelled). Returns the jobs run at once (1: one after the other). Measured (bench/README
// "Ensembles", 2-core VM): a FAUST 5k match on one thread beside another takes ~10.75 s against
// 9.8 s alone (single-threaded WASM), so the gain is modest: ten shapes' match stage 64.3 →
// 60.5 s in threaded WASM, five shapes' 18.4 → 17.1 s natively. Peak memory: the matches at once.
int run_match_batch(std::size_t count, const MatchOptions& options,
                    const std::function<void(std::size_t k, const MatchOptions& options)>& job,
                    const std::function<long long(std::size_t k)>& vertices, const std::function<bool(double)>& progress,
                    const MatchBatchOptions& batch = {});

}  // namespace meshmatch
