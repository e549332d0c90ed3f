// Zhang's calibration: view checks, OpenCV's calibrateCamera (the start, or the whole solve with
// --solver opencv), the Ceres bundle adjustment on goniocal's camera model, the outlier-view loop
// and the CalibrationResult both solvers hand out.
#include "chessboard/calibrate.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <opencv2/calib3d.hpp>

#include "calib/uncertainty.h"
#include "io/error.h"
#include "model/angles.h"
#include "model/opencv_model.h"

namespace goniocal::chessboard {

namespace {

using model::kRadToArcsec;
constexpr std::size_t kMinViews = kMinCalibrationViews;
constexpr std::size_t kMinCorners = 6;
// The jackknife over views needs enough views that each left out still leaves a good solve.
constexpr std::size_t kMinJackknifeViews = 6;

// A view's pose: angle-axis rotation (rad) then translation (mm), board frame (mm) to camera.
using Pose = std::array<double, 6>;

struct ViewData {
  const CalibrationView* view = nullptr;
  std::vector<cv::Point3d> object_mm;
  std::vector<cv::Point2d> image;
};

// residual = predicted - observed (pixels) of one board corner; false behind the camera.
struct CornerError {
  double x_mm, y_mm, u, v;
  template <typename T>
  bool operator()(const T* intr, const T* pose, T* residual) const {
    const T board[3] = {T(x_mm), T(y_mm), T(0)};
    T camera[3];
    ceres::AngleAxisRotatePoint(pose, board, camera);
    for (int k = 0; k < 3; ++k) camera[k] += pose[3 + k];
    T uv[2];
    if (!model::project(intr, camera, uv)) return false;
    residual[0] = uv[0] - T(u);
    residual[1] = uv[1] - T(v);
    return true;
  }
  static ceres::CostFunction* create(const cv::Point3d& object, const cv::Point2d& image) {
    return new ceres::AutoDiffCostFunction<CornerError, 2, model::kIntrinsicCount, 6>(
        new CornerError{object.x, object.y, image.x, image.y});
  }
};

// Per-corner predicted - observed; NaN where a corner falls behind the camera.
std::vector<cv::Point2d> view_residuals(const model::Intrinsics& in, const Pose& pose, const ViewData& v) {
  std::vector<cv::Point2d> out;
  for (std::size_t i = 0; i < v.image.size(); ++i) {
    double r[2];
    if (CornerError{v.object_mm[i].x, v.object_mm[i].y, v.image[i].x, v.image[i].y}(in.data(), pose.data(), r)) {
      out.emplace_back(r[0], r[1]);
    } else {
      out.emplace_back(NAN, NAN);
    }
  }
  return out;
}

double view_rms(const model::Intrinsics& in, const Pose& pose, const ViewData& v) {
  double sum = 0;
  for (const cv::Point2d& r : view_residuals(in, pose, v)) sum += r.dot(r);
  const double rms = std::sqrt(sum / static_cast<double>(v.image.size()));
  return std::isfinite(rms) ? rms : 1e9;
}

double median(std::vector<double> values) {
  const auto mid = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), mid, values.end());
  return *mid;
}

cv::Matx33d camera_matrix(const model::Intrinsics& in) {
  return {in[model::ax], 0, in[model::u0], 0, in[model::ay], in[model::v0], 0, 0, 1};
}
// OpenCV's distCoeffs of goniocal's model (model/opencv_model.h swaps p1 and p2).
model::opencv::Distortion opencv_distortion(const model::Intrinsics& in) {
  return model::opencv::distortion_coefficients(model::opencv::from_goniocal(in));
}

Pose pose_from(const cv::Mat& rvec, const cv::Mat& tvec) {
  cv::Mat r, t;
  rvec.convertTo(r, CV_64F), tvec.convertTo(t, CV_64F);
  return {r.at<double>(0), r.at<double>(1), r.at<double>(2), t.at<double>(0), t.at<double>(1), t.at<double>(2)};
}

