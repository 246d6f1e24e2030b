#include <meshmatch/spectral/green_embedding.h>

#include <meshmatch/util/error.h>

namespace meshmatch {

Eigen::MatrixXd point_embedding(const SpectralShape& s, EmbeddingKind kind) {
  const int d = s.k() - 1;
  Eigen::MatrixXd E = s.phi.rightCols(d);
  if (kind == EmbeddingKind::Green)
    for (int i = 0; i < d; ++i) {
      if (!(s.lambda[i + 1] > 0)) throw Error(ErrorKind::Numerical, "a zero eigenvalue beyond the first: the shape is not connected");
      E.col(i) /= s.lambda[i + 1];
    }
  return E;
}

Eigen::VectorXd biharmonic_distances(const SpectralShape& s, int p) {
  const Eigen::MatrixXd E = point_embedding(s, EmbeddingKind::Green);
  return (E.rowwise() - E.row(p)).rowwise().norm();
}

}  // namespace meshmatch
