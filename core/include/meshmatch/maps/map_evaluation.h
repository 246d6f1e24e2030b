// meshmatch — evaluating a point-to-point map against ground truth (Kim, Lipman & Funkhouser
// 2011 protocol): the geodesic distance on the target between the mapped point and the true
// one, divided by √(target area); its mean and the cumulative curve.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include <meshmatch/geodesic/geodesic_distance.h>
#include <meshmatch/mesh/mesh.h>

namespace meshmatch {

// Ground truth as (source vertex, target vertex) pairs.
using Correspondences = std::vector<std::pair<int, int>>;

// Reads a file of vertex ids, one per line; lines may carry extra columns ("id x y z" as in
// SHREC'07 .vts) and '#' comments. base: 0 or 1 for 0-/1-based ids, -1 to detect (0-based if
// any id is 0, else 1-based if any id equals vertex_count, else 1-based for one-column files
// — the BCICP convention — and 0-based for files with coordinates — the SHREC'07 one).
std::vector<int> read_vertex_ids(const std::string& path, int vertex_count, int base = -1);
// Line k of source_ids ↔ line k of target_ids.
Correspondences correspondences_from_ids(const std::vector<int>& source_ids, const std::vector<int>& target_ids);
// Vertex i ↔ vertex i for all i < min(n_source, n_target).
Correspondences identity_correspondences(int n_source, int n_target);
// A dense map file: line i holds the target vertex of source vertex i (0-based), as written
// by `meshmatch align`.
std::vector<int> read_map(const std::string& path, int source_vertices, int target_vertices);
// Written to a temporary file beside `path` and renamed into place: the file appears only
// complete (an error or a kill leaves no partial one).
void write_map(const std::string& path, const std::vector<int>& map);
// A vertex-to-point map file: line i is "face b0 b1 b2" for source vertex i (0-based face of
// the target, barycentric coordinates of its corners F(face, 0..2)), as written by `meshmatch
// match --out-points`. read_point_map checks the face range, finite coordinates ≥ −1e-6 and
// their sum (1 within 1e-4; they are then renormalized).
std::vector<SurfacePoint> read_point_map(const std::string& path, int source_vertices, const Mesh& target);
void write_point_map(const std::string& path, const std::vector<SurfacePoint>& map);
// Each point as a vertex: its corner of largest barycentric coordinate.
std::vector<int> nearest_vertices(const Mesh& target, const std::vector<SurfacePoint>& points);
// Each vertex as a point: on one of its faces (coordinate 1 at its corner); a vertex in no
// face is refused (InvalidMesh).
std::vector<SurfacePoint> vertex_points(const Mesh& target, const std::vector<int>& vertices);

struct MapEvaluationOptions {
  FieldMethod method = FieldMethod::Exact;  // geodesics on the target
  int max_pairs = 0;                        // evaluate at most this many GT pairs (evenly spaced); 0 = all
  // (Exact only) Each error on its own: exact geodesics from the mapped point, propagated only
  // as far as the true point (a geodesic disk; the radius starts at 1.5 × their straight
  // distance + 2 mean edges and triples until the true point is inside). Every error is then
  // as exact as a whole field's, and a good map's evaluation costs a fraction of one field per
  // point, so all ground-truth points can be used (the papers' protocol). Also the only way to
  // evaluate a vertex-to-point map exactly. false: one whole field per distinct true target
  // vertex, shared by the maps (vertex maps only).
  bool local = true;
  int threads = 0;
  double curve_max = 0.25;                  // curve thresholds 0 … curve_max
  int curve_steps = 26;
};

struct MapEvaluation {
  std::vector<double> errors;           // per evaluated GT pair, normalized by √area
  double mean = 0, median = 0, max = 0;
  std::vector<double> thresholds, fraction_below;  // cumulative curve
  double fraction_below_025 = 0;
  std::size_t pairs = 0;
};

// map: source vertex → target vertex. gt: (source, true target).
MapEvaluation evaluate_map(const Mesh& target, const std::vector<int>& map, const Correspondences& gt,
                           const MapEvaluationOptions& options = {});

// A vertex-to-point map (method Exact: exact distances from each mapped point; Heat: the
// field of the true vertex interpolated at the point).
MapEvaluation evaluate_point_map(const Mesh& target, const std::vector<SurfacePoint>& map, const Correspondences& gt,
                                 const MapEvaluationOptions& options = {});

// The same for several maps of one target at once (fields computed once): e.g. a map and its
// symmetric-flip ground truth.
std::vector<MapEvaluation> evaluate_maps(const Mesh& target, const std::vector<std::vector<int>>& maps,
                                         const std::vector<Correspondences>& gts, const MapEvaluationOptions& options = {});

}  // namespace meshmatch
