// meshmatch CLI — shared argument parsing for the subcommands (cli/*.cpp).
#pragma once

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <utility>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include <meshmatch/util/error.h>
#include <meshmatch/operators/laplacian.h>

namespace meshmatch::cli {

using meshmatch::Error;
using meshmatch::ErrorKind;

struct Args {
  std::vector<std::string> positional;
  std::map<std::string, std::string> options;
};

// `known`: options taking a value (--opt V or --opt=V). `flags`: boolean options without a
// value (--exact), stored as options[flag] = "1".
inline Args parse(int argc, char** argv, const std::vector<std::string>& known,
                  const std::vector<std::string>& flags = {}) {
  Args a;
  for (int i = 2; i < argc; ++i) {
    std::string s = argv[i];
    if (s.rfind("--", 0) == 0) {
      bool is_flag = false;
      for (const auto& f : flags) is_flag |= f == s.substr(0, s.find('='));
      if (is_flag) {
        if (s.find('=') != std::string::npos) throw Error(ErrorKind::Usage, "option " + s.substr(0, s.find('=')) + " takes no value");
        a.options[s] = "1";
        continue;
      }
      std::string value;
      const auto eq = s.find('=');
      if (eq != std::string::npos) {
        value = s.substr(eq + 1);
        s = s.substr(0, eq);
      } else {
        if (i + 1 >= argc) throw Error(ErrorKind::Usage, "option " + s + " needs a value");
        value = argv[++i];
      }
      bool ok = false;
      for (const auto& k : known) ok |= k == s;
      if (!ok) throw Error(ErrorKind::Usage, "unknown option " + s);
      a.options[s] = value;
    } else {
      a.positional.push_back(s);
    }
  }
  return a;
}

// --laplacian cotan|intrinsic (default: LaplacianOptions{}.kind, the intrinsic operator).
inline LaplacianOptions laplacian_options(const Args& a) {
  LaplacianOptions o;
  if (a.options.count("--laplacian")) o.kind = laplacian_kind_from_name(a.options.at("--laplacian"));
  return o;
}

// The CLI's "laplacian" report: {kind, flips, tufted, seconds}.
inline nlohmann::json laplacian_json(const LaplacianInfo& l) {
  return {{"kind", laplacian_kind_name(l.kind)}, {"flips", l.flips}, {"tufted", l.tufted}, {"seconds", l.seconds}};
}
// Two shapes: the kind, the sums of flips and seconds, and each shape's own report.
inline nlohmann::json laplacian_json(const LaplacianInfo& s, const LaplacianInfo& t) {
  return {{"kind", laplacian_kind_name(s.kind)}, {"flips", s.flips + t.flips}, {"seconds", s.seconds + t.seconds},
          {"source", laplacian_json(s)}, {"target", laplacian_json(t)}};
}

inline long long parse_int(const std::string& s, const char* what, long long lo, long long hi) {
  char* e = nullptr;
  const long long v = std::strtoll(s.c_str(), &e, 10);
  if (s.empty() || *e || v < lo || v > hi)
    throw Error(ErrorKind::Usage, std::string(what) + " must be an integer in [" + std::to_string(lo) + ", " +
                                      std::to_string(hi) + "], got '" + s + "'");
  return v;
}

// Reads a file of vertex pairs "i j" (0-based; '#' comments, blank lines allowed); both ids
// are checked against the vertex counts (kind Parse on a bad line, Io if unreadable).
inline std::vector<std::pair<int, int>> read_vertex_pairs(const std::string& path, long long n_first, long long n_second) {
  std::ifstream in(path);
  if (!in) throw Error(ErrorKind::Io, "cannot open '" + path + "'");
  std::vector<std::pair<int, int>> out;
  std::string line;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    const auto hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    std::istringstream ls(line);
    long long a, b;
    if (!(ls >> a)) continue;
    std::string extra;
    if (!(ls >> b) || (ls >> extra)) throw Error(ErrorKind::Parse, path + ":" + std::to_string(lineno) + ": expected two vertex ids 'i j'");
    if (a < 0 || b < 0 || a >= n_first || b >= n_second)
      throw Error(ErrorKind::Parse, path + ":" + std::to_string(lineno) + ": vertex id out of range");
    out.emplace_back(static_cast<int>(a), static_cast<int>(b));
  }
  return out;
}

}  // namespace meshmatch::cli
