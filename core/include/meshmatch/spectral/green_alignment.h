// meshmatch — dense correspondences by aligning Green's-function embeddings (thesis ch. 5,
// Algorithm 1).
//
// The alignment G(f) = B f + t maps the Green's functions of the source M onto those of the
// target N (Eq. 5.4). B ((k−1)×(k−1)), t and, with conformality, t̃ minimize least-squares
// energies of point-to-point constraints (Eq. 5.25) and functional constraints (Eq. 5.26),
// where the pullback functional map F is the affine function of B and t of Eq. 5.11. The
// initial alignment solves Eq. 5.27 (t = t̃ = 0, ε‖B‖²_F); then I iterations alternate
// bidirectional nearest-neighbour matches between S farthest-point samples of each shape
// (Eq. 5.28, biharmonic metric) with the solve of Eq. 5.29. Both shapes are normalized to
// unit area, so F and B are expressed in the unit-area eigenbases.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <memory>
#include <utility>
#include <vector>

#include <meshmatch/spectral/green_embedding.h>
#include <meshmatch/spectral/spectral_shape.h>

namespace meshmatch {

// T pulls h (a function on the target N) back onto f (a function on the source M): F h = f
// (Eq. 5.16). Both as per-vertex values.
struct FunctionalConstraint {
  Eigen::VectorXd source;  // f on M, #V_M
  Eigen::VectorXd target;  // h on N, #V_N
};

struct AlignmentOptions {
  int iterations = 20;       // I of Algorithm 1
  int samples = 200;         // S farthest-point samples per shape (biharmonic metric)
  double alpha = 0.0;        // conformality weight α ∈ [0, 1]
  double epsilon = 1e-6;     // regularizer ε‖B‖²_F of the initial solve (Eq. 5.27)
  EmbeddingKind embedding = EmbeddingKind::Green;
  std::uint64_t seed = 0;    // first farthest-point sample
  // Eq. 5.28 matches each sample of one shape to its nearest point among ALL points of the
  // other (true) or only among the other shape's samples (false, Algorithm 1 as printed).
  // Matching to all points removes the error floor of two unrelated sample sets (half the
  // sample spacing) at the cost of two k-d tree queries per sample.
  bool match_to_all = true;
  // Which dense maps the result carries (Algorithm 1, line 7): both (default), only
  // source_to_target, or none (B, t and the energies only; GreenAligner::images maps chosen
  // vertices). Each is one nearest-neighbour query per vertex of one shape.
  enum class Maps { Both, SourceToTarget, None };
  Maps maps = Maps::Both;
  // Threads for the dense maps' queries (0 = default_threads()). 1 by default: callers that
  // run several alignments in parallel must not nest thread pools (the WASM build's pool is
  // fixed).
  int threads = 1;
  // With α = 0 the normal equations of Eq. 5.27/5.29 are Kronecker-structured (every output
  // row of [B t] sees the same Gram matrix of the point pairs, every column the same one of the
  // functional constraints, scaled): true solves them as k − 1 small systems after one
  // (k−1)×(k−1) eigen-decomposition, instead of factoring the ((k−1)² + k−1)-square system
  // (380 × 380 at k = 20, ~330 times per match). The same solution up to rounding (≈1e-15
  // relative); false: the dense Cholesky, as before 25 Dec (α > 0 always uses it).
  bool kronecker_solve = true;
  // Called after each iteration (0 = initial solve) with the energy; return false to cancel.
  std::function<bool(int, double)> progress;
};

struct AlignmentResult {
  Eigen::MatrixXd B;                   // (k−1)×(k−1)
  Eigen::VectorXd t, t_tilde;          // k−1
  Eigen::MatrixXd F;                   // k×k pullback functional map (Eq. 5.11), unit-area bases
  std::vector<int> source_to_target;   // #V_M: T(p)
  std::vector<int> target_to_source;   // #V_N: the map back, nearest aligned source point
  std::vector<double> energy;          // Eq. 5.27 then Eq. 5.29 per iteration
  std::vector<int> samples_source, samples_target;
  double seconds = 0;
};

// Algorithm 1 for one pair of shapes, prepared once: both embeddings, the farthest-point
// samples (line 2) and the k-d tree over the target's points. solve() is const and may run
// from several threads at once; its results equal align_green's with the same options.
// The shapes must outlive the aligner.
class GreenAligner {
 public:
  // Uses options.embedding, samples, seed and match_to_all; solve() requires the same ones.
  GreenAligner(const SpectralShape& M, const SpectralShape& N, const AlignmentOptions& options = {});
  ~GreenAligner();
  GreenAligner(GreenAligner&&) noexcept;
  GreenAligner& operator=(GreenAligner&&) noexcept;
  // point_constraints: (source vertex, target vertex) pairs. Needs at least one constraint of
  // either kind. Throws Usage if options differ from the constructor's in the fields above.
  AlignmentResult solve(const std::vector<std::pair<int, int>>& point_constraints,
                        const std::vector<FunctionalConstraint>& functional_constraints, const AlignmentOptions& options) const;
  // T(p) for the given source vertices under an alignment r from solve() (its B and t):
  // the nearest target point, as in r.source_to_target.
  std::vector<int> images(const AlignmentResult& r, const std::vector<int>& source_vertices) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// point_constraints: (source vertex, target vertex) pairs. Needs at least one constraint of
// either kind; k = M.k() = N.k(). A GreenAligner used once.
AlignmentResult align_green(const SpectralShape& M, const SpectralShape& N,
                            const std::vector<std::pair<int, int>>& point_constraints,
                            const std::vector<FunctionalConstraint>& functional_constraints,
                            const AlignmentOptions& options = {});

// F of Eq. 5.11 from B and t (unit-area shapes).
Eigen::MatrixXd functional_map_from_alignment(const SpectralShape& M, const SpectralShape& N, const Eigen::MatrixXd& B,
                                              const Eigen::VectorXd& t);

// The pullback functional map of a point-wise map T (Eq. 5.7) in the truncated bases:
// F_ij = ⟨φ_i^M, φ_j^N ∘ T⟩_M.
Eigen::MatrixXd functional_map_from_points(const SpectralShape& M, const SpectralShape& N, const std::vector<int>& T);

// Farthest-point sampling in an embedding (Euclidean distance between rows).
std::vector<int> farthest_point_samples(const Eigen::MatrixXd& embedding, int count, std::uint64_t seed);

namespace detail {
using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
// For each query row, the index of the nearest data row (squared distances summed as
// nanoflann's L2 metric does; ties: the lowest index), warm-started from `out` where it holds
// one index per query — the k-d tree's exact answers, for points that move every iteration
// (GreenAligner::solve, match_to_all). Exposed for the tests.
void nearest_scan(const RowMatrix& data, const RowMatrix& queries, std::vector<int>& out);
}  // namespace detail

}  // namespace meshmatch