// A view's pose under a fixed camera: solvePnP on the OpenCV part of the model, then (b1, b2
// non-zero) refined by Ceres with the intrinsics held.
Pose pose_under(const model::Intrinsics& in, const ViewData& v) {
  std::vector<cv::Point3d> obj = v.object_mm;
  cv::Mat rvec, tvec;
  cv::solvePnP(obj, v.image, camera_matrix(in), opencv_distortion(in), rvec, tvec);
  Pose pose = pose_from(rvec, tvec);
  if (in[model::b1] == 0 && in[model::b2] == 0) return pose;
  model::Intrinsics fixed = in;
  ceres::Problem problem;
  for (std::size_t i = 0; i < v.image.size(); ++i)
    problem.AddResidualBlock(CornerError::create(v.object_mm[i], v.image[i]), nullptr, fixed.data(), pose.data());
  problem.SetParameterBlockConstant(fixed.data());
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.num_threads = 1;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  return pose;
}

// What a solve over the views in `use` leaves: the camera, every used view's pose, and what the
// result reports about its uncertainty.
struct Fit {
  model::Intrinsics intrinsics{};
  std::vector<Pose> poses;  // per view; valid where used
  model::Intrinsics opencv_std{};
  bool have_covariance = false;
  calib::IntrinsicsCovariance covariance = calib::IntrinsicsCovariance::Zero();
  std::vector<std::string> held;
  std::vector<std::string> warnings;
  int iterations = 0;
  double final_cost = 0;
  bool converged = true;
};

Fit opencv_fit(const std::vector<ViewData>& views, const std::vector<bool>& use, cv::Size size) {
  std::vector<std::vector<cv::Point3f>> object;
  std::vector<std::vector<cv::Point2f>> image;
  std::vector<std::size_t> index;
  for (std::size_t i = 0; i < views.size(); ++i) {
    if (!use[i]) continue;
    object.emplace_back(), image.emplace_back();
    for (const auto& p : views[i].object_mm) object.back().emplace_back(static_cast<float>(p.x), static_cast<float>(p.y), 0.f);
    for (const auto& p : views[i].image) image.back().emplace_back(p);
    index.push_back(i);
  }
  cv::Mat k, dist, std_intrinsics, std_extrinsics, per_view;
  std::vector<cv::Mat> rvecs, tvecs;
  Fit fit;
  try {
    fit.final_cost = cv::calibrateCamera(object, image, size, k, dist, rvecs, tvecs, std_intrinsics, std_extrinsics,
                                         per_view, 0,
                                         cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-12));
  } catch (const cv::Exception& e) {
    throw Error(ErrorKind::solve_failed, std::string("chessboard calibrate: OpenCV failed: ") + e.what());
  }
  const cv::Matx33d km(k);
  const double* d = dist.ptr<double>();
  fit.intrinsics = model::opencv::to_goniocal(
      model::opencv::from_matrix_and_distortion(km(0, 0), km(1, 1), km(0, 2), km(1, 2), {d[0], d[1], d[2], d[3], d[4]}));
  // stdDeviationsIntrinsics: fx fy cx cy k1 k2 p1 p2 k3 ..., the same permutation.
  const double* sd = std_intrinsics.ptr<double>();
  model::opencv::Params opencv_std{};
  std::copy(sd, sd + model::opencv::kParamCount, opencv_std.begin());
  fit.opencv_std = model::opencv::to_goniocal(opencv_std);
  fit.opencv_std[model::b1] = fit.opencv_std[model::b2] = NAN;
  fit.held = {"b1", "b2"};
  fit.poses.assign(views.size(), Pose{});
  for (std::size_t n = 0; n < index.size(); ++n) fit.poses[index[n]] = pose_from(rvecs[n], tvecs[n]);
  fit.warnings.push_back("std: OpenCV 4.6 stdDeviationsIntrinsics, known to be inflated by about sqrt(2)");
  return fit;
}

// The bundle adjustment problem over the used views, solved in place.
struct Bundle {
  std::unique_ptr<ceres::Problem> problem;
  ceres::Solver::Summary summary;
  std::size_t n_residuals = 0, n_free = 0;
};

