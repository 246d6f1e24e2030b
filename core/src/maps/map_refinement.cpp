#include <meshmatch/maps/map_refinement.h>

#include <Eigen/SVD>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <string>

#include <meshmatch/mesh/vertex_rings.h>
#include <meshmatch/util/error.h>
#include <meshmatch/util/parallel.h>

namespace meshmatch {

namespace {

using RowMatrixXf = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

using Rings = VertexRings;  // (mesh/vertex_rings.h)

// Faces around each vertex (CSR).
struct VertexFaces {
  std::vector<int> start, face;
  explicit VertexFaces(const Mesh& m) {
    const std::size_t n = static_cast<std::size_t>(m.V.rows());
    start.assign(n + 1, 0);
    for (Eigen::Index f = 0; f < m.F.rows(); ++f)
      for (int c = 0; c < 3; ++c) ++start[static_cast<std::size_t>(m.F(f, c)) + 1];
    for (std::size_t v = 0; v < n; ++v) start[v + 1] += start[v];
    face.resize(static_cast<std::size_t>(start[n]));
    std::vector<int> fill(start.begin(), start.end() - 1);
    for (Eigen::Index f = 0; f < m.F.rows(); ++f)
      for (int c = 0; c < 3; ++c) face[static_cast<std::size_t>(fill[static_cast<std::size_t>(m.F(f, c))]++)] = static_cast<int>(f);
  }
};

inline float dist2(const float* a, const float* b, int k) {
  float s = 0;
  for (int i = 0; i < k; ++i) {
    const float d = a[i] - b[i];
    s += d * d;
  }
  return s;
}

// One side's update: for every vertex x of the domain, the vertex y of the codomain nearest to
// the query Q(x) in the codomain's spectral coordinates P (first k columns), by steepest
// descent on the codomain's vertex graph from the current images of x and (ring_seeds) of its
// neighbours.
//
// The descents of one x (from its image and its neighbours' images) mostly walk over the same
// few vertices, and consecutive steps see the same neighbours again: each squared distance of
// Q(x) to P(z) is computed once per x and then looked up (a table stamped with x; the same
// float, so the same descents bit for bit; on the FAUST 5k pair's refine stage 77 % of
// the evaluations repeated one already made for the same x).
std::vector<int> nearest_by_descent(const RowMatrixXf& Q, const RowMatrixXf& P, int k, const Rings& domain, const Rings& codomain,
                                    const std::vector<int>& map, bool ring_seeds, int threads) {
  const int n = static_cast<int>(Q.rows());
  const std::size_t m = static_cast<std::size_t>(P.rows());
  std::vector<int> out(static_cast<std::size_t>(n));
  // In chunks of vertices, each with its own table (stamp[z] == x + 1: value[z] holds x's
  // distance to z); the chunks are independent, so any thread count gives the same maps.
  const int chunk = 256, chunks = (n + chunk - 1) / chunk;
  parallel_for(chunks, threads, [&](int c) {
    std::vector<int> stamp(m, 0);
    std::vector<float> value(m);
    for (int x = c * chunk; x < std::min(n, (c + 1) * chunk); ++x) {
      const int now = x + 1;
      const float* q = Q.row(x).data();
      auto distance = [&](int z) {
        const std::size_t i = static_cast<std::size_t>(z);
        if (stamp[i] != now) {
          stamp[i] = now;
          value[i] = dist2(q, P.row(z).data(), k);
        }
        return value[i];
      };
      int best = map[static_cast<std::size_t>(x)];
      float best_d = distance(best);
      auto descend = [&](int y) {
        float d = distance(y);
        for (int steps = 0; steps < 1000; ++steps) {
          int move = -1;
          for (int j = codomain.start[static_cast<std::size_t>(y)]; j < codomain.start[static_cast<std::size_t>(y) + 1]; ++j) {
            const int z = codomain.next[static_cast<std::size_t>(j)];
            const float dz = distance(z);
            if (dz < d) d = dz, move = z;
          }
          if (move < 0) break;
          y = move;
        }
        if (d < best_d || (d == best_d && y < best)) best_d = d, best = y;
      };
      descend(map[static_cast<std::size_t>(x)]);
      if (ring_seeds)
        for (int j = domain.start[static_cast<std::size_t>(x)]; j < domain.start[static_cast<std::size_t>(x) + 1]; ++j) {
          const int y = map[static_cast<std::size_t>(domain.next[static_cast<std::size_t>(j)])];
          if (y != best) descend(y);
        }
      out[static_cast<std::size_t>(x)] = best;
    }
  });
  return out;
}

// Closest point of q to the triangle (a, b, c) in R^k (Ericson, "Real-Time Collision
// Detection" §5.1.5, written with dot products only, so any dimension works): the barycentric
// coordinates and the squared distance.
float closest_on_triangle(const float* q, const float* a, const float* b, const float* c, int k, float w[3]) {
  double aa = 0, ax = 0, cc = 0, d1 = 0, d2 = 0, pp = 0;
  for (int i = 0; i < k; ++i) {
    const double ab = b[i] - a[i], ac = c[i] - a[i], ap = q[i] - a[i];
    aa += ab * ab, ax += ab * ac, cc += ac * ac, d1 += ab * ap, d2 += ac * ap, pp += ap * ap;
  }
  const double d3 = d1 - aa, d4 = d2 - ax, d5 = d1 - ax, d6 = d2 - cc;
  double v = 0, u = 0;  // q ≈ a + v·ab + u·ac
  if (d1 <= 0 && d2 <= 0) {
    v = 0, u = 0;
  } else if (d3 >= 0 && d4 <= d3) {
    v = 1, u = 0;
  } else if (d6 >= 0 && d5 <= d6) {
    v = 0, u = 1;
  } else {
    const double vc = d1 * d4 - d3 * d2, vb = d5 * d2 - d1 * d6, va = d3 * d6 - d5 * d4;
    if (vc <= 0 && d1 >= 0 && d3 <= 0) {
      v = d1 / (d1 - d3), u = 0;
    } else if (vb <= 0 && d2 >= 0 && d6 <= 0) {
      v = 0, u = d2 / (d2 - d6);
    } else if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
      u = (d4 - d3) / ((d4 - d3) + (d5 - d6)), v = 1 - u;
    } else {
      const double den = 1.0 / (va + vb + vc);
      v = vb * den, u = vc * den;
    }
  }
  if (!std::isfinite(v) || !std::isfinite(u)) v = 0, u = 0;  // degenerate triangle
  v = std::clamp(v, 0.0, 1.0), u = std::clamp(u, 0.0, 1.0 - v);
  w[0] = static_cast<float>(std::max(0.0, 1 - v - u)), w[1] = static_cast<float>(v), w[2] = static_cast<float>(u);
  const double d = pp - 2 * v * d1 - 2 * u * d2 + v * v * aa + 2 * v * u * ax + u * u * cc;
  return static_cast<float>(std::max(0.0, d));
}

// The vertex-to-point step: per domain vertex, the closest point of Q(x) over the codomain's
// triangles around its image.
std::vector<SurfacePoint> nearest_points(const RowMatrixXf& Q, const RowMatrixXf& P, int k, const Mesh& codomain, const VertexFaces& vf,
                                         const std::vector<int>& map, int threads) {
  const int n = static_cast<int>(Q.rows());
  std::vector<SurfacePoint> out(static_cast<std::size_t>(n));
  parallel_for(n, threads, [&](int x) {
    const int y = map[static_cast<std::size_t>(x)];
    SurfacePoint best;
    float best_d = std::numeric_limits<float>::infinity();
    for (int j = vf.start[static_cast<std::size_t>(y)]; j < vf.start[static_cast<std::size_t>(y) + 1]; ++j) {
      const int f = vf.face[static_cast<std::size_t>(j)];
      float w[3];
      const float d = closest_on_triangle(Q.row(x).data(), P.row(codomain.F(f, 0)).data(), P.row(codomain.F(f, 1)).data(),
                                          P.row(codomain.F(f, 2)).data(), k, w);
      if (d < best_d) {
        best_d = d;
        best.face = f;
        const double sum = static_cast<double>(w[0]) + w[1] + w[2];
        for (int c = 0; c < 3; ++c) best.b[c] = static_cast<double>(w[c]) / sum;
      }
    }
    if (!std::isfinite(best_d)) {  // a vertex in no face: not reached for a mesh's vertices
      best.face = 0;
    }
    out[static_cast<std::size_t>(x)] = best;
  });
  return out;
}

// Σ_x m_x a(x)ᵀ b(map(x)) over the first k columns (k × k), in blocks of rows (no n × k copies).
Eigen::MatrixXd pullback(const RowMatrixXf& A, const Eigen::VectorXd& mass, const RowMatrixXf& B, const std::vector<int>& map, int k) {
  const Eigen::Index n = A.rows(), block = 512;
  Eigen::MatrixXf G(block, k), H(block, k), C = Eigen::MatrixXf::Zero(k, k);
  for (Eigen::Index x0 = 0; x0 < n; x0 += block) {
    const Eigen::Index m = std::min(block, n - x0);
    for (Eigen::Index i = 0; i < m; ++i) {
      G.row(i) = A.row(x0 + i).head(k) * static_cast<float>(mass[x0 + i]);
      H.row(i) = B.row(map[static_cast<std::size_t>(x0 + i)]).head(k);
    }
    C.noalias() += G.topRows(m).transpose() * H.topRows(m);
  }
  return C.cast<double>();
}

}  // namespace

