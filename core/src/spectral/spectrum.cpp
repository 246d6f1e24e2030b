#include <meshmatch/spectral/spectrum.h>

#include <Eigen/Eigenvalues>
#include <Eigen/SparseCholesky>
#include <Spectra/SymEigsShiftSolver.h>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <vector>

#include <meshmatch/util/error.h>

namespace meshmatch {

namespace {

using SpMat = Eigen::SparseMatrix<double>;

// y = (A − σI)^{-1} x with one sparse LDLᵀ factorization (AMD ordering).
class ShiftInvertLDLT {
 public:
  using Scalar = double;
  ShiftInvertLDLT(const SpMat& A, const std::function<bool(double)>* progress, double expected_ops)
      : A_(A), progress_(progress), expected_(expected_ops) {}
  Eigen::Index rows() const { return A_.rows(); }
  Eigen::Index cols() const { return A_.cols(); }
  void set_shift(const double& sigma) {
    SpMat S = A_;
    for (Eigen::Index i = 0; i < S.rows(); ++i) S.coeffRef(i, i) -= sigma;
    ldlt_.compute(S);
    if (ldlt_.info() != Eigen::Success)
      throw Error(ErrorKind::Numerical, "the sparse LDLT factorization of the shifted Laplacian failed");
    const Eigen::VectorXd d = ldlt_.vectorD();
    if ((d.array() <= 0).any() || !d.allFinite())
      throw Error(ErrorKind::Numerical, "the shifted Laplacian is not positive definite (non-finite or negative pivots)");
  }
  void perform_op(const double* x, double* y) const {
    Eigen::Map<const Eigen::VectorXd> xv(x, A_.rows());
    Eigen::Map<Eigen::VectorXd> yv(y, A_.rows());
    yv = ldlt_.solve(xv);
    ++ops_;
    if (progress_ && *progress_ && ops_ % 8 == 0)
      if (!(*progress_)(std::min(0.95, static_cast<double>(ops_) / expected_)))
        throw Error(ErrorKind::Cancelled, "spectrum computation cancelled");
  }
  long long ops() const { return ops_; }

