// meshmatch — the matcher's result in the inputs' vertex indices (largest component, simplified
// copies, vertex-to-point maps on the input faces).
#include <meshmatch/matcher/matcher.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <functional>
#include <numeric>
#include <string>
#include <thread>

#include <meshmatch/mesh/face_orientation.h>
#include <meshmatch/mesh/mesh_components.h>
#include <meshmatch/mesh/mesh_report.h>
#include <meshmatch/mesh/mesh_simplify.h>
#include <meshmatch/mesh/point_cloud_mesh.h>
#include <meshmatch/mesh/weld.h>
#include <meshmatch/maps/map_orientation.h>
#include <meshmatch/operators/mean_curvature.h>
#include <meshmatch/util/error.h>
#include <meshmatch/util/parallel.h>

#include "matcher_internal.h"
#include <meshmatch/maps/map_evaluation.h>
#include <meshmatch/maps/map_upsampling.h>

namespace meshmatch {

using detail::since;

void Matcher::publish() {
  // MatchOptions::largest_component: the matcher ran on the shapes' largest components; every
  // vertex index of the result goes back to the inputs'. The maps extend to the other vertices
  // through their nearest component vertices (extend_map).
  if (!partial_) {
    result_.source_to_target_points = published_points(unit_points_[0], *s_, *t_, target_, result_.source_to_target);
    result_.target_to_source_points = published_points(unit_points_[1], *t_, *s_, source_, result_.target_to_source);
    return;
  }
  const LargestComponentResult &S = s_->part, &T = t_->part;
  published_ = result_;
  MatchResult& p = published_;
  auto ids = [](std::vector<int>& v, const LargestComponentResult& c) {
    for (int& x : v) x = c.to_input[static_cast<std::size_t>(x)];
  };
  auto pairs = [&](std::vector<std::pair<int, int>>& v) {
    for (auto& [a, b] : v) a = S.to_input[static_cast<std::size_t>(a)], b = T.to_input[static_cast<std::size_t>(b)];
  };
  ids(p.source_features, S);
  ids(p.target_features, T);
  pairs(p.sparse);
  pairs(p.dense_constraints);
  const bool upsample = options_.upsample_maps && (s_->simplified_from > 0 || t_->simplified_from > 0);
  const auto t0 = std::chrono::steady_clock::now();
  p.source_upsampled = p.target_upsampled = 0;
  if (!result_.source_to_target.empty())
    p.source_to_target = upsample ? upsampled_map(result_.source_to_target, *s_, *t_, source_, target_, &p.source_upsampled)
                                  : extend_map(result_.source_to_target, S, T);
  if (!result_.target_to_source.empty())
    p.target_to_source = upsample ? upsampled_map(result_.target_to_source, *t_, *s_, target_, source_, &p.target_upsampled)
                                  : extend_map(result_.target_to_source, T, S);
  if (upsample) p.seconds[4] += since(t0);  // (the align stage's seconds include the upsampling)
  for (std::vector<int>& m : p.verification_maps)
    if (!m.empty()) m = extend_map(m, S, T);
  p.source_to_target_points = published_points(unit_points_[0], *s_, *t_, target_, p.source_to_target);
  p.target_to_source_points = published_points(unit_points_[1], *t_, *s_, source_, p.target_to_source);
}

std::vector<SurfacePoint> Matcher::published_points(const std::vector<SurfacePoint>& unit_points, const Shape& from, const Shape& to,
                                                    const Mesh& to_input, const std::vector<int>& published_map) const {
  // A point cloud target has no faces to put points on.
  if (to_input.F.rows() == 0 || published_map.empty()) return {};
  // The refined points sit on the matched copy's faces; where that copy's faces are the
  // input's (the same vertex triple, maybe wound otherwise), they are moved onto those faces.
  // A simplified shape (its triangles are not the input's), and the maps without the refine
  // stage, give each vertex image as a point.
  const bool exact = !unit_points.empty() && from.simplified_from == 0 && to.simplified_from == 0;
  if (exact) {
    std::map<std::array<int, 3>, int> face_of;
    for (Eigen::Index f = 0; f < to_input.F.rows(); ++f) {
      std::array<int, 3> key = {to_input.F(f, 0), to_input.F(f, 1), to_input.F(f, 2)};
      std::sort(key.begin(), key.end());
      face_of.emplace(key, static_cast<int>(f));
    }
    std::vector<SurfacePoint> conv(unit_points.size());
    bool ok = true;
    for (std::size_t i = 0; i < unit_points.size() && ok; ++i) {
      const SurfacePoint& u = unit_points[i];
      int v[3];
      for (int k = 0; k < 3; ++k) v[k] = to.part.to_input[static_cast<std::size_t>(to.unit.F(u.face, k))];
      std::array<int, 3> key = {v[0], v[1], v[2]};
      std::sort(key.begin(), key.end());
      const auto it = face_of.find(key);
      if (it == face_of.end()) {
        ok = false;
        break;
      }
      SurfacePoint q;
      q.face = it->second;
      for (int c = 0; c < 3; ++c) {
        q.b[c] = 0;
        for (int k = 0; k < 3; ++k)
          if (to_input.F(q.face, c) == v[k]) q.b[c] = u.b[k];
      }
      conv[i] = q;
    }
    if (ok) {
      if (!partial_) return conv;
      std::vector<SurfacePoint> out(from.part.from_input.size());
      for (std::size_t x = 0; x < out.size(); ++x) out[x] = conv[static_cast<std::size_t>(from.part.from_input[x])];
      // (A user-added pair on an input vertex off the component keeps its vertex image.)
      return out;
    }
  }
  return vertex_points(to_input, published_map);
}

std::vector<int> Matcher::upsampled_map(const std::vector<int>& map, const Shape& from, const Shape& to, const Mesh& from_input,
                                        const Mesh& to_input, int* upsampled) const {
  // Each shape's full component (its input positions) and its simplified copy in the same frame
  // (the kept vertices at their input positions); a shape that was not simplified is its own copy.
  struct Side {
    Vertices full;
    Mesh coarse;
    std::vector<int> cell, full_to_input, full_from_input;
  };
  auto side = [](const Shape& s, const Mesh& input) {
    Side d;
    const bool simplified = s.simplified_from > 0;
    d.full_to_input = simplified ? s.full_to_input : s.part.to_input;
    d.full_from_input = simplified ? s.full_from_input : s.part.from_input;
    d.full.resize(static_cast<Eigen::Index>(d.full_to_input.size()), 3);
    for (std::size_t i = 0; i < d.full_to_input.size(); ++i) d.full.row(static_cast<Eigen::Index>(i)) = input.V.row(d.full_to_input[i]);
    d.coarse.F = s.unit.F;
    d.coarse.V.resize(s.unit.V.rows(), 3);
    for (Eigen::Index k = 0; k < s.unit.V.rows(); ++k) d.coarse.V.row(k) = input.V.row(s.part.to_input[static_cast<std::size_t>(k)]);
    if (simplified) {
      d.cell = s.full_to_unit;
    } else {
      d.cell.resize(d.full_to_input.size());
      std::iota(d.cell.begin(), d.cell.end(), 0);
    }
    return d;
  };
  const Side a = side(from, from_input), b = side(to, to_input);
  MapUpsamplingOptions uo = options_.upsampling;
  uo.threads = options_.threads;
  const MapUpsamplingResult r = upsample_map(a.full, a.coarse, a.cell, map, b.full, b.coarse, b.cell, uo);
  // Component vertices → input vertices; an input vertex off the component takes the image of
  // the component vertex nearest to it.
  std::vector<int> out(a.full_from_input.size());
  for (std::size_t x = 0; x < out.size(); ++x)
    out[x] = b.full_to_input[static_cast<std::size_t>(r.map[static_cast<std::size_t>(a.full_from_input[x])])];
  if (upsampled) *upsampled = r.blended;
  return out;
}

}  // namespace meshmatch
