// Eigenvalue convergence under refinement, cotan against intrinsic Delaunay operator
// (core/include/meshmatch/operators/laplacian.h), on a sphere and a torus, each meshed twice: well shaped (icosphere;
// near-square torus grid) and as rings of slivers (every other ring turned by half a step,
// rings 8× closer than the points on a ring: 152° caps, the cotan weights negative).
//
//   meshmatch_bench_spectrum_operator [--levels N]
//
// Sphere (radius 1): λ = l(l+1), multiplicity 2l+1; the error is the mean relative error of
// λ₁…λ₁₅ (l = 1…3). Torus (R = 1, r = 0.35): no closed form; the reference is the intrinsic
// operator on a fine well-shaped grid (~29k vertices), λ₁…λ₁₀.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <algorithm>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "shapes.h"  // tests/core: the icosphere of the unit tests
#include <meshmatch/spectral/spectrum.h>

using namespace meshmatch;

namespace {

Mesh from(const std::vector<Eigen::Vector3d>& v, const std::vector<Eigen::Vector3i>& f) {
  Mesh m;
  m.V.resize(static_cast<Eigen::Index>(v.size()), 3);
  m.F.resize(static_cast<Eigen::Index>(f.size()), 3);
  for (std::size_t i = 0; i < v.size(); ++i) m.V.row(static_cast<Eigen::Index>(i)) = v[i].transpose();
  for (std::size_t i = 0; i < f.size(); ++i) m.F.row(static_cast<Eigen::Index>(i)) = f[i].transpose();
  return m;
}

// Zips two closed rings of vertex ids (angles ascending in [0, 2π)) into triangles.
void zip(const std::vector<int>& a, const std::vector<double>& ta, const std::vector<int>& b, const std::vector<double>& tb,
         std::vector<Eigen::Vector3i>& f) {
  const std::size_t na = a.size(), nb = b.size();
  std::size_t i = 0, k = 0;
  while (i < na || k < nb) {
    const double na_t = i < na ? (i + 1 < na ? ta[i + 1] : ta[0] + 2 * M_PI) : 1e300;
    const double nb_t = k < nb ? (k + 1 < nb ? tb[k + 1] : tb[0] + 2 * M_PI) : 1e300;
    if (na_t <= nb_t) {
      f.push_back({a[i], a[(i + 1) % na], b[k % nb]});
      ++i;
    } else {
      f.push_back({a[i % na], b[(k + 1) % nb], b[k]});
      ++k;
    }
  }
}

// UV sphere of rings at θ_j = πj/ny with n points each, ring j turned by (j odd)·π/n.
Mesh sliver_sphere(int n, int ny) {
  std::vector<Eigen::Vector3d> v{{0, 0, 1}};
  std::vector<Eigen::Vector3i> f;
  std::vector<std::vector<int>> ring(static_cast<std::size_t>(ny) + 1);
  std::vector<std::vector<double>> ang(static_cast<std::size_t>(ny) + 1);
  for (int j = 1; j < ny; ++j) {
    const double th = M_PI * j / ny, off = (j % 2) * M_PI / n;
    for (int i = 0; i < n; ++i) {
      const double ph = 2 * M_PI * i / n + off;
      ring[static_cast<std::size_t>(j)].push_back(static_cast<int>(v.size()));
      ang[static_cast<std::size_t>(j)].push_back(ph);
      v.push_back({std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th)});
    }
  }
  const int south = static_cast<int>(v.size());
  v.push_back({0, 0, -1});
  for (int i = 0; i < n; ++i) f.push_back({0, ring[1][static_cast<std::size_t>(i)], ring[1][static_cast<std::size_t>((i + 1) % n)]});
  for (int j = 1; j + 1 < ny; ++j) zip(ring[static_cast<std::size_t>(j)], ang[static_cast<std::size_t>(j)], ring[static_cast<std::size_t>(j) + 1], ang[static_cast<std::size_t>(j) + 1], f);
  const auto& last = ring[static_cast<std::size_t>(ny) - 1];
  for (int i = 0; i < n; ++i) f.push_back({south, last[static_cast<std::size_t>((i + 1) % n)], last[static_cast<std::size_t>(i)]});
  return from(v, f);
}

