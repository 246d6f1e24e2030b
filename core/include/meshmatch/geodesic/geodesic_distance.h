// meshmatch — geodesic distance fields by either method, one or many sources at a time.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <memory>
#include <mutex>
#include <unordered_map>
#include <vector>

#include <meshmatch/geodesic/exact_geodesic.h>
#include <meshmatch/geodesic/heat_geodesic.h>
#include <meshmatch/mesh/mesh.h>

namespace meshmatch {

enum class FieldMethod {
  Heat,   // heat method (chapter 3 used it for landmark fields [CWW13]); ~1–2 % mean error
  Exact,  // exact polyhedral geodesics (window propagation)
};

// "heat" | "exact"; throws Error(Usage) on anything else.
FieldMethod field_method_from_name(const std::string& name);

struct GeodesicFieldOptions {
  FieldMethod method = FieldMethod::Heat;
  HeatGeodesicOptions heat;
  ExactGeodesicOptions exact;
  int threads = 0;  // for batches; 0 = hardware concurrency
  // Single-source fields kept by their source vertex, up to this many bytes (0: none), and
  // returned for the same source again instead of recomputed (both methods are deterministic:
  // the same values). The matcher turns it on (MatchOptions::field_memo_bytes): its landmark,
  // feature and trilateration fields often share sources, across the two feature-set runs too.
  std::size_t memo_bytes = 0;
};

// Single-source fields shared by several solvers over the same mesh, e.g. the matches of an
// ensemble from one hub shape (matcher.h PreparedShape): each field is computed by whichever
// solver asks first and then read by the others (two asking at once may both compute it: the
// same values). Thread-safe; up to max_bytes of fields.
class SharedFieldStore {
 public:
  explicit SharedFieldStore(std::size_t max_bytes) : max_bytes_(max_bytes) {}
  bool find(int source, Eigen::VectorXd& out) const;
  void insert(int source, const Eigen::VectorXd& field);
  int hits() const;

 private:
  mutable std::mutex mutex_;
  std::unordered_map<int, Eigen::VectorXd> fields_;
  std::size_t max_bytes_, used_ = 0;
  mutable int hits_ = 0;
};

// Factorizes / precomputes once per mesh; fields are then computed per source, in parallel
// for batches.
class GeodesicFieldSolver {
 public:
  GeodesicFieldSolver(const Mesh& mesh, GeodesicFieldOptions options = {});
  ~GeodesicFieldSolver();
  // Distances from the nearest of `sources` to every vertex (+inf where unreachable).
  Eigen::VectorXd field(const std::vector<int>& sources) const;
  // One field per source, as the columns of an #V × sources.size() matrix (parallel).
  Eigen::MatrixXd fields(const std::vector<int>& sources) const;
  const GeodesicFieldOptions& options() const { return options_; }
  int num_vertices() const;
  // The heat solver (its operator: heat()->laplacian()), or nullptr for exact fields.
  const HeatGeodesicSolver* heat() const { return heat_.get(); }
  // The memo (GeodesicFieldOptions::memo_bytes): fields returned from it, its bytes, and
  // dropping it (the matcher does after the runs that share it, before its refine stage).
  int memo_hits() const;
  std::size_t memo_bytes_used() const;
  void clear_memo() const;
  // Whether fields computed from now on are kept (lookups always are); on by default. The
  // matcher keeps only its first run's feature and trilateration fields, which the second run
  // asks for again (its landmark fields are not asked for twice often enough to pay for it).
  void set_memo_recording(bool on) const;
  // Single-source fields are also looked up in (after the memo) and added to `store`, shared
  // with other solvers over an identical mesh and options (nullptr: none). The memo and its
  // hits are the same as without it. Set before computing fields.
  void set_shared_store(std::shared_ptr<SharedFieldStore> store) { shared_ = std::move(store); }

 private:
  const Mesh& mesh_;
  GeodesicFieldOptions options_;
  std::unique_ptr<HeatGeodesicSolver> heat_;
  std::unique_ptr<ExactGeodesicSolver> exact_;
  mutable std::mutex memo_mutex_;
  mutable std::unordered_map<int, Eigen::VectorXd> memo_;
  mutable std::size_t memo_used_ = 0;
  mutable int memo_hits_ = 0;
  mutable bool memo_recording_ = true;
  std::shared_ptr<SharedFieldStore> shared_;
};

}  // namespace meshmatch
