#include <meshmatch/spectral/shape_descriptors.h>

#include <cmath>
#include <fstream>
#include <limits>

#include <meshmatch/util/error.h>

namespace meshmatch {

Eigen::MatrixXd heat_kernel_signatures(const SpectralShape& s, int count) {
  const int k = s.k();
  if (k < 3 || count < 1) throw Error(ErrorKind::Usage, "HKS needs at least 3 eigenpairs and one time");
  const double tmin = 4 * std::log(10.0) / s.lambda[k - 1], tmax = 4 * std::log(10.0) / s.lambda[1];
  Eigen::MatrixXd H(s.num_vertices(), count);
  const Eigen::MatrixXd phi2 = s.phi.array().square();
  for (int c = 0; c < count; ++c) {
    const double tau = count == 1 ? tmin : std::exp(std::log(tmin) + (std::log(tmax) - std::log(tmin)) * c / (count - 1));
    const Eigen::VectorXd w = (-s.lambda.array() * tau).exp();
    H.col(c) = phi2 * w;
    const double norm = std::sqrt(H.col(c).cwiseProduct(s.mass).dot(H.col(c)));
    if (norm > 0) H.col(c) /= norm;
  }
  return H;
}

Eigen::MatrixXd label_indicators(const std::vector<int>& v, const std::vector<int>& labels) {
  Eigen::MatrixXd I = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(v.size()), static_cast<Eigen::Index>(labels.size()));
  for (std::size_t i = 0; i < v.size(); ++i)
    for (std::size_t l = 0; l < labels.size(); ++l)
      if (v[i] == labels[l]) I(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(l)) = 1.0;
  return I;
}

std::vector<int> read_labels(const std::string& path, int n) {
  std::ifstream in(path);
  if (!in) throw Error(ErrorKind::Io, "cannot open '" + path + "'");
  std::vector<int> out;
  long long v;
  while (in >> v) {
    if (v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max())
      throw Error(ErrorKind::Parse, path + ": label " + std::to_string(v) + " does not fit an int");
    out.push_back(static_cast<int>(v));
  }
  if (!in.eof()) throw Error(ErrorKind::Parse, path + ": labels must be integers, one per vertex");
  if (static_cast<int>(out.size()) != n)
    throw Error(ErrorKind::Parse, path + ": " + std::to_string(out.size()) + " labels for " + std::to_string(n) + " vertices");
  return out;
}

}  // namespace meshmatch
