// The part-based shape space benchmark (issue 36 item 6), native: single-part (one global
// shape space, ensemble.h) against part-based ensembles (part_ensemble.h) on shared
// collections, with coarse segmentations derived from each collection's landmarks.
//
//   meshmatch_bench_parts [--collections a,b,…] [--iterations K] [--max-pairs N] [--part-init matcher|rigid]
//                         [--boundary-rounds R] [--keep-boundaries] [--write-parts DIR] [--data DIR] [--out DIR]
//                         [--sync-neighbours K] [--ring-max-vertices N]
//
// --sync-neighbours K (default: PartEnsembleOptions's, 4): the initial maps from the hub are
// synchronized over a ring of K/2 next neighbours (ring matches on copies of at most
// --ring-max-vertices vertices): for the single-part space as build_ensemble does it, for the
// part-based one by build_part_ensemble itself (its own matches, compositions only through
// inputs that have the vertex's part type); 0: the matcher's maps from the hub for both.
//
// Collections (../shared/data):
//   horses            TOSCA 5k horse0, 5, 6                       (one layout)
//   centaurs          TOSCA 5k centaur0, 1, 2                     (one layout)
//   horses+centaurs   the six together                            (two layouts: head or human torso at the front)
//   cats              TOSCA 5k cat0 … 4                           (one layout)
//   fourleg           SHREC'07 381 … 388 (different animals)      (one layout)
//   birds             SHREC'07 241 … 248                          (one layout)
// Segmentation ("nearest geodesic region"): every vertex takes the part of its geodesically
// nearest landmark (exact geodesics), every face the part of its corner nearest to a landmark;
// then decompose_parts' cleaning. Landmark → part:
//   four-legged (TOSCA cat/horse 21 landmarks, SHREC fourleg 21; the BIM naming):
//     head 1: 0 1 2 3 15 16 (tip, top, head–neck junctions, eyes); torso 0: 4 6 8 10 12 13 14 17–20
//     (the leg junctions, body centres, tail junction); legs 2–5: the tips 5 (front left), 11 (front
//     right), 7 (back left), 9 (back right). The tail stays with the torso (no landmark).
//   centaur (46): human 6: 0–3 15 16 21–39 (head and human body); torso 0: 4 6 8 10 12 13 14 17–20
//     40 41; legs 2–5 as above (the knees 42–45 are not used: the horses have none).
//   birds (12; SHREC class 13's sym.info pairs 1–9, 2–8, 3–7, 4–6): body 0: 0 1 3 7 9 10 11; wings
//     1: 2, 2: 8; tail 3: 4 5 6.
// TOSCA landmarks are given on the high-resolution pose 0; they go to the 5k pose 0 by nearest
// position and to the other poses through the 5k ground truth (corres/*.vts).
// Ground truth: TOSCA within a class dense (corres/*.vts, up to --max-pairs points per pair,
// exact geodesics), from the class's first shape to the others; across horse → centaur the 15
// shared torso and leg landmarks (4–14, 17–20); SHREC the class landmarks, from input 0.
// Reported per collection and method (the matcher's maps through the hub = "initial", the
// optimized single-part ensemble, the optimized part-based one): mean geodesic error ×100
// (√area-normalized) and fraction under 0.25, averaged over the pairs, the fraction of
// ground-truth points a method leaves unmapped (a part the target lacks), seconds; per part
// type the three measures before → after at d = min(3, n − 2) modes. Every default was set on
// the synthetic assemblies of tests/core/ensemble (part_shapes.h): every collection here is
// held out. Markdown on stdout and in DIR/parts.md.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <meshmatch/ensemble/ensemble.h>
#include <meshmatch/ensemble/part_ensemble.h>
#include <meshmatch/ensemble/part_synthesis.h>
#include <meshmatch/geodesic/exact_geodesic.h>
#include <meshmatch/io/mesh_io.h>
#include <meshmatch/maps/map_evaluation.h>
#include <meshmatch/matcher/matcher.h>
#include <meshmatch/mesh/part_segmentation.h>

using namespace meshmatch;

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

struct Shape {
  std::string name, cls;  // cls: "horse", "centaur", "cat", "fourleg", "bird"
  Mesh mesh;
  std::vector<int> landmarks;  // vertex per landmark (−1: none)
  std::vector<int> gt;         // TOSCA: corres line k → vertex (0-based); empty for SHREC
};

struct Collection {
  std::string name;
  std::vector<std::string> shapes;  // "tosca:horse0", "shrec:381"
};

