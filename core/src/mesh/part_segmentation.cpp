#include <meshmatch/mesh/part_segmentation.h>

#include <algorithm>
#include <cstdint>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <unordered_map>

#include <meshmatch/util/error.h>
#include <meshmatch/util/union_find.h>

namespace meshmatch {

namespace {

std::uint64_t edge_key(int a, int b) {
  if (a > b) std::swap(a, b);
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(a)) << 32) | static_cast<std::uint32_t>(b);
}

// Faces across each face's three edges (−1: none; a non-manifold edge gives its first other face).
std::vector<int> face_neighbours(const Mesh& M) {
  std::unordered_map<std::uint64_t, std::vector<int>> by_edge;
  by_edge.reserve(static_cast<std::size_t>(M.F.rows()) * 2);
  for (Eigen::Index f = 0; f < M.F.rows(); ++f)
    for (int c = 0; c < 3; ++c) by_edge[edge_key(M.F(f, c), M.F(f, (c + 1) % 3))].push_back(static_cast<int>(f));
  std::vector<int> nb(static_cast<std::size_t>(M.F.rows()) * 3, -1);
  for (Eigen::Index f = 0; f < M.F.rows(); ++f)
    for (int c = 0; c < 3; ++c)
      for (int g : by_edge[edge_key(M.F(f, c), M.F(f, (c + 1) % 3))])
        if (g != f) {
          nb[static_cast<std::size_t>(f) * 3 + static_cast<std::size_t>(c)] = g;
          break;
        }
  return nb;
}

// Connected pieces of equal label (through shared edges): piece id per face.
std::vector<int> pieces(const std::vector<int>& labels, const std::vector<int>& nb, int& count) {
  const std::size_t nf = labels.size();
  detail::UnionFind uf(nf);
  for (std::size_t f = 0; f < nf; ++f)
    for (int c = 0; c < 3; ++c) {
      const int g = nb[f * 3 + static_cast<std::size_t>(c)];
      if (g >= 0 && labels[static_cast<std::size_t>(g)] == labels[f]) uf.unite(f, static_cast<std::size_t>(g));
    }
  std::vector<int> id(nf, -1), root_id(nf, -1);
  count = 0;
  for (std::size_t f = 0; f < nf; ++f) {
    const std::size_t r = uf.find(f);
    if (root_id[r] < 0) root_id[r] = count++;
    id[f] = root_id[r];
  }
  return id;
}

}  // namespace

