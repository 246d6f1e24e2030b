// Part-based shape spaces (thesis §4.4): decomposition, the per-type optimization recovering
// known modes, docking rules, synthesis reproducing a held-out instance with C⁰ seams, part
// swaps and forbidden layouts.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <meshmatch/io/part_model_io.h>

#include <meshmatch/ensemble/ensemble.h>
#include <meshmatch/ensemble/part_ensemble.h>
#include <meshmatch/ensemble/part_synthesis.h>
#include <meshmatch/ensemble/surface_projection.h>
#include <meshmatch/mesh/part_segmentation.h>
#include <meshmatch/util/error.h>

#include "part_shapes.h"

using namespace meshmatch;
using namespace meshmatch::test;

namespace {

struct Collection {
  std::vector<PartShape> shapes;
  std::vector<Mesh> meshes;
  std::vector<std::vector<int>> labels;
};

Collection collection(int n, unsigned seed) {
  Collection c;
  c.shapes = part_collection(n, seed);
  for (const PartShape& s : c.shapes) {
    c.meshes.push_back(s.mesh);
    c.labels.push_back(s.labels);
  }
  return c;
}

PartEnsembleOptions options_for(const Collection& c, double slide) {
  PartEnsembleOptions o;
  o.initial_map = [&c, slide](int a, int b) {
    return part_map(c.shapes[static_cast<std::size_t>(a)], c.shapes[static_cast<std::size_t>(b)], slide);
  };
  o.model.specificity_samples = 50;
  return o;
}

// Open edges (used by one face) of an assembly, and the largest distance from the open-edge
// vertices of part `part` to the open edges of the other parts (0 without open edges).
double max_seam_gap(const SynthesisResult& R, int part = -1) {
  std::map<std::pair<int, int>, std::pair<int, int>> count;  // edge → (faces, part of the last)
  for (Eigen::Index f = 0; f < R.mesh.F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = R.mesh.F(f, k), b = R.mesh.F(f, (k + 1) % 3);
      auto& c = count[{std::min(a, b), std::max(a, b)}];
      ++c.first;
      c.second = R.face_part[static_cast<std::size_t>(f)];
    }
  std::vector<std::pair<std::pair<int, int>, int>> open;
  for (const auto& kv : count)
    if (kv.second.first == 1) open.push_back({kv.first, kv.second.second});
  double gap = 0;
  for (const auto& e : open) {
    if (part >= 0 && e.second != part) continue;
    for (int v : {e.first.first, e.first.second}) {
      double best = 1e300;
      for (const auto& g : open) {
        if (g.second == e.second) continue;
        const Eigen::Vector3d a = R.mesh.V.row(g.first.first).transpose(), b = R.mesh.V.row(g.first.second).transpose();
        const Eigen::Vector3d x = R.mesh.V.row(v).transpose();
        const double l2 = (b - a).squaredNorm();
        const double t = l2 > 0 ? std::clamp((x - a).dot(b - a) / l2, 0.0, 1.0) : 0.0;
        best = std::min(best, (a + t * (b - a) - x).norm());
      }
      gap = std::max(gap, best);
    }
  }
  return gap;
}

// Mean distance between docked boundary vertices and their partner points, over all docks and
// the shapes where they are observed (unit-area units).
double mean_dock_gap(const PartEnsemble& E, const std::vector<Mesh>& meshes) {
  const std::vector<Mesh> unit = unit_area_inputs(meshes);
  double gap = 0;
  long count = 0;
  for (const PartDock& d : E.docks) {
    const PartTypeModel& A = E.types[static_cast<std::size_t>(d.type_a)];
    const PartTypeModel& B = E.types[static_cast<std::size_t>(d.type_b)];
    for (int i : d.shapes) {
      const int ka = static_cast<int>(std::find(A.shapes.begin(), A.shapes.end(), i) - A.shapes.begin());
      const int kb = static_cast<int>(std::find(B.shapes.begin(), B.shapes.end(), i) - B.shapes.begin());
      const Eigen::MatrixXd XA = part_positions(E, unit, d.type_a, ka), XB = part_positions(E, unit, d.type_b, kb);
      const auto& la = A.sites[static_cast<std::size_t>(d.site_a)].vertices;
      const auto& lb = B.sites[static_cast<std::size_t>(d.site_b)].vertices;
      for (std::size_t k = 0; k < la.size(); ++k) {
        const double t = d.a_on_b[k];
        const std::size_t k0 = static_cast<std::size_t>(std::floor(t)) % lb.size();
        const double f = t - std::floor(t);
        const Eigen::RowVector3d p = (1 - f) * XB.row(lb[k0]) + f * XB.row(lb[(k0 + 1) % lb.size()]);
        gap += (XA.row(la[k]) - p).norm();
        ++count;
      }
    }
  }
  return count ? gap / static_cast<double>(count) : 0.0;
}

// The faces of type `type` (a hemispherical cap) against the sphere through their rim (centre:
// the rim's centroid, radius: its mean distance): the mean relative radial deviation.
double cap_error(const SynthesisResult& R, int type) {
  std::map<std::pair<int, int>, int> count;
  std::set<int> verts;
  for (Eigen::Index f = 0; f < R.mesh.F.rows(); ++f) {
    if (R.face_type[static_cast<std::size_t>(f)] != type) continue;
    for (int k = 0; k < 3; ++k) {
      const int a = R.mesh.F(f, k), b = R.mesh.F(f, (k + 1) % 3);
      ++count[{std::min(a, b), std::max(a, b)}];
      verts.insert(a);
    }
  }
  std::set<int> rim;
  for (const auto& kv : count)
    if (kv.second == 1) rim.insert(kv.first.first), rim.insert(kv.first.second);
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (int v : rim) c += R.mesh.V.row(v).transpose();
  c /= static_cast<double>(std::max<std::size_t>(rim.size(), 1));
  double r = 0;
  for (int v : rim) r += (R.mesh.V.row(v).transpose() - c).norm();
  r /= static_cast<double>(std::max<std::size_t>(rim.size(), 1));
  double e = 0;
  int n = 0;
  for (int v : verts)
    if (!rim.count(v)) e += std::abs((R.mesh.V.row(v).transpose() - c).norm() - r), ++n;
  return n ? e / n / r : 0.0;
}

}  // namespace

