// docs/match_options.json declares the match options of both front ends once; its defaults
// must be core's (MatchOptions{}), and every core field it names must exist here.
#include <catch2/catch.hpp>

#include <algorithm>
#include <fstream>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <string>

#include <meshmatch/matcher/matcher.h>
#include <meshmatch/util/error.h>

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

TEST_CASE("match options table: core refuses every value outside the table's range (validated once)", "[matcher][options]") {
  std::ifstream in(std::string(MESHMATCH_SOURCE_DIR) + "/docs/match_options.json");
  REQUIRE(in.good());
  const nlohmann::json table = nlohmann::json::parse(in);
  // core field → a setter (the numeric options of the table)
  const std::map<std::string, std::function<void(MatchOptions&, double)>> set = {
      {"feature_points", [](MatchOptions& o, double v) { o.feature_points = static_cast<int>(v); }},
      {"k_best", [](MatchOptions& o, double v) { o.k_best = static_cast<int>(v); }},
      {"landmarks", [](MatchOptions& o, double v) { o.landmarks = static_cast<int>(v); }},
      {"finalists", [](MatchOptions& o, double v) { o.finalists = static_cast<int>(v); }},
      {"max_vertices", [](MatchOptions& o, double v) { o.max_vertices = static_cast<int>(v); }},
      {"orientation_weight", [](MatchOptions& o, double v) { o.orientation_weight = v; }},
      {"pmf_samples", [](MatchOptions& o, double v) { o.pmf_samples = static_cast<int>(v); }},
      {"eigenpairs", [](MatchOptions& o, double v) { o.eigenpairs = static_cast<int>(v); }},
      {"alignment.iterations", [](MatchOptions& o, double v) { o.alignment.iterations = static_cast<int>(v); }},
      {"qap_time_limit", [](MatchOptions& o, double v) { o.qap_time_limit = v; }},
  };
  const Mesh none;
  int checked = 0;
  for (const nlohmann::json& e : table["options"]) {
    if (e["type"] != "int" && e["type"] != "number") continue;
    const std::string field = e["core"];
    INFO(field);
    REQUIRE(set.count(field) == 1);
    const double step = e["type"] == "int" ? 1 : 1e-6 * std::max(1.0, e["max"].get<double>());
    for (double v : {e["min"].get<double>() - step, e["max"].get<double>() + step}) {
      MatchOptions o;
      set.at(field)(o, v);
      try {
        Matcher m(none, none, o);
        FAIL_CHECK(field << " = " << v << " accepted");
      } catch (const meshmatch::Error& err) {
        CHECK(err.kind() == ErrorKind::Usage);
        CHECK(std::string(err.what()).find(field) != std::string::npos);
      }
    }
    // the ends of the range themselves are accepted
    for (double v : {e["min"].get<double>(), e["max"].get<double>()}) {
      MatchOptions o;
      set.at(field)(o, v);
      CHECK_NOTHROW(validate_match_options(o));
    }
    ++checked;
  }
  CHECK(checked == 10);
}
