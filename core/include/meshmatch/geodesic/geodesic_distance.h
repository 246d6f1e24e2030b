// meshmatch — geodesic distance fields by either method, one or many sources at a time.
#pragma once

#include <Eigen/Core>
#include <memory>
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

 private:
  const Mesh& mesh_;
  GeodesicFieldOptions options_;
  std::unique_ptr<HeatGeodesicSolver> heat_;
  std::unique_ptr<ExactGeodesicSolver> exact_;
};

}  // namespace meshmatch
