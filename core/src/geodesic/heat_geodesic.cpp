#include <meshmatch/geodesic/heat_geodesic.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>

#include <meshmatch/util/error.h>
#include <meshmatch/operators/intrinsic_triangulation.h>
#include <meshmatch/mesh/mesh_topology.h>

namespace meshmatch {

using SpMat = Eigen::SparseMatrix<double>;
using LDLT = Eigen::SimplicialLDLT<SpMat, Eigen::Lower, Eigen::AMDOrdering<int>>;

struct HeatGeodesicSolver::Impl {
  // Built once per solver (prepare): the operator and the faces it lives on.
  Laplacian L;
  // The faces: the mesh's, or the intrinsic Delaunay triangulation's (then each laid out in its
  // own plane, z = 0). Per face: its vertices, corner positions, gradient operator rows
  // g_c = (N × e_c)/(2A) for the edge opposite corner c, the cotangents at the corners for the
  // divergence, and its area times its weight (0.5 on a tufted cover).
  int num_faces = 0;
  std::vector<int> vertex;            // 3 per face
  std::vector<Eigen::Vector3d> pos;   // 3 per face
  std::vector<Eigen::Vector3d> grad;  // 3 per face
  std::vector<double> cot;            // 3 per face
  std::vector<double> area;           // per face
  double face_weight = 1.0;
  std::vector<char> face_ok;
  std::vector<double> lengths;        // per halfedge of those faces: the spacing statistics
  double mean_length = 0;
  std::vector<char> boundary;         // per vertex: Dirichlet condition of the boundary average
  std::vector<int> component;         // per vertex (connected components of C)
  int components = 0;
  // Rebuilt for each time step (build).
  LDLT heat_neumann;
  LDLT heat_dirichlet;            // on interior vertices only
  std::vector<int> interior;      // interior vertex → mesh vertex
  std::vector<int> interior_of;   // mesh vertex → interior index or -1
  LDLT poisson;                   // C with one pinned vertex per component removed (t-independent)
  std::vector<int> reduced_of;    // mesh vertex → reduced index or -1 (pinned)
};

HeatGeodesicSolver::HeatGeodesicSolver(const Mesh& mesh, HeatGeodesicOptions options)
    : mesh_(mesh), boundary_average_(options.boundary_average), laplacian_options_(options.laplacian) {
  laplacian_options_.full_mass = false;
  prepare();
  spacing_ = options.spacing == HeatSpacing::Percentile90Edge ? HeatSpacing::Percentile90Edge : HeatSpacing::MeanEdge;
  build(options.time_scale, spacing_);
  if (options.spacing == HeatSpacing::Auto && mesh.V.rows() > 0 && eikonal_residual(distances({0})) > 0.15) {
    spacing_ = HeatSpacing::Percentile90Edge;
    build(options.time_scale, spacing_);
  }
}

double HeatGeodesicSolver::eikonal_residual(const Eigen::VectorXd& phi) const {
  const Impl& m = *impl_;
  double s = 0, area = 0;
  for (int f = 0; f < m.num_faces; ++f) {
    if (!m.face_ok[static_cast<std::size_t>(f)]) continue;
    const int i0 = m.vertex[static_cast<std::size_t>(3 * f)], i1 = m.vertex[static_cast<std::size_t>(3 * f + 1)],
              i2 = m.vertex[static_cast<std::size_t>(3 * f + 2)];
    if (!std::isfinite(phi[i0]) || !std::isfinite(phi[i1]) || !std::isfinite(phi[i2])) continue;
    const Eigen::Vector3d g = phi[i0] * m.grad[static_cast<std::size_t>(3 * f)] + phi[i1] * m.grad[static_cast<std::size_t>(3 * f + 1)] +
                              phi[i2] * m.grad[static_cast<std::size_t>(3 * f + 2)];
    const double a = m.area[static_cast<std::size_t>(f)];
    s += a * std::abs(g.norm() - 1.0);
    area += a;
  }
  return area > 0 ? s / area : 0.0;
}

void HeatGeodesicSolver::prepare() {
  const Mesh& mesh = mesh_;
  impl_ = std::make_unique<Impl>();
  Impl& m = *impl_;
  const int n = static_cast<int>(mesh.V.rows());
  const MeshTopology topo = mesh_topology(mesh);
  // The intrinsic triangulation, unless the cotan operator was asked for; a mesh it leaves
  // unchanged keeps its own faces (the same operator, bit for bit: IntrinsicTriangulation::unchanged).
  IntrinsicTriangulation T;
  bool mesh_faces = laplacian_options_.kind == LaplacianKind::Cotan;
  if (!mesh_faces) {
    IntrinsicTriangulationOptions io;
    io.mollify = laplacian_options_.mollify;
    T = intrinsic_delaunay_triangulation(mesh, io);
    mesh_faces = T.unchanged();
  }
  if (mesh_faces) {
    const auto tl = std::chrono::steady_clock::now();
    m.L = cotan_laplacian(mesh);
    m.L.info.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - tl).count();
    if (laplacian_options_.kind == LaplacianKind::Intrinsic) {
      m.L.info.kind = LaplacianKind::Intrinsic;
      m.L.info.seconds += T.seconds;
    }
    m.num_faces = static_cast<int>(mesh.F.rows());
    m.vertex.resize(static_cast<std::size_t>(3 * m.num_faces));
    m.pos.resize(static_cast<std::size_t>(3 * m.num_faces));
    for (int f = 0; f < m.num_faces; ++f)
      for (int c = 0; c < 3; ++c) {
        m.vertex[static_cast<std::size_t>(3 * f + c)] = mesh.F(f, c);
        m.pos[static_cast<std::size_t>(3 * f + c)] = mesh.V.row(mesh.F(f, c)).transpose();
      }
    m.lengths = topo.length;
    m.mean_length = topo.mean_edge_length;
  } else {
    m.L = intrinsic_laplacian(T);
    m.num_faces = T.num_faces();
    m.face_weight = T.face_weight;
    m.vertex.resize(static_cast<std::size_t>(3 * m.num_faces));
    m.pos.resize(static_cast<std::size_t>(3 * m.num_faces));
    for (int f = 0; f < m.num_faces; ++f) {
      const std::array<Eigen::Vector2d, 3> p = T.layout(f);
      for (int c = 0; c < 3; ++c) {
        m.vertex[static_cast<std::size_t>(3 * f + c)] = T.faces[static_cast<std::size_t>(f)][static_cast<std::size_t>(c)];
        m.pos[static_cast<std::size_t>(3 * f + c)] = Eigen::Vector3d(p[static_cast<std::size_t>(c)].x(), p[static_cast<std::size_t>(c)].y(), 0.0);
      }
    }
    // The spacing of t = time_scale · h² comes from the flipped (geodesic) edges, as in CGAL.
    m.lengths = T.length;
    double sum = 0;
    for (double l : m.lengths) sum += l;
    m.mean_length = m.lengths.empty() ? 0.0 : sum / static_cast<double>(m.lengths.size());
  }
  const Laplacian& L = m.L;
  for (int i = 0; i < n; ++i)
    if (!(L.W[i] > 0) || !std::isfinite(L.W[i]))
      throw Error(ErrorKind::InvalidMesh, "vertex " + std::to_string(i) + " has zero area (unreferenced or only in degenerate triangles)");
  laplacian_info_ = L.info;
  // Boundary vertices: on the intrinsic operator those of edges with one face (a non-manifold
  // edge is no boundary for the tufted cover); on the cotan one mesh_topology's.
  m.boundary = laplacian_options_.kind == LaplacianKind::Intrinsic ? T.boundary_vertex : topo.boundary;
  has_boundary_ = false;
  for (char b : m.boundary) has_boundary_ |= b != 0;

