// meshmatch — quadratic assignment problems between shapes (thesis §6.4.2): feature points,
// the isometric-distortion QAP of Eq. 6.24, and the Product Manifold Filter (Eq. 6.25–6.27).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <utility>
#include <vector>

#include <meshmatch/geodesic/geodesic_bounds.h>
#include <meshmatch/qap/qap_problem.h>

namespace meshmatch {

struct FeaturePointOptions {
  int count = 15;              // points wanted
  double neighbourhood = 0.2;  // extremality radius, as a fraction of the geodesic diameter
  bool minima = false;         // also take local minima of the average geodesic distance
  bool fill = true;            // add farthest points until `count` (else: extrema only, ≤ count)
};

// Points of extremal average geodesic distance (AGD) within a geodesic neighbourhood of
// 1/5 the diameter (§6.4.2), most extreme first, then geodesically farthest points until
// `count`. Distances come from landmark bounds (d_min, Eq. 3.3), the AGD is the mean over
// the landmarks (farthest-point samples, i.e. a uniform sample of the surface).
std::vector<int> shape_feature_points(const GeodesicBounds& bounds, const FeaturePointOptions& options = {});

// m×m matrix of geodesic distances between points, from their fields (exact or heat; the
// two directions are averaged so the matrix is symmetric).
Eigen::MatrixXd point_distances(const GeodesicFieldSolver& solver, const std::vector<int>& points);
// The same from landmark bounds: d_min (a metric, constant time per pair).
Eigen::MatrixXd point_distances(const GeodesicBounds& bounds, const std::vector<int>& points);

// σ of Eq. 6.24: mean over points of the distance to the closest other point.
double nearest_neighbour_scale(const Eigen::MatrixXd& D);

// The QAP of Eq. 6.24 as a cost to minimize: K_{pq,rs} = 1 − exp(−(d_pr − d'_qs)²/σ²)
// (the thesis's A^ISO is the similarity exp(·); 1 − exp(·) has the same minimizers and is 0
// for a perfect isometry). sigma ≤ 0: the mean of both shapes' nearest_neighbour_scale.
QapProblem isometry_qap(const Eigen::MatrixXd& D_source, const Eigen::MatrixXd& D_target, double sigma = 0);

struct PmfOptions {
  double sigma = 0;         // final kernel width; ≤ 0: mean of both nearest_neighbour_scale
  // The kernel starts wide (sigma_start_fraction × the largest distance) and shrinks
  // geometrically to σ over `anneal_steps` iterations, as in Vestner et al.; a narrow kernel
  // from the start only sees the seeds' immediate neighbours.
  double sigma_start_fraction = 0.25;
  int anneal_steps = 10;
  double locality = 0;      // r = r' of the PMF rules; ≤ 0: 2σ (of the current iteration)
  int max_iterations = 60;
};

struct PmfResult {
  std::vector<int> match;         // source sample i → target sample match[i]
  int iterations = 0;
  bool converged = false;         // a stationary point of (PMF-LP'), Theorem 23
  std::vector<double> energy;     // ½[X]ᵀ A^PMF [X] per iteration (Eq. 6.25)
};

// Product Manifold Filter (PMF-LP, Eq. 6.26) between two sample sets with distance matrices
// D_source (n×n) and D_target (n×n), grown from the seed correspondences (sample indices).
// A^PMF_{pq,rs} = −exp(−(d_pr² + d'_qs²)/σ²) (the product kernel of Vestner et al. 2017, as a
// cost to minimize), 0 where locality disagrees (d_pr < r ∧ d'_qs > 2r, or vice versa).
// Iterates LAPs until the assignment is stationary.
PmfResult product_manifold_filter(const Eigen::MatrixXd& D_source, const Eigen::MatrixXd& D_target,
                                  const std::vector<std::pair<int, int>>& seeds, const PmfOptions& options = {});

}  // namespace meshmatch

namespace meshmatch {

// ---------------------------------------------------------------------------------------
// Partial isometric matching: the quadratic assignment matching (QAM, Eq. 6.21) of `pairs`
// source points to distinct target points, with the distortion kernel of Eq. 6.24,
//     cost = Σ_{t≠u} 1 − exp(−(d_{p_t p_u} − d'_{q_t q_u})² / σ²),
// i.e. choose WHICH `pairs` source points to match as well as where. Feature points are never
// perfectly repeatable between two shapes (remeshing and pose move the extrema of the average
// geodesic distance, and the farthest-point fill is arbitrary), and in a square QAP every
// unrepeatable point adds ~2n distorted terms; the QAM matches the most consistent subset and
// ignores the rest. Solved exactly by depth-first branch and bound (the terms are ≥ 0, so
// the partial cost is a lower bound; source points in the given order, each matched or
// skipped), enumerating the k_best cheapest matchings. An equivalent QAP of size n + m −
// pairs exists (Theorem 21, qam_to_qap), but its dummy rows make branch and bound revisit
// (m − pairs)! equivalent permutations; this search visits each matching once.
struct IsometryQamOptions {
  int pairs = 6;          // k of Eq. 6.21
  int k_best = 10;        // matchings to enumerate
  double sigma = 0;       // ≤ 0: mean nearest-neighbour distance of both point sets
  long long max_nodes = 50'000'000;  // search budget; beyond it the result is not certified
  // Cut a node when its cost plus the least each missing pair adds with the pairs already
  // chosen exceeds the k-th best cost (the same matchings, far fewer nodes: 30–60× on the
  // matcher's 10-of-18 feature QAMs). false: cut on the node's cost alone (the baseline).
  bool look_ahead = true;
  // Called whenever the cheapest matching found so far improves (nodes visited, its cost);
  // return false to cancel (Error Cancelled). The valid lower bound during the search is 0
  // (all terms are ≥ 0); at the end it is the optimum.
  std::function<bool(long long, double)> on_improve;
};
struct IsometryQamMatching {
  std::vector<std::pair<int, int>> pairs;  // (source point, target point), by source point
  double cost = 0;
};
struct IsometryQamResult {
  std::vector<IsometryQamMatching> best;   // ascending cost
  double lower_bound = 0;                  // valid bound on the optimum (= best[0].cost when complete)
  bool complete = false;                   // the tree was fully explored: best[0] is optimal
  long long nodes = 0;
  double sigma = 0;
};
IsometryQamResult isometry_qam(const Eigen::MatrixXd& D_source, const Eigen::MatrixXd& D_target, const IsometryQamOptions& options = {});

}  // namespace meshmatch
