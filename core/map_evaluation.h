// meshmatch — evaluating a point-to-point map against ground truth (Kim, Lipman & Funkhouser
// 2011 protocol): the geodesic distance on the target between the mapped point and the true
// one, divided by √(target area); its mean and the cumulative curve.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "geodesic_distance.h"
#include "mesh.h"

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
void write_map(const std::string& path, const std::vector<int>& map);

struct MapEvaluationOptions {
  FieldMethod method = FieldMethod::Exact;  // geodesics on the target
  int max_pairs = 0;                        // evaluate at most this many GT pairs (evenly spaced); 0 = all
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

// The same for several maps of one target at once (fields computed once): e.g. a map and its
// symmetric-flip ground truth.
std::vector<MapEvaluation> evaluate_maps(const Mesh& target, const std::vector<std::vector<int>>& maps,
                                         const std::vector<Correspondences>& gts, const MapEvaluationOptions& options = {});

}  // namespace meshmatch