TEST_CASE("decompose_parts: pieces, loops, Euler characteristic, cleaning, typed errors", "[parts]") {
  const PartShape s = part_shape(PartParams{}, 20, 5, 0.1);
  const PartDecomposition D = decompose_parts(s.mesh, s.labels);
  REQUIRE(D.parts.size() == 3);
  REQUIRE(D.part_of_type == std::vector<int>{0, 1, 2});
  CHECK(D.parts[0].loops.size() == 2);  // the body: a tube
  CHECK(D.parts[0].euler == 0);
  CHECK(D.parts[1].loops.size() == 1);  // the arm: a disc
  CHECK(D.parts[1].euler == 1);
  CHECK(D.parts[2].euler == 1);
  for (const auto& l : D.parts[0].loops) CHECK(l.size() == 20);
  std::multiset<int> across(D.parts[0].loop_neighbour.begin(), D.parts[0].loop_neighbour.end());
  CHECK(across == std::multiset<int>{1, 2});
  CHECK(D.relabeled_faces == 0);
  // an island of one face is cleaned away
  std::vector<int> lab = s.labels;
  lab[static_cast<std::size_t>(D.parts[0].faces[10])] = 1;
  const PartDecomposition C = decompose_parts(s.mesh, lab);
  CHECK(C.relabeled_faces == 1);
  CHECK(C.labels == s.labels);
  // a type in two large pieces is refused
  lab = s.labels;
  for (int f : D.parts[2].faces) lab[static_cast<std::size_t>(f)] = 1;
  try {
    decompose_parts(s.mesh, lab);
    FAIL("two pieces of one type were accepted");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::Usage);
  }
  CHECK_THROWS_AS(decompose_parts(s.mesh, std::vector<int>(3, 0)), Error);
  CHECK_THROWS_AS(parse_part_labels("0\n1\nx\n", 3), Error);
  CHECK(parse_part_labels("# labels\n0\n\n1\n2\n", 3) == std::vector<int>{0, 1, 2});
  CHECK_THROWS_AS(parse_part_labels("0\n1\n", 3), Error);
}