Bundle solve_bundle(model::Intrinsics& in, std::vector<Pose>& poses, const std::vector<ViewData>& views,
                    const std::vector<bool>& use, bool hold_b1, bool hold_b2) {
  Bundle b;
  b.problem = std::make_unique<ceres::Problem>();
  for (std::size_t i = 0; i < views.size(); ++i) {
    if (!use[i]) continue;
    for (std::size_t p = 0; p < views[i].image.size(); ++p) {
      b.problem->AddResidualBlock(CornerError::create(views[i].object_mm[p], views[i].image[p]), nullptr, in.data(),
                                  poses[i].data());
      b.n_residuals += 2;
    }
    b.n_free += 6;
  }
  std::vector<int> held;
  if (hold_b1) held.push_back(model::b1), in[model::b1] = 0;
  if (hold_b2) held.push_back(model::b2), in[model::b2] = 0;
  if (!held.empty()) b.problem->SetManifold(in.data(), new ceres::SubsetManifold(model::kIntrinsicCount, held));
  b.n_free += static_cast<std::size_t>(model::kIntrinsicCount) - held.size();
  ceres::Solver::Options options;
  options.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  options.linear_solver_type = ceres::DENSE_SCHUR;
  options.max_num_iterations = 200;
  options.function_tolerance = 1e-14;
  options.parameter_tolerance = 1e-14;
  options.gradient_tolerance = 1e-16;
  options.num_threads = 1;
  ceres::Solve(options, b.problem.get(), &b.summary);
  return b;
}

std::string format(const char* fmt, double a) {
  char text[200];
  std::snprintf(text, sizeof text, fmt, a);
  return text;
}

// OpenCV's solve as the start, then goniocal's model by Ceres: b2 (and with allow_b b1) free
// unless the data cannot separate it, then the covariance scaled by sigma^2 = SSR / (m - n).
Fit ceres_fit(const std::vector<ViewData>& views, const std::vector<bool>& use, cv::Size size, const ZhangOptions& options) {
  const Fit start = opencv_fit(views, use, size);
  Fit fit;
  fit.intrinsics = start.intrinsics;
  fit.poses = start.poses;
  bool hold_b1 = !options.allow_b, hold_b2 = !(options.free_b2 || options.allow_b);
  Bundle b = solve_bundle(fit.intrinsics, fit.poses, views, use, hold_b1, hold_b2);
  fit.iterations = static_cast<int>(b.summary.iterations.size());
  std::vector<int> tried;
  if (!hold_b1) tried.push_back(model::b1);
  if (!hold_b2) tried.push_back(model::b2);
  if (!tried.empty()) {
    // Columns are the tangent space: a held b1 has none, so b2's column is one to the left.
    const Eigen::MatrixXd corr = calib::tangent_correlations(*b.problem, {fit.intrinsics.data()});
    auto worst = [&](int which) {
      const Eigen::Index col = which - (hold_b1 && which > model::b1 ? 1 : 0);
      double w = 0;
      for (Eigen::Index j = 0; j < corr.cols(); ++j)
        if (j != col && std::isfinite(corr(col, j))) w = std::max(w, std::abs(corr(col, j)));
      return w;
    };
    std::vector<int> hold;
    if (corr.rows() == 0) {
      hold = tried;
      fit.warnings.push_back(std::string(tried.size() == 2 ? "b1, b2" : model::kIntrinsicNames[static_cast<std::size_t>(tried[0])]) +
                             " held at 0: with " + (tried.size() == 2 ? "them" : "it") + " free the normal equations are singular");
    } else {
      for (int which : tried) {
        const double w = worst(which);
        if (w > options.b_max_correlation) {
          hold.push_back(which);
          fit.warnings.push_back(std::string(model::kIntrinsicNames[static_cast<std::size_t>(which)]) +
                                 format(" held at 0: it is degenerate with another parameter in this data (|correlation| %.6f)", w));
        }
      }
    }
    for (int which : hold) (which == model::b1 ? hold_b1 : hold_b2) = true;
    if (!hold.empty()) {
      fit.intrinsics = start.intrinsics;
      fit.poses = start.poses;
      b = solve_bundle(fit.intrinsics, fit.poses, views, use, hold_b1, hold_b2);
      fit.iterations += static_cast<int>(b.summary.iterations.size());
    }
  }
  if (hold_b1) fit.held.push_back("b1");
  if (hold_b2) fit.held.push_back("b2");
  if (b.summary.termination_type == ceres::FAILURE || b.summary.termination_type == ceres::USER_FAILURE)
    throw Error(ErrorKind::solve_failed, "chessboard calibrate: the bundle adjustment failed: " + b.summary.message);
  fit.converged = b.summary.termination_type == ceres::CONVERGENCE;
  if (!fit.converged) fit.warnings.push_back("the solver stopped before converging: " + b.summary.message);
  fit.final_cost = b.summary.final_cost;
  const double dof = static_cast<double>(b.n_residuals) - static_cast<double>(b.n_free);
  if (!(dof > 0)) throw Error(ErrorKind::solve_failed, "chessboard calibrate: fewer corners than parameters");
  const double scale = 2.0 * b.summary.final_cost / dof;

  const calib::BlockCovariance covariance(*b.problem, {{fit.intrinsics.data(), fit.intrinsics.data()}}, scale);
  if (covariance.ok()) {
    constexpr int n = model::kIntrinsicCount;
    fit.covariance = covariance.block(fit.intrinsics.data(), n, fit.intrinsics.data(), n);
    fit.have_covariance = true;
  } else {
    fit.warnings.push_back("the covariance is rank deficient: the views do not determine every parameter");
  }
  return fit;
}

