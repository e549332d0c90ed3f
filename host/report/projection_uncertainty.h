// The projection uncertainty across the image, as mrcal-show-projection-uncertainty draws it:
// the 1-sigma spread of the pixel at which the calibrated camera projects a fixed point, from
// the solve's covariance.
//
// Method (first order, as mrcal's): take the direction through image point q under the solved
// intrinsics, place the point at the working distance, and propagate the covariance Sigma of the
// free parameters (intrinsics, and t_RC for the full model) through q' = project(theta', p + dt):
// Var(q) = J Sigma J^T, reported as the worst-direction standard deviation (the 2x2 covariance's
// largest eigenvalue, square-rooted). A point is fixed in the table's frame, not the camera's:
// like mrcal's frame poses, R_RC (a board's poses) takes up the common rotation a change of the
// intrinsics implies over the observations, so J is the intrinsics' effect minus that of the
// rotation fitted to it at the observed pixels (least squares). Sigma is rebuilt from RESULT.json's
// std (the covariance's where a result keeps both) and correlation of the free parameters.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "calib/result.h"

namespace goniocal::report {

// The covariance of the result's free parameters, in correlation_names' order: intrinsics in
// their units, t_x t_y t_z in metres. nullopt when the result carries no usable covariance.
struct ParameterCovariance {
  std::vector<std::string> names;
  Eigen::MatrixXd covariance;
};
std::optional<ParameterCovariance> parameter_covariance(const calib::CalibrationResult& result);

// The point a pixel stands for: the working distance from the table's rotation centre (the
// reference points' mean distance, full model) or none (a direction: paper model, chessboard).
std::optional<double> working_distance_m(const calib::CalibrationResult& result);

class ProjectionUncertainty {
 public:
  // Throws Error(bad_input) when the result has no usable covariance.
  explicit ProjectionUncertainty(const calib::CalibrationResult& result);
  // Var(q) of the pixel at which a table-fixed point seen at (u, v) is projected, px^2; nullopt
  // where the model cannot be inverted.
  std::optional<Eigen::Matrix2d> covariance(double u, double v) const;
  // sqrt of its largest eigenvalue, px; NaN where the model cannot be inverted.
  double worst_direction_stdev(double u, double v) const;
  std::optional<double> distance_m() const { return distance_m_; }

 private:
  // dq/d(free parameters) at (u, v) without the rotation compensation, and dq/d(rotation).
  bool jacobians(double u, double v, Eigen::MatrixXd* d_q_d_theta, Eigen::Matrix<double, 2, 3>* d_q_d_w) const;

  const calib::CalibrationResult& result_;
  ParameterCovariance sigma_;
  std::vector<int> intrinsic_of_;  // per free parameter: the intrinsic index, or -1 - axis for t_RC
  std::optional<double> distance_m_;
  Eigen::MatrixXd rotation_response_;  // 3 x n: the rotation fitted to a parameter change
};

struct UncertaintyGrid {
  std::vector<double> u, v;    // pixel coordinates of the grid's columns and rows
  Eigen::MatrixXd stdev_px;    // rows: v, columns: u; NaN where the model cannot be inverted
};
// A grid of about `columns` across the image (rows in proportion), edge to edge.
UncertaintyGrid uncertainty_grid(const ProjectionUncertainty& p, const calib::CameraSpec& camera, int columns = 40);

}  // namespace goniocal::report
