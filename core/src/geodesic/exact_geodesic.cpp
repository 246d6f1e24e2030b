#include <meshmatch/geodesic/exact_geodesic.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <queue>

#include <meshmatch/util/error.h>

namespace meshmatch {

namespace {

// sqrt(x² + y²): std::hypot guards against overflow, which unit-scale edge frames cannot
// reach, and costs several times more (a libm call in the WASM build) — it was called a few
// times per window.
inline double norm2(double x, double y) { return std::sqrt(x * x + y * y); }

struct Window {
  int he;         // half-edge A→B of face he/3; the window propagates into that face
  int vertex;     // ≥ 0: not a window but that vertex's event (its distance in sigma); −1: a window
  double b0, b1;  // interval on the edge, measured from A
  double sx, sy;  // unfolded pseudo-source in the edge's frame (A at 0, B at (L,0), face at y > 0; sy ≤ 0)
  double sigma;   // geodesic distance from the source to the pseudo-source
  double d0() const { return norm2(b0 - sx, sy); }
  double d1() const { return norm2(b1 - sx, sy); }
};

// An event is a Window (or a vertex's, Window::vertex ≥ 0): a window travels in its event (it
// is read once, when taken), so the queue holds only the frontier's windows, not every window
// made (≈ 40 per vertex), and taking one reads one line. The bucketed queue keeps no key: a
// window's is recomputed when it is taken, where it is needed at all (max_distance), from the
// same values (48 bytes an event instead of 64: ~1/4 less memory traffic in the queue).
using Event = Window;
// The strict queue's entries (its heap compares keys).
struct KeyedEvent {
  double key;
  Event e;
  bool operator>(const KeyedEvent& o) const { return key > o.key; }
};

// The event queue over storage it does not own (kept between calls, see distances()).
// Strict: a binary min-heap, events in order of their smallest distance (as in ICH).
// Bucketed: events in buckets of `width` by distance, the buckets in order, each bucket in
// insertion order — the idea of Xu et al.'s fast wavefront propagation (2015): the heap's
// sifting was ~35 % of the time, and the order only matters for efficiency, not for the
// result (every filter compares against lengths of real paths; a vertex improved later is
// queued again). New events never lie below the current bucket except by rounding; those go
// into it.
class EventQueue {
 public:
  // max_key: no real distance exceeds it (keys above, or NaN from a degenerate face, are put
  // into the last or the current bucket instead of indexing far out).
  EventQueue(std::vector<KeyedEvent>& heap, std::vector<std::vector<Event>>& buckets, std::vector<std::vector<Event>>& spare, double width,
             double max_key)
      : heap_(heap), buckets_(buckets), spare_(spare), inv_width_(width > 0 ? 1.0 / width : 0.0),
        last_(width > 0 ? static_cast<std::size_t>(std::min(1e8, std::max(1.0, max_key / width)) + 1) : 0) {
    heap_.clear();
    for (auto& b : buckets_) retire(b);
    buckets_.clear();  // (a larger mesh's bucket count would otherwise be walked through)
  }
  bool empty() {
    if (inv_width_ == 0) return heap_.empty();
    while (cur_ < buckets_.size() && head_ >= buckets_[cur_].size()) {
      retire(buckets_[cur_]);
      ++cur_;
      head_ = 0;
    }
    return cur_ >= buckets_.size();
  }
  // The next event; call after empty() returned false.
  Event take() {
    if (inv_width_ == 0) {
      std::pop_heap(heap_.begin(), heap_.end(), std::greater<KeyedEvent>());
      const Event e = heap_.back().e;
      heap_.pop_back();
      return e;
    }
    return buckets_[cur_][head_++];
  }
  // key: the event's smallest distance (a vertex's: its distance; a window's: min_distance()).
  void push(double key, const Event& e) {
    if (inv_width_ == 0) {
      heap_.push_back({key, e});
      std::push_heap(heap_.begin(), heap_.end(), std::greater<KeyedEvent>());
      return;
    }
    const double k = key * inv_width_;
    const std::size_t b = !(k >= static_cast<double>(cur_)) ? cur_ : k >= static_cast<double>(last_) ? std::max(cur_, last_) : static_cast<std::size_t>(k);
    if (b >= buckets_.size()) buckets_.resize(b + 1);
    std::vector<Event>& bucket = buckets_[b];
    if (bucket.capacity() == 0 && !spare_.empty()) {  // storage of a finished bucket
      bucket.swap(spare_.back());
      spare_.pop_back();
    }
    bucket.push_back(e);
  }

