#include <meshmatch/operators/laplacian.h>

#include <Eigen/Geometry>
#include <chrono>
#include <cmath>
#include <vector>

#include <meshmatch/util/error.h>
#include <meshmatch/operators/intrinsic_triangulation.h>

namespace meshmatch {

LaplacianKind laplacian_kind_from_name(const std::string& name) {
  if (name == "cotan") return LaplacianKind::Cotan;
  if (name == "intrinsic") return LaplacianKind::Intrinsic;
  throw Error(ErrorKind::Usage, "laplacian must be cotan or intrinsic, got '" + name + "'");
}

const char* laplacian_kind_name(LaplacianKind kind) { return kind == LaplacianKind::Cotan ? "cotan" : "intrinsic"; }

Laplacian build_laplacian(const Mesh& mesh, const LaplacianOptions& options) {
  if (options.kind == LaplacianKind::Cotan) {
    const auto t0 = std::chrono::steady_clock::now();
    Laplacian L = cotan_laplacian(mesh, options);
    L.info.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return L;
  }
  if (options.full_mass) throw Error(ErrorKind::Usage, "the intrinsic Laplacian has a lumped mass only");
  IntrinsicTriangulationOptions io;
  io.mollify = options.mollify;
  const IntrinsicTriangulation T = intrinsic_delaunay_triangulation(mesh, io);
  if (T.unchanged()) {
    // Already intrinsically Delaunay: the same operator as cotan_laplacian, whose extrinsic
    // formula is used so that the two agree bit for bit.
    const auto t0 = std::chrono::steady_clock::now();
    Laplacian L = cotan_laplacian(mesh, options);
    L.info.kind = LaplacianKind::Intrinsic;
    L.info.seconds = T.seconds + std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return L;
  }
  return intrinsic_laplacian(T);
}

Laplacian cotan_laplacian(const Mesh& mesh, const LaplacianOptions& options) {
  const Eigen::Index n = mesh.V.rows();
  Laplacian L;
  L.W = Eigen::VectorXd::Zero(n);
  std::vector<Eigen::Triplet<double>> tc, tw;
  tc.reserve(static_cast<std::size_t>(mesh.F.rows()) * 12);
  if (options.full_mass) tw.reserve(static_cast<std::size_t>(mesh.F.rows()) * 9);
  const double cmax = options.max_cotangent;

  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    const int idx[3] = {mesh.F(f, 0), mesh.F(f, 1), mesh.F(f, 2)};
    const Eigen::Vector3d p[3] = {mesh.V.row(idx[0]).transpose(), mesh.V.row(idx[1]).transpose(),
                                  mesh.V.row(idx[2]).transpose()};
    const double twice_area = (p[1] - p[0]).cross(p[2] - p[0]).norm();
    if (!(twice_area > 0) || !std::isfinite(twice_area)) {
      L.zero_area_faces++;
      continue;
    }
    const double area = 0.5 * twice_area;
    for (int c = 0; c < 3; ++c) {
      // Angle at corner c is opposite the edge (c+1, c+2): cot = (u·v)/|u×v|.
      const int i = idx[(c + 1) % 3], j = idx[(c + 2) % 3];
      const Eigen::Vector3d u = p[(c + 1) % 3] - p[c], v = p[(c + 2) % 3] - p[c];
      const double cr = u.cross(v).norm();
      double cot = cr > 0 ? u.dot(v) / cr : (u.dot(v) >= 0 ? cmax : -cmax);
      if (!(std::abs(cot) <= cmax)) {
        cot = cot > 0 ? cmax : -cmax;
        L.clamped_cotangents++;
      }
      const double w = 0.5 * cot;  // ⟨∇b_i, ∇b_j⟩ on this triangle is -cot/2
      tc.emplace_back(i, j, -w);
      tc.emplace_back(j, i, -w);
      tc.emplace_back(i, i, w);
      tc.emplace_back(j, j, w);
      L.W[idx[c]] += area / 3.0;  // Eq. 2.19
    }
    if (options.full_mass)  // Eq. 2.18: A/6 on the diagonal, A/12 off it
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) tw.emplace_back(idx[a], idx[b], a == b ? area / 6.0 : area / 12.0);
  }
  L.C.resize(n, n);
  L.C.setFromTriplets(tc.begin(), tc.end());
  L.C.makeCompressed();
  if (options.full_mass) {
    L.W_full.resize(n, n);
    L.W_full.setFromTriplets(tw.begin(), tw.end());
    L.W_full.makeCompressed();
  }
  return L;
}

}  // namespace meshmatch