// Jackknife over views: the solve again without each used view in turn (started from the full
// solution, the same parameters held), var = (n - 1) / n * sum (theta_i - mean)^2. Unlike the
// covariance it does not assume that the corners' errors are independent: a detector's errors
// are correlated within a view (they share its blur, tilt and sampling), and what a view adds
// or takes away is what resampling views measures. NaN where held.
model::Intrinsics jackknife_std(const Fit& fit, const std::vector<ViewData>& views, const std::vector<bool>& use) {
  const bool hold_b1 = std::count(fit.held.begin(), fit.held.end(), "b1") > 0;
  const bool hold_b2 = std::count(fit.held.begin(), fit.held.end(), "b2") > 0;
  std::vector<model::Intrinsics> leave_out;
  for (std::size_t i = 0; i < views.size(); ++i) {
    if (!use[i]) continue;
    std::vector<bool> without = use;
    without[i] = false;
    model::Intrinsics in = fit.intrinsics;
    std::vector<Pose> poses = fit.poses;
    const Bundle b = solve_bundle(in, poses, views, without, hold_b1, hold_b2);
    if (b.summary.termination_type == ceres::FAILURE || b.summary.termination_type == ceres::USER_FAILURE)
      throw Error(ErrorKind::solve_failed, "chessboard calibrate: the solve without view " + views[i].view->name +
                                               " (jackknife) failed: " + b.summary.message);
    leave_out.push_back(in);
  }
  const double n = static_cast<double>(leave_out.size());
  model::Intrinsics out;
  for (std::size_t p = 0; p < out.size(); ++p) {
    double mean = 0, sum2 = 0;
    for (const auto& in : leave_out) mean += in[p] / n;
    for (const auto& in : leave_out) sum2 += (in[p] - mean) * (in[p] - mean);
    out[p] = sum2 > 0 ? std::sqrt((n - 1) / n * sum2) : NAN;
  }
  return out;
}

}  // namespace

ZhangSolver parse_zhang_solver(const std::string& text) {
  if (text == "ceres") return ZhangSolver::ceres;
  if (text == "opencv") return ZhangSolver::opencv;
  throw Error(ErrorKind::usage, "--solver: expected ceres or opencv, got '" + text + "'");
}

