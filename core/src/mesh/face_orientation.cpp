#include <meshmatch/mesh/face_orientation.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

namespace meshmatch {

FaceOrientationResult orient_faces(const Mesh& mesh) {
  FaceOrientationResult out;
  out.faces = mesh.F;
  const Eigen::Index nf = mesh.F.rows();
  if (nf == 0) return out;

  // Every half-edge (f, c) runs F(f,c) → F(f,c+1). Sorting them by their undirected edge puts
  // the faces of one edge next to each other.
  struct HalfEdge {
    std::int64_t key;  // min·n + max
    int face;
    bool forward;      // runs from the smaller index to the larger
  };
  const std::int64_t n = mesh.V.rows();
  std::vector<HalfEdge> h;
  h.reserve(static_cast<std::size_t>(3 * nf));
  std::vector<char> degenerate(static_cast<std::size_t>(nf), 0);
  for (Eigen::Index f = 0; f < nf; ++f) {
    const int a = mesh.F(f, 0), b = mesh.F(f, 1), c = mesh.F(f, 2);
    if (a == b || b == c || a == c) {
      degenerate[static_cast<std::size_t>(f)] = 1;
      continue;
    }
    for (int k = 0; k < 3; ++k) {
      const std::int64_t u = mesh.F(f, k), v = mesh.F(f, (k + 1) % 3);
      h.push_back({std::min(u, v) * n + std::max(u, v), static_cast<int>(f), u < v});
    }
  }
  std::sort(h.begin(), h.end(), [](const HalfEdge& x, const HalfEdge& y) { return x.key < y.key || (x.key == y.key && x.face < y.face); });

  // Adjacency across manifold edges: (neighbour, same) where `same` says that the two faces
  // traverse the edge in the same direction, i.e. disagree in orientation.
  struct Link {
    int other;
    bool same;
  };
  std::vector<std::vector<Link>> adj(static_cast<std::size_t>(nf));
  for (std::size_t i = 0; i < h.size();) {
    std::size_t j = i + 1;
    while (j < h.size() && h[j].key == h[i].key) ++j;
    if (j - i == 2 && h[i].face != h[i + 1].face) {
      const bool same = h[i].forward == h[i + 1].forward;
      adj[static_cast<std::size_t>(h[i].face)].push_back({h[i + 1].face, same});
      adj[static_cast<std::size_t>(h[i + 1].face)].push_back({h[i].face, same});
    }
    i = j;
  }

  auto area = [&](Eigen::Index f) {
    const Eigen::RowVector3d p = mesh.V.row(mesh.F(f, 0)), q = mesh.V.row(mesh.F(f, 1)), r = mesh.V.row(mesh.F(f, 2));
    const double a = 0.5 * (q - p).cross(r - p).norm();
    return std::isfinite(a) ? a : 0.0;
  };

  std::vector<signed char> flip(static_cast<std::size_t>(nf), -1);  // -1 unvisited, else 0/1
  std::vector<int> queue, patch;
  for (Eigen::Index s = 0; s < nf; ++s) {
    if (flip[static_cast<std::size_t>(s)] >= 0 || degenerate[static_cast<std::size_t>(s)]) continue;
    flip[static_cast<std::size_t>(s)] = 0;
    queue.assign(1, static_cast<int>(s));
    patch.clear();
    for (std::size_t qi = 0; qi < queue.size(); ++qi) {
      const int f = queue[qi];
      patch.push_back(f);
      for (const Link& l : adj[static_cast<std::size_t>(f)]) {
        // A face that traverses the shared edge the same way must take the other state.
        const signed char want = static_cast<signed char>(flip[static_cast<std::size_t>(f)] ^ (l.same ? 1 : 0));
        signed char& g = flip[static_cast<std::size_t>(l.other)];
        if (g < 0) {
          g = want;
          queue.push_back(l.other);
        }
      }
    }
    double flipped_area = 0, kept_area = 0;
    for (int f : patch) (flip[static_cast<std::size_t>(f)] ? flipped_area : kept_area) += area(f);
    if (flipped_area > kept_area)
      for (int f : patch) flip[static_cast<std::size_t>(f)] ^= 1;
  }
  for (Eigen::Index f = 0; f < nf; ++f) {
    if (flip[static_cast<std::size_t>(f)] == 1) {
      std::swap(out.faces(f, 1), out.faces(f, 2));
      ++out.flipped;
    }
  }
  // Edges still traversed the same way by both faces (each counted once).
  for (Eigen::Index f = 0; f < nf; ++f)
    for (const Link& l : adj[static_cast<std::size_t>(f)])
      if (l.other > f && (l.same != (flip[static_cast<std::size_t>(f)] != flip[static_cast<std::size_t>(l.other)]))) ++out.conflicts;
  out.orientable = out.conflicts == 0;
  return out;
}

}  // namespace meshmatch