 private:
  const SpMat& A_;
  Eigen::SimplicialLDLT<SpMat, Eigen::Lower, Eigen::AMDOrdering<int>> ldlt_;
  const std::function<bool(double)>* progress_;
  double expected_;
  mutable long long ops_ = 0;
};

// Connected components of the sparsity graph of C.
std::vector<std::vector<int>> components_of(const SpMat& C) {
  const int n = static_cast<int>(C.rows());
  std::vector<int> comp(static_cast<std::size_t>(n), -1);
  std::vector<std::vector<int>> out;
  std::vector<int> stack;
  for (int s = 0; s < n; ++s) {
    if (comp[static_cast<std::size_t>(s)] >= 0) continue;
    const int id = static_cast<int>(out.size());
    out.emplace_back();
    stack.push_back(s);
    comp[static_cast<std::size_t>(s)] = id;
    while (!stack.empty()) {
      const int v = stack.back();
      stack.pop_back();
      out.back().push_back(v);
      for (SpMat::InnerIterator it(C, v); it; ++it) {
        const int w = static_cast<int>(it.index());
        if (comp[static_cast<std::size_t>(w)] < 0) {
          comp[static_cast<std::size_t>(w)] = id;
          stack.push_back(w);
        }
      }
    }
    std::sort(out.back().begin(), out.back().end());
  }
  return out;
}

struct Partial {
  Eigen::VectorXd values;
  Eigen::MatrixXd vectors;  // in the component's local numbering, ψ (not yet W^{-1/2}-scaled)
};

}  // namespace

SpectrumResult laplacian_spectrum(const Laplacian& L, const SpectrumOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  const Eigen::Index n = L.C.rows();
  if (opt.k < 1) throw Error(ErrorKind::Usage, "k must be at least 1");
  if (opt.k > n)
    throw Error(ErrorKind::Usage, "k = " + std::to_string(opt.k) + " exceeds the vertex count " + std::to_string(n));
  for (Eigen::Index i = 0; i < n; ++i)
    if (!(L.W[i] > 0))
      throw Error(ErrorKind::InvalidMesh, "vertex " + std::to_string(i) +
                                              " has zero area (it is in no triangle of positive area): remove "
                                              "unreferenced vertices and degenerate triangles first");
  const Eigen::VectorXd d = L.W.cwiseSqrt().cwiseInverse();  // W^{-1/2}
  double area = L.W.sum();

  SpectrumResult res;
  res.laplacian = L.info;
  const auto comps = components_of(L.C);
  res.components = static_cast<int>(comps.size());
  std::vector<Partial> parts(comps.size());
  double done_weight = 0;
  for (std::size_t ci = 0; ci < comps.size(); ++ci) {
    const std::vector<int>& vs = comps[ci];
    const int nc = static_cast<int>(vs.size());
    const int kc = std::min(opt.k, nc);
    // Local A = D C D restricted to this component.
    std::vector<int> local(static_cast<std::size_t>(n), -1);
    for (int i = 0; i < nc; ++i) local[static_cast<std::size_t>(vs[static_cast<std::size_t>(i)])] = i;
    std::vector<Eigen::Triplet<double>> trip;
    for (int i = 0; i < nc; ++i) {
      const int v = vs[static_cast<std::size_t>(i)];
      for (SpMat::InnerIterator it(L.C, v); it; ++it)
        trip.emplace_back(local[static_cast<std::size_t>(it.index())], i, d[it.index()] * it.value() * d[v]);
    }
    SpMat A(nc, nc);
    A.setFromTriplets(trip.begin(), trip.end());
    Partial& part = parts[ci];
    const bool dense = nc <= opt.dense_threshold || (kc > opt.max_sparse_fraction * nc && nc <= 5000);
    if (dense) {
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(Eigen::MatrixXd(A), opt.compute_vectors ? Eigen::ComputeEigenvectors
                                                                                                 : Eigen::EigenvaluesOnly);
      if (es.info() != Eigen::Success) throw Error(ErrorKind::Numerical, "the dense eigensolver did not converge");
      part.values = es.eigenvalues().head(kc);
      if (opt.compute_vectors) part.vectors = es.eigenvectors().leftCols(kc);
    } else {
      if (kc > opt.max_sparse_fraction * nc)
        throw Error(ErrorKind::TooLarge, "k = " + std::to_string(opt.k) + " is too close to the vertex count " +
                                             std::to_string(nc) + " of a component: at most " +
                                             std::to_string(static_cast<int>(opt.max_sparse_fraction * nc)) +
                                             " eigenpairs can be computed for it");
      const int ncv = std::min(nc, std::max(static_cast<int>(opt.basis_factor * kc) + 1, kc + 20));
      if (static_cast<double>(ncv) * nc * 8.0 > opt.max_basis_bytes)
        throw Error(ErrorKind::TooLarge, "k = " + std::to_string(opt.k) + " on " + std::to_string(nc) +
                                             " vertices needs a Lanczos basis of " +
                                             std::to_string(static_cast<long long>(ncv * 8.0 * nc / 1e6)) +
                                             " MB, above the limit");
      // σ slightly below 0, scale-invariant (λ₂ · area is O(10) for any shape), so that
      // A − σI is positive definite and the wanted end of the spectrum is closest to σ.
      const double sigma = -1e-2 / area;
      std::function<bool(double)> prog;
      if (opt.progress) {
        const double w0 = done_weight, wc = static_cast<double>(nc) / static_cast<double>(n);
        prog = [&, w0, wc](double f) { return opt.progress(w0 + wc * f); };
      }
      ShiftInvertLDLT op(A, opt.progress ? &prog : nullptr, 3.0 * ncv);
      Spectra::SymEigsShiftSolver<ShiftInvertLDLT> eigs(op, kc, ncv, sigma);
      eigs.init();
      eigs.compute(Spectra::SortRule::LargestMagn, opt.max_iterations, opt.tolerance, Spectra::SortRule::SmallestAlge);
      if (eigs.info() != Spectra::CompInfo::Successful)
        throw Error(ErrorKind::Numerical, "the Lanczos eigensolver did not converge for k = " + std::to_string(kc) +
                                              " (try a smaller k or a larger max_iterations)");
      part.values = eigs.eigenvalues();
      if (opt.compute_vectors) part.vectors = eigs.eigenvectors();
      res.operations += op.ops();
      res.restarts += static_cast<int>(eigs.num_iterations());
    }
    done_weight += static_cast<double>(nc) / static_cast<double>(n);
    if (opt.progress && !opt.progress(std::min(0.99, done_weight)))
      throw Error(ErrorKind::Cancelled, "spectrum computation cancelled");
  }

  // Merge: the k smallest over all components.
  struct Item {
    double value;
    std::size_t comp;
    Eigen::Index j;
  };
  std::vector<Item> items;
  for (std::size_t ci = 0; ci < parts.size(); ++ci)
    for (Eigen::Index j = 0; j < parts[ci].values.size(); ++j) items.push_back({parts[ci].values[j], ci, j});
  std::stable_sort(items.begin(), items.end(), [](const Item& a, const Item& b) { return a.value < b.value; });
  items.resize(static_cast<std::size_t>(opt.k));
  res.eigenvalues.resize(opt.k);
  // One component holding every vertex in order, its pairs already ascending: its vectors
  // become the result in place (no second n × k matrix at the peak).
  bool in_place = opt.compute_vectors && parts.size() == 1 && static_cast<int>(comps[0].size()) == n &&
                  parts[0].vectors.cols() == opt.k;
  for (int i = 0; in_place && i < n; ++i) in_place = comps[0][static_cast<std::size_t>(i)] == i;
  for (int c = 0; in_place && c < opt.k; ++c) in_place = items[static_cast<std::size_t>(c)].j == c;
  if (in_place) {
    res.eigenvectors = std::move(parts[0].vectors);
    for (int c = 0; c < opt.k; ++c) {
      res.eigenvalues[c] = items[static_cast<std::size_t>(c)].value;
      auto col = res.eigenvectors.col(c);
      Eigen::Index arg = 0;
      double best = -1;
      for (int i = 0; i < n; ++i) {
        const double v = col[i] * d[i];  // φ = W^{-1/2} ψ
        col[i] = v;
        if (std::abs(v) > best + 1e-12 * std::abs(v)) {
          best = std::abs(v);
          arg = i;
        }
      }
      if (col[arg] < 0) col *= -1.0;
    }
    res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return res;
  }
  if (opt.compute_vectors) res.eigenvectors = Eigen::MatrixXd::Zero(n, opt.k);
  for (int c = 0; c < opt.k; ++c) {
    const Item& it = items[static_cast<std::size_t>(c)];
    // A is PSD: round-off can leave the zero eigenvalues a hair below 0.
    res.eigenvalues[c] = it.value;
    if (!opt.compute_vectors) continue;
    const std::vector<int>& vs = comps[it.comp];
    Eigen::Index arg = 0;
    double best = -1;
    for (std::size_t i = 0; i < vs.size(); ++i) {
      const double v = parts[it.comp].vectors(static_cast<Eigen::Index>(i), it.j) * d[vs[i]];  // φ = W^{-1/2} ψ
      res.eigenvectors(vs[i], c) = v;
      if (std::abs(v) > best + 1e-12 * std::abs(v)) {
        best = std::abs(v);
        arg = vs[i];
      }
    }
    if (res.eigenvectors(arg, c) < 0) res.eigenvectors.col(c) *= -1.0;
  }
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

SpectrumResult mesh_spectrum(const Mesh& mesh, const SpectrumOptions& options, const LaplacianOptions& laplacian) {
  return laplacian_spectrum(build_laplacian(mesh, laplacian), options);
}

}  // namespace meshmatch
