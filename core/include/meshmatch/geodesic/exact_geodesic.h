// meshmatch — exact polyhedral geodesic distances (window propagation).
//
// The Chen–Han / ICH family (Chen & Han 1990; Xin & Wang 2009, "Improving Chen and Han's
// algorithm"): a window is an interval of an edge together with the unfolded position of a
// (pseudo-)source that sees it directly; windows are propagated across faces in order of
// their smallest distance (priority queue, as in ICH), and a window is dropped as soon as
// one of its edge's end vertices is provably closer to all its points (ICH filter, using
// the triangle inequality). Saddle vertices (angle sum > 2π) and boundary vertices become
// pseudo-sources, since shortest paths can bend only there.
//
// Result: the exact length of the shortest path on the piecewise-flat surface from the
// nearest source to every vertex. Worst-case O(n² log n) windows; typical meshes are far
// below (see bench/). Unreachable vertices (other components) get +inf. Vertices of the
// source's component that no window reaches (seen on meshes built over point clouds, around
// inconsistently wound or non-manifold patches) get edge-path (Dijkstra) distances from the
// reached ones instead, an upper bound; ExactGeodesicStats::graph_filled counts them.
#pragma once

#include <Eigen/Core>
#include <atomic>
#include <cstddef>
#include <limits>
#include <vector>

#include <meshmatch/mesh/mesh.h>
#include <meshmatch/mesh/mesh_topology.h>

namespace meshmatch {

struct ExactGeodesicOptions {
  // Abort (Error Numerical) if more than this many windows per vertex are created: a
  // guard against pathological meshes, far above what real meshes need.
  double max_windows_per_vertex = 20000;
  // Let a saddle pseudo-source emit only into its shadow cone (directions ≥ π away from the
  // arriving path on both sides). Exact, and ~8× fewer windows on noisy scans; false emits
  // everywhere (the reference behaviour, kept for tests).
  bool saddle_shadow_cone = true;
  // Process the windows strictly in order of distance (a binary heap, as in ICH); false: in
  // buckets of bucket_width × the mean edge length, in order of the buckets (fast wavefront
  // propagation, Xu et al. 2015). Both give the same distances (the order changes only how
  // many windows are made); the buckets are faster (5k vertices: see bench/README.md).
  bool strict_order = false;
  double bucket_width = 0.5;
};

struct ExactGeodesicStats {
  long long windows_created = 0;
  long long windows_propagated = 0;
  long long vertex_sources = 0;  // pseudo-source events processed
  long long graph_filled = 0;    // vertices given edge-path distances (see above)
};

// Precomputes the adjacency once; distances() is const and may be called from several
// threads at once.
class ExactGeodesicSolver {
 public:
  explicit ExactGeodesicSolver(const Mesh& mesh, ExactGeodesicOptions options = {});
  Eigen::VectorXd distances(const std::vector<int>& sources, ExactGeodesicStats* stats = nullptr) const;
  // Only the distances up to max_distance: windows and vertex events farther than it are not
  // propagated, so the work is that of the geodesic disk of this radius. Every vertex whose
  // distance is ≤ max_distance gets it exactly (a window's key is the least distance over its
  // interval, and a child window is never nearer than its parent); the others get +inf or an
  // upper bound > max_distance. (No edge-path fill.)
  Eigen::VectorXd distances(const std::vector<int>& sources, double max_distance, ExactGeodesicStats* stats = nullptr) const;
  // The same from a point inside a face (SurfacePoint: face + barycentric coordinates), the
  // Chen–Han source in general position: its three edges seen from the point are the first
  // windows. Points within 1e-9 of an edge are moved that far inside (a source on an edge line
  // would give degenerate windows); a point at a corner is that vertex.
  Eigen::VectorXd distances_from_point(const SurfacePoint& point, double max_distance = std::numeric_limits<double>::infinity(),
                                       ExactGeodesicStats* stats = nullptr) const;
  const MeshTopology& topology() const { return topo_; }

 private:
  Eigen::VectorXd run(const std::vector<int>& sources, const SurfacePoint* point, double max_distance, ExactGeodesicStats* stats) const;
  const Mesh& mesh_;
  MeshTopology topo_;
  ExactGeodesicOptions options_;
  std::vector<char> pseudo_source_;  // saddle or boundary vertex
  std::vector<double> fan_start_;    // per corner: angle of its first edge around the vertex
  std::vector<char> fan_ok_;         // per vertex: the fan is one closed cycle
  // Per half-edge h (A→B, L = |AB|): the face's third corner C in h's frame (A at the origin,
  // B at (L, 0)), as {x, y}: the same expression the propagation computed per window before
  // (one division and one square root each time), so the distances are bit for bit the same.
  std::vector<double> apex_;
};

// Each thread keeps the solver's working storage (windows, events) between calls, which is
// most of the speed on small meshes (no regrowth, no page faults), up to this many bytes
// (default 1 GiB; storage beyond it is freed after the call). Process-wide; embedders with a
// tight heap whose threads live on (the WASM build: pool workers, whose memory would add to the
// heap's high-water mark) lower it once at start-up.
std::atomic<std::size_t>& exact_geodesic_scratch_limit();

// Convenience for a single call.
Eigen::VectorXd exact_geodesic_distance(const Mesh& mesh, const std::vector<int>& sources);

}  // namespace meshmatch