  // Components of the stiffness graph; pin the first vertex of each for the Poisson solve,
  // whose matrix does not depend on t.
  m.component.assign(static_cast<std::size_t>(n), -1);
  std::vector<int> stack;
  for (int s = 0; s < n; ++s) {
    if (m.component[static_cast<std::size_t>(s)] >= 0) continue;
    m.component[static_cast<std::size_t>(s)] = m.components;
    stack.push_back(s);
    while (!stack.empty()) {
      const int v = stack.back();
      stack.pop_back();
      for (SpMat::InnerIterator it(L.C, v); it; ++it)
        if (m.component[static_cast<std::size_t>(it.index())] < 0) {
          m.component[static_cast<std::size_t>(it.index())] = m.components;
          stack.push_back(static_cast<int>(it.index()));
        }
    }
    ++m.components;
  }
  std::vector<char> pinned_done(static_cast<std::size_t>(m.components), 0);
  m.reduced_of.assign(static_cast<std::size_t>(n), -1);
  int r = 0;
  for (int i = 0; i < n; ++i) {
    const int c = m.component[static_cast<std::size_t>(i)];
    if (!pinned_done[static_cast<std::size_t>(c)]) {
      pinned_done[static_cast<std::size_t>(c)] = 1;
      continue;
    }
    m.reduced_of[static_cast<std::size_t>(i)] = r++;
  }
  std::vector<Eigen::Triplet<double>> tr;
  for (int k = 0; k < L.C.outerSize(); ++k)
    for (SpMat::InnerIterator it(L.C, k); it; ++it) {
      const int a = m.reduced_of[static_cast<std::size_t>(it.row())], b = m.reduced_of[static_cast<std::size_t>(it.col())];
      if (a >= 0 && b >= 0) tr.emplace_back(a, b, it.value());
    }
  SpMat P(r, r);
  P.setFromTriplets(tr.begin(), tr.end());
  if (r > 0) {
    m.poisson.compute(P);
    if (m.poisson.info() != Eigen::Success) throw Error(ErrorKind::Numerical, "heat method: Poisson factorization failed");
  }