MapRefinementResult refine_maps(const Mesh& S, SpectralShape s, const Mesh& T, SpectralShape t, const std::vector<int>& f0,
                                const std::vector<int>& g0, const MapRefinementOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  const Eigen::Index ns = S.V.rows(), nt = T.V.rows();
  if (s.phi.rows() != ns || t.phi.rows() != nt || s.mass.size() != ns || t.mass.size() != nt)
    throw Error(ErrorKind::Usage, "refine_maps: the spectra do not belong to the meshes");
  if (static_cast<Eigen::Index>(f0.size()) != ns || static_cast<Eigen::Index>(g0.size()) != nt)
    throw Error(ErrorKind::Usage, "refine_maps: one image per vertex expected in both maps");
  for (int y : f0)
    if (y < 0 || y >= nt) throw Error(ErrorKind::Usage, "refine_maps: the source-to-target map refers to a vertex out of range");
  for (int x : g0)
    if (x < 0 || x >= ns) throw Error(ErrorKind::Usage, "refine_maps: the target-to-source map refers to a vertex out of range");
  if (opt.k_start < 1 || opt.k_step < 1) throw Error(ErrorKind::Usage, "refine_maps: k_start and k_step must be positive");
  const int kmax = static_cast<int>(std::min(s.phi.cols(), t.phi.cols()));
  const int k_end = std::min(opt.k_end, kmax), k_start = std::min(opt.k_start, k_end);
  MapRefinementResult r;
  r.source_to_target = f0, r.target_to_source = g0;
  if (k_end < 1) return r;
  const RowMatrixXf PS = s.phi.leftCols(k_end).cast<float>(), PT = t.phi.leftCols(k_end).cast<float>();
  s.phi = Eigen::MatrixXd(), t.phi = Eigen::MatrixXd();  // (single precision from here on)
  const Rings rs(S), rt(T);
  std::vector<int>& f = r.source_to_target;
  std::vector<int>& g = r.target_to_source;
  std::vector<int> levels;
  for (int k = k_start; k < k_end; k += opt.k_step) levels.push_back(k);
  levels.push_back(k_end);
  for (int i = 0; i < opt.final_iterations; ++i) levels.push_back(k_end);
  Eigen::MatrixXd Cf;  // of the last level (T-coefficients → S-coefficients)
  RowMatrixXf QS, QT;
  for (std::size_t li = 0; li < levels.size(); ++li) {
    const int k = levels[li];
    // The two pullbacks (and below the two queries) are independent: on two threads where
    // allowed (each the same computation as alone: the same bits).
    Eigen::MatrixXd C, D;
    parallel_for(2, opt.threads, [&](int side) {
      if (side == 0) C = pullback(PS, s.mass, PT, f, k);  // Φ_Sᵀ M_S Π_f Φ_T
      else D = pullback(PT, t.mass, PS, g, k);            // Φ_Tᵀ M_T Π_g Φ_S
    });
    if (opt.bijective) C = 0.5 * (C + D.transpose());
    if (opt.commutativity > 0)
      for (int i = 0; i < k; ++i)
        for (int j = 0; j < k; ++j) {
          const double dl = s.lambda[i] - t.lambda[j];
          C(i, j) /= 1.0 + opt.commutativity * dl * dl;
          if (!opt.bijective) D(j, i) /= 1.0 + opt.commutativity * dl * dl;
        }
    if (opt.orthogonal) {
      // The polar factor U Vᵀ by the divide-and-conquer SVD: 126 → 54 ms over the 15 levels of
      // a 150-eigenpair schedule (natively; serial, between two parallel steps). It agrees with
      // JacobiSVD's to ~1e-14, far below the float rounding of C below, so the maps came out
      // the same bit for bit on every pair it was compared on (bench/README "Speed", 25 Dec).
      Eigen::BDCSVD<Eigen::MatrixXd> svd(C, Eigen::ComputeFullU | Eigen::ComputeFullV);
      C = svd.matrixU() * svd.matrixV().transpose();
      if (!opt.bijective) {
        Eigen::BDCSVD<Eigen::MatrixXd> svd2(D, Eigen::ComputeFullU | Eigen::ComputeFullV);
        D = svd2.matrixU() * svd2.matrixV().transpose();
      }
    }
    const Eigen::MatrixXf Cf32 = C.cast<float>();
    const Eigen::MatrixXf Dg32 = (opt.bijective ? Eigen::MatrixXd(C.transpose()) : D).cast<float>();
    parallel_for(2, opt.threads, [&](int side) {
      if (side == 0) QS = PS.leftCols(k) * Cf32;  // Φ_S(x) C ≈ Φ_T(f(x))
      else QT = PT.leftCols(k) * Dg32;            // Φ_T(y) Cᵀ ≈ Φ_S(g(y))
    });
    std::vector<int> nf = nearest_by_descent(QS, PT, k, rs, rt, f, opt.ring_seeds, opt.threads);
    std::vector<int> ng = nearest_by_descent(QT, PS, k, rt, rs, g, opt.ring_seeds, opt.threads);
    f.swap(nf), g.swap(ng);
    Cf = C;
    r.levels = static_cast<int>(li) + 1;
    r.k_final = k;
    if (opt.progress && !opt.progress(static_cast<double>(li + 1) / static_cast<double>(levels.size() + (opt.points ? 1 : 0))))
      throw Error(ErrorKind::Cancelled, "map refinement cancelled");
  }
  if (opt.points) {
    const VertexFaces vs(S), vt(T);
    r.source_to_target_points = nearest_points(QS, PT, r.k_final, T, vt, f, opt.threads);
    r.target_to_source_points = nearest_points(QT, PS, r.k_final, S, vs, g, opt.threads);
    if (opt.progress && !opt.progress(1.0)) throw Error(ErrorKind::Cancelled, "map refinement cancelled");
  }
  std::size_t moved = 0;
  for (Eigen::Index x = 0; x < ns; ++x) moved += f[static_cast<std::size_t>(x)] != f0[static_cast<std::size_t>(x)];
  for (Eigen::Index y = 0; y < nt; ++y) moved += g[static_cast<std::size_t>(y)] != g0[static_cast<std::size_t>(y)];
  r.moved = static_cast<double>(moved) / static_cast<double>(ns + nt);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace meshmatch
