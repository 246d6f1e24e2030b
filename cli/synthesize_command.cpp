// meshmatch synthesize: a new assembly from a part-based shape space (thesis §4.4.1
// "Synthesis", Eq. 4.16; core/include/meshmatch/ensemble/part_synthesis.h).
//   meshmatch synthesize MODEL_DIR --layout LAYOUT.json|input:K [--params P:v1,v2;P2:…]
//                        [--iterations N] [--no-blend] --out NEW.glb|.off|.obj|.ply
// MODEL_DIR is what `meshmatch ensemble --parts --out MODEL_DIR` wrote (its parts_model.json);
// LAYOUT.json is described in core/include/meshmatch/io/part_model_io.h; --params sets part P's
// shape parameters (in units of σ) over the layout's. A .glb output carries the per-face part
// types in its extras.
#include <cmath>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "cli_common.h"
#include <meshmatch/ensemble/part_synthesis.h>
#include <meshmatch/io/mesh_io.h>
#include <meshmatch/io/part_model_io.h>

using nlohmann::json;

namespace meshmatch::cli {

namespace {

std::string read_text(const std::string& path, const char* what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(ErrorKind::Io, std::string("cannot open the ") + what + " '" + path + "'");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::string> split(const std::string& s, char c) {
  std::vector<std::string> out;
  std::string cur;
  for (char ch : s) {
    if (ch == c) {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += ch;
    }
  }
  out.push_back(cur);
  return out;
}

}  // namespace

int cmd_synthesize(int argc, char** argv) {
  const Args a = parse(argc, argv, {"--layout", "--params", "--out", "--iterations"}, {"--no-blend"});
  if (a.positional.size() != 1) throw Error(ErrorKind::Usage, "synthesize needs one MODEL_DIR (what `ensemble --parts --out DIR` wrote)");
  if (!a.options.count("--out")) throw Error(ErrorKind::Usage, "--out NEW.glb is required");
  if (!a.options.count("--layout")) throw Error(ErrorKind::Usage, "--layout LAYOUT.json (or input:K) is required");
  const std::string out = a.options.at("--out");
  const MeshFormat format = format_from_name(out);
  const PartShapeSpace S = part_space_from_json(read_text(a.positional[0] + "/parts_model.json", "parts model"));
  SynthesisOptions so;
  if (a.options.count("--no-blend")) so.blend = false;
  if (a.options.count("--iterations")) so.iterations = static_cast<int>(parse_int(a.options.at("--iterations"), "--iterations", 1, 10000));
  const std::string& lay = a.options.at("--layout");
  Assembly A;
  if (lay.rfind("input:", 0) == 0) {
    A = input_assembly(S, static_cast<int>(parse_int(lay.substr(6), "--layout input:K", 0, static_cast<long long>(S.input_types.size()) - 1)));
  } else {
    A = assembly_from_json(read_text(lay, "layout"), S, &so);
  }
  if (a.options.count("--params")) {
    for (const std::string& item : split(a.options.at("--params"), ';')) {
      if (item.empty()) continue;
      const auto colon = item.find(':');
      if (colon == std::string::npos) throw Error(ErrorKind::Usage, "--params: '" + item + "' is not PART:v1,v2,…");
      const int p = static_cast<int>(parse_int(item.substr(0, colon), "--params part", 0, static_cast<long long>(A.parts.size()) - 1));
      std::vector<double> v;
      for (const std::string& x : split(item.substr(colon + 1), ',')) {
        char* e = nullptr;
        const double d = std::strtod(x.c_str(), &e);
        if (x.empty() || *e != '\0' || !std::isfinite(d)) throw Error(ErrorKind::Usage, "--params: '" + x + "' is not a number");
        v.push_back(d);
      }
      A.parts[static_cast<std::size_t>(p)].params = v;
    }
  }
  const SynthesisResult R = synthesize_assembly(S, A, so);
  std::vector<std::uint8_t> bytes;
  if (format == MeshFormat::Glb || format == MeshFormat::Gltf) {
    json extras{{"meshmatch", "synthesized assembly"}, {"face_type", R.face_type}, {"face_part", R.face_part},
                {"layout", json::parse(assembly_to_json(A))}};
    bytes = write_gltf_morphs(R.mesh, {}, {}, format == MeshFormat::Glb, extras.dump());
  } else {
    bytes = write_mesh(R.mesh, format);
  }
  {
    const std::string tmp = out + ".partial";
    std::ofstream f(tmp, std::ios::binary);
    if (!f) throw Error(ErrorKind::Io, "cannot write '" + out + "'");
    f.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    f.close();
    if (!f || std::rename(tmp.c_str(), out.c_str()) != 0) {
      std::remove(tmp.c_str());
      throw Error(ErrorKind::Io, "cannot write '" + out + "'");
    }
  }
  std::cout << json{{"out", out},
                    {"parts", A.parts.size()},
                    {"docks", A.docks.size()},
                    {"vertices", R.mesh.V.rows()},
                    {"faces", R.mesh.F.rows()},
                    {"welded", R.welded},
                    {"t_junctions", R.t_junctions},
                    {"blended_docks", R.blended_docks},
                    {"energy", R.energy},
                    {"iterations", R.iterations},
                    {"layout", json::parse(assembly_to_json(A))}}
                   .dump()
            << "\n";
  return 0;
}

}  // namespace meshmatch::cli