// Torus: n rings around the big circle (u), m points per ring (v); sliver: ring i turned by
// (i odd)·π/m. Well shaped (sliver = false): every ring aligned, quads split by a diagonal.
Mesh torus(int n, int m, bool sliver, double R = 1, double r = 0.35) {
  std::vector<Eigen::Vector3d> v;
  std::vector<Eigen::Vector3i> f;
  std::vector<std::vector<int>> ring(static_cast<std::size_t>(n));
  std::vector<std::vector<double>> ang(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const double u = 2 * M_PI * i / n, off = sliver ? (i % 2) * M_PI / m : 0.0;
    for (int j = 0; j < m; ++j) {
      const double w = 2 * M_PI * j / m + off;
      ring[static_cast<std::size_t>(i)].push_back(static_cast<int>(v.size()));
      ang[static_cast<std::size_t>(i)].push_back(w);
      v.push_back({(R + r * std::cos(w)) * std::cos(u), (R + r * std::cos(w)) * std::sin(u), r * std::sin(w)});
    }
  }
  for (int i = 0; i < n; ++i) {
    const std::size_t a = static_cast<std::size_t>(i), b = static_cast<std::size_t>((i + 1) % n);
    if (sliver) {
      std::vector<double> tb = ang[b];
      if (i + 1 == n)  // the last ring meets ring 0 (not turned) after an odd count: angles as they are
        for (double& t : tb) t = std::fmod(t, 2 * M_PI);
      zip(ring[a], ang[a], ring[b], tb, f);
    } else {
      for (int j = 0; j < m; ++j) {
        const int p = ring[a][static_cast<std::size_t>(j)], q = ring[b][static_cast<std::size_t>(j)];
        const int p1 = ring[a][static_cast<std::size_t>((j + 1) % m)], q1 = ring[b][static_cast<std::size_t>((j + 1) % m)];
        f.push_back({p, q, q1});
        f.push_back({p, q1, p1});
      }
    }
  }
  return from(v, f);
}

Eigen::VectorXd eigen(const Mesh& m, LaplacianKind kind, int k, long long* flips) {
  SpectrumOptions so;
  so.k = k;
  so.compute_vectors = false;
  LaplacianOptions lo;
  lo.kind = kind;
  const SpectrumResult r = mesh_spectrum(m, so, lo);
  if (flips) *flips = r.laplacian.flips;
  return r.eigenvalues;
}

double mean_rel(const Eigen::VectorXd& got, const std::vector<double>& want) {
  double s = 0;
  for (std::size_t i = 1; i < want.size(); ++i) s += std::abs(got[static_cast<Eigen::Index>(i)] - want[i]) / want[i];
  return s / static_cast<double>(want.size() - 1);
}

}  // namespace

int main(int argc, char** argv) {
  int levels = 4;
  for (int i = 1; i < argc; ++i)
    if (!std::strcmp(argv[i], "--levels") && i + 1 < argc) levels = std::max(1, std::atoi(argv[++i]));
  std::vector<double> sphere{0};
  for (int l = 1; l <= 3; ++l)
    for (int q = 0; q < 2 * l + 1; ++q) sphere.push_back(l * (l + 1.0));
  std::printf("## sphere (λ₁…λ₁₅ against l(l+1)), mean relative error\n\n");
  std::printf("| mesh | #V | cotan | intrinsic | flips |\n|---|---:|---:|---:|---:|\n");
  for (int l = 1; l <= levels; ++l) {
    const Mesh m = test::icosphere(l + 1);
    long long flips = 0;
    const double ec = mean_rel(eigen(m, LaplacianKind::Cotan, 16, nullptr), sphere);
    const double ei = mean_rel(eigen(m, LaplacianKind::Intrinsic, 16, &flips), sphere);
    std::printf("| icosphere %d | %ld | %.2e | %.2e | %lld |\n", l + 1, static_cast<long>(m.V.rows()), ec, ei, flips);
  }
  for (int l = 0; l < levels; ++l) {
    const int n = 8 << l;
    const Mesh m = sliver_sphere(n, 4 * n);
    long long flips = 0;
    const double ec = mean_rel(eigen(m, LaplacianKind::Cotan, 16, nullptr), sphere);
    const double ei = mean_rel(eigen(m, LaplacianKind::Intrinsic, 16, &flips), sphere);
    std::printf("| sliver rings %d × %d | %ld | %.2e | %.2e | %lld |\n", n, 4 * n, static_cast<long>(m.V.rows()), ec, ei, flips);
    std::fflush(stdout);
  }
  std::printf("\n## torus R = 1, r = 0.35 (λ₁…λ₁₀ against a fine well-shaped grid, 286 × 100, intrinsic)\n\n");
  const Eigen::VectorXd ref = eigen(torus(286, 100, false), LaplacianKind::Intrinsic, 11, nullptr);
  const std::vector<double> want(ref.data(), ref.data() + ref.size());
  std::printf("| mesh | #V | cotan | intrinsic | flips |\n|---|---:|---:|---:|---:|\n");
  for (int l = 0; l < levels; ++l) {
    for (bool sliver : {false, true}) {
      // Well shaped: rings ≈ as far apart as the points on a ring (n/m ≈ R/r); slivers: rings
      // 8× closer than the points on a ring, every other one turned by half a step.
      const int m = 8 << l, n = sliver ? 2 * static_cast<int>(std::lround(4.0 * m * (1.0 / 0.35))) : static_cast<int>(std::lround(m / 0.35));
      const Mesh t = torus(n, m, sliver);
      long long flips = 0;
      const double ec = mean_rel(eigen(t, LaplacianKind::Cotan, 11, nullptr), want);
      const double ei = mean_rel(eigen(t, LaplacianKind::Intrinsic, 11, &flips), want);
      std::printf("| %s %d × %d | %ld | %.2e | %.2e | %lld |\n", sliver ? "sliver rings" : "grid", n, m, static_cast<long>(t.V.rows()), ec, ei, flips);
      std::fflush(stdout);
    }
  }
  return 0;
}
