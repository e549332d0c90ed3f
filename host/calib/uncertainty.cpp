#include "calib/uncertainty.h"

#include <ceres/ceres.h>

#include <Eigen/QR>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <vector>

#include "model/angles.h"

namespace goniocal::calib {

void fill_uncertainty(CalibrationResult& result, const IntrinsicsCovariance& intrinsics, const Eigen::Matrix3d* t_rc,
                      const Eigen::Matrix<double, 11, 3>* intrinsics_t_rc) {
  std::vector<int> free_intrinsics;
  for (int i = 0; i < model::kIntrinsicCount; ++i) {
    const double var = intrinsics(i, i);
    const bool held = var <= 0;
    result.std[static_cast<size_t>(i)] = held ? std::nan("") : std::sqrt(var);
    if (!held) free_intrinsics.push_back(i);
  }
  const auto nf = static_cast<Eigen::Index>(free_intrinsics.size());
  const Eigen::Index n = nf + (t_rc ? 3 : 0);
  Eigen::MatrixXd cov = Eigen::MatrixXd::Zero(n, n);
  result.correlation_names.clear();
  for (Eigen::Index a = 0; a < nf; ++a) {
    result.correlation_names.emplace_back(model::kIntrinsicNames[static_cast<size_t>(free_intrinsics[static_cast<size_t>(a)])]);
    for (Eigen::Index b = 0; b < nf; ++b)
      cov(a, b) = intrinsics(free_intrinsics[static_cast<size_t>(a)], free_intrinsics[static_cast<size_t>(b)]);
  }
  if (t_rc) {
    for (const char* name : {"t_x", "t_y", "t_z"}) result.correlation_names.emplace_back(name);
    cov.block(nf, nf, 3, 3) = *t_rc;
    for (Eigen::Index a = 0; a < nf; ++a)
      for (Eigen::Index b = 0; b < 3; ++b) {
        cov(a, nf + b) = (*intrinsics_t_rc)(free_intrinsics[static_cast<size_t>(a)], b);
        cov(nf + b, a) = cov(a, nf + b);
      }
    result.t_rc_std_mm = Eigen::Vector3d(std::sqrt((*t_rc)(0, 0)), std::sqrt((*t_rc)(1, 1)), std::sqrt((*t_rc)(2, 2))) * 1000.0;
  }
  const Eigen::VectorXd sd = cov.diagonal().cwiseMax(0).cwiseSqrt();
  result.correlation = cov.array() / (sd * sd.transpose()).array();
  result.predicted_angular_error_arcsec = predicted_angular_error_arcsec(result.intrinsics, intrinsics, result.camera);
}

double predicted_angular_error_arcsec(const model::Intrinsics& intrinsics, const IntrinsicsCovariance& covariance,
                                      const CameraSpec& camera) {
  // d ray / d intrinsics over an 11x11 grid of the image, stacked.
  const int grid = 11;
  std::vector<Eigen::Matrix<double, 3, model::kIntrinsicCount>> jacobians;
  std::vector<Eigen::Vector3d> rays;
  for (int i = 0; i < grid; ++i) {
    for (int j = 0; j < grid; ++j) {
      const double u = (camera.width - 1.0) * (0.05 + 0.9 * i / (grid - 1.0));
      const double v = (camera.height - 1.0) * (0.05 + 0.9 * j / (grid - 1.0));
      Eigen::Vector3d ray;
      if (!model::unproject(intrinsics, u, v, &ray)) continue;
      Eigen::Matrix<double, 3, model::kIntrinsicCount> jacobian;
      bool ok = true;
      for (int k = 0; k < model::kIntrinsicCount && ok; ++k) {
        const double h = std::max(1e-7, 1e-7 * std::abs(intrinsics[static_cast<size_t>(k)]));
        model::Intrinsics plus = intrinsics, minus = intrinsics;
        plus[static_cast<size_t>(k)] += h;
        minus[static_cast<size_t>(k)] -= h;
        Eigen::Vector3d rp, rm;
        ok = model::unproject(plus, u, v, &rp) && model::unproject(minus, u, v, &rm);
        jacobian.col(k) = (rp - rm) / (2 * h);
      }
      if (!ok) continue;
      jacobians.push_back(jacobian);
      rays.push_back(ray);
    }
  }
  if (jacobians.empty()) return std::nan("");
  const auto n = static_cast<Eigen::Index>(jacobians.size());
  Eigen::MatrixXd stacked(3 * n, model::kIntrinsicCount), rotation(3 * n, 3);
  for (Eigen::Index k = 0; k < n; ++k) {
    stacked.block(3 * k, 0, 3, model::kIntrinsicCount) = jacobians[static_cast<size_t>(k)];
    const Eigen::Vector3d& r = rays[static_cast<size_t>(k)];
    // A small rotation w moves every ray by w x r = -[r]x w.
    Eigen::Matrix3d cross;
    cross << 0, r.z(), -r.y(), -r.z(), 0, r.x(), r.y(), -r.x(), 0;
    rotation.block(3 * k, 0, 3, 3) = cross;
  }
  // A common rotation of all rays (e.g. from the principal point) is taken up by R_RC and is no
  // error of a measured angle: remove it before propagating.
  const Eigen::MatrixXd q = Eigen::HouseholderQR<Eigen::MatrixXd>(rotation).householderQ() * Eigen::MatrixXd::Identity(3 * n, 3);
  const Eigen::MatrixXd relative = stacked - q * (q.transpose() * stacked);
  // A unit ray's small change is perpendicular to it, so its length is the angle.
  const double mean_variance = (relative * covariance * relative.transpose()).trace() / static_cast<double>(n);
  return std::sqrt(std::max(mean_variance, 0.0)) * model::kRadToArcsec;
}

BlockCovariance::BlockCovariance(ceres::Problem& problem, const Pairs& blocks, double scale) : scale_(scale) {
  ceres::Covariance::Options options;
  options.algorithm_type = ceres::SPARSE_QR;
  options.sparse_linear_algebra_library_type = ceres::EIGEN_SPARSE;
  options.num_threads = 1;
  covariance_ = std::make_unique<ceres::Covariance>(options);
  ok_ = covariance_->Compute(blocks, &problem);
}

BlockCovariance::~BlockCovariance() = default;

Eigen::MatrixXd BlockCovariance::block(const double* a, int rows, const double* b, int cols) const {
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> c(rows, cols);
  covariance_->GetCovarianceBlock(a, b, c.data());
  return c * scale_;
}

Eigen::MatrixXd dense_jacobian(ceres::Problem& problem, const std::vector<double*>& blocks_first) {
  ceres::Problem::EvaluateOptions evaluate;
  problem.GetParameterBlocks(&evaluate.parameter_blocks);
  std::stable_partition(evaluate.parameter_blocks.begin(), evaluate.parameter_blocks.end(), [&](double* block) {
    return std::find(blocks_first.begin(), blocks_first.end(), block) != blocks_first.end();
  });
  std::stable_sort(evaluate.parameter_blocks.begin(),
                   evaluate.parameter_blocks.begin() + static_cast<std::ptrdiff_t>(blocks_first.size()),
                   [&](double* a, double* b) {
                     return std::find(blocks_first.begin(), blocks_first.end(), a) <
                            std::find(blocks_first.begin(), blocks_first.end(), b);
                   });
  ceres::CRSMatrix crs;
  problem.Evaluate(evaluate, nullptr, nullptr, nullptr, &crs);
  Eigen::MatrixXd j = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
  for (int row = 0; row < crs.num_rows; ++row)
    for (int k = crs.rows[static_cast<size_t>(row)]; k < crs.rows[static_cast<size_t>(row) + 1]; ++k)
      j(row, crs.cols[static_cast<size_t>(k)]) = crs.values[static_cast<size_t>(k)];
  return j;
}

Eigen::VectorXd multiple_correlations(ceres::Problem& problem, double* block) {
  const int size = problem.ParameterBlockTangentSize(block);
  const Eigen::MatrixXd j = dense_jacobian(problem, {block});
  Eigen::VectorXd out = Eigen::VectorXd::Constant(size, std::nan(""));
  for (Eigen::Index c = 0; c < size; ++c) {
    if (!(j.col(c).norm() > 0)) continue;
    std::vector<Eigen::Index> others;
    for (Eigen::Index col = 0; col < j.cols(); ++col)
      if (col != c && j.col(col).norm() > 0) others.push_back(col);
    Eigen::MatrixXd basis(j.rows(), static_cast<Eigen::Index>(others.size()));
    for (size_t k = 0; k < others.size(); ++k) basis.col(static_cast<Eigen::Index>(k)) = j.col(others[k]).normalized();
    const Eigen::VectorXd column = j.col(c).normalized();
    Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(basis);
    qr.setThreshold(1e-12);
    const Eigen::VectorXd unexplained = column - basis * qr.solve(column);
    out(c) = std::sqrt(std::max(0.0, 1.0 - unexplained.squaredNorm()));
  }
  return out;
}

Eigen::MatrixXd tangent_correlations(ceres::Problem& problem, const std::vector<double*>& blocks_first) {
  const Eigen::MatrixXd j = dense_jacobian(problem, blocks_first);
  std::vector<Eigen::Index> kept;
  for (Eigen::Index col = 0; col < j.cols(); ++col)
    if (j.col(col).norm() > 0) kept.push_back(col);
  if (kept.empty()) return {};
  Eigen::MatrixXd scaled(j.rows(), static_cast<Eigen::Index>(kept.size()));
  for (size_t c = 0; c < kept.size(); ++c) scaled.col(static_cast<Eigen::Index>(c)) = j.col(kept[c]).normalized();
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(scaled.transpose() * scaled, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::VectorXd sv = svd.singularValues();
  if (!(sv(sv.size() - 1) > 1e-13 * sv(0))) return {};
  const Eigen::MatrixXd inverse = svd.matrixV() * sv.cwiseInverse().asDiagonal() * svd.matrixU().transpose();
  Eigen::MatrixXd out = Eigen::MatrixXd::Constant(j.cols(), j.cols(), std::nan(""));
  for (size_t a = 0; a < kept.size(); ++a)
    for (size_t b = 0; b < kept.size(); ++b) {
      const auto ia = static_cast<Eigen::Index>(a), ib = static_cast<Eigen::Index>(b);
      out(kept[a], kept[b]) = inverse(ia, ib) / std::sqrt(inverse(ia, ia) * inverse(ib, ib));
    }
  return out;
}

}  // namespace goniocal::calib
