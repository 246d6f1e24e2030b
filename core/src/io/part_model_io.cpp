#include <meshmatch/io/part_model_io.h>

#include <nlohmann/json.hpp>

#include <meshmatch/util/error.h>

namespace meshmatch {

using nlohmann::json;

namespace {

json matrix_json(const Eigen::MatrixXd& X) {
  json a = json::array();
  for (Eigen::Index i = 0; i < X.rows(); ++i)
    for (Eigen::Index k = 0; k < X.cols(); ++k) a.push_back(X(i, k));
  return a;
}

Eigen::MatrixXd matrix_from(const json& a, Eigen::Index rows, const char* what) {
  if (!a.is_array() || static_cast<Eigen::Index>(a.size()) != rows * 3)
    throw Error(ErrorKind::Parse, std::string("parts model: '") + what + "' is not " + std::to_string(rows) + " × 3 numbers");
  Eigen::MatrixXd X(rows, 3);
  for (Eigen::Index i = 0; i < rows * 3; ++i) {
    const json& v = a[static_cast<std::size_t>(i)];
    if (!v.is_number()) throw Error(ErrorKind::Parse, std::string("parts model: '") + what + "' holds a non-number");
    X(i / 3, i % 3) = v.get<double>();
  }
  return X;
}

template <class T>
T get(const json& o, const char* key, const char* where) {
  if (!o.is_object() || !o.contains(key)) throw Error(ErrorKind::Parse, std::string(where) + ": '" + key + "' is missing");
  try {
    return o.at(key).get<T>();
  } catch (const json::exception&) {
    throw Error(ErrorKind::Parse, std::string(where) + ": '" + key + "' has the wrong kind of value");
  }
}

}  // namespace

std::string part_space_to_json(const PartShapeSpace& S) {
  json types = json::array();
  for (const PartTypeSpace& T : S.types) {
    if (T.mean.V.rows() == 0) {
      types.push_back(nullptr);
      continue;
    }
    json faces = json::array();
    for (Eigen::Index f = 0; f < T.mean.F.rows(); ++f)
      for (int k = 0; k < 3; ++k) faces.push_back(T.mean.F(f, k));
    json modes = json::array();
    for (const Eigen::MatrixXd& m : T.modes) modes.push_back(matrix_json(m));
    json sites = json::array();
    for (const PartSite& s : T.sites) sites.push_back({{"vertices", s.vertices}, {"neighbour", s.neighbour}});
    std::vector<double> w(T.weights.data(), T.weights.data() + T.weights.size());
    types.push_back({{"type", T.type}, {"vertices", matrix_json(T.mean.V)}, {"faces", faces}, {"sigma", T.sigma}, {"modes", modes},
                     {"weights", w}, {"sites", sites}});
  }
  json docks = json::array();
  for (const PartDock& d : S.docks) {
    json x{{"type_a", d.type_a}, {"site_a", d.site_a}, {"type_b", d.type_b}, {"site_b", d.site_b}, {"shapes", d.shapes},
           {"a_on_b", d.a_on_b}, {"b_on_a", d.b_on_a}};
    if (d.pair.mean.rows() > 0) {
      json modes = json::array();
      for (const Eigen::MatrixXd& m : d.pair.modes) modes.push_back(matrix_json(m));
      std::vector<double> sigma(d.pair.sigma.data(), d.pair.sigma.data() + d.pair.sigma.size());
      std::vector<double> w(d.pair.weights.data(), d.pair.weights.data() + d.pair.weights.size());
      x["pair"] = {{"band_a", d.band_a}, {"band_b", d.band_b}, {"sigma_a", d.sigma_a}, {"sigma_b", d.sigma_b},
                   {"mean", matrix_json(d.pair.mean)}, {"modes", modes}, {"sigma", sigma}, {"weights", w}};
    }
    docks.push_back(x);
  }
  json inputs = json::array();
  for (std::size_t i = 0; i < S.input_types.size(); ++i)
    inputs.push_back({{"types", S.input_types[i]}, {"docks", S.input_docks[i]}, {"coefficients", S.coefficients[i]}});
  return json{{"format", "meshmatch-parts-1"}, {"scale", S.scale}, {"types", types}, {"docks", docks}, {"inputs", inputs}}.dump();
}

PartShapeSpace part_space_from_json(const std::string& text) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    throw Error(ErrorKind::Parse, std::string("parts model: not JSON (") + e.what() + ")");
  }
  if (!j.is_object() || j.value("format", std::string()) != "meshmatch-parts-1")
    throw Error(ErrorKind::Parse, "parts model: not a meshmatch parts model (format 'meshmatch-parts-1')");
  PartShapeSpace S;
  S.scale = get<double>(j, "scale", "parts model");
  const json types = get<json>(j, "types", "parts model");
  if (!types.is_array()) throw Error(ErrorKind::Parse, "parts model: 'types' is not a list");
  for (const json& t : types) {
    PartTypeSpace T;
    T.type = static_cast<int>(S.types.size());
    if (!t.is_null()) {
      const std::vector<int> faces = get<std::vector<int>>(t, "faces", "parts model type");
      const json verts = get<json>(t, "vertices", "parts model type");
      const Eigen::Index m = static_cast<Eigen::Index>(verts.size() / 3);
      T.mean.V = matrix_from(verts, m, "vertices");
      if (faces.size() % 3 != 0 || faces.empty()) throw Error(ErrorKind::Parse, "parts model: a type's faces are not triples");
      T.mean.F.resize(static_cast<Eigen::Index>(faces.size() / 3), 3);
      for (std::size_t k = 0; k < faces.size(); ++k) {
        if (faces[k] < 0 || faces[k] >= m) throw Error(ErrorKind::Parse, "parts model: a face index is out of range");
        T.mean.F(static_cast<Eigen::Index>(k / 3), static_cast<int>(k % 3)) = faces[k];
      }
      T.sigma = get<std::vector<double>>(t, "sigma", "parts model type");
      const json modes = get<json>(t, "modes", "parts model type");
      for (const json& md : modes) T.modes.push_back(matrix_from(md, m, "modes"));
      if (T.modes.size() != T.sigma.size()) throw Error(ErrorKind::Parse, "parts model: one sigma per mode is needed");
      const std::vector<double> w = get<std::vector<double>>(t, "weights", "parts model type");
      if (static_cast<Eigen::Index>(w.size()) != m) throw Error(ErrorKind::Parse, "parts model: one weight per vertex is needed");
      T.weights = Eigen::Map<const Eigen::VectorXd>(w.data(), m);
      for (const json& s : get<json>(t, "sites", "parts model type")) {
        PartSite site;
        site.vertices = get<std::vector<int>>(s, "vertices", "parts model site");
        site.neighbour = get<int>(s, "neighbour", "parts model site");
        for (int v : site.vertices)
          if (v < 0 || v >= m) throw Error(ErrorKind::Parse, "parts model: a site vertex is out of range");
        if (site.vertices.size() < 3) throw Error(ErrorKind::Parse, "parts model: a site has fewer than 3 vertices");
        T.sites.push_back(site);
      }
    }
    S.types.push_back(std::move(T));
  }
  const int K = static_cast<int>(S.types.size());
  for (const json& d : get<json>(j, "docks", "parts model")) {
    PartDock D;
    D.type_a = get<int>(d, "type_a", "parts model dock");
    D.site_a = get<int>(d, "site_a", "parts model dock");
    D.type_b = get<int>(d, "type_b", "parts model dock");
    D.site_b = get<int>(d, "site_b", "parts model dock");
    D.shapes = get<std::vector<int>>(d, "shapes", "parts model dock");
    D.a_on_b = get<std::vector<double>>(d, "a_on_b", "parts model dock");
    D.b_on_a = get<std::vector<double>>(d, "b_on_a", "parts model dock");
    auto site_ok = [&](int t, int s) {
      return t >= 0 && t < K && S.types[static_cast<std::size_t>(t)].mean.V.rows() > 0 && s >= 0 &&
             s < static_cast<int>(S.types[static_cast<std::size_t>(t)].sites.size());
    };
    if (!site_ok(D.type_a, D.site_a) || !site_ok(D.type_b, D.site_b)) throw Error(ErrorKind::Parse, "parts model: a dock names a site that is not there");
    const std::size_t la = S.types[static_cast<std::size_t>(D.type_a)].sites[static_cast<std::size_t>(D.site_a)].vertices.size();
    const std::size_t lb = S.types[static_cast<std::size_t>(D.type_b)].sites[static_cast<std::size_t>(D.site_b)].vertices.size();
    if (D.a_on_b.size() != la || D.b_on_a.size() != lb) throw Error(ErrorKind::Parse, "parts model: a dock's partner parameters do not fit its sites");
    for (double t : D.a_on_b)
      if (!(t >= 0 && t < static_cast<double>(lb))) throw Error(ErrorKind::Parse, "parts model: a partner parameter is out of range");
    for (double t : D.b_on_a)
      if (!(t >= 0 && t < static_cast<double>(la))) throw Error(ErrorKind::Parse, "parts model: a partner parameter is out of range");
    if (d.contains("pair")) {  // the pair geometry (optional: without it synthesis does not blend at this dock)
      const json& p = d.at("pair");
      D.band_a = get<std::vector<int>>(p, "band_a", "parts model pair");
      D.band_b = get<std::vector<int>>(p, "band_b", "parts model pair");
      D.sigma_a = get<double>(p, "sigma_a", "parts model pair");
      D.sigma_b = get<double>(p, "sigma_b", "parts model pair");
      const Eigen::Index ma = S.types[static_cast<std::size_t>(D.type_a)].mean.V.rows(), mb = S.types[static_cast<std::size_t>(D.type_b)].mean.V.rows();
      for (int v : D.band_a)
        if (v < 0 || v >= ma) throw Error(ErrorKind::Parse, "parts model: a pair band vertex is out of range");
      for (int v : D.band_b)
        if (v < 0 || v >= mb) throw Error(ErrorKind::Parse, "parts model: a pair band vertex is out of range");
      const Eigen::Index rows = static_cast<Eigen::Index>(D.band_a.size() + D.band_b.size());
      D.pair.mean = matrix_from(get<json>(p, "mean", "parts model pair"), rows, "pair mean");
      for (const json& md : get<json>(p, "modes", "parts model pair")) D.pair.modes.push_back(matrix_from(md, rows, "pair modes"));
      const std::vector<double> sg = get<std::vector<double>>(p, "sigma", "parts model pair");
      const std::vector<double> w = get<std::vector<double>>(p, "weights", "parts model pair");
      if (sg.size() != D.pair.modes.size() || static_cast<Eigen::Index>(w.size()) != rows || !(D.sigma_a > 0) || !(D.sigma_b > 0))
        throw Error(ErrorKind::Parse, "parts model: a pair model's sigma, weights or band widths do not fit");
      D.pair.sigma = Eigen::Map<const Eigen::VectorXd>(sg.data(), static_cast<Eigen::Index>(sg.size()));
      D.pair.weights = Eigen::Map<const Eigen::VectorXd>(w.data(), rows);
    }
    S.docks.push_back(std::move(D));
  }
  for (const json& in : get<json>(j, "inputs", "parts model")) {
    S.input_types.push_back(get<std::vector<int>>(in, "types", "parts model input"));
    S.input_docks.push_back(get<std::vector<std::vector<int>>>(in, "docks", "parts model input"));
    S.coefficients.push_back(get<std::vector<std::vector<double>>>(in, "coefficients", "parts model input"));
    for (int t : S.input_types.back())
      if (t < 0 || t >= K || S.types[static_cast<std::size_t>(t)].mean.V.rows() == 0) throw Error(ErrorKind::Parse, "parts model: an input names an absent type");
    if (S.coefficients.back().size() != S.input_types.back().size()) throw Error(ErrorKind::Parse, "parts model: one coefficient list per input type is needed");
    for (const auto& d : S.input_docks.back())
      if (d.size() != 4) throw Error(ErrorKind::Parse, "parts model: an input dock is not [type a, site a, type b, site b]");
  }
  return S;
}