TEST_CASE("part ensemble: per-type optimization recovers the known modes; docking rules", "[parts]") {
  const Collection c = collection(8, 5);
  const PartEnsembleOptions o = options_for(c, 0.7);
  const PartEnsemble E = build_part_ensemble(c.meshes, c.labels, o);
  REQUIRE(E.types.size() == 4);
  CHECK(E.types[0].shapes.size() == 8);
  CHECK(E.types[2].shapes == std::vector<int>{0, 1, 2, 3});
  CHECK(E.types[3].shapes == std::vector<int>{4, 5, 6, 7});
  CHECK(E.types[3].source == 4);
  // true modes: body 2 (rb, Lb), arm 2 (rb, La), leg 2 (rb, Ll), cap 1 (rb)
  const int truth[4] = {2, 2, 2, 1};
  for (int t = 0; t < 4; ++t) {
    const double before = E.types[static_cast<std::size_t>(t)].initial.compactness[static_cast<std::size_t>(truth[t] - 1)];
    const double after = E.types[static_cast<std::size_t>(t)].model.compactness[static_cast<std::size_t>(truth[t] - 1)];
    INFO("type " << t << ": compactness(" << truth[t] << ") " << before << " → " << after);
    CHECK(after >= 0.99);
    CHECK(1 - after <= 0.2 * (1 - before));  // the unexplained variance falls at least fivefold
  }
  // docks: body top ↔ arm, body bottom ↔ leg and ↔ cap (the same body site)
  REQUIRE(E.docks.size() == 3);
  std::set<int> bottom_sites;
  for (const PartDock& d : E.docks) {
    CHECK(d.type_a == 0);
    if (d.type_b == 1) CHECK(d.shapes.size() == 8);
    else bottom_sites.insert(d.site_a);
    CHECK(d.a_on_b.size() == E.types[0].sites[static_cast<std::size_t>(d.site_a)].vertices.size());
  }
  CHECK(bottom_sites.size() == 1);
  // maps through the types' urshapes: input 0 (leg) → input 4 (cap): leg vertices have none
  int none = 0;
  for (int v : E.maps[4]) none += v < 0;
  CHECK(none > 0);
  int unmapped = 0;
  for (int v : E.maps[1]) unmapped += v < 0;
  CHECK(unmapped == 0);
  // the boundary consistency: docked boundaries meet closer than without it
  {
    PartEnsembleOptions o0 = o;
    o0.consistency_weight = 0;
    const PartEnsemble E0 = build_part_ensemble(c.meshes, c.labels, o0);
    const double g1 = mean_dock_gap(E, c.meshes), g0 = mean_dock_gap(E0, c.meshes);
    INFO("mean seam gap with / without the consistency: " << g1 << " / " << g0);
    CHECK(g1 < 0.9 * g0);
  }
  // the optimized segmentation agrees with the true one on almost every face
  for (int i = 0; i < 8; ++i) {
    int same = 0;
    for (std::size_t f = 0; f < c.labels[static_cast<std::size_t>(i)].size(); ++f) same += E.labels[static_cast<std::size_t>(i)][f] == c.labels[static_cast<std::size_t>(i)][f];
    CHECK(same >= 0.95 * static_cast<double>(c.labels[static_cast<std::size_t>(i)].size()));
  }
}

