// docs/match_options.json declares the match options of both front ends once; its defaults
// must be core's (MatchOptions{}), and every core field it names must exist here.
#include <catch2/catch.hpp>

#include <fstream>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <string>

#include <meshmatch/matcher/matcher.h>

using namespace meshmatch;

TEST_CASE("match options table: the defaults are MatchOptions{}'s", "[matcher][options]") {
  std::ifstream in(std::string(MESHMATCH_SOURCE_DIR) + "/docs/match_options.json");
  REQUIRE(in.good());
  const nlohmann::json table = nlohmann::json::parse(in);
  const MatchOptions o;
  const char* score = o.finalist_score == MatchOptions::FinalistScore::GuardedCurvature ? "guarded"
                      : o.finalist_score == MatchOptions::FinalistScore::Cycle           ? "cycle"
                                                                                         : "curvature";
  // core field → its default as JSON (secondFeatureSet: on iff a second neighbourhood is set)
  const std::map<std::string, nlohmann::json> core = {
      {"feature_points", o.feature_points},
      {"k_best", o.k_best},
      {"landmarks", o.landmarks},
      {"pmf", o.pmf},
      {"symmetric_flips", o.symmetric_flips},
      {"symmetric_flips_always", o.symmetric_flips_always},
      {"select_by_curvature", o.select_by_curvature},
      {"verify_all", o.verify_all},
      {"finalists", o.finalists},
      {"finalist_score", score},
      {"trilaterate", o.trilaterate},
      {"largest_component", o.largest_component},
      {"max_vertices", o.max_vertices},
      {"upsample_maps", o.upsample_maps},
      {"second_neighbourhood", o.second_neighbourhood > 0 && o.second_neighbourhood != o.features.neighbourhood},
      {"laplacian", laplacian_kind_name(o.laplacian)},
      {"orientation_weight", o.orientation_weight},
      {"pmf_samples", o.pmf_samples},
      {"eigenpairs", o.eigenpairs},
      {"alignment.iterations", o.alignment.iterations},
      {"qap_time_limit", o.qap_time_limit},
      {"refine", o.refine},
  };
  REQUIRE(table["options"].size() == core.size());
  for (const nlohmann::json& e : table["options"]) {
    const std::string field = e["core"];
    INFO(e["js"].get<std::string>() << " (" << field << ")");
    REQUIRE(core.count(field) == 1);
    const nlohmann::json& want = core.at(field);
    if (want.is_number())
      CHECK(e["default"].get<double>() == Approx(want.get<double>()));
    else
      CHECK(e["default"] == want);
    if (e.contains("min") && want.is_number()) CHECK(want.get<double>() >= e["min"].get<double>());
    if (e.contains("max") && want.is_number()) CHECK(want.get<double>() <= e["max"].get<double>());
    if (e["type"] == "enum") {
      bool listed = false;
      for (const auto& v : e["values"]) listed = listed || v == want;
      CHECK(listed);
    }
  }
}
