#pragma once
// Distances between two feature sets (docs/design/metrics.md §2): the Fréchet distance on a
// PCA fitted to the real features, and KID with clean-fid's unbiased estimator
// (`kernel_distance`: random subsets without replacement, cubic polynomial
// kernel k(x, y) = (xᵀy / d + 1)³). Everything is accumulated in double.
#include <Eigen/Core>
#include <cstdint>

#include "core/rng.h"
#include "eval/occupancy_features.h"

namespace caslayout::eval {

// Rows are samples. Requires a non-empty, rectangular matrix.
Eigen::MatrixXd to_matrix(const FeatureMatrix& rows);

struct Pca {
  Eigen::RowVectorXd mean;     // (D)
  Eigen::MatrixXd components;  // (D, k), orthonormal columns, largest variance first
  Eigen::MatrixXd project(const Eigen::MatrixXd& x) const;  // (n, D) -> (n, k)
};
// k is capped at min(n − 1, D). Requires n >= 2.
Pca fit_pca(const Eigen::MatrixXd& x, int k);

// ‖μ_a − μ_b‖² + Tr(Σ_a + Σ_b − 2 (Σ_a^{1/2} Σ_b Σ_a^{1/2})^{1/2}), covariances
// with the n − 1 normaliser, the square root of the symmetric form by
// eigen-decomposition with tiny negative eigenvalues clamped to 0. Requires at
// least two rows each and equal widths.
double frechet_distance(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b);

struct KidResult {
  double kid = 0;       // clean-fid's number
  double subset_std = 0;  // spread of the per-subset estimates
  int subset_size = 0;
  int subsets = 0;
};
// m = min(n_real, n_gen, max_subset) (>= 2 required), `subsets` draws.
KidResult kernel_distance(const Eigen::MatrixXd& real, const Eigen::MatrixXd& gen, int subsets, int max_subset,
                          Rng& rng);

}  // namespace caslayout::eval
