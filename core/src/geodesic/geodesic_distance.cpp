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
  const bool memo = options_.memo_bytes > 0 && sources.size() == 1;
  if (memo) {
    std::lock_guard<std::mutex> lock(memo_mutex_);
    const auto it = memo_.find(sources.front());
    if (it != memo_.end()) {
      ++memo_hits_;
      return it->second;
    }
  }
  Eigen::VectorXd d;
  const bool shared = shared_ && sources.size() == 1;
  if (!shared || !shared_->find(sources.front(), d)) {
    d = heat_ ? heat_->distances(sources) : exact_->distances(sources);
    if (shared) shared_->insert(sources.front(), d);
  }
  if (memo) {
    const std::size_t b = static_cast<std::size_t>(d.size()) * sizeof(double);
    std::lock_guard<std::mutex> lock(memo_mutex_);
    if (memo_recording_ && memo_used_ + b <= options_.memo_bytes && memo_.emplace(sources.front(), d).second) memo_used_ += b;
  }
  return d;
}

bool SharedFieldStore::find(int source, Eigen::VectorXd& out) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = fields_.find(source);
  if (it == fields_.end()) return false;
  out = it->second;
  ++hits_;
  return true;
}

void SharedFieldStore::insert(int source, const Eigen::VectorXd& field) {
  const std::size_t b = static_cast<std::size_t>(field.size()) * sizeof(double);
  std::lock_guard<std::mutex> lock(mutex_);
  if (used_ + b <= max_bytes_ && fields_.emplace(source, field).second) used_ += b;
}

int SharedFieldStore::hits() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return hits_;
}

int GeodesicFieldSolver::memo_hits() const {
  std::lock_guard<std::mutex> lock(memo_mutex_);
  return memo_hits_;
}

std::size_t GeodesicFieldSolver::memo_bytes_used() const {
  std::lock_guard<std::mutex> lock(memo_mutex_);
  return memo_used_;
}

void GeodesicFieldSolver::set_memo_recording(bool on) const {
  std::lock_guard<std::mutex> lock(memo_mutex_);
  memo_recording_ = on;
}

void GeodesicFieldSolver::clear_memo() const {
  std::lock_guard<std::mutex> lock(memo_mutex_);
  memo_.clear();
  memo_used_ = 0;
}

Eigen::MatrixXd GeodesicFieldSolver::fields(const std::vector<int>& sources) const {
  Eigen::MatrixXd out(mesh_.V.rows(), static_cast<Eigen::Index>(sources.size()));
  parallel_for(static_cast<int>(sources.size()), options_.threads,
               [&](int i) { out.col(i) = field({sources[static_cast<std::size_t>(i)]}); });
  return out;
}

}  // namespace meshmatch
