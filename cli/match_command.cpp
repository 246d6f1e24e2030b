// meshmatch match: the automatic pipeline (thesis ch. 7.1).
#include <chrono>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cli_common.h"
#include <meshmatch/maps/map_evaluation.h>
#include <meshmatch/matcher/matcher.h>
#include <meshmatch/io/mesh_io.h>

using nlohmann::json;

namespace meshmatch::cli {

int cmd_match(int argc, char** argv) {
  const Args a = parse(argc, argv, {"--out", "--report", "--k-best", "--constraints", "--points", "--solution",
                                    "--time-limit", "--out-reverse", "--weld", "--finalists", "--finalist-score", "--max-vertices", "--laplacian",
                                    "--out-points", "--out-points-reverse"},
                          {"--no-trilaterate", "--whole", "--no-upsample", "--one-feature-set", "--no-refine"});
  if (a.positional.size() != 2) throw Error(ErrorKind::Usage, "match needs SRC and TGT meshes");
  if (!a.options.count("--out")) throw Error(ErrorKind::Usage, "--out MAP is required");
  MatchOptions o;
  if (a.options.count("--k-best")) o.k_best = static_cast<int>(parse_int(a.options.at("--k-best"), "--k-best", 1, 100));
  if (a.options.count("--points")) o.feature_points = static_cast<int>(parse_int(a.options.at("--points"), "--points", 3, 30));
  if (a.options.count("--time-limit")) o.qap_time_limit = static_cast<double>(parse_int(a.options.at("--time-limit"), "--time-limit", 1, 3600));
  if (a.options.count("--no-trilaterate")) o.trilaterate = false;
  if (a.options.count("--no-upsample")) o.upsample_maps = false;
  if (a.options.count("--no-refine")) o.refine = false;  // MatchOptions::refine: the maps of the align stage
  if (a.options.count("--laplacian")) o.laplacian = laplacian_kind_from_name(a.options.at("--laplacian"));
  if (a.options.count("--one-feature-set")) o.second_neighbourhood = 0;  // no second run (MatchOptions::second_neighbourhood)
  if (a.options.count("--whole")) o.largest_component = false;  // several components: an error
  if (a.options.count("--finalists")) o.finalists = static_cast<int>(parse_int(a.options.at("--finalists"), "--finalists", 1, 100));
  if (a.options.count("--finalist-score")) {
    const std::string& f = a.options.at("--finalist-score");
    if (f == "cycle") o.finalist_score = MatchOptions::FinalistScore::Cycle;
    else if (f == "curvature") o.finalist_score = MatchOptions::FinalistScore::Curvature;
    else if (f == "guarded") o.finalist_score = MatchOptions::FinalistScore::GuardedCurvature;
    else throw Error(ErrorKind::Usage, "--finalist-score must be guarded, cycle or curvature, not '" + f + "'");
  }
  if (a.options.count("--max-vertices")) o.max_vertices = static_cast<int>(parse_int(a.options.at("--max-vertices"), "--max-vertices", 0, 100'000'000));
  if (o.max_vertices > 0 && o.max_vertices < 100) throw Error(ErrorKind::Usage, "--max-vertices must be 0 (never simplify) or at least 100");
  int solution = 0;
  if (a.options.count("--solution")) solution = static_cast<int>(parse_int(a.options.at("--solution"), "--solution", 0, 99));
  MeshReadOptions ro;
  ro.allow_points = true;  // point clouds (PLY without faces, .xyz) are meshed over their points
  const Mesh src = read_mesh_file(a.positional[0], ro), tgt = read_mesh_file(a.positional[1], ro);
  // Vertex-to-point maps need faces on the side they point into.
  if (a.options.count("--out-points") && tgt.F.rows() == 0)
    throw Error(ErrorKind::Usage, "--out-points needs a target with faces (the target is a point cloud)");
  if (a.options.count("--out-points-reverse") && src.F.rows() == 0)
    throw Error(ErrorKind::Usage, "--out-points-reverse needs a source with faces (the source is a point cloud)");
  std::vector<std::pair<int, int>> added;
  if (a.options.count("--constraints")) added = read_vertex_pairs(a.options.at("--constraints"), src.V.rows(), tgt.V.rows());
  Matcher m(src, tgt, o);
  m.run();
  if (solution != 0 || !added.empty()) m.rerun(std::min<int>(solution, static_cast<int>(m.result().solutions.size()) - 1), added);
  const MatchResult& r = m.result();
  write_map(a.options.at("--out"), r.source_to_target);
  if (a.options.count("--out-reverse")) write_map(a.options.at("--out-reverse"), r.target_to_source);
  if (a.options.count("--out-points")) write_point_map(a.options.at("--out-points"), r.source_to_target_points);
  if (a.options.count("--out-points-reverse")) write_point_map(a.options.at("--out-points-reverse"), r.target_to_source_points);
  json sols = json::array();
  for (const MatchSolution& s : r.solutions) sols.push_back({{"permutation", s.permutation}, {"cost", s.cost}, {"flipped_from", s.flipped_from}});
  json sets = json::array();
  for (const FeatureSetRun& f : r.feature_sets)
    sets.push_back({{"neighbourhood", f.neighbourhood}, {"chosen", f.chosen}, {"distortion", f.distortion}, {"curvature", f.curvature},
                    {"orientation", f.orientation}, {"seconds", f.seconds}});
  json stages = json::object();
  for (int s = 0; s < kMatchStages; ++s) stages[match_stage_name(static_cast<MatchStage>(s))] = r.seconds[s];
  json profile = json::array();  // MatchResult::profile: wall seconds per sub-step, in order
  for (const ProfileEntry& e : r.profile) profile.push_back({{"name", e.name}, {"seconds", e.seconds}, {"count", e.count}});
  json j{{"source_vertices", src.V.rows()},
         {"target_vertices", tgt.V.rows()},
         {"source_features", r.source_features},
         {"target_features", r.target_features},
         {"qap", {{"lower_bound", r.qap_lower_bound}, {"upper_bound", r.qap_upper_bound}, {"gap", r.qap_gap},
                  {"certified_optimal", r.qap_certified}, {"solutions", sols}, {"chosen", r.chosen},
                  {"distortion", r.distortion}, {"orientation", r.orientation}, {"curvature", r.curvature},
                  {"final_distortion", r.final_distortion}, {"final_curvature", r.final_curvature},
                  {"final_distortion_back", r.final_distortion_back}, {"final_curvature_back", r.final_curvature_back},
                  {"final_cycle", r.final_cycle}, {"final_orientation", r.final_orientation},
                  {"early_cycle", r.early_cycle}, {"early_orientation", r.early_orientation},
                  {"finalist_fields", r.finalist_fields}, {"finalist_fields_shared", r.finalist_fields_shared}, {"fields_memoized", r.fields_memoized}, {"nodes", r.qap_nodes},
                  {"search_seconds", r.qap_search_seconds}}},
         {"feature_sets", sets},
         {"feature_set", r.feature_set},
         {"sparse", r.sparse},
         {"dense_constraints", r.dense_constraints.size()},
         {"alignment_energy", r.alignment_energy},
         {"trilateration", {{"anchors", r.trilateration_anchors}, {"moved", r.trilateration_moved}, {"fields", r.trilateration_fields}}},
         {"seconds", stages},
         {"profile", profile},
         {"refinement", {{"method", r.refinement.method}, {"seconds", r.refinement.seconds}, {"iterations", r.refinement.iterations},
                         {"k", r.refinement.k}, {"moved", r.refinement.moved},
                         {"error_proxy", "bijectivity: mean d(x, g(f(x))) over samples of both shapes, landmark lower bounds, sqrt(area) units"},
                         {"error_proxy_before", r.refinement.error_proxy_before}, {"error_proxy_after", r.refinement.error_proxy_after}}},
         {"laplacian", laplacian_json(r.source_laplacian, r.target_laplacian)},
         {"source_point_cloud_faces", r.source_point_cloud_faces},
         {"target_point_cloud_faces", r.target_point_cloud_faces},
         {"components", {{"source", {{"count", r.source_components}, {"vertices_matched", r.source_vertices_matched}, {"area_matched", r.source_area_matched}, {"faces_reoriented", r.source_faces_reoriented}, {"vertices_welded", r.source_vertices_welded}, {"simplified_from", r.source_simplified_from}, {"upsampled", r.source_upsampled}}},
                         {"target", {{"count", r.target_components}, {"vertices_matched", r.target_vertices_matched}, {"area_matched", r.target_area_matched}, {"faces_reoriented", r.target_faces_reoriented}, {"vertices_welded", r.target_vertices_welded}, {"simplified_from", r.target_simplified_from}, {"upsampled", r.target_upsampled}}}}},
         {"out", a.options.at("--out")}};
  if (a.options.count("--report")) {
    std::ofstream rep(a.options.at("--report"));
    if (!rep) throw Error(ErrorKind::Io, "cannot write '" + a.options.at("--report") + "'");
    rep << j.dump(2, ' ', false, json::error_handler_t::replace) << "\n";
  }
  j.erase("sparse");
  std::cout << j.dump(-1, ' ', false, json::error_handler_t::replace) << "\n";
  return 0;
}

}  // namespace meshmatch::cli