 private:
  // A finished bucket's storage goes to the spare list, for the buckets still to come: the
  // events held at any time stay those of the frontier, as with the heap (keeping every
  // bucket's capacity would hold all events ever queued: +50–100 MB per field at 50k vertices).
  void retire(std::vector<Event>& b) {
    if (b.capacity() == 0) return;
    b.clear();
    spare_.emplace_back();
    spare_.back().swap(b);
  }
  std::vector<KeyedEvent>& heap_;
  std::vector<std::vector<Event>>& buckets_;
  std::vector<std::vector<Event>>& spare_;
  double inv_width_;
  std::size_t last_;
  std::size_t cur_ = 0, head_ = 0;
};

struct Scratch {
  std::vector<KeyedEvent> heap;
  std::vector<std::vector<Event>> buckets, spare;
  std::size_t bytes() const {
    std::size_t n = heap.capacity() * sizeof(KeyedEvent);
    for (const auto& b : buckets) n += b.capacity() * sizeof(Event);
    for (const auto& b : spare) n += b.capacity() * sizeof(Event);
    return n;
  }
};

// A vertex's event: v at distance d.
inline Event vertex_event(int v, double d) {
  Event e{};
  e.vertex = v;
  e.sigma = d;
  return e;
}

// d0, d1: w.d0(), w.d1() (computed once by the caller).
inline double min_distance(const Window& w, double d0, double d1) {
  if (w.sx >= w.b0 && w.sx <= w.b1) return w.sigma - w.sy;
  return w.sigma + std::min(d0, d1);
}

inline double cross2(double ax, double ay, double bx, double by) { return ax * by - ay * bx; }

// Position of q in the frame with origin o and x axis along unit u: x, and |y| (the side the
// y axis points to does not matter, emit() takes |y|).
inline void to_frame(double ox, double oy, double ux, double uy, double qx, double qy, double& x, double& y) {
  x = (qx - ox) * ux + (qy - oy) * uy;
  y = (qx - ox) * -uy + (qy - oy) * ux;
}

}  // namespace

ExactGeodesicSolver::ExactGeodesicSolver(const Mesh& mesh, ExactGeodesicOptions options)
    : mesh_(mesh), topo_(mesh_topology(mesh)), options_(options) {
  const std::size_t nv = static_cast<std::size_t>(mesh.V.rows());
  // Angular position of every corner in the fan around its vertex (interior manifold
  // vertices whose faces form one closed cycle only).
  fan_start_.assign(static_cast<std::size_t>(3 * mesh.F.rows()), 0.0);
  fan_ok_.assign(nv, 0);
  for (std::size_t v = 0; v < nv; ++v) {
    const int b = topo_.vertex_face_start[v], e = topo_.vertex_face_start[v + 1];
    if (topo_.boundary[v] || e == b) continue;
    const int first = topo_.vertex_corners[static_cast<std::size_t>(b)];
    int h = first, steps = 0;
    double phi = 0;
    for (; steps < e - b; ++steps) {
      fan_start_[static_cast<std::size_t>(h)] = phi;
      phi += topo_.angle[static_cast<std::size_t>(h)];
      const int f = h / 3, c = h % 3;
      const int next = topo_.opposite[static_cast<std::size_t>(3 * f + (c + 2) % 3)];  // v→b in the next face
      if (next < 0 || mesh.F(next / 3, next % 3) != static_cast<int>(v)) break;
      h = next;
      if (h == first) break;
    }
    fan_ok_[v] = h == first && steps + 1 == e - b;
  }
  // The third corner of every half-edge's face in that half-edge's frame (see apex_).
  apex_.resize(2 * topo_.length.size());
  for (std::size_t h = 0; h < topo_.length.size(); ++h) {
    const std::size_t f3 = h - h % 3;
    const double L = topo_.length[h], lBC = topo_.length[f3 + (h % 3 + 1) % 3], lAC = topo_.length[f3 + (h % 3 + 2) % 3];
    const double cx = (L * L + lAC * lAC - lBC * lBC) / (2.0 * L);
    apex_[2 * h] = cx;
    apex_[2 * h + 1] = std::sqrt(std::max(0.0, lAC * lAC - cx * cx));
  }
  // Pseudo-sources (geodesics may bend there): saddles, boundary vertices, and vertices whose
  // faces do not form one closed fan (non-manifold, e.g. two fans meeting at a vertex, as in
  // meshes built over point clouds): windows cannot pass such a vertex, only a vertex source can.
  pseudo_source_.resize(nv);
  for (std::size_t v = 0; v < nv; ++v)
    pseudo_source_[v] = topo_.boundary[v] || topo_.angle_sum[v] > 2.0 * M_PI + 1e-9 ||
                        (!fan_ok_[v] && topo_.vertex_face_start[v + 1] > topo_.vertex_face_start[v]);
}

Eigen::VectorXd ExactGeodesicSolver::distances(const std::vector<int>& sources, ExactGeodesicStats* stats) const {
  return run(sources, nullptr, std::numeric_limits<double>::infinity(), stats);
}

Eigen::VectorXd ExactGeodesicSolver::distances(const std::vector<int>& sources, double max_distance, ExactGeodesicStats* stats) const {
  return run(sources, nullptr, max_distance, stats);
}

Eigen::VectorXd ExactGeodesicSolver::distances_from_point(const SurfacePoint& point, double max_distance, ExactGeodesicStats* stats) const {
  if (point.face < 0 || point.face >= mesh_.F.rows()) throw Error(ErrorKind::Usage, "source face " + std::to_string(point.face) + " is out of range");
  double b[3], sum = 0;
  for (int k = 0; k < 3; ++k) {
    if (!std::isfinite(point.b[k])) throw Error(ErrorKind::Usage, "source point: barycentric coordinates must be finite");
    b[k] = std::max(0.0, point.b[k]);
    sum += b[k];
  }
  if (!(sum > 0)) throw Error(ErrorKind::Usage, "source point: barycentric coordinates must not all be zero");
  for (double& x : b) x /= sum;
  for (int k = 0; k < 3; ++k)
    if (b[k] > 1.0 - 1e-12) return run({mesh_.F(point.face, k)}, nullptr, max_distance, stats);
  // Off the edge lines: b ← (b + ε)/(1 + 3ε).
  const double eps = 1e-9;
  SurfacePoint p;
  p.face = point.face;
  for (int k = 0; k < 3; ++k) p.b[k] = (b[k] + eps) / (1.0 + 3.0 * eps);
  return run({}, &p, max_distance, stats);
}

Eigen::VectorXd ExactGeodesicSolver::run(const std::vector<int>& sources, const SurfacePoint* point, double max_distance,
                                         ExactGeodesicStats* stats) const {
  const int nv = static_cast<int>(mesh_.V.rows());
  const double inf = std::numeric_limits<double>::infinity();
  Eigen::VectorXd dist = Eigen::VectorXd::Constant(nv, inf);
  const double tol = 1e-12 * topo_.mean_edge_length;
  const auto& F = mesh_.F;
  const auto& len = topo_.length;
  const auto& opp = topo_.opposite;
  // The event queue (the frontier's windows) lives in per-thread scratch storage kept between
  // calls: growing the window storage afresh (then every window made, ≈ 40 per vertex, 10 MB at
  // 5k vertices) was ~60 % of the time natively at 5k (page faults and copies on every
  // reallocation; 95 → 36 ms per field).
  thread_local Scratch scratch;
  // Kept for the next call unless over the limit, on every exit, an error (window budget, bad
  // source) included. (A driver computing fields on a 28k-vertex mesh: peak RSS 101 MB with
  // every window kept, 35 MB with the frontier's only.)
  struct Trim {
    Scratch& s;
    ~Trim() {
      if (s.bytes() > exact_geodesic_scratch_limit().load()) s = Scratch{};
    }
  } trim{scratch};
  EventQueue queue(scratch.heap, scratch.buckets, scratch.spare, options_.strict_order ? 0.0 : options_.bucket_width * topo_.mean_edge_length,
                   topo_.mean_edge_length * static_cast<double>(topo_.length.size()));  // ≥ the sum of all edges
  ExactGeodesicStats st;
  const double budget = options_.max_windows_per_vertex * nv;
  // Per half-edge h (= per corner C opposite h): the best distance to C by a window on h,
  // and where that window's ray to C crosses h.
  std::vector<double> winner_d(static_cast<std::size_t>(3 * F.rows()), inf), winner_x(static_cast<std::size_t>(3 * F.rows()), 0.0);

  // Direction (angle in the fan around v) back along the best path found so far, or NaN.
  std::vector<double> arrival(static_cast<std::size_t>(nv), std::numeric_limits<double>::quiet_NaN());
  auto update_vertex = [&](int v, double d, double back_angle) {
    if (d < dist[v] - tol) {
      dist[v] = d;
      arrival[static_cast<std::size_t>(v)] = back_angle;
      if (pseudo_source_[static_cast<std::size_t>(v)]) queue.push(d, vertex_event(v, d));
    }
  };
  // A window found inside face he/3 on its half-edge he, with interval [t0, t1] and source
  // (px, py) in that half-edge's frame (face he/3 at y > 0, so py ≥ 0 here); it continues
  // into the face across the edge, whose frame is this one mirrored.
  auto emit = [&](int he, double t0, double t1, double px, double py, double sigma) {
    const int g = opp[static_cast<std::size_t>(he)];
    if (g < 0) return;
    const double L = len[static_cast<std::size_t>(g)];
    Window w{g, -1, std::max(0.0, L - t1), std::min(L, L - t0), L - px, -std::abs(py), sigma};
    if (!(w.b1 - w.b0 > 1e-10 * L)) return;
    const int A = F(g / 3, g % 3), B = F(g / 3, (g % 3 + 1) % 3);
    // ICH filter: an end vertex reaches every point of the window more cheaply.
    const double d0 = w.d0(), d1 = w.d1();
    if (dist[A] + w.b1 < sigma + d1 - tol || dist[B] + (L - w.b0) < sigma + d0 - tol) return;
    if (++st.windows_created > budget)
      throw Error(ErrorKind::Numerical, "exact geodesics: window budget exceeded (pathological mesh?)");
    queue.push(min_distance(w, d0, d1), w);
  };

  for (int s : sources) {
    if (s < 0 || s >= nv) throw Error(ErrorKind::Usage, "source vertex " + std::to_string(s) + " is out of range");
    if (dist[s] > 0) {
      dist[s] = 0;
      queue.push(0.0, vertex_event(s, 0.0));
    }
  }

  if (point) {
    // A point source inside face f: per half-edge 3f + k (corner k → k+1, the face at y > 0 in
    // its frame) the point in that frame, emitted across the edge with σ = 0; the corners get
    // their straight distances (no arrival direction: a corner that is a pseudo-source emits
    // everywhere).
    const int f = point->face;
    for (int k = 0; k < 3; ++k) {
      const int h = 3 * f + k;
      const double L = len[static_cast<std::size_t>(h)];
      const double lnext = len[static_cast<std::size_t>(3 * f + (k + 1) % 3)], lprev = len[static_cast<std::size_t>(3 * f + (k + 2) % 3)];
      const double cx = (L * L + lprev * lprev - lnext * lnext) / (2.0 * L), cy = std::sqrt(std::max(0.0, lprev * lprev - cx * cx));
      const double bn = point->b[(k + 1) % 3], bp = point->b[(k + 2) % 3];
      const double px = bn * L + bp * cx, py = bp * cy;
      // k's corner at (0, 0), k+1's at (L, 0), k+2's at (cx, cy).
      update_vertex(F(f, k), std::sqrt(px * px + py * py), std::numeric_limits<double>::quiet_NaN());
      emit(h, 0.0, L, px, py, 0.0);
    }
  }

  const bool bounded = !std::isinf(max_distance);
  while (!queue.empty()) {
    const Event ev = queue.take();
    if (ev.vertex >= 0) {
      const int v = ev.vertex;
      if (ev.sigma > max_distance) continue;  // beyond the radius asked for (see distances(…, max_distance))
      if (ev.sigma > dist[v] + tol) continue;  // stale
      const double d = dist[v];
      st.vertex_sources++;
      // A shortest path through a saddle leaves it at an angle ≥ π from where it came on
      // both sides; all other directions are served by the windows that passed beside v.
      // So v only has to emit into its shadow cone [θ+π, θ+Θ−π] (θ: arrival direction,
      // Θ: angle sum). Sources, boundary and irregular vertices emit everywhere.
      const double theta = arrival[static_cast<std::size_t>(v)];
      const bool cone = options_.saddle_shadow_cone && fan_ok_[static_cast<std::size_t>(v)] && !std::isnan(theta);
      const double Theta = topo_.angle_sum[static_cast<std::size_t>(v)], width = Theta - 2.0 * M_PI;
      for (int k = topo_.vertex_face_start[static_cast<std::size_t>(v)]; k < topo_.vertex_face_start[static_cast<std::size_t>(v) + 1]; ++k) {
        const int h = topo_.vertex_corners[static_cast<std::size_t>(k)];  // corner of v = half-edge v→a
        const int f = h / 3, c = h % 3;
        const int a = F(f, (c + 1) % 3), b = F(f, (c + 2) % 3);
        const double la = len[static_cast<std::size_t>(h)], lb = len[static_cast<std::size_t>(3 * f + (c + 2) % 3)];
        const int ca = 3 * f + (c + 1) % 3, cb = 3 * f + (c + 2) % 3;  // corners of a and b
        update_vertex(a, d + la, fan_start_[static_cast<std::size_t>(ca)] + topo_.angle[static_cast<std::size_t>(ca)]);
        update_vertex(b, d + lb, fan_start_[static_cast<std::size_t>(cb)]);
        const int hab = 3 * f + (c + 1) % 3;
        const double lab = len[static_cast<std::size_t>(hab)];
        // v in the frame of a→b (face f at y > 0): the apex of a→b (|va| = la, |bv| = lb).
        const double vx = apex_[2 * static_cast<std::size_t>(hab)], vy = apex_[2 * static_cast<std::size_t>(hab) + 1];
        if (!cone) {
          emit(hab, 0.0, lab, vx, vy, d);
          continue;
        }
        // The part of this face's angle [0, α] inside the cone, as face-local angles.
        const double alpha = topo_.angle[static_cast<std::size_t>(h)];
        double r = std::fmod(fan_start_[static_cast<std::size_t>(h)] - theta - M_PI, Theta);
        if (r < 0) r += Theta;
        double lo, hi;
        if (r <= width) {
          lo = 0;
          hi = std::min(alpha, width - r);
        } else if (Theta - r <= alpha) {
          lo = Theta - r;
          hi = std::min(alpha, Theta - r + width);
        } else {
          continue;
        }
        lo = std::max(0.0, lo - 1e-9);
        hi = std::min(alpha, hi + 1e-9);
        // Unfold v at 0, a on the x axis, b at angle α; intersect the two cone rays with ab.
        const double ax = la, ay = 0, bx = lb * std::cos(alpha), by = lb * std::sin(alpha);
        auto hit = [&](double beta) {
          const double ux = std::cos(beta), uy = std::sin(beta);
          const double den = cross2(bx - ax, by - ay, ux, uy);
          double t = std::abs(den) > 0 ? -cross2(ax, ay, ux, uy) / den : 0.0;
          return std::min(1.0, std::max(0.0, t)) * lab;
        };
        emit(hab, hit(lo), hit(hi), vx, vy, d);
      }
      continue;
    }
    const Window& w = ev;
    if (bounded && min_distance(w, w.d0(), w.d1()) > max_distance) continue;  // (its key, as pushed)
    const int f = w.he / 3, c = w.he % 3;
    const int A = F(f, c), B = F(f, (c + 1) % 3), C = F(f, (c + 2) % 3);
    const double L = len[static_cast<std::size_t>(w.he)];
    if (dist[A] + w.b1 < w.sigma + w.d1() - tol || dist[B] + (L - w.b0) < w.sigma + w.d0() - tol) continue;
    st.windows_propagated++;
    const int hBC = 3 * f + (c + 1) % 3, hCA = 3 * f + (c + 2) % 3;
    const double lBC = len[static_cast<std::size_t>(hBC)], lAC = len[static_cast<std::size_t>(hCA)];
    const double cx = apex_[2 * static_cast<std::size_t>(w.he)], cy = apex_[2 * static_cast<std::size_t>(w.he) + 1];
    const double sx = w.sx, sy = w.sy;
    // Where the ray from the source through C crosses the edge.
    const double xC = cy - sy > 0 ? sx + (cx - sx) * (-sy) / (cy - sy) : cx;
    // Rays through vertices are common (regular grids); a slack of 1e-9·L lets the windows
    // on either side of such a ray see C. The distance error this can cause is O(slack).
    const double slack = 1e-9 * L;
    const double dC = w.sigma + norm2(cx - sx, cy - sy);
    const bool sees_C = xC >= w.b0 - slack && xC <= w.b1 + slack;
    if (sees_C && dC < dist[C] - tol) {  // (update_vertex's test first: the angle costs an atan2)
      // Back direction C→s inside the corner at C (which spans C→A .. C→B).
      const double ax = -cx, ay = -cy, qx = sx - cx, qy = sy - cy;
      const double local = std::atan2(std::abs(cross2(ax, ay, qx, qy)), ax * qx + ay * qy);
      update_vertex(C, dC, fan_start_[static_cast<std::size_t>(hCA)] + std::min(local, topo_.angle[static_cast<std::size_t>(hCA)]));
    }
    double left_hi = std::min(w.b1, xC), right_lo = std::max(w.b0, xC);
    // Chen–Han's "one angle, one split", in its trimming form: once some window w1 has
    // reached C through this edge with distance d1 ≤ σ + |sC|, every ray of this window that
    // crosses w1's segment from the edge (at x1) to C is beaten there by w1 (triangle
    // inequality), so the left child keeps only x < x1 and the right child only x > x1.
    const std::size_t corner = static_cast<std::size_t>(w.he);
    if (winner_d[corner] <= dC) {
      left_hi = std::min(left_hi, winner_x[corner]);
      right_lo = std::max(right_lo, winner_x[corner]);
    } else if (sees_C) {
      winner_d[corner] = dC;
      winner_x[corner] = xC;
    }
    // Point where the ray from s through (x,0) leaves the face, as a parameter μ on
    // A→C (left) or B→C (right).
    auto on_AC = [&](double x) {
      if (x >= xC) return 1.0;
      const double dx = x - sx, dy = -sy;
      const double den = cross2(cx, cy, dx, dy);
      const double mu = std::abs(den) > 0 ? cross2(sx, sy, dx, dy) / den : 1.0;
      return std::min(1.0, std::max(0.0, mu));
    };
    auto on_BC = [&](double x) {
      if (x <= xC) return 1.0;
      const double dx = x - sx, dy = -sy;
      const double den = cross2(cx - L, cy, dx, dy);
      const double mu = std::abs(den) > 0 ? cross2(sx - L, sy, dx, dy) / den : 1.0;
      return std::min(1.0, std::max(0.0, mu));
    };
    if (left_hi > w.b0) {  // left child on C→A: rays through [b0, left_hi]; frame origin C, x toward A, y toward B
      const double m0 = on_AC(w.b0), me = on_AC(left_hi);
      double px, py;
      to_frame(cx, cy, -cx / lAC, -cy / lAC, sx, sy, px, py);
      emit(hCA, (1.0 - me) * lAC, (1.0 - m0) * lAC, px, py, w.sigma);
    }
    if (right_lo < w.b1) {  // right child on B→C: rays through [right_lo, b1]; origin B, x toward C, y toward A
      const double m1 = on_BC(w.b1), ms = on_BC(right_lo);
      double px, py;
      to_frame(L, 0.0, (cx - L) / lBC, cy / lBC, sx, sy, px, py);
      emit(hBC, m1 * lBC, ms * lBC, px, py, w.sigma);
    }
  }
  // Vertices no window reached although an edge path leads there: Dijkstra along the edges
  // from every reached vertex (their exact distances stay as they are).
  bool missed = false;
  for (int v = 0; v < nv && !missed && std::isinf(max_distance); ++v) missed = !std::isfinite(dist[v]);
  if (missed) {
    std::vector<std::vector<std::pair<int, double>>> adj(static_cast<std::size_t>(nv));
    for (Eigen::Index f = 0; f < F.rows(); ++f)
      for (int c = 0; c < 3; ++c) {
        const int a = F(f, c), b = F(f, (c + 1) % 3);
        const double l = len[static_cast<std::size_t>(3 * f + c)];
        adj[static_cast<std::size_t>(a)].emplace_back(b, l);
        adj[static_cast<std::size_t>(b)].emplace_back(a, l);
      }
    std::vector<char> exact(static_cast<std::size_t>(nv));
    std::priority_queue<std::pair<double, int>, std::vector<std::pair<double, int>>, std::greater<>> q;
    for (int v = 0; v < nv; ++v) {
      exact[static_cast<std::size_t>(v)] = std::isfinite(dist[v]);
      if (exact[static_cast<std::size_t>(v)]) q.push({dist[v], v});
    }
    while (!q.empty()) {
      const auto [d, v] = q.top();
      q.pop();
      if (d > dist[v]) continue;
      for (const auto& [w, l] : adj[static_cast<std::size_t>(v)])
        if (!exact[static_cast<std::size_t>(w)] && d + l < dist[w]) {
          if (!std::isfinite(dist[w])) ++st.graph_filled;
          dist[w] = d + l;
          q.push({dist[w], w});
        }
    }
  }
  if (stats) *stats = st;
  return dist;
}

std::atomic<std::size_t>& exact_geodesic_scratch_limit() {
  static std::atomic<std::size_t> limit{std::size_t{1} << 30};
  return limit;
}

Eigen::VectorXd exact_geodesic_distance(const Mesh& mesh, const std::vector<int>& sources) {
  return ExactGeodesicSolver(mesh).distances(sources);
}

}  // namespace meshmatch
