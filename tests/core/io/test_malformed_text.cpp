// Every file of tests/data/malformed/text/ (the text readers' corpus: fuzz findings and broken
// files) is rejected by its reader with the kind listed in its expected.tsv.
#include <catch2/catch.hpp>
#include <fstream>
#include <sstream>
#include <string>

#include <meshmatch/io/qaplib_io.h>
#include <meshmatch/maps/map_evaluation.h>
#include <meshmatch/spectral/shape_descriptors.h>
#include <meshmatch/util/error.h>

#include "shapes.h"

using namespace meshmatch;

TEST_CASE("malformed text files give the expected error kinds", "[io][malformed]") {
  const std::string dir = std::string(MESHMATCH_TEST_DATA) + "/malformed/text/";
  std::ifstream tsv(dir + "expected.tsv");
  REQUIRE(tsv);
  std::string line;
  std::getline(tsv, line);  // header
  const Mesh tet = test::icosphere(0);
  int n = 0;
  while (std::getline(tsv, line)) {
    std::istringstream ls(line);
    std::string file, reader, kind;
    std::getline(ls, file, '\t');
    std::getline(ls, reader, '\t');
    std::getline(ls, kind, '\t');
    INFO(file << " (" << reader << "): expected " << kind);
    const std::string p = dir + file;
    std::string got = "none";
    try {
      if (reader == "vertex_ids") read_vertex_ids(p, 100);
      else if (reader == "map") read_map(p, 50, 60);
      else if (reader == "point_map") read_point_map(p, 1, tet);
      else if (reader == "labels") read_labels(p, 4);
      else if (reader == "qaplib") read_qaplib(p);
      else FAIL("unknown reader " << reader);
    } catch (const Error& e) {
      got = e.kind_name();
    }
    CHECK(got == kind);
    ++n;
  }
  CHECK(n >= 6);
}