  const int nf = m.num_faces;
  m.grad.resize(static_cast<std::size_t>(3 * nf));
  m.cot.resize(static_cast<std::size_t>(3 * nf));
  m.area.resize(static_cast<std::size_t>(nf));
  m.face_ok.resize(static_cast<std::size_t>(nf));
  for (int f = 0; f < nf; ++f) {
    const Eigen::Vector3d p[3] = {m.pos[static_cast<std::size_t>(3 * f)], m.pos[static_cast<std::size_t>(3 * f + 1)],
                                  m.pos[static_cast<std::size_t>(3 * f + 2)]};
    const Eigen::Vector3d N2 = (p[1] - p[0]).cross(p[2] - p[0]);  // 2A · normal
    const double a2 = N2.norm();
    m.area[static_cast<std::size_t>(f)] = 0.5 * a2 * m.face_weight;
    m.face_ok[static_cast<std::size_t>(f)] = a2 > 0 && std::isfinite(a2);
    if (!m.face_ok[static_cast<std::size_t>(f)]) continue;
    const Eigen::Vector3d Nn = N2 / a2;
    for (int c = 0; c < 3; ++c) {
      const Eigen::Vector3d e = p[(c + 2) % 3] - p[(c + 1) % 3];  // edge opposite corner c, CCW
      m.grad[static_cast<std::size_t>(3 * f + c)] = Nn.cross(e) / a2;  // ∇b_c = N × e / (2A)
      const Eigen::Vector3d u = p[(c + 1) % 3] - p[c], v = p[(c + 2) % 3] - p[c];
      m.cot[static_cast<std::size_t>(3 * f + c)] = u.dot(v) / std::max(u.cross(v).norm(), 1e-300);
    }
  }
}

void HeatGeodesicSolver::build(double time_scale, HeatSpacing spacing) {
  Impl& m = *impl_;
  const int n = static_cast<int>(mesh_.V.rows());
  double h = m.mean_length;
  if (spacing == HeatSpacing::Percentile90Edge && !m.lengths.empty()) {
    std::vector<double> l = m.lengths;
    std::nth_element(l.begin(), l.begin() + static_cast<std::ptrdiff_t>(l.size() * 9 / 10), l.end());
    h = l[l.size() * 9 / 10];
  }
  t_ = time_scale * h * h;

  SpMat A = m.L.C * t_;
  for (int i = 0; i < n; ++i) A.coeffRef(i, i) += m.L.W[i];
  m.heat_neumann.compute(A);
  if (m.heat_neumann.info() != Eigen::Success) throw Error(ErrorKind::Numerical, "heat method: factorization of W + tC failed");

  m.interior.clear();
  m.interior_of.clear();
  if (has_boundary_ && boundary_average_) {
    m.interior_of.assign(static_cast<std::size_t>(n), -1);
    for (int i = 0; i < n; ++i)
      if (!m.boundary[static_cast<std::size_t>(i)]) {
        m.interior_of[static_cast<std::size_t>(i)] = static_cast<int>(m.interior.size());
        m.interior.push_back(i);
      }
    std::vector<Eigen::Triplet<double>> tr;
    for (int k = 0; k < A.outerSize(); ++k)
      for (SpMat::InnerIterator it(A, k); it; ++it) {
        const int r = m.interior_of[static_cast<std::size_t>(it.row())], c = m.interior_of[static_cast<std::size_t>(it.col())];
        if (r >= 0 && c >= 0) tr.emplace_back(r, c, it.value());
      }
    SpMat D(static_cast<Eigen::Index>(m.interior.size()), static_cast<Eigen::Index>(m.interior.size()));
    D.setFromTriplets(tr.begin(), tr.end());
    if (!m.interior.empty()) {
      m.heat_dirichlet.compute(D);
      if (m.heat_dirichlet.info() != Eigen::Success) throw Error(ErrorKind::Numerical, "heat method: Dirichlet factorization failed");
    }
  }
}

HeatGeodesicSolver::~HeatGeodesicSolver() = default;