TEST_CASE("part synthesis: a held-out instance is reproduced; seams are C0; swaps and forbidden layouts", "[parts]") {
  // model of 7 shapes (exact correspondences); input 7 of a larger draw held out
  Collection all = collection(9, 21);
  Collection c;
  const int held = 1;  // a leg shape
  for (int i = 0; i < 9; ++i)
    if (i != held) {
      c.shapes.push_back(all.shapes[static_cast<std::size_t>(i)]);
      c.meshes.push_back(all.meshes[static_cast<std::size_t>(i)]);
      c.labels.push_back(all.labels[static_cast<std::size_t>(i)]);
    }
  PartEnsembleOptions o = options_for(c, 0.0);
  o.optimize = false;
  const PartEnsemble E = build_part_ensemble(c.meshes, c.labels, o);
  const PartShapeSpace S = part_shape_space(E);
  // the held-out shape's coefficients per type from its true correspondences
  const PartShape& H = all.shapes[static_cast<std::size_t>(held)];
  const double sH = std::sqrt(surface_area(H.mesh));
  Assembly A = input_assembly(S, 0);  // input 0 has the held-out's layout (leg)
  REQUIRE(A.parts.size() == 3);
  std::vector<Eigen::MatrixXd> truth(A.parts.size());
  for (std::size_t k = 0; k < A.parts.size(); ++k) {
    const PartTypeModel& T = E.types[static_cast<std::size_t>(A.parts[k].type)];
    const std::vector<SurfacePoint> pts = part_map(c.shapes[static_cast<std::size_t>(T.source)], H, 0.0);
    Mesh unitH = H.mesh;
    unitH.V /= sH;
    const SurfaceProjector P(unitH);
    Eigen::MatrixXd X(static_cast<Eigen::Index>(T.urshape_vertices.size()), 3);
    for (std::size_t u = 0; u < T.urshape_vertices.size(); ++u) X.row(static_cast<Eigen::Index>(u)) = P.position(pts[static_cast<std::size_t>(T.urshape_vertices[u])]).transpose();
    truth[k] = X;
    const Eigen::VectorXd lam = model_coefficients(T.model, X);
    A.parts[k].params.assign(lam.data(), lam.data() + lam.size());
  }
  const SynthesisResult R = synthesize_assembly(S, A);
  CHECK(R.t_junctions == 0);
  CHECK(R.welded > 0);
  CHECK(max_seam_gap(R) == 0.0);  // welded: a closed surface (no open edge)
  // compare with the held-out (rigidly aligned, vertex to vertex through the parts)
  Eigen::MatrixXd Ysyn(0, 3), Ytrue(0, 3);
  {
    std::vector<Eigen::RowVector3d> a, b;
    // vertex k of part p: the output vertex of its first face corner
    int fi = 0;
    for (std::size_t p = 0; p < A.parts.size(); ++p) {
      const Mesh& U = S.types[static_cast<std::size_t>(A.parts[p].type)].mean;
      std::vector<int> out(static_cast<std::size_t>(U.V.rows()), -1);
      for (Eigen::Index f = 0; f < U.F.rows(); ++f, ++fi)
        for (int k = 0; k < 3; ++k) out[static_cast<std::size_t>(U.F(f, k))] = R.mesh.F(fi, k);
      for (Eigen::Index u = 0; u < U.V.rows(); ++u) {
        a.push_back(R.mesh.V.row(out[static_cast<std::size_t>(u)]) / S.scale);
        b.push_back(truth[p].row(u));
      }
    }
    Ysyn.resize(static_cast<Eigen::Index>(a.size()), 3);
    Ytrue.resize(static_cast<Eigen::Index>(a.size()), 3);
    for (std::size_t k = 0; k < a.size(); ++k) Ysyn.row(static_cast<Eigen::Index>(k)) = a[k], Ytrue.row(static_cast<Eigen::Index>(k)) = b[k];
  }
  const Eigen::VectorXd w = Eigen::VectorXd::Constant(Ysyn.rows(), 1.0 / static_cast<double>(Ysyn.rows()));
  Eigen::Matrix3d Rt;
  Eigen::Vector3d tt;
  weighted_rigid_fit(Ysyn, Ytrue, w, Rt, tt);
  const Eigen::MatrixXd Yal = (Ysyn * Rt.transpose()).rowwise() + tt.transpose();
  const double err = (Yal - Ytrue).rowwise().norm().mean();
  // against the mean assembly's error (what synthesis with λ = 0 gives)
  Assembly A0 = A;
  for (auto& p : A0.parts) p.params.clear();
  const SynthesisResult R0 = synthesize_assembly(S, A0);
  Eigen::MatrixXd Y0 = Ysyn;
  {
    int fi = 0, row = 0;
    for (std::size_t p = 0; p < A0.parts.size(); ++p) {
      const Mesh& U = S.types[static_cast<std::size_t>(A0.parts[p].type)].mean;
      std::vector<int> out(static_cast<std::size_t>(U.V.rows()), -1);
      for (Eigen::Index f = 0; f < U.F.rows(); ++f, ++fi)
        for (int k = 0; k < 3; ++k) out[static_cast<std::size_t>(U.F(f, k))] = R0.mesh.F(fi, k);
      for (Eigen::Index u = 0; u < U.V.rows(); ++u) Y0.row(row++) = R0.mesh.V.row(out[static_cast<std::size_t>(u)]) / S.scale;
    }
  }
  weighted_rigid_fit(Y0, Ytrue, w, Rt, tt);
  const double err0 = (((Y0 * Rt.transpose()).rowwise() + tt.transpose()) - Ytrue).rowwise().norm().mean();
  INFO("held-out reproduction: mean vertex error " << err << " (the mean assembly: " << err0 << "), unit-area units");
  CHECK(err < 0.1 * err0);
  CHECK(err < 5e-3);

  // swap: input 0's leg replaced by the cap at the same body site
  Assembly B = input_assembly(S, 0);
  int cap_site = -1, body_bottom = -1;
  for (const PartDock& d : S.docks)
    if (d.type_b == 3) cap_site = d.site_b, body_bottom = d.site_a;
  REQUIRE(cap_site >= 0);
  for (std::size_t k = 0; k < B.parts.size(); ++k)
    if (B.parts[k].type == 2) B.parts[k] = {3, {}};
  for (AssemblyDock& d : B.docks)
    if (B.parts[static_cast<std::size_t>(d.part_b)].type == 3) d.site_b = cap_site, d.site_a = body_bottom;
  const SynthesisResult RS = synthesize_assembly(S, B);
  CHECK(RS.t_junctions > 0);  // the cap comes from another input: its loop lies on the body's
  int cap_part = -1;
  for (std::size_t k = 0; k < B.parts.size(); ++k)
    if (B.parts[k].type == 3) cap_part = static_cast<int>(k);
  CHECK(max_seam_gap(RS, cap_part) < 1e-9);
  // the pair geometry (Fig. 4.6b, c): the swapped cap follows the body's radius at the seam. The
  // ideal cap is the hemisphere on the body's bottom loop; with the blending the cap is closer.
  CHECK(RS.blended_docks == 2);
  SynthesisOptions plain;
  plain.blend = false;
  const SynthesisResult RP = synthesize_assembly(S, B, plain);
  CHECK(RP.blended_docks == 0);
  const double cb = cap_error(RS, 3), cp = cap_error(RP, 3);
  INFO("swapped cap against the ideal hemisphere (relative): blended " << cb << ", not blended " << cp);
  CHECK(cb < 0.6 * cp);
  CHECK(RS.mesh.V.allFinite());
  // forbidden: the arm's site on the leg's
  Assembly F;
  F.parts = {{1, {}}, {2, {}}};
  F.docks = {{0, 0, 1, 0}};
  try {
    synthesize_assembly(S, F);
    FAIL("a dock never observed was accepted");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::Usage);
  }
  // deterministic, and the same through the model's JSON (pair geometry included)
  const SynthesisResult R2 = synthesize_assembly(S, A);
  CHECK(R2.mesh.V == R.mesh.V);
  const PartShapeSpace SJ = part_space_from_json(part_space_to_json(S));
  const SynthesisResult RJ = synthesize_assembly(SJ, B);
  CHECK(RJ.blended_docks == RS.blended_docks);
  CHECK((RJ.mesh.V - RS.mesh.V).cwiseAbs().maxCoeff() < 1e-9);
}