PartDecomposition decompose_parts(const Mesh& M, const std::vector<int>& in_labels, const PartOptions& o) {
  const std::size_t nf = static_cast<std::size_t>(M.F.rows());
  if (in_labels.size() != nf)
    throw Error(ErrorKind::Usage, "parts: " + std::to_string(in_labels.size()) + " labels for " + std::to_string(nf) + " faces");
  for (std::size_t f = 0; f < nf; ++f)
    if (in_labels[f] < 0 || in_labels[f] >= o.max_types)
      throw Error(ErrorKind::Usage, "parts: face " + std::to_string(f) + " has label " + std::to_string(in_labels[f]) +
                                        " (labels are 0 … " + std::to_string(o.max_types - 1) + ")");
  const std::vector<int> nb = face_neighbours(M);
  PartDecomposition D;
  D.labels = in_labels;
  // Cleaning: small pieces join the type they share most edges with.
  for (int round = 0; round < 16; ++round) {
    int count = 0;
    const std::vector<int> id = pieces(D.labels, nb, count);
    std::vector<long> size(static_cast<std::size_t>(count), 0);
    std::vector<int> piece_label(static_cast<std::size_t>(count), 0);
    for (std::size_t f = 0; f < nf; ++f) {
      ++size[static_cast<std::size_t>(id[f])];
      piece_label[static_cast<std::size_t>(id[f])] = D.labels[f];
    }
    std::map<int, long> largest;
    for (int p = 0; p < count; ++p) largest[piece_label[static_cast<std::size_t>(p)]] = std::max(largest[piece_label[static_cast<std::size_t>(p)]], size[static_cast<std::size_t>(p)]);
    std::vector<std::map<int, long>> border(static_cast<std::size_t>(count));
    for (std::size_t f = 0; f < nf; ++f)
      for (int c = 0; c < 3; ++c) {
        const int g = nb[f * 3 + static_cast<std::size_t>(c)];
        if (g >= 0 && D.labels[static_cast<std::size_t>(g)] != D.labels[f]) ++border[static_cast<std::size_t>(id[f])][D.labels[static_cast<std::size_t>(g)]];
      }
    bool changed = false;
    std::vector<int> to(static_cast<std::size_t>(count), -1);
    for (int p = 0; p < count; ++p) {
      const long big = largest[piece_label[static_cast<std::size_t>(p)]];
      if (size[static_cast<std::size_t>(p)] == big || static_cast<double>(size[static_cast<std::size_t>(p)]) >= o.min_piece_fraction * static_cast<double>(big)) continue;
      const auto& b = border[static_cast<std::size_t>(p)];
      if (b.empty()) continue;  // a separate component of the mesh: left as it is
      to[static_cast<std::size_t>(p)] = std::max_element(b.begin(), b.end(), [](const auto& x, const auto& y) { return x.second < y.second; })->first;
    }
    for (std::size_t f = 0; f < nf; ++f)
      if (to[static_cast<std::size_t>(id[f])] >= 0) {
        D.labels[f] = to[static_cast<std::size_t>(id[f])];
        changed = true;
      }
    if (!changed) break;
  }
  for (std::size_t f = 0; f < nf; ++f) D.relabeled_faces += D.labels[f] != in_labels[f];
  int count = 0;
  const std::vector<int> id = pieces(D.labels, nb, count);
  const int max_label = nf ? *std::max_element(D.labels.begin(), D.labels.end()) : -1;
  D.part_of_type.assign(static_cast<std::size_t>(max_label + 1), -1);
  std::vector<int> piece_of_type(static_cast<std::size_t>(max_label + 1), -1);
  std::vector<long> piece_size(static_cast<std::size_t>(count), 0);
  for (std::size_t f = 0; f < nf; ++f) ++piece_size[static_cast<std::size_t>(id[f])];
  for (std::size_t f = 0; f < nf; ++f) {
    int& p = piece_of_type[static_cast<std::size_t>(D.labels[f])];
    if (p < 0) p = id[f];
    else if (p != id[f])
      throw Error(ErrorKind::Usage, "parts: type " + std::to_string(D.labels[f]) + " is in separate pieces (" + std::to_string(piece_size[static_cast<std::size_t>(p)]) +
                                        " and " + std::to_string(piece_size[static_cast<std::size_t>(id[f])]) +
                                        " faces); each part type must be one connected piece per shape: give separate pieces separate types");
  }
  for (int t = 0; t <= max_label; ++t) {
    if (piece_of_type[static_cast<std::size_t>(t)] < 0) continue;
    PartInstance P;
    P.type = t;
    std::vector<int> local(static_cast<std::size_t>(M.V.rows()), -1);
    for (std::size_t f = 0; f < nf; ++f)
      if (D.labels[f] == t) P.faces.push_back(static_cast<int>(f));
    for (int f : P.faces)
      for (int c = 0; c < 3; ++c) local[static_cast<std::size_t>(M.F(f, c))] = 0;
    for (Eigen::Index v = 0; v < M.V.rows(); ++v)
      if (local[static_cast<std::size_t>(v)] == 0) {
        local[static_cast<std::size_t>(v)] = static_cast<int>(P.vertices.size());
        P.vertices.push_back(static_cast<int>(v));
      }
    P.mesh.V.resize(static_cast<Eigen::Index>(P.vertices.size()), 3);
    for (std::size_t k = 0; k < P.vertices.size(); ++k) P.mesh.V.row(static_cast<Eigen::Index>(k)) = M.V.row(P.vertices[k]);
    P.mesh.F.resize(static_cast<Eigen::Index>(P.faces.size()), 3);
    for (std::size_t k = 0; k < P.faces.size(); ++k)
      for (int c = 0; c < 3; ++c) P.mesh.F(static_cast<Eigen::Index>(k), c) = local[static_cast<std::size_t>(M.F(P.faces[k], c))];
    // boundary: directed edges of the part whose face across is not in the part
    std::unordered_map<int, std::vector<std::pair<int, int>>> out;  // from → (to, type across)
    long edges2 = 0;
    for (int f : P.faces)
      for (int c = 0; c < 3; ++c) {
        const int g = nb[static_cast<std::size_t>(f) * 3 + static_cast<std::size_t>(c)];
        const int a = local[static_cast<std::size_t>(M.F(f, c))], b = local[static_cast<std::size_t>(M.F(f, (c + 1) % 3))];
        if (g >= 0 && D.labels[static_cast<std::size_t>(g)] == t) {
          ++edges2;
          continue;
        }
        out[a].push_back({b, g >= 0 ? D.labels[static_cast<std::size_t>(g)] : -1});
      }
    long boundary_edges = 0;
    for (const auto& kv : out) boundary_edges += static_cast<long>(kv.second.size());
    P.euler = static_cast<int>(static_cast<long>(P.vertices.size()) - (edges2 / 2 + boundary_edges) + static_cast<long>(P.faces.size()));
    // chain into loops (a vertex with two outgoing boundary edges is left to the first loop through it)
    std::vector<int> starts;
    for (const auto& kv : out) starts.push_back(kv.first);
    std::sort(starts.begin(), starts.end());
    for (int s : starts) {
      auto it = out.find(s);
      if (it == out.end() || it->second.empty()) continue;
      std::vector<int> loop;
      std::map<int, long> across;
      int v = s;
      while (true) {
        auto e = out.find(v);
        if (e == out.end() || e->second.empty()) break;
        const auto step = e->second.back();
        e->second.pop_back();
        loop.push_back(v);
        ++across[step.second];
        v = step.first;
        if (v == s) break;
        if (loop.size() > P.vertices.size()) break;
      }
      if (loop.size() < 3) continue;
      P.loops.push_back(loop);
      P.loop_neighbour.push_back(std::max_element(across.begin(), across.end(), [](const auto& x, const auto& y) { return x.second < y.second; })->first);
    }
    D.part_of_type[static_cast<std::size_t>(t)] = static_cast<int>(D.parts.size());
    D.parts.push_back(std::move(P));
  }
  return D;
}