Assembly assembly_from_json(const std::string& text, const PartShapeSpace& S, SynthesisOptions* options) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    throw Error(ErrorKind::Parse, std::string("layout: not JSON (") + e.what() + ")");
  }
  if (!j.is_object()) throw Error(ErrorKind::Parse, "layout: not a JSON object");
  Assembly A;
  if (j.contains("input")) A = input_assembly(S, get<int>(j, "input", "layout"));
  if (j.contains("parts")) {
    A.parts.clear();
    for (const json& p : get<json>(j, "parts", "layout")) {
      AssemblyPart ap;
      ap.type = get<int>(p, "type", "layout part");
      if (p.contains("params")) ap.params = get<std::vector<double>>(p, "params", "layout part");
      A.parts.push_back(ap);
    }
  }
  if (j.contains("docks")) {
    A.docks.clear();
    for (const json& d : get<json>(j, "docks", "layout"))
      A.docks.push_back({get<int>(d, "a", "layout dock"), get<int>(d, "site_a", "layout dock"), get<int>(d, "b", "layout dock"), get<int>(d, "site_b", "layout dock")});
  }
  if (j.contains("replace")) {
    for (const json& r : get<json>(j, "replace", "layout")) {
      const int part = get<int>(r, "part", "layout replace"), type = get<int>(r, "type", "layout replace");
      if (part < 0 || part >= static_cast<int>(A.parts.size())) throw Error(ErrorKind::Usage, "layout: replace names part " + std::to_string(part) + ", which is not in the layout");
      if (type < 0 || type >= static_cast<int>(S.types.size()) || S.types[static_cast<std::size_t>(type)].mean.V.rows() == 0)
        throw Error(ErrorKind::Usage, "layout: replace names type " + std::to_string(type) + ", which the model does not have");
      A.parts[static_cast<std::size_t>(part)] = {type, r.contains("params") ? get<std::vector<double>>(r, "params", "layout replace") : std::vector<double>{}};
      for (AssemblyDock& d : A.docks) {
        if (d.part_a != part && d.part_b != part) continue;
        const bool mine_a = d.part_a == part;
        const int other = mine_a ? d.part_b : d.part_a, other_site = mine_a ? d.site_b : d.site_a;
        if (other < 0 || other >= static_cast<int>(A.parts.size())) continue;
        const int ot = A.parts[static_cast<std::size_t>(other)].type;
        std::vector<int> sites;
        for (const PartDock& rule : S.docks) {
          if (rule.type_a == ot && rule.site_a == other_site && rule.type_b == type) sites.push_back(rule.site_b);
          if (rule.type_b == ot && rule.site_b == other_site && rule.type_a == type) sites.push_back(rule.site_a);
        }
        if (sites.size() != 1)
          throw Error(ErrorKind::Usage, "layout: type " + std::to_string(type) + (sites.empty() ? " never docks" : " docks in several ways at") + " site " +
                                            std::to_string(other_site) + " of type " + std::to_string(ot) + " in the collection");
        (mine_a ? d.site_a : d.site_b) = sites[0];
      }
    }
  }
  if (j.contains("params")) {  // {"P": [λ/σ, …]}: part P's parameters over the layout's
    const json& pr = get<json>(j, "params", "layout");
    if (!pr.is_object()) throw Error(ErrorKind::Parse, "layout: 'params' is not an object of part → values");
    for (auto it = pr.begin(); it != pr.end(); ++it) {
      std::size_t used = 0;
      int part = -1;
      try {
        part = std::stoi(it.key(), &used);
      } catch (...) {
        used = 0;
      }
      if (used != it.key().size() || part < 0 || part >= static_cast<int>(A.parts.size()))
        throw Error(ErrorKind::Usage, "layout: params names part '" + it.key() + "', which is not in the layout");
      try {
        A.parts[static_cast<std::size_t>(part)].params = it.value().get<std::vector<double>>();
      } catch (const json::exception&) {
        throw Error(ErrorKind::Parse, "layout: params of part " + it.key() + " are not a list of numbers");
      }
    }
  }
  if (options && j.contains("handles")) {
    for (const json& h : get<json>(j, "handles", "layout")) {
      const std::vector<double> p = get<std::vector<double>>(h, "position", "layout handle");
      if (p.size() != 3) throw Error(ErrorKind::Parse, "layout: a handle's position is not [x, y, z]");
      options->handles.push_back({get<int>(h, "part", "layout handle"), get<int>(h, "vertex", "layout handle"), Eigen::Vector3d(p[0], p[1], p[2]) / S.scale});
    }
  }
  return A;
}

std::string assembly_to_json(const Assembly& A) {
  json parts = json::array(), docks = json::array();
  for (const AssemblyPart& p : A.parts) parts.push_back({{"type", p.type}, {"params", p.params}});
  for (const AssemblyDock& d : A.docks) docks.push_back({{"a", d.part_a}, {"site_a", d.site_a}, {"b", d.part_b}, {"site_b", d.site_b}});
  return json{{"parts", parts}, {"docks", docks}}.dump();
}

}  // namespace meshmatch
