// Soak benchmark (issue 34 item 5), native: many mixed jobs in one process, as a long-lived
// engine sees them, and whether memory grows.
//
//   meshmatch_bench_soak [--jobs 200] [--max-vertices 1500] [SOURCE TARGET]
//
// A cycle of five jobs, repeated until --jobs jobs ran: load (both meshes parsed from their
// bytes into a live set), spectrum (k = 30 of the source), geodesics (16 landmark heat fields
// and their bounds on the target), match (the automatic matcher on the pair, simplified to
// --max-vertices so a job takes about a second), free (the oldest pair of the live set). The
// meshes default to the page's default pair (web/assets). After every cycle (when the live set
// is back to its steady size) it samples the heap in use (glibc mallinfo2: arena + mmapped
// bytes in use) and the resident set (/proc/self/statm). Printed: the samples, and the growth
// from the end of the warm-up (cycle 4) to the last cycle, target ≤ 5 % (issue 34).
// The WebAssembly counterpart is bench/soak_wasm_bench.mjs.
#include <malloc.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <fstream>
#include <iostream>
#include <iterator>
#include <string>
#include <vector>

#include <meshmatch/geodesic/geodesic_bounds.h>
#include <meshmatch/geodesic/geodesic_distance.h>
#include <meshmatch/io/mesh_io.h>
#include <meshmatch/matcher/matcher.h>
#include <meshmatch/spectral/spectrum.h>

using namespace meshmatch;

namespace {

std::vector<std::uint8_t> file_bytes(const std::string& p) {
  std::ifstream f(p, std::ios::binary);
  if (!f) {
    std::cerr << "soak: cannot read " << p << "\n";
    std::exit(1);
  }
  return std::vector<std::uint8_t>(std::istreambuf_iterator<char>(f), {});
}

double heap_in_use() {
  const struct mallinfo2 m = mallinfo2();
  return static_cast<double>(m.uordblks + m.hblkhd);
}

double rss() {
  std::ifstream f("/proc/self/statm");
  double size = 0, resident = 0;
  f >> size >> resident;
  return resident * static_cast<double>(sysconf(_SC_PAGESIZE));
}

}  // namespace

int main(int argc, char** argv) {
  int jobs = 200, max_vertices = 1500;
  std::vector<std::string> files;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--jobs" && i + 1 < argc) jobs = std::atoi(argv[++i]);
    else if (a == "--max-vertices" && i + 1 < argc) max_vertices = std::atoi(argv[++i]);
    else files.push_back(a);
  }
  if (files.empty()) files = {std::string(MESHMATCH_SOURCE_DIR) + "/web/assets/default_a.glb",
                              std::string(MESHMATCH_SOURCE_DIR) + "/web/assets/default_b.glb"};
  if (files.size() != 2 || jobs < 25) {
    std::cerr << "usage: meshmatch_bench_soak [--jobs N>=25] [--max-vertices N] [SOURCE TARGET]\n";
    return 2;
  }
  const std::vector<std::uint8_t> a = file_bytes(files[0]), b = file_bytes(files[1]);
  const MeshFormat fa = format_from_name(files[0]), fb = format_from_name(files[1]);

  std::deque<std::pair<Mesh, Mesh>> live;
  std::vector<double> heap, res;
  int done = 0, failed = 0;
  const auto t0 = std::chrono::steady_clock::now();
  std::printf("cycle  jobs  heap in use MB  RSS MB\n");
  while (done < jobs) {
    for (int step = 0; step < 5 && done < jobs; ++step, ++done) {
      try {
        switch (step) {
          case 0:
            live.emplace_back(read_mesh(a.data(), a.size(), fa), read_mesh(b.data(), b.size(), fb));
            break;
          case 1: {
            SpectrumOptions so;
            so.k = 30;
            const SpectrumResult r = mesh_spectrum(live.back().first, so);
            if (r.eigenvalues.size() != 30) ++failed;
            break;
          }
          case 2: {
            const GeodesicFieldSolver solver(live.back().second);
            LandmarkOptions lo;
            lo.count = 16;
            const LandmarkBoundsResult r = landmark_bounds(solver, lo);
            if (r.bounds.landmarks().size() != 16) ++failed;
            break;
          }
          case 3: {
            MatchOptions mo;
            mo.max_vertices = max_vertices;
            Matcher m(live.back().first, live.back().second, mo);
            m.run();
            if (m.result().source_to_target.size() != static_cast<std::size_t>(live.back().first.num_vertices())) ++failed;
            break;
          }
          case 4:
            if (live.size() > 1) live.pop_front();  // keeps one pair loaded, as a page does
            break;
        }
      } catch (const std::exception& e) {
        std::fprintf(stderr, "job %d failed: %s\n", done, e.what());
        ++failed;
      }
    }
    malloc_trim(0);
    heap.push_back(heap_in_use());
    res.push_back(rss());
    std::printf("%5zu  %4d  %14.2f  %6.1f\n", heap.size(), done, heap.back() / 1e6, res.back() / 1e6);
    std::fflush(stdout);
  }
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const std::size_t w = std::min<std::size_t>(3, heap.size() - 1);  // the 4th cycle ends the warm-up
  const double gh = (heap.back() - heap[w]) / heap[w] * 100, gr = (res.back() - res[w]) / res[w] * 100;
  std::printf("\n%d jobs in %.1f s, %d failed; from cycle %zu to %zu: heap in use %+.2f %%, RSS %+.2f %% (target <= 5 %%)\n",
              done, secs, failed, w + 1, heap.size(), gh, gr);
  return failed == 0 && gh <= 5 && gr <= 5 ? 0 : 1;
}
