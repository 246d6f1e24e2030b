#include <meshmatch/ensemble/shape_model.h>

#include <algorithm>
#include <cmath>
#include <string>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include <meshmatch/util/error.h>
#include <meshmatch/util/parallel.h>

namespace meshmatch {

namespace {

// splitmix64 + Box–Muller: the same numbers natively and in WebAssembly (std::normal_distribution
// differs between libstdc++ and libc++).
struct Normal {
  std::uint64_t s;
  bool have = false;
  double spare = 0;
  double uniform() {
    s += 0x9E3779B97F4A7C15ull;
    std::uint64_t z = s;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    return (static_cast<double>(z >> 11) + 0.5) * (1.0 / 9007199254740992.0);
  }
  double operator()() {
    if (have) {
      have = false;
      return spare;
    }
    const double u = uniform(), v = uniform();
    const double r = std::sqrt(-2.0 * std::log(u)), a = 6.283185307179586 * v;
    spare = r * std::sin(a);
    have = true;
    return r * std::cos(a);
  }
};

// PCA core on aligned shapes: mean, eigen-decomposition of the Gram matrix, modes.
struct Pca {
  Eigen::MatrixXd mean;
  Eigen::VectorXd lambda;
  std::vector<Eigen::MatrixXd> modes;
  Eigen::MatrixXd V;  // n × r eigenvectors (descending)
};

Pca pca(const std::vector<const Eigen::MatrixXd*>& X, const Eigen::VectorXd& w) {
  const int n = static_cast<int>(X.size());
  Pca p;
  p.mean = Eigen::MatrixXd::Zero(X[0]->rows(), 3);
  for (const auto* x : X) p.mean += *x;
  p.mean /= n;
  Eigen::MatrixXd G(n, n);
  for (int i = 0; i < n; ++i)
    for (int k = i; k < n; ++k) {
      const double g = ((*X[static_cast<std::size_t>(i)] - p.mean).cwiseProduct(*X[static_cast<std::size_t>(k)] - p.mean).rowwise().sum().array() * w.array()).sum();
      G(i, k) = G(k, i) = g;
    }
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(G);
  const Eigen::VectorXd ev = es.eigenvalues().reverse();
  const Eigen::MatrixXd EV = es.eigenvectors().rowwise().reverse();
  const double top = std::max(ev.size() ? ev[0] : 0.0, 0.0);
  int r = 0;
  while (r < std::min(n - 1, static_cast<int>(ev.size())) && ev[r] > 1e-12 * top && ev[r] > 0) ++r;
  p.lambda = ev.head(r);
  p.V = EV.leftCols(r);
  for (int k = 0; k < r; ++k) {
    Eigen::MatrixXd phi = Eigen::MatrixXd::Zero(p.mean.rows(), 3);
    for (int i = 0; i < n; ++i) phi += p.V(i, k) * (*X[static_cast<std::size_t>(i)] - p.mean);
    p.modes.push_back(phi / std::sqrt(p.lambda[k]));
  }
  return p;
}

double dot_w(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::VectorXd& w) {
  return (A.cwiseProduct(B).rowwise().sum().array() * w.array()).sum();
}

}  // namespace

double weighted_mean_distance(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::VectorXd& w) {
  return ((A - B).rowwise().norm().array() * w.array()).sum();
}

void weighted_rigid_fit(const Eigen::MatrixXd& X, const Eigen::MatrixXd& Y, const Eigen::VectorXd& w, Eigen::Matrix3d& R,
                        Eigen::Vector3d& t) {
  const double sw = w.sum();
  const Eigen::RowVector3d cx = (X.array().colwise() * w.array()).colwise().sum() / sw;
  const Eigen::RowVector3d cy = (Y.array().colwise() * w.array()).colwise().sum() / sw;
  const Eigen::Matrix3d H = (X.rowwise() - cx).transpose() * ((Y.rowwise() - cy).array().colwise() * w.array()).matrix();
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  if ((svd.matrixV() * svd.matrixU().transpose()).determinant() < 0) D(2, 2) = -1;
  R = svd.matrixV() * D * svd.matrixU().transpose();
  t = cy.transpose() - R * cx.transpose();
}

ProcrustesAlignment generalized_procrustes(const std::vector<Eigen::MatrixXd>& shapes, const Eigen::VectorXd& weights, int iterations,
                                           int threads) {
  const int n = static_cast<int>(shapes.size());
  if (n < 2) throw Error(ErrorKind::Usage, "a shape model needs at least 2 shapes");
  const Eigen::Index m = shapes[0].rows();
  for (const auto& s : shapes)
    if (s.rows() != m || s.cols() != 3) throw Error(ErrorKind::Usage, "every shape of a model needs the same m × 3 points");
  if (weights.size() != m || !(weights.minCoeff() >= 0) || !(weights.sum() > 0))
    throw Error(ErrorKind::Usage, "shape model weights: one non-negative weight per point, not all zero");
  const Eigen::VectorXd w = weights / weights.sum();
  // Align all to the current mean, re-average (the first shape's frame). The fits of one round
  // are independent: on the threads, each the same computation as serially.
  ProcrustesAlignment A;
  A.aligned = shapes;
  A.rotation.assign(static_cast<std::size_t>(n), Eigen::Matrix3d::Identity());
  A.translation.assign(static_cast<std::size_t>(n), Eigen::Vector3d::Zero());
  Eigen::MatrixXd mean = shapes[0], next(m, 3);
  for (int it = 0; it < std::max(1, iterations); ++it) {
    parallel_for(n, threads, [&](int i) {
      const std::size_t u = static_cast<std::size_t>(i);
      weighted_rigid_fit(shapes[u], mean, w, A.rotation[u], A.translation[u]);
      A.aligned[u].noalias() = shapes[u] * A.rotation[u].transpose();
      A.aligned[u].rowwise() += A.translation[u].transpose();
    });
    next.setZero();
    for (const auto& a : A.aligned) next += a;
    next /= n;
    const double change = weighted_mean_distance(next, mean, w);
    mean.swap(next);
    if (it > 0 && change < 1e-12) break;
  }
  return A;
}

ShapeModel build_shape_model(const std::vector<Eigen::MatrixXd>& shapes, const Eigen::VectorXd& weights,
                             const ShapeModelOptions& o) {
  const int n = static_cast<int>(shapes.size());
  ProcrustesAlignment A = generalized_procrustes(shapes, weights, o.procrustes_iterations, o.threads);
  const Eigen::Index m = shapes[0].rows();
  ShapeModel M;
  M.weights = weights / weights.sum();
  const Eigen::VectorXd& w = M.weights;
  M.aligned = std::move(A.aligned);
  M.rotation = std::move(A.rotation);
  M.translation = std::move(A.translation);
  std::vector<const Eigen::MatrixXd*> all;
  for (const auto& a : M.aligned) all.push_back(&a);
  const Pca p = pca(all, w);
  M.mean = p.mean;
  M.eigenvalues = p.lambda;
  M.modes = p.modes;
  const int r = static_cast<int>(p.lambda.size());
  M.sigma = (p.lambda / std::max(1, n - 1)).cwiseSqrt();
  M.coefficients.resize(n, r);
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < r; ++k) M.coefficients(i, k) = std::sqrt(p.lambda[k]) * p.V(i, k);
  if (!o.measures) return M;