std::vector<Collection> collections() {
  return {{"horses", {"tosca:horse0", "tosca:horse5", "tosca:horse6"}},
          {"centaurs", {"tosca:centaur0", "tosca:centaur1", "tosca:centaur2"}},
          {"horses+centaurs", {"tosca:horse0", "tosca:horse5", "tosca:horse6", "tosca:centaur0", "tosca:centaur1", "tosca:centaur2"}},
          {"cats", {"tosca:cat0", "tosca:cat1", "tosca:cat2", "tosca:cat3", "tosca:cat4"}},
          {"fourleg", {"shrec:381", "shrec:382", "shrec:383", "shrec:384", "shrec:385", "shrec:386", "shrec:387", "shrec:388"}},
          {"birds", {"shrec:241", "shrec:242", "shrec:243", "shrec:244", "shrec:245", "shrec:246", "shrec:247", "shrec:248"}}};
}

std::vector<int> part_of_landmark(const std::string& cls) {
  if (cls == "bird") return {0, 0, 1, 0, 3, 3, 3, 0, 2, 0, 0, 0};
  std::vector<int> p(cls == "centaur" ? 46 : 21, 0);
  for (int k : {0, 1, 2, 3, 15, 16}) p[static_cast<std::size_t>(k)] = cls == "centaur" ? 6 : 1;
  p[5] = 2, p[11] = 3, p[7] = 4, p[9] = 5;
  if (cls == "centaur") {
    for (int k = 21; k <= 39; ++k) p[static_cast<std::size_t>(k)] = 6;
    for (int k = 42; k <= 45; ++k) p[static_cast<std::size_t>(k)] = -1;  // knees: unused
  }
  return p;
}

std::vector<Shape> load(const Collection& c, const std::string& data) {
  std::vector<Shape> out;
  std::map<std::string, std::vector<int>> pose0_lines;  // class → landmark → corres line on the class's pose 0
  for (const std::string& s : c.shapes) {
    Shape sh;
    const bool tosca = s.rfind("tosca:", 0) == 0;
    sh.name = s.substr(s.find(':') + 1);
    if (tosca) {
      sh.cls = sh.name.substr(0, sh.name.find_first_of("0123456789"));
      sh.mesh = read_mesh_file(data + "/tosca_5k_bcicp/" + sh.name + ".off");
      sh.gt = read_vertex_ids(data + "/tosca_5k_bcicp/corres/" + sh.name + ".vts", static_cast<int>(sh.mesh.V.rows()), 1);
      if (!pose0_lines.count(sh.cls)) {
        // landmarks of the high-resolution pose 0 → the 5k pose 0 (nearest position) → their corres lines
        const Mesh hi = read_mesh_file(data + "/tosca_hires/" + sh.cls + "0.off");
        const Mesh lo = read_mesh_file(data + "/tosca_5k_bcicp/" + sh.cls + "0.off");
        const std::vector<int> gt0 = read_vertex_ids(data + "/tosca_5k_bcicp/corres/" + sh.cls + "0.vts", static_cast<int>(lo.V.rows()), 1);
        std::ifstream pid(data + "/tosca_hires/landmarks/" + sh.cls + ".pid");
        std::vector<int> lines;
        int id = 0, a = 0, b = 0, d = 0;
        while (pid >> id >> a >> b >> d) {
          const Eigen::RowVector3d x = hi.V.row(id);
          int best = 0;
          double bd = std::numeric_limits<double>::infinity();
          for (std::size_t k = 0; k < gt0.size(); ++k) {
            const double e = (lo.V.row(gt0[k]) - x).squaredNorm();
            if (e < bd) bd = e, best = static_cast<int>(k);
          }
          lines.push_back(best);
        }
        pose0_lines[sh.cls] = lines;
      }
      for (int line : pose0_lines[sh.cls]) sh.landmarks.push_back(sh.gt[static_cast<std::size_t>(line)]);
    } else {
      const int id = std::stoi(sh.name);
      sh.cls = (id - 1) / 20 == 12 ? "bird" : "fourleg";
      sh.mesh = read_mesh_file(data + "/shrec07_watertight/" + sh.name + ".off");
      sh.landmarks = read_vertex_ids(data + "/shrec07_watertight/corres/" + sh.name + ".vts", static_cast<int>(sh.mesh.V.rows()), 0);
    }
    out.push_back(std::move(sh));
  }
  return out;
}

