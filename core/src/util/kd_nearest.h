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

namespace meshmatch::detail {

using KdRowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using KdTree = nanoflann::KDTreeEigenMatrixAdaptor<KdRowMatrix, -1, nanoflann::metric_L2, true>;

// The index of the nearest row of the tree's points to q (dim coordinates); seed: a candidate
// row, or −1 for none. dist (optional): its squared distance as nanoflann computes it.
inline Eigen::Index kd_nearest(const KdTree& tree, const double* q, Eigen::Index seed, double* dist = nullptr) {
  Eigen::Index idx = 0;
  double d2 = 0;
  nanoflann::KNNResultSet<double, Eigen::Index> result(1);
  result.init(&idx, &d2);
  if (seed >= 0) result.addPoint(tree.index->distance.evalMetric(q, static_cast<std::size_t>(seed), tree.index->dim), seed);
  tree.index->findNeighbors(result, q, nanoflann::SearchParams());
  if (dist) *dist = d2;
  return idx;
}

}  // namespace meshmatch::detail
