// meshmatch — what the matcher's source files share (private: not installed). The matcher is
// split by stage: matcher.cpp (the pipeline: features, QAP, verification, selection, refine,
// re-runs), matcher_final.cpp (the final stage of a hypothesis and the finalists' phases),
// matcher_prepare.cpp (the prepare stage, per shape) and matcher_publish.cpp (the result in the
// inputs' vertex indices).
#pragma once

#include <algorithm>
#include <atomic>
#include <chrono>
#include <exception>
#include <memory>
#include <system_error>
#include <thread>
#include <vector>

#include <meshmatch/matcher/matcher.h>
#include <meshmatch/util/parallel.h>
#include <meshmatch/mesh/mesh_components.h>
#include <meshmatch/operators/mean_curvature.h>

namespace meshmatch {

struct Matcher::Shape {
  Mesh unit;  // scaled to unit area, so that geodesic scales agree between the shapes
  // (Shared pointers so that a PreparedShape's copy can copy a Shape whole: copy_prepared then
  // gives the copy a solver of its own; the bounds are immutable and shared.)
  std::shared_ptr<GeodesicFieldSolver> geodesics;
  std::shared_ptr<const GeodesicBounds> bounds;
  SpectralShape spectrum;
  std::vector<int> samples;  // PMF samples: the feature points first, then farthest points
  Eigen::MatrixXd sample_distances;  // d_min between the samples (Eq. 3.3)
  Eigen::MatrixXd feature_fields;    // #V × #features geodesic distances from the features
  Eigen::MatrixXd feature_distances;  // #features² (symmetrized), as given to the QAM
  FieldMethod method = FieldMethod::Heat;  // of `geodesics` (the landmark fields)
  int winding = 1;                          // mesh_winding(unit)
  MeanCurvatureResult curvature;            // of unit
  int point_cloud_faces = 0;                // > 0: the input was a point cloud, meshed into unit
  LargestComponentResult part;              // unit's component of the input (its mesh moved into unit)
  std::size_t faces_reoriented = 0;         // of unit, by orient_faces
  std::size_t welded = 0;                   // input vertices merged into coincident ones (a soup joined)
  int simplified_from = 0;                  // > 0: unit is a simplified copy of a component this large
  // Where simplified: the component before it (vertex → input vertex, input vertex → its
  // component vertex, as LargestComponentResult) and each component vertex's simplified vertex.
  std::vector<int> full_to_input, full_from_input, full_to_unit;
};

namespace detail {
// The threads a stage may use: MatchOptions::threads (0: the hardware's), within the process cap.
inline int allowed_threads(int requested) {
  const int cap = threads_cap();
  const int threads = requested > 0 ? requested : default_threads();
  return cap > 0 ? std::min(threads, cap) : threads;
}

// One shape's spectrum for the refine stage (matcher.cpp).
SpectralShape refine_spectrum(const Mesh& unit, const MatchOptions& o, const std::function<bool(double)>& progress);

inline double since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

// The two shapes' independent work: `target` on a second thread (which starts no further
// threads: the WASM build's pthreads come from a fixed pool) and `source` on this one, then
// `poll` every 20 ms from this thread until the target is done (progress and cancellation are
// reported from the calling thread only: the WASM progress callback is JavaScript). An error on
// this thread sets `cancel` and waits for the target; the target's error is rethrown here. No
// thread to be had: one after the other.
template <class Source, class Target, class Poll>
void run_both_shapes(Source&& source, Target&& target, Poll&& poll, std::atomic<bool>& cancel) {
  std::exception_ptr target_error;
  std::atomic<bool> done{false};
  std::thread worker;
  try {
    worker = std::thread([&]() {
      try {
        target();
      } catch (...) {
        target_error = std::current_exception();
      }
      done.store(true);
    });
  } catch (const std::system_error&) {
    target();
    done.store(true);
  }
  try {
    source();
    while (!done.load()) {
      poll();
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  } catch (...) {
    cancel.store(true);
    if (worker.joinable()) worker.join();
    throw;
  }
  if (worker.joinable()) worker.join();
  if (target_error) std::rethrow_exception(target_error);
}
}  // namespace detail

}  // namespace meshmatch