Eigen::VectorXd HeatGeodesicSolver::distances(const std::vector<int>& sources) const {
  const Impl& m = *impl_;
  const int n = static_cast<int>(mesh_.V.rows()), nf = m.num_faces;
  if (sources.empty()) throw Error(ErrorKind::Usage, "no source vertex given");
  Eigen::VectorXd delta = Eigen::VectorXd::Zero(n);
  std::vector<char> has_source(static_cast<std::size_t>(m.components), 0);
  bool source_on_boundary = false;
  for (int s : sources) {
    if (s < 0 || s >= n) throw Error(ErrorKind::Usage, "source vertex " + std::to_string(s) + " is out of range");
    delta[s] = 1.0;
    has_source[static_cast<std::size_t>(m.component[static_cast<std::size_t>(s)])] = 1;
    if (!m.interior_of.empty() && m.interior_of[static_cast<std::size_t>(s)] < 0) source_on_boundary = true;
  }
  // 1. Heat step.
  Eigen::VectorXd u = m.heat_neumann.solve(delta);
  if (!m.interior.empty() && !source_on_boundary) {
    Eigen::VectorXd di(static_cast<Eigen::Index>(m.interior.size()));
    for (std::size_t i = 0; i < m.interior.size(); ++i) di[static_cast<Eigen::Index>(i)] = delta[m.interior[i]];
    const Eigen::VectorXd ui = m.heat_dirichlet.solve(di);
    Eigen::VectorXd ud = Eigen::VectorXd::Zero(n);
    for (std::size_t i = 0; i < m.interior.size(); ++i) ud[m.interior[i]] = ui[static_cast<Eigen::Index>(i)];
    u = 0.5 * (u + ud);
  }
  // 2–3. Normalized negative gradient per face, integrated divergence per vertex.
  Eigen::VectorXd div = Eigen::VectorXd::Zero(n);
  for (int f = 0; f < nf; ++f) {
    if (!m.face_ok[static_cast<std::size_t>(f)]) continue;
    const int i0 = m.vertex[static_cast<std::size_t>(3 * f)], i1 = m.vertex[static_cast<std::size_t>(3 * f + 1)],
              i2 = m.vertex[static_cast<std::size_t>(3 * f + 2)];
    Eigen::Vector3d g = u[i0] * m.grad[static_cast<std::size_t>(3 * f)] + u[i1] * m.grad[static_cast<std::size_t>(3 * f + 1)] +
                        u[i2] * m.grad[static_cast<std::size_t>(3 * f + 2)];
    const double gn = g.norm();
    if (!(gn > 0)) continue;
    const Eigen::Vector3d X = -g / gn;
    const int idx[3] = {i0, i1, i2};
    for (int c = 0; c < 3; ++c) {
      // ∇·X at vertex i: ½ Σ cot θ₁ (e₁·X) + cot θ₂ (e₂·X), e₁, e₂ the edges leaving i,
      // θ₁, θ₂ the angles opposite them.
      const int i = idx[c];
      const Eigen::Vector3d& pi = m.pos[static_cast<std::size_t>(3 * f + c)];
      const Eigen::Vector3d e1 = m.pos[static_cast<std::size_t>(3 * f + (c + 1) % 3)] - pi;
      const Eigen::Vector3d e2 = m.pos[static_cast<std::size_t>(3 * f + (c + 2) % 3)] - pi;
      div[i] += 0.5 * m.face_weight * (m.cot[static_cast<std::size_t>(3 * f + (c + 2) % 3)] * e1.dot(X) +
                       m.cot[static_cast<std::size_t>(3 * f + (c + 1) % 3)] * e2.dot(X));
    }
  }
  // 4. Poisson: C φ = −div (C is positive semi-definite, the cotan Laplacian is −C).
  Eigen::VectorXd rhs(static_cast<Eigen::Index>(m.poisson.rows()));
  for (int i = 0; i < n; ++i)
    if (m.reduced_of[static_cast<std::size_t>(i)] >= 0) rhs[m.reduced_of[static_cast<std::size_t>(i)]] = -div[i];
  Eigen::VectorXd phi = Eigen::VectorXd::Zero(n);
  if (rhs.size() > 0) {
    const Eigen::VectorXd x = m.poisson.solve(rhs);
    for (int i = 0; i < n; ++i)
      if (m.reduced_of[static_cast<std::size_t>(i)] >= 0) phi[i] = x[m.reduced_of[static_cast<std::size_t>(i)]];
  }
  std::vector<double> lo(static_cast<std::size_t>(m.components), std::numeric_limits<double>::infinity());
  for (int i = 0; i < n; ++i) lo[static_cast<std::size_t>(m.component[static_cast<std::size_t>(i)])] = std::min(lo[static_cast<std::size_t>(m.component[static_cast<std::size_t>(i)])], phi[i]);
  for (int i = 0; i < n; ++i) {
    const int c = m.component[static_cast<std::size_t>(i)];
    phi[i] = has_source[static_cast<std::size_t>(c)] ? phi[i] - lo[static_cast<std::size_t>(c)] : std::numeric_limits<double>::infinity();
  }
  return phi;
}

}  // namespace meshmatch