// Measured (part_ensemble.h, PartEnsembleOptions): with E_B released in the second half the
// misplaced boundaries move part of the way back (0.921 → 0.938 of the faces right); kept, they
// stay where painted (0.924).
TEST_CASE("part ensemble: misplaced part boundaries move toward the true ones", "[parts]") {
  Collection c = collection(8, 9);
  // on every other shape the body/arm boundary is painted a quarter arm too far
  auto faces_true = c.labels;
  for (int i = 1; i < 8; i += 2) {
    const PartShape& s = c.shapes[static_cast<std::size_t>(i)];
    std::vector<int>& lab = c.labels[static_cast<std::size_t>(i)];
    for (Eigen::Index f = 0; f < s.mesh.F.rows(); ++f) {
      if (lab[static_cast<std::size_t>(f)] != 1) continue;
      double z = 0;
      for (int k = 0; k < 3; ++k) z += s.mesh.V(s.mesh.F(f, k), 2) / 3;
      if (z < s.p.Lb + 0.25 * s.p.La) lab[static_cast<std::size_t>(f)] = 0;
    }
  }
  auto agreement = [&](const std::vector<std::vector<int>>& L) {
    long same = 0, all = 0;
    for (int i = 1; i < 8; i += 2)
      for (std::size_t f = 0; f < L[static_cast<std::size_t>(i)].size(); ++f, ++all) same += L[static_cast<std::size_t>(i)][f] == faces_true[static_cast<std::size_t>(i)][f];
    return static_cast<double>(same) / static_cast<double>(all);
  };
  const PartEnsembleOptions o = options_for(c, 0.3);
  const PartEnsemble E = build_part_ensemble(c.meshes, c.labels, o);
  const double a_in = agreement(E.labels_initial), a1 = agreement(E.labels);
  INFO("faces with the true label on the misplaced shapes: input " << a_in << ", optimized " << a1);
  CHECK(a1 > a_in + 0.01);
  // kept boundaries: no worse, and less moved
  PartEnsembleOptions ok = o;
  ok.release_boundaries = false;
  const PartEnsemble K = build_part_ensemble(c.meshes, c.labels, ok);
  const double a0 = agreement(K.labels);
  INFO("with E_B kept: " << a0);
  CHECK(a0 >= a_in);
  CHECK(a1 > a0);
  // the painted labels themselves are kept as the input's
  CHECK(E.labels_initial[1] == c.labels[1]);
}

