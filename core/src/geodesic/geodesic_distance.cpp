#include <meshmatch/geodesic/geodesic_distance.h>

#include <meshmatch/util/error.h>
#include <meshmatch/util/parallel.h>

namespace meshmatch {

FieldMethod field_method_from_name(const std::string& name) {
  if (name == "heat") return FieldMethod::Heat;
  if (name == "exact") return FieldMethod::Exact;
  throw Error(ErrorKind::Usage, "field method must be 'heat' or 'exact', got '" + name + "'");
}

GeodesicFieldSolver::GeodesicFieldSolver(const Mesh& mesh, GeodesicFieldOptions options) : mesh_(mesh), options_(options) {
  if (options.method == FieldMethod::Heat) heat_ = std::make_unique<HeatGeodesicSolver>(mesh, options.heat);
  else exact_ = std::make_unique<ExactGeodesicSolver>(mesh, options.exact);
}

GeodesicFieldSolver::~GeodesicFieldSolver() = default;

int GeodesicFieldSolver::num_vertices() const { return static_cast<int>(mesh_.V.rows()); }

Eigen::VectorXd GeodesicFieldSolver::field(const std::vector<int>& sources) const {
  return heat_ ? heat_->distances(sources) : exact_->distances(sources);
}

Eigen::MatrixXd GeodesicFieldSolver::fields(const std::vector<int>& sources) const {
  Eigen::MatrixXd out(mesh_.V.rows(), static_cast<Eigen::Index>(sources.size()));
  parallel_for(static_cast<int>(sources.size()), options_.threads,
               [&](int i) { out.col(i) = field({sources[static_cast<std::size_t>(i)]}); });
  return out;
}

}  // namespace meshmatch