namespace {

// Integers one per line in [lo, hi] (blank lines and '#' comments skipped); Parse error naming
// the line and what a value must be.
std::vector<int> parse_int_lines(const std::string& text, long lo, long hi, const std::string& what) {
  std::vector<int> values;
  std::istringstream in(text);
  std::string line;
  long number = 0;
  while (std::getline(in, line)) {
    ++number;
    const auto b = line.find_first_not_of(" \t\r");
    if (b == std::string::npos || line[b] == '#') continue;
    const auto e = line.find_last_not_of(" \t\r");
    const std::string tok = line.substr(b, e - b + 1);
    std::size_t used = 0;
    long v = lo - 1;
    try {
      v = std::stol(tok, &used);
    } catch (...) {
      used = 0;
    }
    if (used != tok.size() || v < lo || v > hi)
      throw Error(ErrorKind::Parse, "line " + std::to_string(number) + " is not " + what + ": '" + tok.substr(0, 40) + "'");
    values.push_back(static_cast<int>(v));
  }
  return values;
}

}  // namespace

std::vector<int> parse_part_labels(const std::string& text, long faces) {
  std::vector<int> labels;
  try {
    labels = parse_int_lines(text, 0, 1000000, "a part label (a non-negative integer)");
  } catch (const Error& e) {
    throw Error(e.kind(), std::string("parts: ") + e.what());
  }
  if (static_cast<long>(labels.size()) != faces)
    throw Error(ErrorKind::Parse, "parts: " + std::to_string(labels.size()) + " labels for a mesh of " + std::to_string(faces) + " faces (one label per face is needed)");
  return labels;
}

std::vector<int> parse_landmark_vertices(const std::string& text, long vertices) {
  return parse_int_lines(text, -1, vertices - 1, "a vertex of the mesh (0 … " + std::to_string(vertices - 1) + ", or −1)");
}

std::vector<int> read_part_labels(const std::string& path, long faces) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(ErrorKind::Io, "cannot open the part labels '" + path + "'");
  std::ostringstream s;
  s << in.rdbuf();
  try {
    return parse_part_labels(s.str(), faces);
  } catch (const Error& e) {
    throw Error(e.kind(), "'" + path + "': " + e.what());
  }
}

std::string format_part_labels(const std::vector<int>& labels) {
  std::string s;
  s.reserve(labels.size() * 3);
  for (int l : labels) {
    s += std::to_string(l);
    s += '\n';
  }
  return s;
}

}  // namespace meshmatch
