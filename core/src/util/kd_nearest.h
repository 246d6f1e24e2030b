// Internal: the nearest row of a nanoflann k-d tree over the rows of a row-major Eigen matrix,
// optionally seeded with a candidate (a warm start: the answer of a previous iteration).
//
// Seeding: the candidate's squared distance, summed exactly as nanoflann's L2 metric sums it,
// is the search's starting radius, so every subtree farther than it is pruned. The answer is the
// same row as the unseeded query's, with the same distance bits, except where another row lies
// at exactly the candidate's distance: the unseeded search keeps whichever of the tied rows it
// meets first, the seeded one keeps the candidate.
#pragma once

#include <Eigen/Core>
#include <nanoflann.hpp>
#include <stdexcept>
#include <vector>

namespace meshmatch::detail {

// Points per leaf of the trees over the alignment's embeddings (d ≈ 20) and the trilateration's
// distance coordinates: 48 (was 10). In these dimensions a query visits many leaves, and larger
// ones mean fewer nodes walked for the same exact answer: a FAUST 5k match natively 3.36 →
// 3.29 s (24: 3.34; 96: 3.44; 192: 3.52), SCAPE 12.5k ~1 % slower, single-threaded WASM no
// measurable change; the same maps (bench/README "Speed / 25 Dec (day)").
inline constexpr std::size_t kd_leaf_size = 48;

using KdRowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using KdTree = nanoflann::KDTreeEigenMatrixAdaptor<KdRowMatrix, -1, nanoflann::metric_L2, true>;

// The index of the nearest row of the tree's points to q (dim coordinates); seed: a candidate
// row, or −1 for none. dist (optional): its squared distance as nanoflann computes it.
inline Eigen::Index kd_nearest(const KdTree& tree, const double* q, Eigen::Index seed, double* dist = nullptr) {
  Eigen::Index idx = 0;
  double d2 = 0;
  nanoflann::KNNResultSet<double, Eigen::Index> result(1);
  result.init(&idx, &d2);
  const auto& index = *tree.index;
  if (seed >= 0) result.addPoint(index.distance.evalMetric(q, static_cast<std::size_t>(seed), index.dim), seed);
  // findNeighbors(result, q, SearchParams()) without its allocation per query (a vector of dim
  // distances for a tree of run-time dimension): the same two calls on a per-thread buffer.
  // In the threaded WebAssembly build every allocation takes the allocator's one lock.
  if (index.size(index) > 0) {
    if (!index.root_node) throw std::runtime_error("[nanoflann] findNeighbors() called before building the index.");
    thread_local std::vector<double> dists;
    dists.assign(static_cast<std::size_t>(index.dim), 0.0);
    const double distsq = index.computeInitialDistances(index, q, dists);
    index.searchLevel(result, q, index.root_node, distsq, dists, 1 + nanoflann::SearchParams().eps);
  }
  if (dist) *dist = d2;
  return idx;
}

}  // namespace meshmatch::detail
