// meshmatch — a coarse segmentation of a mesh into typed parts (thesis §4.4.1 "Analysis",
// Fig. 4.4): every face carries a part type p ∈ {0 … K−1}; the faces of one type form one
// part instance; instances meet along boundary loops, and the types across those loops are
// the part graph of the shape (Fig. 4.4c) from which the docking rules are read (Fig. 4.4d).
//
// The segmentation need not be precise (the thesis: "only the topology and coarse geometry
// needs to match"); decompose_parts cleans what painting or a nearest-region labelling leaves
// behind: a piece of a type smaller than PartOptions::min_piece_fraction of that type's
// largest piece on the shape is given to the type it borders most (repeated until stable).
// After that every type must be one connected piece per shape (Usage error otherwise: give
// separate pieces separate types, e.g. left and right arm).
// Cost: O(#F log #F).
#pragma once

#include <string>
#include <vector>

#include <meshmatch/mesh/mesh.h>

namespace meshmatch {

struct PartOptions {
  double min_piece_fraction = 0.2;  // smaller pieces of a type are merged into their neighbours
  int max_types = 256;              // labels must lie in 0 … max_types − 1
};

struct PartInstance {
  int type = 0;
  std::vector<int> faces;                  // faces of the shape, ascending
  Mesh mesh;                               // the part as its own mesh
  std::vector<int> vertices;               // part vertex → shape vertex (ascending)
  std::vector<std::vector<int>> loops;     // boundary loops, part vertex indices in order
  std::vector<int> loop_neighbour;         // per loop: the type across it (the most common), −1: the shape's own boundary
  int euler = 0;                           // V − E + F of the part (a disc: 1; a sphere with h holes: 2 − h)
};

struct PartDecomposition {
  std::vector<int> labels;                 // per face, after cleaning
  std::vector<PartInstance> parts;         // one per type present, ascending type
  std::vector<int> part_of_type;           // type → index into parts, or −1 (size: max label + 1)
  int relabeled_faces = 0;                 // faces the cleaning moved to another type
};

// labels: one per face (Usage error when the count differs, a label is negative or ≥ max_types).
PartDecomposition decompose_parts(const Mesh& mesh, const std::vector<int>& labels, const PartOptions& options = {});

// Part label files (`MESH.parts`): one integer per line, one line per face in file order;
// blank lines and lines starting with '#' are skipped. Parse error (with the line) on anything
// else or a count that is not `faces`.
std::vector<int> parse_part_labels(const std::string& text, long faces);
std::vector<int> read_part_labels(const std::string& path, long faces);
std::string format_part_labels(const std::vector<int>& labels);

// A landmark file (`MESH.landmarks`, part_ensemble.h): one vertex index per line (line k is
// landmark k; −1: the mesh lacks it), blank lines and '#' comments skipped; Parse error (with
// the line) on anything else or a vertex out of range.
std::vector<int> parse_landmark_vertices(const std::string& text, long vertices);

}  // namespace meshmatch