  const int dmax = std::max(1, n - 1);
  const double total = p.lambda.sum();
  M.compactness.resize(static_cast<std::size_t>(dmax));
  double acc = 0;
  for (int d = 1; d <= dmax; ++d) {
    if (d <= r) acc += p.lambda[d - 1];
    M.compactness[static_cast<std::size_t>(d - 1)] = total > 0 ? acc / total : 1.0;
  }
  // Generalization: leave-one-out reconstructions.
  M.generalization.assign(static_cast<std::size_t>(dmax), 0.0);
  for (int i = 0; i < n; ++i) {
    std::vector<const Eigen::MatrixXd*> rest;
    for (int k = 0; k < n; ++k)
      if (k != i) rest.push_back(&M.aligned[static_cast<std::size_t>(k)]);
    const Pca q = n > 2 ? pca(rest, w) : Pca{*rest[0], Eigen::VectorXd(), {}, Eigen::MatrixXd()};
    const Eigen::MatrixXd dev = M.aligned[static_cast<std::size_t>(i)] - q.mean;
    Eigen::MatrixXd rec = q.mean;
    for (int d = 1; d <= dmax; ++d) {
      if (d <= static_cast<int>(q.modes.size())) rec += dot_w(dev, q.modes[static_cast<std::size_t>(d - 1)], w) * q.modes[static_cast<std::size_t>(d - 1)];
      M.generalization[static_cast<std::size_t>(d - 1)] += weighted_mean_distance(M.aligned[static_cast<std::size_t>(i)], rec, w) / n;
    }
  }
  // Specificity: random model instances against the nearest training shape, on evenly spaced points.
  std::vector<Eigen::Index> pts;
  const Eigen::Index np = std::min<Eigen::Index>(m, std::max(1, o.specificity_points));
  for (Eigen::Index j = 0; j < np; ++j) pts.push_back(j * m / np);
  Eigen::VectorXd ws(np);
  Eigen::MatrixXd meanS(np, 3);
  std::vector<Eigen::MatrixXd> modesS(static_cast<std::size_t>(r), Eigen::MatrixXd(np, 3)), trainS(static_cast<std::size_t>(n), Eigen::MatrixXd(np, 3));
  for (Eigen::Index j = 0; j < np; ++j) {
    const Eigen::Index s = pts[static_cast<std::size_t>(j)];
    ws[j] = w[s];
    meanS.row(j) = M.mean.row(s);
    for (int k = 0; k < r; ++k) modesS[static_cast<std::size_t>(k)].row(j) = M.modes[static_cast<std::size_t>(k)].row(s);
    for (int i = 0; i < n; ++i) trainS[static_cast<std::size_t>(i)].row(j) = M.aligned[static_cast<std::size_t>(i)].row(s);
  }
  if (ws.sum() > 0) ws /= ws.sum();
  M.specificity.assign(static_cast<std::size_t>(dmax), 0.0);
  const int samples = std::max(1, o.specificity_samples);
  for (int d = 1; d <= dmax; ++d) {
    Normal g{o.seed * 0x2545F4914F6CDD1Dull + static_cast<std::uint64_t>(d)};
    double sum = 0;
    for (int s = 0; s < samples; ++s) {
      Eigen::MatrixXd x = meanS;
      for (int k = 0; k < std::min(d, r); ++k) x += g() * M.sigma[k] * modesS[static_cast<std::size_t>(k)];
      double best = std::numeric_limits<double>::infinity();
      for (int i = 0; i < n; ++i) best = std::min(best, weighted_mean_distance(x, trainS[static_cast<std::size_t>(i)], ws));
      sum += best;
    }
    M.specificity[static_cast<std::size_t>(d - 1)] = sum / samples;
  }
  return M;
}

Eigen::MatrixXd model_instance(const ShapeModel& model, const Eigen::VectorXd& lambda) {
  Eigen::MatrixXd x = model.mean;
  for (Eigen::Index k = 0; k < lambda.size() && k < static_cast<Eigen::Index>(model.modes.size()); ++k)
    x += lambda[k] * model.modes[static_cast<std::size_t>(k)];
  return x;
}

}  // namespace meshmatch
