// meshmatch — functions used as functional constraints (thesis §2.4, §5.5, Fig. 5.10/5.12).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include <meshmatch/spectral/spectral_shape.h>

namespace meshmatch {

// Heat kernel signatures HKS(x, τ) = Σ_i exp(−λ_i τ) φ_i(x)² (Eq. 2.56), for `count`
// log-spaced times between 4 ln10 / λ_k and 4 ln10 / λ₂ (Sun et al. 2009), each column
// normalized to unit L2 norm (the scale is irrelevant for F h = f). #V × count.
Eigen::MatrixXd heat_kernel_signatures(const SpectralShape& s, int count = 16);

// Per-vertex integer region labels → one indicator function per label (Fig. 5.10).
// Returns #V × labels.size(); `labels` lists the label values that get a column.
Eigen::MatrixXd label_indicators(const std::vector<int>& vertex_labels, const std::vector<int>& labels);
// Reads one integer label per line (#V lines).
std::vector<int> read_labels(const std::string& path, int vertex_count);

}  // namespace meshmatch
