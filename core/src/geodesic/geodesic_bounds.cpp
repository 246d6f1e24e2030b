#include <meshmatch/geodesic/geodesic_bounds.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <random>

#include <meshmatch/util/error.h>

namespace meshmatch {

GeodesicBounds::GeodesicBounds(std::vector<int> landmarks, const Eigen::MatrixXd& fields)
    : landmarks_(std::move(landmarks)), n_(static_cast<int>(fields.rows())), k_(static_cast<int>(fields.cols())) {
  if (static_cast<int>(landmarks_.size()) != k_) throw Error(ErrorKind::Usage, "one field per landmark expected");
  if (k_ < 1) throw Error(ErrorKind::Usage, "at least one landmark is needed");
  D_.resize(static_cast<std::size_t>(n_) * static_cast<std::size_t>(k_));
  for (int v = 0; v < n_; ++v)
    for (int j = 0; j < k_; ++j) {
      const double d = fields(v, j);
      D_[static_cast<std::size_t>(v) * static_cast<std::size_t>(k_) + static_cast<std::size_t>(j)] = static_cast<float>(d);
      finite_ &= std::isfinite(d);
    }
}

float GeodesicBounds::lower(const float* dp, const float* dq) const {
  if (finite_) {
    const Eigen::Map<const Eigen::ArrayXf> a(dp, k_), b(dq, k_);
    return (a - b).abs().maxCoeff();  // Eq. 3.20
  }
  float lo = 0;
  for (int j = 0; j < k_; ++j) {
    const float d = std::abs(dp[j] - dq[j]);
    if (d > lo) lo = d;  // NaN (∞ − ∞: landmark in a third component) is skipped
  }
  return lo;
}

float GeodesicBounds::upper(const float* dp, const float* dq) const {
  const Eigen::Map<const Eigen::ArrayXf> a(dp, k_), b(dq, k_);
  return (a.abs() + b.abs()).minCoeff();  // Eq. 3.21
}

GeodesicBound GeodesicBounds::bound(const float* dp, const float* dq) const {
  GeodesicBound r;
  r.lower_landmark = r.upper_landmark = 0;
  r.upper = std::numeric_limits<float>::infinity();
  for (int j = 0; j < k_; ++j) {
    const float lo = std::abs(dp[j] - dq[j]), up = std::abs(dp[j]) + std::abs(dq[j]);
    if (lo > r.lower) {  // NaN never wins
      r.lower = lo;
      r.lower_landmark = j;
    }
    if (up < r.upper) {
      r.upper = up;
      r.upper_landmark = j;
    }
  }
  return r;
}

std::vector<float> GeodesicBounds::point_row(const Mesh& mesh, const SurfacePoint& p) const {
  if (p.face < 0 || p.face >= mesh.F.rows()) throw Error(ErrorKind::Usage, "face " + std::to_string(p.face) + " is out of range");
  std::vector<float> out(static_cast<std::size_t>(k_), 0.0f);
  for (int c = 0; c < 3; ++c) {
    const float* r = row(mesh.F(p.face, c));
    for (int j = 0; j < k_; ++j) out[static_cast<std::size_t>(j)] += static_cast<float>(p.b[c]) * r[j];
  }
  return out;
}

void GeodesicBounds::bound_pairs(const int* p, const int* q, std::size_t count, float* lo, float* up) const {
  constexpr std::size_t ahead = 8;
  const std::size_t row_bytes = static_cast<std::size_t>(k_) * sizeof(float);
  for (std::size_t i = 0; i < count; ++i) {
    if (i + ahead < count) {
      const char* a = reinterpret_cast<const char*>(row(p[i + ahead]));
      const char* b = reinterpret_cast<const char*>(row(q[i + ahead]));
      for (std::size_t off = 0; off < row_bytes; off += 64) {
        __builtin_prefetch(a + off);
        __builtin_prefetch(b + off);
      }
    }
    const float* a = row(p[i]);
    const float* b = row(q[i]);
    lo[i] = lower(a, b);
    up[i] = upper(a, b);
  }
}

void GeodesicBounds::all_pairs(const std::vector<int>& vertices, Eigen::MatrixXf& lo, Eigen::MatrixXf& up) const {
  const Eigen::Index m = static_cast<Eigen::Index>(vertices.size());
  lo.resize(m, m);
  up.resize(m, m);
  for (Eigen::Index i = 0; i < m; ++i) {
    lo(i, i) = 0;
    up(i, i) = upper(vertices[static_cast<std::size_t>(i)], vertices[static_cast<std::size_t>(i)]);
    for (Eigen::Index j = i + 1; j < m; ++j) {
      const float* a = row(vertices[static_cast<std::size_t>(i)]);
      const float* b = row(vertices[static_cast<std::size_t>(j)]);
      lo(i, j) = lo(j, i) = lower(a, b);
      up(i, j) = up(j, i) = upper(a, b);
    }
  }
}

LandmarkBoundsResult landmark_bounds(const GeodesicFieldSolver& solver, const LandmarkOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  const int n = solver.num_vertices();
  std::vector<int> chosen;
  Eigen::MatrixXd fields;
  if (!options.landmarks.empty()) {
    for (int v : options.landmarks)
      if (v < 0 || v >= n) throw Error(ErrorKind::Usage, "landmark vertex " + std::to_string(v) + " is out of range");
    chosen = options.landmarks;
    fields = solver.fields(chosen);
    if (options.progress && !options.progress(1.0)) throw Error(ErrorKind::Cancelled, "landmark fields cancelled");
  } else {
    const int k = options.count;
    if (k < 1) throw Error(ErrorKind::Usage, "the landmark count must be at least 1");
    if (k > n) throw Error(ErrorKind::Usage, "more landmarks (" + std::to_string(k) + ") than vertices (" + std::to_string(n) + ")");
    if (static_cast<double>(k) * n * 8.0 > 3e9)
      throw Error(ErrorKind::TooLarge, std::to_string(k) + " landmark fields on " + std::to_string(n) + " vertices exceed the memory limit");
    fields.resize(n, k);
    std::mt19937_64 rng(options.seed);
    int next = static_cast<int>(rng() % static_cast<std::uint64_t>(n));
    Eigen::VectorXd nearest = Eigen::VectorXd::Constant(n, std::numeric_limits<double>::infinity());
    for (int j = 0; j < k; ++j) {
      chosen.push_back(next);
      fields.col(j) = solver.field({next});
      nearest = nearest.cwiseMin(fields.col(j));
      nearest[next] = 0;  // heat fields are only approximately 0 at their source
      // Farthest from all chosen; an unreachable vertex (other component) comes first.
      Eigen::Index arg = 0;
      nearest.maxCoeff(&arg);
      next = static_cast<int>(arg);
      if (options.progress && !options.progress(static_cast<double>(j + 1) / k))
        throw Error(ErrorKind::Cancelled, "landmark fields cancelled");
    }
  }
  LandmarkBoundsResult r{GeodesicBounds(chosen, fields), 0.0};
  r.field_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace meshmatch