// Nearest geodesic region of the landmarks, per face (the corner nearest to a landmark decides).
std::vector<int> segment(const Shape& s) {
  const std::vector<int> part = part_of_landmark(s.cls);
  const Eigen::Index nv = s.mesh.V.rows();
  Eigen::VectorXd best = Eigen::VectorXd::Constant(nv, std::numeric_limits<double>::infinity());
  std::vector<int> vlab(static_cast<std::size_t>(nv), 0);
  for (std::size_t k = 0; k < s.landmarks.size() && k < part.size(); ++k) {
    if (part[k] < 0 || s.landmarks[k] < 0) continue;
    const Eigen::VectorXd d = exact_geodesic_distance(s.mesh, {s.landmarks[k]});
    for (Eigen::Index v = 0; v < nv; ++v)
      if (d[v] < best[v]) best[v] = d[v], vlab[static_cast<std::size_t>(v)] = part[k];
  }
  std::vector<int> flab(static_cast<std::size_t>(s.mesh.F.rows()));
  for (Eigen::Index f = 0; f < s.mesh.F.rows(); ++f) {
    int c = s.mesh.F(f, 0);
    for (int k = 1; k < 3; ++k)
      if (best[s.mesh.F(f, k)] < best[c]) c = s.mesh.F(f, k);
    flab[static_cast<std::size_t>(f)] = vlab[static_cast<std::size_t>(c)];
  }
  return flab;
}

struct Score {
  double mean = 0, under = 0, unmapped = 0;
  int pairs = 0;
  void add(const MapEvaluation& m, double un) {
    mean += m.mean, under += m.fraction_below_025, unmapped += un, ++pairs;
  }
  std::string str() const {
    char b[96];
    if (!pairs) return "–";
    std::snprintf(b, sizeof b, "%.2f / %.3f", mean / pairs * 100, under / pairs);
    std::string r = b;
    if (unmapped > 0) {
      std::snprintf(b, sizeof b, " (%.0f %% unmapped)", unmapped / pairs * 100);
      r += b;
    }
    return r;
  }
};

// Evaluate a point map a → b on the ground truth available for the pair: dense within a TOSCA
// class, the class landmarks for SHREC, the shared torso/leg landmarks horse → centaur.
void evaluate(const std::vector<Shape>& S, int a, int b, const std::vector<SurfacePoint>& pts, int max_pairs, Score& dense, Score& sparse) {
  const Shape& A = S[static_cast<std::size_t>(a)];
  const Shape& B = S[static_cast<std::size_t>(b)];
  Correspondences gt;
  bool is_dense = false;
  if (!A.gt.empty() && A.cls == B.cls) {
    gt = correspondences_from_ids(A.gt, B.gt);
    is_dense = true;
  } else if (A.gt.empty() && A.cls == B.cls) {
    gt = correspondences_from_ids(A.landmarks, B.landmarks);
  } else if (A.cls == "horse" && B.cls == "centaur") {
    for (int k : {4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 17, 18, 19, 20}) gt.push_back({A.landmarks[static_cast<std::size_t>(k)], B.landmarks[static_cast<std::size_t>(k)]});
  } else {
    return;
  }
  Correspondences kept;
  for (const auto& p : gt)
    if (pts[static_cast<std::size_t>(p.first)].face >= 0) kept.push_back(p);
  const double unmapped = gt.empty() ? 0.0 : 1.0 - static_cast<double>(kept.size()) / static_cast<double>(gt.size());
  MapEvaluationOptions eo;
  eo.max_pairs = is_dense ? max_pairs : 0;
  MapEvaluation m;
  if (!kept.empty()) m = evaluate_point_map(B.mesh, pts, kept, eo);
  (is_dense ? dense : sparse).add(m, unmapped);
}

// The pairs evaluated: from the first shape of each class to the others of its class, and horse
// → centaur (the first horse to every centaur).
std::vector<std::pair<int, int>> eval_pairs(const std::vector<Shape>& S) {
  std::vector<std::pair<int, int>> p;
  std::map<std::string, int> first;
  for (int i = 0; i < static_cast<int>(S.size()); ++i) {
    const auto it = first.find(S[static_cast<std::size_t>(i)].cls);
    if (it == first.end()) first[S[static_cast<std::size_t>(i)].cls] = i;
    else p.push_back({it->second, i});
  }
  if (first.count("horse") && first.count("centaur"))
    for (int i = 0; i < static_cast<int>(S.size()); ++i)
      if (S[static_cast<std::size_t>(i)].cls == "centaur") p.push_back({first["horse"], i});
  return p;
}

}  // namespace

