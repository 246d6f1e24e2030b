#include <meshmatch/spectral/spectral_shape.h>

#include <cmath>

#include <meshmatch/util/error.h>
#include <meshmatch/operators/laplacian.h>
#include <meshmatch/mesh/mesh_report.h>
#include <meshmatch/operators/point_cloud_laplacian.h>

namespace meshmatch {

namespace {
SpectralShape from_laplacian(const Laplacian& L, int k, const SpectrumOptions& options, double area, const char* what) {
  SpectrumOptions o = options;
  o.k = k;
  o.compute_vectors = true;
  SpectrumResult r = laplacian_spectrum(L, o);
  if (r.components > 1)
    throw Error(ErrorKind::InvalidMesh, std::string("the ") + what + " has " + std::to_string(r.components) +
                                            " connected components; Green's functions need a connected shape");
  SpectralShape s;
  s.lambda = r.eigenvalues;
  s.lambda[0] = 0.0;
  s.phi = std::move(r.eigenvectors);
  s.mass = L.W;
  s.area = area;
  s.laplacian = L.info;
  return s;
}
}  // namespace

SpectralShape spectral_shape(const Mesh& mesh, int k, const SpectrumOptions& options, const LaplacianOptions& laplacian) {
  if (k < 2) throw Error(ErrorKind::Usage, "at least 2 eigenpairs are needed");
  const double area = mesh_report(mesh).area;
  if (!(area > 0) || !std::isfinite(area)) throw Error(ErrorKind::InvalidMesh, "the mesh has no area");
  Mesh unit = mesh;
  unit.V /= std::sqrt(area);
  return from_laplacian(build_laplacian(unit, laplacian), k, options, area, "shape");
}

SpectralShape spectral_shape_points(const Vertices& points, int k, const SpectrumOptions& options) {
  if (k < 2) throw Error(ErrorKind::Usage, "at least 2 eigenpairs are needed");
  const double area = point_cloud_laplacian(points).W.sum();
  return from_laplacian(point_cloud_laplacian(points / std::sqrt(area)), k, options, area, "point cloud's neighbourhood graph");
}

Eigen::VectorXd spectral_coefficients(const SpectralShape& s, const Eigen::VectorXd& f) {
  if (f.size() != s.phi.rows()) throw Error(ErrorKind::Usage, "function length does not match the vertex count");
  return s.phi.transpose() * (s.mass.asDiagonal() * f);
}

}  // namespace meshmatch
