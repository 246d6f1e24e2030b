// meshmatch — constant-time lower and upper geodesic bounds from landmark distance fields
// (thesis ch. 3).
//
// For landmarks R with distance fields d_r (Definition 5; Eq. 3.20/3.21 for arbitrary fields):
//   d_min(p,q) = max_r |d_r(p) − d_r(q)|     (a pseudo-metric; exact at landmarks, Eq. 3.12)
//   d_max(p,q) = min_r |d_r(p)| + |d_r(q)|
// With exact fields d_min ≤ d ≤ d_max, and d_max − d_min ≤ 2 min_{r, z∈{p,q}} d(z,r)
// (Eq. 3.13). The fields are stored as float32, vertex-major (#V × k), so a query reads two
// contiguous rows of k floats: O(k), independent of the mesh size.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <vector>

#include <meshmatch/geodesic/geodesic_distance.h>
#include <meshmatch/mesh/mesh.h>

namespace meshmatch {

struct LandmarkOptions {
  int count = 64;               // landmarks to place by farthest-point sampling
  std::uint64_t seed = 0;       // picks the first landmark (reproducible)
  std::vector<int> landmarks;   // if not empty: use exactly these (count and seed ignored)
  // Called after each field with the fraction done; return false to cancel.
  std::function<bool(double)> progress;
};

struct GeodesicBound {
  float lower = 0, upper = 0;
  int lower_landmark = -1, upper_landmark = -1;  // index into landmarks() of the inducing landmark
};

class GeodesicBounds {
 public:
  // fields: #V × k, column j the distance field of landmarks[j].
  GeodesicBounds(std::vector<int> landmarks, const Eigen::MatrixXd& fields);

  int num_landmarks() const { return k_; }
  int num_vertices() const { return n_; }
  const std::vector<int>& landmarks() const { return landmarks_; }
  // Row of vertex v: its k landmark distances.
  const float* row(int v) const { return D_.data() + static_cast<std::size_t>(v) * static_cast<std::size_t>(k_); }

  float lower(int p, int q) const { return lower(row(p), row(q)); }
  float upper(int p, int q) const { return upper(row(p), row(q)); }
  GeodesicBound bound(int p, int q) const { return bound(row(p), row(q)); }

  // Bounds for arbitrary surface points: landmark distances interpolated linearly in the face.
  std::vector<float> point_row(const Mesh& mesh, const SurfacePoint& p) const;
  float lower(const float* dp, const float* dq) const;
  float upper(const float* dp, const float* dq) const;
  GeodesicBound bound(const float* dp, const float* dq) const;

  // Many vertex pairs at once (p[i], q[i]) → lower[i], upper[i]; prefetches rows ahead,
  // the fast path for large batches.
  void bound_pairs(const int* p, const int* q, std::size_t count, float* lower, float* upper) const;

  // All pairs of a vertex set: m × m matrices.
  void all_pairs(const std::vector<int>& vertices, Eigen::MatrixXf& lower, Eigen::MatrixXf& upper) const;

 private:
  std::vector<int> landmarks_;
  int n_ = 0, k_ = 0;
  std::vector<float> D_;
  bool finite_ = true;  // all distances finite (single component): vectorized fast path
};

struct LandmarkBoundsResult {
  GeodesicBounds bounds;
  double field_seconds = 0;
};

// Farthest-point sampling (§3.4): the first landmark is drawn with the seed, each next one is
// the vertex farthest from all chosen so far, whose field is then the next column. With given
// landmarks the fields are computed in parallel instead.
LandmarkBoundsResult landmark_bounds(const GeodesicFieldSolver& solver, const LandmarkOptions& options);

}  // namespace meshmatch