int main(int argc, char** argv) {
  std::string data = std::string(MESHMATCH_SOURCE_DIR) + "/../shared/data", out = std::string(MESHMATCH_SOURCE_DIR) + "/bench/out";
  std::string only, write_parts;
  int iterations = -1, max_pairs = 500, rounds = -1;
  bool keep = false;
  PartEnsembleOptions::Initialization init = PartEnsembleOptions{}.initialization;
  int sync_neighbours = PartEnsembleOptions{}.sync_neighbours, ring_max_vertices = PartEnsembleOptions{}.ring_max_vertices;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--collections" && i + 1 < argc) only = "," + std::string(argv[++i]) + ",";
    else if (a == "--iterations" && i + 1 < argc) iterations = std::atoi(argv[++i]);
    else if (a == "--max-pairs" && i + 1 < argc) max_pairs = std::atoi(argv[++i]);
    else if (a == "--boundary-rounds" && i + 1 < argc) rounds = std::atoi(argv[++i]);
    else if (a == "--keep-boundaries") keep = true;
    else if (a == "--part-init" && i + 1 < argc) init = std::string(argv[++i]) == "rigid" ? PartEnsembleOptions::Initialization::Rigid : PartEnsembleOptions::Initialization::Matcher;
    else if (a == "--write-parts" && i + 1 < argc) write_parts = argv[++i];
    else if (a == "--sync-neighbours" && i + 1 < argc) sync_neighbours = std::atoi(argv[++i]);
    else if (a == "--ring-max-vertices" && i + 1 < argc) ring_max_vertices = std::atoi(argv[++i]);
    else if (a == "--data" && i + 1 < argc) data = argv[++i];
    else if (a == "--out" && i + 1 < argc) out = argv[++i];
    else {
      std::cerr << "usage: meshmatch_bench_parts [--collections a,b] [--iterations K] [--max-pairs N] [--part-init matcher|rigid]\n"
                   "                             [--boundary-rounds R] [--keep-boundaries] [--write-parts DIR] [--data DIR] [--out DIR]\n"
                   "                             [--sync-neighbours K] [--ring-max-vertices N]\n";
      return 2;
    }
  }
  std::ostringstream md, types_md;
  md << "| collection | N | layouts | dense GT: initial | single-part | part-based | landmark GT: initial | single-part | part-based | s match / single / parts | synthesis of input 0's layout: ms, vertices, seams welded / on a loop |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|\n";
  types_md << "| collection | type | shapes | vertices | rigid init | compactness(d) before → after | generalization(d) | specificity(d) | d |\n"
              "|---|---|---|---|---|---|---|---|---|\n";
  std::cout << md.str() << std::flush;
  for (const Collection& c : collections()) {
    if (!only.empty() && only.find("," + c.name + ",") == std::string::npos) continue;
    std::vector<Shape> S;
    try {
      S = load(c, data);
    } catch (const std::exception& e) {
      std::cerr << c.name << ": " << e.what() << " (skipped)\n";
      continue;
    }
    std::vector<Mesh> in;
    std::vector<std::vector<int>> labels;
    for (const Shape& s : S) {
      in.push_back(s.mesh);
      labels.push_back(segment(s));
      if (!write_parts.empty()) std::ofstream(write_parts + "/" + s.name + ".parts") << format_part_labels(labels.back());
    }
    const std::vector<Mesh> unit = unit_area_inputs(in);
    // the initial maps: the matcher from input 0 (shared by both methods), plus what the
    // part-based one needs from other sources
    auto t0 = Clock::now();
    EnsembleBuildOptions so;
    so.hub = 0;
    // The hub's maps, synchronized over the ring (sync_neighbours > 0) as the part-based pipeline
    // makes them (PartEnsembleOptions::sync_neighbours; a type source other than the hub, the
    // centaurs' human torso, gets its maps unsynchronized here); 0: the matcher's maps as they are.
    so.sync_neighbours = sync_neighbours;
    so.ring_max_vertices = ring_max_vertices;
    so.optimization = EnsembleOptions{};  // as many iterations as the part-based one (30), for a like-for-like comparison
    so.optimize = false;
    so.model.specificity_samples = 200;
    const EnsembleModel initial = build_ensemble(in, so);
    const double t_match = since(t0);
    t0 = Clock::now();
    std::vector<std::vector<SurfacePoint>> given = initial.initial_points;
    so.optimize = true;
    if (iterations >= 0) so.optimization.iterations = iterations;
    const EnsembleModel single = build_ensemble(in, so, &given);
    const double t_single = since(t0);
    t0 = Clock::now();
    PartEnsembleOptions po;
    po.hub = 0;
    po.initialization = init;
    if (keep) po.release_boundaries = false;
    if (rounds >= 0) po.boundary_rounds = rounds;
    if (iterations >= 0) po.optimization.iterations = iterations;
    po.model.specificity_samples = 200;
    std::map<std::pair<int, int>, std::vector<SurfacePoint>> extra;
    po.sync_neighbours = sync_neighbours;
    po.ring_max_vertices = ring_max_vertices;
    // With the ring the part-based pipeline makes its own matches (the same hub maps as the
    // single-part one's, bit for bit, plus its ring, and synchronizes them with the part types:
    // PartEnsembleOptions::sync_neighbours), so its "s parts" includes them; without, it takes the
    // hub's maps made above and matches only a type's other source.
    if (sync_neighbours <= 0)
      po.initial_map = [&](int a, int b) -> std::vector<SurfacePoint> {
        if (a == 0) return initial.initial_points[static_cast<std::size_t>(b)];
        auto& e = extra[{a, b}];
        if (e.empty()) e = Matcher(in[static_cast<std::size_t>(a)], in[static_cast<std::size_t>(b)]).run().source_to_target_points;
        return e;
      };
    PartEnsemble parts;
    try {
      parts = build_part_ensemble(in, labels, po);
    } catch (const std::exception& e) {
      std::cerr << c.name << ": part-based: " << e.what() << "\n";
      continue;
    }
    const double t_parts = since(t0);
    Score d0, d1, d2, s0, s1, s2;
    std::vector<std::pair<int, int>> pairs = eval_pairs(S);
    for (const auto& p : pairs) {
      std::vector<SurfacePoint> pts;
      std::vector<int> verts;
      // initial: through the hub's initial points (a = 0: the matcher's map itself)
      EnsembleModel init_view = initial;
      init_view.points = initial.initial_points;
      ensemble_map(init_view, unit, p.first, p.second, pts, verts);
      evaluate(S, p.first, p.second, pts, max_pairs, d0, s0);
      ensemble_map(single, unit, p.first, p.second, pts, verts);
      evaluate(S, p.first, p.second, pts, max_pairs, d1, s1);
      part_ensemble_map(parts, unit, p.first, p.second, pts, verts);
      evaluate(S, p.first, p.second, pts, max_pairs, d2, s2);
    }
    std::map<std::string, int> classes;
    for (const Shape& s : S) ++classes[s.cls];
    // synthesis of input 0's own layout at its coefficients
    const PartShapeSpace space = part_shape_space(parts);
    t0 = Clock::now();
    const SynthesisResult syn = synthesize_assembly(space, input_assembly(space, 0));
    const double t_syn = since(t0);
    char row[1024];
    std::snprintf(row, sizeof row, "| %s | %zu | %zu | %s | %s | %s | %s | %s | %s | %.0f / %.0f / %.0f | %.0f ms, %ld, %d / %d |\n", c.name.c_str(), S.size(),
                  classes.size(), d0.str().c_str(), d1.str().c_str(), d2.str().c_str(), s0.str().c_str(), s1.str().c_str(), s2.str().c_str(), t_match,
                  t_single, t_parts, t_syn * 1000, static_cast<long>(syn.mesh.V.rows()), syn.welded, syn.t_junctions);
    std::cout << row << std::flush;
    md << row;
    for (const PartTypeModel& T : parts.types) {
      if (T.shapes.size() < 3) continue;
      const int d = std::min<int>(3, static_cast<int>(T.shapes.size()) - 2);
      const std::size_t k = static_cast<std::size_t>(d - 1);
      int rigid = 0;
      for (char r : T.rigid_initialized) rigid += r;
      std::snprintf(row, sizeof row, "| %s | %d | %zu | %ld | %d | %.4f → %.4f | %.4f → %.4f | %.4f → %.4f | %d |\n", c.name.c_str(), T.type, T.shapes.size(),
                    static_cast<long>(T.urshape.V.rows()), rigid, T.initial.compactness[k], T.model.compactness[k], T.initial.generalization[k],
                    T.model.generalization[k], T.initial.specificity[k], T.model.specificity[k], d);
      types_md << row;
    }
  }
  std::cout << "\n" << types_md.str();
  std::ofstream(out + "/parts.md") << md.str() << "\n" << types_md.str();
  return 0;
}
