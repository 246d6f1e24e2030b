// Uses meshmatch from an installed tree only (find_package(meshmatch), <meshmatch/...>):
// reads an OFF from memory, builds a flat grid and checks exact geodesics against the plane's
// Euclidean distances, and the Laplacian's first eigenvalue (0 on a connected mesh).
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>

#include <meshmatch/geodesic/exact_geodesic.h>
#include <meshmatch/io/mesh_io.h>
#include <meshmatch/mesh/mesh.h>
#include <meshmatch/spectral/spectrum.h>
#include <meshmatch/util/error.h>

int main() {
  using namespace meshmatch;
  const std::string off = "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
  Mesh tri = read_mesh(reinterpret_cast<const std::uint8_t*>(off.data()), off.size(), MeshFormat::Off);
  if (tri.V.rows() != 3 || tri.F.rows() != 1) { std::puts("read_mesh: wrong counts"); return 1; }
  try {
    const std::string bad = "OFF\n3 1 0\n0 0 0\n";
    read_mesh(reinterpret_cast<const std::uint8_t*>(bad.data()), bad.size(), MeshFormat::Off);
    std::puts("a truncated OFF was accepted"); return 1;
  } catch (const Error& e) {
    if (e.kind() != ErrorKind::Parse) { std::printf("truncated OFF: kind %s\n", e.kind_name()); return 1; }
  }
  const int n = 12;  // grid on the unit square
  Mesh grid;
  grid.V.resize(n * n, 3);
  grid.F.resize(2 * (n - 1) * (n - 1), 3);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) grid.V.row(i * n + j) << double(j) / (n - 1), double(i) / (n - 1), 0.0;
  int f = 0;
  for (int i = 0; i + 1 < n; ++i)
    for (int j = 0; j + 1 < n; ++j) {
      const int a = i * n + j, b = a + 1, c = a + n, d = c + 1;
      grid.F.row(f++) << a, b, d;
      grid.F.row(f++) << a, d, c;
    }
  const Eigen::VectorXd dist = ExactGeodesicSolver(grid).distances({0});
  double worst = 0;
  for (int v = 0; v < n * n; ++v) worst = std::max(worst, std::abs(dist[v] - grid.V.row(v).norm()));
  if (!(worst < 1e-9)) { std::printf("geodesic error %g on the plane\n", worst); return 1; }
  SpectrumOptions so;
  so.k = 4;
  const SpectrumResult s = mesh_spectrum(grid, so);
  if (!(std::abs(s.eigenvalues[0]) < 1e-8) || !(s.eigenvalues[1] > 1.0)) {
    std::printf("spectrum %g %g\n", s.eigenvalues[0], s.eigenvalues[1]); return 1;
  }
  std::printf("installed meshmatch ok: plane geodesic error %.1e, lambda1 %.4f\n", worst, s.eigenvalues[1]);
  return 0;
}