TEST_CASE("part ensemble: landmark pairs pull the correspondences to the truth; bad lists are typed errors", "[parts]") {
  const Collection c = collection(6, 13);
  // three landmarks per part type at t = 0.5 of that part (−1 where the shape lacks it)
  std::vector<std::vector<int>> marks;
  for (const PartShape& s : c.shapes) {
    std::vector<int> m;
    for (int type = 0; type < 4; ++type)
     for (double th : {0.3, 2.4, 4.5}) {
      const bool has = type < 2 || (type == 2) == s.p.leg;
      if (!has) {
        m.push_back(-1);
        continue;
      }
      const Eigen::Vector3d x = part_point(s.p, type, th, 0.5);
      Eigen::Index best = 0;
      (s.mesh.V.rowwise() - x.transpose()).rowwise().squaredNorm().minCoeff(&best);
      m.push_back(static_cast<int>(best));
    }
    marks.push_back(m);
  }
  // the body's mean angular error against the truth (every shape's points vs the source's part coordinates)
  auto body_error = [&](const PartEnsemble& E) {
    const PartTypeModel& T = E.types[0];
    const std::vector<Mesh> unit = unit_area_inputs(c.meshes);
    double err = 0;
    long n = 0;
    for (std::size_t k = 1; k < T.shapes.size(); ++k) {
      const Eigen::MatrixXd X = part_positions(E, unit, 0, static_cast<int>(k));
      for (std::size_t u = 0; u < T.urshape_vertices.size(); ++u) {
        int type = 0;
        double th = 0, t = 0;
        part_coordinates(c.shapes[static_cast<std::size_t>(T.source)], T.urshape_vertices[u], type, th, t);
        if (t < 0.1 || t > 0.9) continue;  // away from the seams (the rings there are shared)
        const double got = std::atan2(X(static_cast<Eigen::Index>(u), 1), X(static_cast<Eigen::Index>(u), 0));
        err += std::abs(std::remainder(got - th, 2 * kPartPi));
        ++n;
      }
    }
    return err / static_cast<double>(std::max(n, 1L));
  };
  PartEnsembleOptions o = options_for(c, 1.2);
  const PartEnsemble E0 = build_part_ensemble(c.meshes, c.labels, o);
  o.landmarks = marks;
  const PartEnsemble E1 = build_part_ensemble(c.meshes, c.labels, o);
  const double e0 = body_error(E0), e1 = body_error(E1);
  INFO("body angular error: without landmarks " << e0 << " rad, with " << e1);
  CHECK(e1 < 0.3 * e0);
  // typed errors
  PartEnsembleOptions bad = options_for(c, 0.0);
  bad.optimize = false;
  bad.landmarks = marks;
  bad.landmarks[2].pop_back();
  CHECK_THROWS_AS(build_part_ensemble(c.meshes, c.labels, bad), Error);
  bad.landmarks = marks;
  bad.landmarks[1][0] = static_cast<int>(c.meshes[1].V.rows());
  CHECK_THROWS_AS(build_part_ensemble(c.meshes, c.labels, bad), Error);
  bad.landmarks = {marks[0]};
  CHECK_THROWS_AS(build_part_ensemble(c.meshes, c.labels, bad), Error);
  // the ring's options
  bad = options_for(c, 0.0);
  bad.optimize = false;
  bad.sync_neighbours = -1;
  CHECK_THROWS_AS(build_part_ensemble(c.meshes, c.labels, bad), Error);
  bad.sync_neighbours = 4;
  bad.ring_max_vertices = -5;
  CHECK_THROWS_AS(build_part_ensemble(c.meshes, c.labels, bad), Error);
}
