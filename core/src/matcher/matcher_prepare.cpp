// meshmatch — the matcher's prepare stage (unit-area copies, landmark bounds, spectra), per shape.
#include <meshmatch/matcher/matcher.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <functional>
#include <numeric>
#include <string>
#include <thread>

#include <meshmatch/mesh/face_orientation.h>
#include <meshmatch/mesh/mesh_components.h>
#include <meshmatch/mesh/mesh_report.h>
#include <meshmatch/mesh/mesh_simplify.h>
#include <meshmatch/mesh/point_cloud_mesh.h>
#include <meshmatch/mesh/weld.h>
#include <meshmatch/maps/map_orientation.h>
#include <meshmatch/operators/mean_curvature.h>
#include <meshmatch/util/error.h>
#include <meshmatch/util/parallel.h>

#include "matcher_internal.h"

namespace meshmatch {

using detail::run_both_shapes;
using detail::since;

namespace {
// The prepare stage, per shape, in two steps (stage_prepare runs them for both shapes, on two
// threads where allowed).
//
// 1. The surface to match (s.unit, in the input's units) and how it relates to the input: a
//    point cloud meshed over its points; the largest component (pieces that only touch at
//    coincident vertices welded first); one winding; coordinates scaled if the area over- or
//    underflows; a simplified copy above max_vertices (simplify_progress: its progress in
//    [0, 1], false cancels). Returns the surface's area. name: "source" | "target" (messages).
double prepare_surface(Matcher::Shape& s, const Mesh& m, const char* name, const MatchOptions& o,
                       const std::function<bool(double)>& simplify_progress) {
  if (m.F.rows() == 0) {  // a point cloud: meshed over its points (same vertices, same order)
    try {
      PointCloudMeshResult pm = point_cloud_mesh(m.V, m.N, o.point_cloud);
      s.unit = std::move(pm.mesh);
    } catch (const Error& e) {
      throw Error(e.kind(), std::string("the ") + name + " point cloud: " + e.what());
    }
    s.point_cloud_faces = static_cast<int>(s.unit.F.rows());
  } else {
    s.unit = m;
  }
  if (o.largest_component) {
    s.part = largest_component(s.unit);
    if (s.part.components > 1) {
      // Pieces that only touch at coincident vertices (a triangle soup: OFF and PLY files are
      // read as stored, core/include/meshmatch/io/mesh_io.h) are one surface: weld them (core/include/meshmatch/mesh/weld.h) when that
      // joins components, and compose input → welded → component vertex ids.
      WeldResult w = weld_vertices(s.unit);
      if (w.merged > 0) {
        LargestComponentResult joined = largest_component(w.mesh);
        if (joined.components < s.part.components) {
          std::vector<int> first(static_cast<std::size_t>(w.mesh.V.rows()), -1);  // welded → its first input vertex
          for (std::size_t i = 0; i < w.old_to_new.size(); ++i)
            if (first[static_cast<std::size_t>(w.old_to_new[i])] < 0) first[static_cast<std::size_t>(w.old_to_new[i])] = static_cast<int>(i);
          for (int& k : joined.to_input) k = first[static_cast<std::size_t>(k)];
          std::vector<int> from(w.old_to_new.size());
          for (std::size_t i = 0; i < from.size(); ++i) from[i] = joined.from_input[static_cast<std::size_t>(w.old_to_new[i])];
          joined.from_input = std::move(from);
          if (joined.whole) joined.mesh = std::move(w.mesh);
          joined.whole = false;  // vertex ids differ from the input's
          s.welded = w.merged;
          s.part = std::move(joined);
        }
      }
    }
    if (!s.part.whole) s.unit = std::move(s.part.mesh);
    s.part.mesh = Mesh{};
  } else {
    s.part = LargestComponentResult{};
    s.part.to_input.resize(static_cast<std::size_t>(s.unit.V.rows()));
    std::iota(s.part.to_input.begin(), s.part.to_input.end(), 0);
    s.part.from_input = s.part.to_input;
  }
  // Normals (mean curvature, the orientation functions and test) need one winding across
  // the surface: faces wound against their neighbours are turned (core/include/meshmatch/mesh/face_orientation.h).
  // Not a point cloud's mesh: point_cloud_mesh winds each triangle by the points' normals,
  // and propagating across its few non-manifold folds would turn whole patches inward.
  if (s.point_cloud_faces == 0) {
    FaceOrientationResult fo = orient_faces(s.unit);
    s.faces_reoriented = fo.flipped;
    if (fo.flipped > 0) s.unit.F = std::move(fo.faces);
  }
  double area = mesh_report(s.unit).area;
  if (!(area > 0 && std::isfinite(area))) {
    // Coordinates so large (≳1e150) or small (≲1e-150) that the area over- or underflows:
    // scale by the largest coordinate first (normal meshes never come here, so their
    // results stay bit for bit the same).
    const double m = s.unit.V.cwiseAbs().maxCoeff();
    if (m > 0 && std::isfinite(m)) {
      s.unit.V /= m;
      area = mesh_report(s.unit).area;
    }
  }
  if (!(area > 0)) throw Error(ErrorKind::InvalidMesh, std::string("the ") + name + " mesh has no area");
  if (!std::isfinite(area))
    throw Error(ErrorKind::InvalidMesh, std::string("the ") + name + " mesh's area overflows (coordinates near the double range)");
  if (o.max_vertices > 0 && s.unit.V.rows() > o.max_vertices) {
    // A large mesh is matched as a simplified copy (core/include/meshmatch/mesh/mesh_simplify.h: its vertices are a
    // subset of the component's); every other vertex follows its nearest kept vertex.
    SimplifyOptions so = o.simplify;
    so.progress = simplify_progress;
    SimplifyResult sr = simplify_mesh(s.unit, std::max(o.max_vertices, 4), so);
    if (sr.simplified) {
      s.simplified_from = static_cast<int>(s.unit.V.rows());
      s.full_to_input = s.part.to_input;
      s.full_from_input = s.part.from_input;
      s.full_to_unit = sr.from_input;
      for (int& k : sr.to_input) k = s.part.to_input[static_cast<std::size_t>(k)];
      for (int& k : s.part.from_input) {
        k = sr.from_input[static_cast<std::size_t>(k)];
        if (k < 0)  // only without largest_component, which drops such vertices
          throw Error(ErrorKind::InvalidMesh, std::string("the ") + name + " mesh has vertices in no face (option largest_component off)");
      }
      s.part.to_input = std::move(sr.to_input);
      s.part.whole = false;
      s.unit = std::move(sr.mesh);
      area = mesh_report(s.unit).area;
    }
  }
  return area;
}

// The geodesic solver's options for shape s (its unit mesh made).
GeodesicFieldOptions field_options(const Matcher::Shape& s, const MatchOptions& o) {
  GeodesicFieldOptions go;
  go.threads = o.threads;  // (the landmark fields come one at a time: no threads)
  // (Only where the second run repeats fields and the memo costs no heap: MatchOptions.)
  go.memo_bytes = s.unit.V.rows() <= std::min(o.finalists_max_vertices, o.field_memo_max_vertices) ? o.field_memo_bytes : 0;
  go.heat.laplacian.kind = o.laplacian;
  // (Point clouds' meshes too: window propagation treats their few non-manifold edges as
  // boundary, see mesh_topology.h.)
  go.method = s.unit.V.rows() <= o.exact_landmarks_max_vertices ? FieldMethod::Exact : FieldMethod::Heat;
  return go;
}

// 2. Its intrinsic data at unit area: winding, mean curvature, the landmark fields and bounds
//    (ch. 3; landmark_progress in [0, 1], false cancels) and the spectrum (Green's embedding).
void prepare_fields(Matcher::Shape& s, const char* name, double area, const MatchOptions& o,
                    const std::function<bool(double)>& landmark_progress, Profile& profile) {
  const std::string step = std::string("prepare.") + name + ".";
  if (s.unit.V.rows() < o.eigenpairs)
    throw Error(ErrorKind::InvalidMesh, std::string("the ") + name + " mesh is too small to match: " + std::to_string(s.unit.V.rows()) +
                                            (s.part.whole ? " vertices" : " vertices on its largest component") + ", at least " +
                                            std::to_string(o.eigenpairs) + " are needed (one per eigenpair)");
  s.unit.V /= std::sqrt(area);
  ProfileTimer curvature(&profile, step + "curvature");
  s.winding = mesh_winding(s.unit);
  s.curvature = mean_curvature(s.unit);
  curvature.stop();
  const GeodesicFieldOptions go = field_options(s, o);
  s.method = go.method;
  s.geodesics = std::make_unique<GeodesicFieldSolver>(s.unit, go);
  LandmarkOptions lo;
  lo.count = std::min(o.landmarks, static_cast<int>(s.unit.V.rows()));
  lo.seed = 1;
  lo.progress = landmark_progress;
  ProfileTimer landmarks(&profile, step + "landmark_fields");
  s.geodesics->set_memo_recording(false);  // (run() records its first run's fields)
  s.bounds = std::make_unique<GeodesicBounds>(landmark_bounds(*s.geodesics, lo).bounds);
  landmarks.stop();
  ProfileTimer spectrum(&profile, step + "spectrum");
  try {
    LaplacianOptions lo_spectrum;
    lo_spectrum.kind = o.laplacian;
    s.spectrum = spectral_shape(s.unit, o.eigenpairs, {}, lo_spectrum);
  } catch (const Error& e) {
    if (e.kind() != ErrorKind::InvalidMesh) throw;
    throw Error(e.kind(), std::string("the ") + name + ": " + e.what());
  }
}
// A match's own copy of a prepared shape (PreparedShape): everything the prepare stage made
// (the bounds shared, they are immutable), and a geodesic solver of its own over the copy (its
// memo belongs to this match's runs; `fields` is the store shared by all the copies).
std::unique_ptr<Matcher::Shape> copy_prepared(const Matcher::Shape& p, const MatchOptions& o, std::shared_ptr<SharedFieldStore> fields) {
  auto s = std::make_unique<Matcher::Shape>(p);
  s->geodesics = std::make_shared<GeodesicFieldSolver>(s->unit, field_options(*s, o));
  s->geodesics->set_memo_recording(false);  // (as prepare_fields leaves it)
  s->geodesics->set_shared_store(std::move(fields));
  return s;
}
}  // namespace

PreparedShape::PreparedShape(const Mesh& mesh, const MatchOptions& options, const std::function<bool(double)>& progress)
    : mesh_(&mesh), vertices_(mesh.V.rows()), faces_(mesh.F.rows()), options_(options) {
  validate_match_options(options_);
  options_.progress = nullptr;
  auto poll = [&](double from, double to) {
    return [&progress, from, to](double f) {
      if (progress && !progress(from + (to - from) * std::min(f, 1.0))) throw Error(ErrorKind::Cancelled, "matching cancelled during prepare");
      return true;
    };
  };
  Profile profile;
  shape_ = std::make_unique<Matcher::Shape>();
  ProfileTimer surface(&profile, "prepare.source.surface");
  const double area = prepare_surface(*shape_, mesh, "source", options_, poll(0.0, 0.1));
  surface.stop();
  auto fields = [&]() { prepare_fields(*shape_, "source", area, options_, poll(shape_->simplified_from > 0 ? 0.1 : 0.0, 1.0), profile); };
  if (!options_.refine) {
    fields();
  } else {
    // The refine stage's spectrum of the unit-area shape (fields() scales shape_->unit to unit
    // area first, so it works on its own copy of it), beside the landmark fields where a second
    // thread is allowed (it reports nothing: progress and cancellation from this thread only).
    Mesh unit = shape_->unit;
    unit.V /= std::sqrt(area);
    std::atomic<bool> cancel{false};
    auto spectrum = [&]() {
      ProfileTimer t(&profile, "refine.spectra.source");
      refine_spectrum_ = detail::refine_spectrum(unit, options_, [&](double) { return !cancel.load(); });
    };
    const int limit = options_.parallel_prepare_max_vertices;
    if (detail::allowed_threads(options_.threads) >= 2 && unit.V.rows() <= limit) {
      detail::run_both_shapes(fields, spectrum, [] {}, cancel);
    } else {
      fields();
      spectrum();
    }
  }
  profile_ = profile.entries();
  const GeodesicFieldOptions go = field_options(*shape_, options_);
  if (go.memo_bytes > 0)
    fields_ = std::make_shared<SharedFieldStore>(std::min(go.memo_bytes, std::size_t{64} * static_cast<std::size_t>(shape_->unit.V.rows()) * sizeof(double)));
}

bool PreparedShape::refine_spectrum_for(const MatchOptions& o) const {
  return o.refine && options_.refine && o.refine_spectrum_tolerance == options_.refine_spectrum_tolerance &&
         o.refine_basis_factor == options_.refine_basis_factor && o.refinement.k_end == options_.refinement.k_end;
}

PreparedShape::~PreparedShape() = default;

bool PreparedShape::compatible(const Mesh& mesh, const MatchOptions& o) const {
  const MatchOptions& p = options_;
  const PointCloudMeshOptions &a = p.point_cloud, &b = o.point_cloud;
  const SimplifyOptions &c = p.simplify, &d = o.simplify;
  return &mesh == mesh_ && mesh.V.rows() == vertices_ && mesh.F.rows() == faces_ && p.largest_component == o.largest_component &&
         p.max_vertices == o.max_vertices && p.eigenpairs == o.eigenpairs && p.landmarks == o.landmarks &&
         p.exact_landmarks_max_vertices == o.exact_landmarks_max_vertices && p.laplacian == o.laplacian && a.neighbours == b.neighbours &&
         a.min_votes == b.min_votes && a.max_tilt_degrees == b.max_tilt_degrees && a.max_hole_edges == b.max_hole_edges &&
         a.max_normal_angle_degrees == b.max_normal_angle_degrees && c.boundary_weight == d.boundary_weight &&
         c.edge_length_weight == d.edge_length_weight && c.min_normal_cos == d.min_normal_cos && c.min_quality == d.min_quality;
}

void Matcher::stage_prepare() {
  const auto t0 = std::chrono::steady_clock::now();
  orientation_.reset();  // (it refers to the shapes about to be replaced)
  report(MatchStage::Prepare, 0);
  // Per shape: its progress in [0, 1] (landmark fields 0 … 0.9, spectrum 0.9 … 1) and a cancel
  // flag. The two shapes are independent; with two threads allowed (and both meshes at most
  // parallel_prepare_max_vertices) the target is prepared on a second thread. The landmark
  // fields are farthest-point samples (each field picks the next landmark), so they cannot be
  // split within a shape. Only the calling thread calls report() (the WASM build's progress
  // callback is JavaScript, callable from the worker's own thread only).
  std::atomic<double> progress[2] = {{0.0}, {0.0}};
  std::atomic<bool> cancel{false};
  const std::thread::id caller = std::this_thread::get_id();
  double reported = 0;
  auto report_both = [&]() {  // monotone, from the calling thread only
    reported = std::max(reported, 0.5 * (progress[0].load() + progress[1].load()));
    report(MatchStage::Prepare, reported);
  };
  auto make = [&](const Mesh& m, int which) {
    auto s = std::make_unique<Shape>();
    const char* name = which ? "target" : "source";
    auto poll = [&, which](double from, double to) {  // this shape's progress in [from, to]
      return [&, which, from, to](double f) {
        progress[which].store(from + (to - from) * std::min(f, 1.0));
        if (std::this_thread::get_id() == caller) report_both();  // throws Cancelled if asked to
        return !cancel.load();
      };
    };
    // the first 10 % for a simplification, then the landmark fields up to 90 %
    ProfileTimer surface(&profile_, std::string("prepare.") + name + ".surface");
    const double area = prepare_surface(*s, m, name, options_, poll(0.0, 0.1));
    surface.stop();
    prepare_fields(*s, name, area, options_, poll(s->simplified_from > 0 ? 0.1 : 0.0, 0.9), profile_);
    progress[which].store(1.0);
    return s;
  };
  const int threads = detail::allowed_threads(options_.threads);
  const int limit = options_.parallel_prepare_max_vertices;
  if (source_prepared_ || target_prepared_) {  // from PreparedShapes (checked in the constructor)
    std::unique_ptr<Shape> source, target;
    if (source_prepared_) {
      ProfileTimer copy(&profile_, "prepare.source.copy");
      source = copy_prepared(*source_prepared_->shape_, options_, source_prepared_->fields_);
      copy.stop();
      progress[0].store(1.0);
    }
    if (target_prepared_) {
      ProfileTimer copy(&profile_, "prepare.target.copy");
      target = copy_prepared(*target_prepared_->shape_, options_, target_prepared_->fields_);
      copy.stop();
      progress[1].store(1.0);
    }
    if (!source) source = make(source_, 0);
    if (!target) target = make(target_, 1);
    s_ = std::move(source);
    t_ = std::move(target);
  } else if (threads >= 2 && source_.V.rows() <= limit && target_.V.rows() <= limit) {
    std::unique_ptr<Shape> target;
    run_both_shapes([&]() { s_ = make(source_, 0); }, [&]() { target = make(target_, 1); }, report_both, cancel);
    t_ = std::move(target);
  } else {
    s_ = make(source_, 0);
    t_ = make(target_, 1);
  }
  report_both();
  result_.source_point_cloud_faces = s_->point_cloud_faces;
  result_.target_point_cloud_faces = t_->point_cloud_faces;
  result_.source_components = s_->part.components;
  result_.target_components = t_->part.components;
  result_.source_vertices_matched = static_cast<int>(s_->unit.V.rows());
  result_.target_vertices_matched = static_cast<int>(t_->unit.V.rows());
  result_.source_area_matched = s_->part.area_fraction;
  result_.target_area_matched = t_->part.area_fraction;
  result_.source_simplified_from = s_->simplified_from;
  result_.source_laplacian = s_->spectrum.laplacian;
  result_.target_laplacian = t_->spectrum.laplacian;
  result_.target_simplified_from = t_->simplified_from;
  result_.source_vertices_welded = static_cast<int>(s_->welded);
  result_.target_vertices_welded = static_cast<int>(t_->welded);
  result_.source_faces_reoriented = static_cast<int>(s_->faces_reoriented);
  result_.target_faces_reoriented = static_cast<int>(t_->faces_reoriented);
  partial_ = !s_->part.whole || !t_->part.whole;
  // Every alignment of this pair (verifications, finalists, re-runs) shares the embeddings,
  // samples and target k-d tree.
  ProfileTimer aligner(&profile_, "prepare.aligner");
  aligner_ = std::make_unique<GreenAligner>(s_->spectrum, t_->spectrum, options_.alignment);
  aligner.stop();
  // Every orientation score of this pair's maps (verifications, finalists, runs) shares the
  // meshes' normals, windings and the source's edge graph.
  orientation_ = std::make_unique<MapOrientationScorer>(s_->unit, t_->unit, options_.orientation);
  result_.seconds[0] = since(t0);
}

}  // namespace meshmatch
