// Turning a covariance into what a result reports: standard deviations, the correlation matrix
// of the free parameters, and the predicted angular error of a measured direction.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <utility>
#include <vector>

#include "calib/result.h"

namespace ceres {
class Problem;
class Covariance;
}

namespace goniocal::calib {

using IntrinsicsCovariance = Eigen::Matrix<double, model::kIntrinsicCount, model::kIntrinsicCount>;

// Fills result.std, t_rc_std_mm, correlation_names/correlation and
// predicted_angular_error_arcsec. t_rc covariances (metres^2) may be null. Held parameters
// (zero variance) are left out of the correlation and get a NaN std.
void fill_uncertainty(CalibrationResult& result, const IntrinsicsCovariance& intrinsics,
                      const Eigen::Matrix3d* t_rc, const Eigen::Matrix<double, 11, 3>* intrinsics_t_rc);

// RMS over a grid of the image of the angle (arcsec) by which a pixel's ray is uncertain, from
// the intrinsics' covariance alone (first-order propagation through model::unproject).
double predicted_angular_error_arcsec(const model::Intrinsics& intrinsics, const IntrinsicsCovariance& covariance,
                                      const CameraSpec& camera);

// The covariance of chosen parameter blocks of a solved Ceres problem, times `scale` (the
// solver's sigma^2, e.g. SSR / (m - n)), as every goniocal solver computes it: SPARSE_QR on J
// itself (rank-revealing relative to the column norms; J^T J would square a condition number
// that spans 0.05 (k3) to 5000 (rotations) px per unit into one DENSE_SVD calls singular) with
// Eigen's SparseQR on one thread (SuiteSparseQR here runs TBB workers that cost more than the
// factorisation on a busy two-core machine). ok() is false when J is rank deficient.
class BlockCovariance {
 public:
  using Pairs = std::vector<std::pair<const double*, const double*>>;
  BlockCovariance(ceres::Problem& problem, const Pairs& blocks, double scale);
  ~BlockCovariance();
  BlockCovariance(const BlockCovariance&) = delete;
  BlockCovariance& operator=(const BlockCovariance&) = delete;
  bool ok() const { return ok_; }
  // The scaled rows x cols block between parameter blocks a and b (ambient coordinates); one of
  // the pairs given to the constructor.
  Eigen::MatrixXd block(const double* a, int rows, const double* b, int cols) const;

 private:
  std::unique_ptr<ceres::Covariance> covariance_;
  double scale_ = 1;
  bool ok_ = false;
};

// Correlations of a Ceres problem's free parameters (tangent space, the blocks in `blocks`' order
// first, then the rest), from its Jacobian with columns scaled to unit norm so the test is
// unit-free. Columns that are identically zero (parameters nothing depends on) get NaN. Empty
// when J^T J is singular to 1e-13 relative: a question for degeneracy tests (is b1 separable
// from ax?), where ceres::Covariance would refuse with a log line.
Eigen::MatrixXd tangent_correlations(ceres::Problem& problem, const std::vector<double*>& blocks_first);

// For each tangent column of `block` (a free block of a Ceres problem), its multiple correlation
// with every other free column of the problem's Jacobian: sqrt(1 - |part not explained by the
// others|^2) of the unit-normed column, 1 when it is a linear combination of them, NaN when nothing
// depends on it. The degeneracy test of the table errors (issue 15): robust to degeneracies among
// the other columns (rank-revealing QR), unlike a pairwise correlation.
Eigen::VectorXd multiple_correlations(ceres::Problem& problem, double* block);

// The problem's Jacobian (tangent space, dense), with the columns of `blocks_first` first in that
// order, then the other blocks'.
Eigen::MatrixXd dense_jacobian(ceres::Problem& problem, const std::vector<double*>& blocks_first);

}  // namespace goniocal::calib
