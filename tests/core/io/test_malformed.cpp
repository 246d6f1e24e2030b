// Every file of tests/data/malformed/ is rejected with the kind listed in expected.tsv,
// through the public file reader; none crashes, hangs or allocates what a header claims.
#include <catch2/catch.hpp>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <meshmatch/util/error.h>
#include <meshmatch/io/mesh_io.h>

using namespace meshmatch;

TEST_CASE("malformed corpus gives the expected error kinds", "[io][malformed]") {
  const std::string dir = std::string(MESHMATCH_TEST_DATA) + "/malformed/";
  std::ifstream tsv(dir + "expected.tsv");
  REQUIRE(tsv);
  std::string line;
  std::getline(tsv, line);  // header
  int n = 0;
  while (std::getline(tsv, line)) {
    std::istringstream ls(line);
    std::string file, kind;
    std::getline(ls, file, '\t');
    std::getline(ls, kind, '\t');
    INFO(file << ": expected " << kind);
    std::string got = "none";
    std::string message;
    try {
      read_mesh_file(dir + file);
    } catch (const Error& e) {
      got = e.kind_name();
      message = e.what();
    }
    INFO("message: " << message);
    CHECK(got == kind);
    CHECK(!message.empty());
    ++n;
  }
  CHECK(n >= 15);
}

TEST_CASE("every truncation of a valid GLB, PLY and OFF is rejected or read, never crashes", "[io][malformed]") {
  Mesh m;
  m.V.resize(4, 3);
  m.V << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1;
  m.F.resize(4, 3);
  m.F << 0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3;
  for (MeshFormat f : {MeshFormat::Glb, MeshFormat::Ply, MeshFormat::Off, MeshFormat::Gltf, MeshFormat::Obj}) {
    const std::vector<std::uint8_t> full = write_mesh(m, f);
    int rejected = 0;
    for (std::size_t len = 0; len < full.size(); ++len) {
      try {
        const Mesh back = read_mesh(full.data(), len, f);
        CHECK(back.F.rows() <= 4);  // a prefix that happens to parse is still a valid mesh
      } catch (const Error&) {
        ++rejected;
      }
    }
    INFO(format_name(f));
    CHECK(rejected > 0);
  }
}