ZhangCalibration calibrate_zhang(const std::vector<CalibrationView>& views, const BoardSpec& board,
                                 const ZhangOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  if (board.square_mm() <= 0) {
    throw Error(ErrorKind::usage, "chessboard calibrate: the board's square size is needed (--board ...:SQUARE_MM)");
  }
  std::vector<ViewData> data;
  std::string too_few;
  for (const CalibrationView& v : views) {
    if (v.corners.size() < kMinCorners) {
      too_few += (too_few.empty() ? "" : ", ") + v.name + " (" + std::to_string(v.corners.size()) + " corners)";
      continue;
    }
    if (!data.empty() && v.image_size != data.front().view->image_size) {
      throw Error(ErrorKind::bad_input, "chessboard calibrate: " + v.name + " is " + std::to_string(v.image_size.width) +
                                            "x" + std::to_string(v.image_size.height) + ", unlike " +
                                            data.front().view->name + " (" +
                                            std::to_string(data.front().view->image_size.width) + "x" +
                                            std::to_string(data.front().view->image_size.height) + ")");
    }
    ViewData d;
    d.view = &v;
    for (const DetectedCorner& c : v.corners) {
      const cv::Point2d b = board.corner(c.id) * board.square_mm();
      d.object_mm.emplace_back(b.x, b.y, 0.0);
      d.image.push_back(c.position);
    }
    data.push_back(std::move(d));
  }
  if (data.size() < kMinViews) {
    throw Error(ErrorKind::solve_failed, "chessboard calibrate: " + std::to_string(data.size()) + " usable view" +
                                             (data.size() == 1 ? "" : "s") + " of " + std::to_string(views.size()) +
                                             "; at least 3 are needed" +
                                             (too_few.empty() ? "" : "; too few corners in " + too_few));
  }
  const cv::Size size = data.front().view->image_size;

  // Solve on every view; flag views far worse than the median and solve again without them,
  // until the flags settle.
  std::vector<bool> outlier(data.size(), false);
  std::vector<double> rms(data.size(), 0.0);
  Fit fit;
  for (int round = 0; round < 4; ++round) {
    std::vector<bool> use(data.size());
    for (std::size_t i = 0; i < data.size(); ++i) use[i] = !outlier[i];
    if (static_cast<std::size_t>(std::count(use.begin(), use.end(), true)) < kMinViews)
      throw Error(ErrorKind::solve_failed, "chessboard calibrate: fewer than 3 views agree with each other");
    fit = options.solver == ZhangSolver::ceres ? ceres_fit(data, use, size, options) : opencv_fit(data, use, size);
    for (std::size_t i = 0; i < data.size(); ++i) {
      if (!use[i]) fit.poses[i] = pose_under(fit.intrinsics, data[i]);
      rms[i] = view_rms(fit.intrinsics, fit.poses[i], data[i]);
    }
    const double limit = std::max(0.3, options.outlier_ratio * median(rms));
    std::vector<bool> next(data.size());
    for (std::size_t i = 0; i < data.size(); ++i) next[i] = rms[i] > limit;
    if (next == outlier) break;
    outlier = next;
  }

  ZhangCalibration out;
  calib::CalibrationResult& r = out.result;
  r.model = options.solver == ZhangSolver::ceres ? "zhang" : "zhang-opencv";
  r.camera = {size.width, size.height, options.pixel_pitch_um, options.focal_mm};
  r.intrinsics = fit.intrinsics;
  r.held = fit.held;
  r.warnings = fit.warnings;
  r.std.fill(NAN);
  if (fit.have_covariance) {
    std::vector<bool> use(data.size());
    for (std::size_t i = 0; i < data.size(); ++i) use[i] = !outlier[i];
    model::Intrinsics cov_std;
    for (std::size_t p = 0; p < cov_std.size(); ++p) {
      const double var = fit.covariance(static_cast<Eigen::Index>(p), static_cast<Eigen::Index>(p));
      cov_std[p] = var > 0 ? std::sqrt(var) : NAN;
    }
    r.std_covariance = cov_std;
    calib::IntrinsicsCovariance reported = fit.covariance;
    r.std_method = "covariance";
    const auto used = static_cast<std::size_t>(std::count(use.begin(), use.end(), true));
    if (used >= kMinJackknifeViews) {
      r.std_jackknife = jackknife_std(fit, data, use);
      // std: the larger of the two per parameter (the covariance's sigma scaled up where the
      // views scatter more than it predicts); the correlations stay the covariance's.
      Eigen::Matrix<double, model::kIntrinsicCount, 1> ratio;
      for (std::size_t p = 0; p < cov_std.size(); ++p) {
        const double jack = (*r.std_jackknife)[p];
        ratio(static_cast<Eigen::Index>(p)) = std::isfinite(cov_std[p]) && std::isfinite(jack) ? std::max(1.0, jack / cov_std[p]) : 1.0;
      }
      reported = ratio.asDiagonal() * fit.covariance * ratio.asDiagonal();
      r.std_method = "max(covariance, jackknife over views)";
    } else {
      r.warnings.push_back("std from the covariance alone (it assumes independent corner errors): " +
                           std::to_string(used) + " views, the jackknife over views needs " +
                           std::to_string(kMinJackknifeViews));
    }
    calib::fill_uncertainty(r, reported, nullptr, nullptr);
  } else if (options.solver == ZhangSolver::opencv) {
    r.std = fit.opencv_std;
  }

  double su = 0, sv = 0, sa = 0;
  std::size_t accepted = 0;
  for (std::size_t i = 0; i < data.size(); ++i) {
    const CalibrationView& v = *data[i].view;
    ViewFit vf{v.name, rms[i], outlier[i], {}, {}};
    vf.rvec = {fit.poses[i][0], fit.poses[i][1], fit.poses[i][2]};
    vf.tvec_mm = {fit.poses[i][3], fit.poses[i][4], fit.poses[i][5]};
    out.views.push_back(vf);
    if (outlier[i]) r.warnings.push_back("outlier view left out: " + v.name + format(" (RMS %.4f px)", rms[i]));
    const std::vector<cv::Point2d> res = view_residuals(fit.intrinsics, fit.poses[i], data[i]);
    for (std::size_t p = 0; p < res.size(); ++p) {
      calib::ObservationResidual o;
      o.point = v.name + ":" + std::to_string(v.corners[p].id);
      o.psi_deg = o.phi_deg = NAN;
      o.u = data[i].image[p].x, o.v = data[i].image[p].y;
      o.du = res[p].x, o.dv = res[p].y;
      o.rejected = outlier[i];
      if (outlier[i]) {
        ++r.n_rejected;
      } else {
        su += o.du * o.du, sv += o.dv * o.dv, ++accepted;
        sa += std::pow(o.du / r.intrinsics[model::ax], 2) + std::pow(o.dv / r.intrinsics[model::ay], 2);
      }
      r.residuals.push_back(o);
    }
  }
  r.n_observations = r.residuals.size();
  const double n = static_cast<double>(std::max<std::size_t>(1, accepted));
  r.rms_u_px = std::sqrt(su / n);
  r.rms_v_px = std::sqrt(sv / n);
  r.angular_rms_arcsec = std::sqrt(sa / (2.0 * n)) * kRadToArcsec;  // per coordinate, as the rotary solver
  if (std::max(r.rms_u_px, r.rms_v_px) > 1.0)
    r.warnings.push_back("poor fit: residual RMS " + format("%.2f", r.rms_u_px) + " / " + format("%.2f px (u / v)", r.rms_v_px));
  r.solver.iterations = fit.iterations;
  r.solver.final_cost = fit.final_cost;
  r.solver.converged = fit.converged;
  r.solver.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  r.source = "chessboard " + board.text() + ", " + std::to_string(data.size()) + " views (" +
             (options.solver == ZhangSolver::ceres ? "ceres" : "opencv") + ")";
  return out;
}

}  // namespace goniocal::chessboard
