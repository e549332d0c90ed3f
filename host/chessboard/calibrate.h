// Zhang's calibration from detected chessboard views, handed back as the same CalibrationResult
// the rotary-table solver produces (so RESULT.json, the exports, `goniocal compare` and the report
// are shared).
//
// Two solvers on the same views:
//   ceres   (default) OpenCV's calibrateCamera as the start, then a Ceres bundle adjustment of
//           goniocal's own camera model (model/camera_model.h: ax ay u0 v0 k1 k2 k3 p1 p2 b1 b2)
//           and every view's pose; b2 tried free and b1 held (allow_b: b1 tried too), each kept
//           free only when the data separate it (the rotary solver's degeneracy test). Holding
//           b2 at 0 on a camera that has it biases ax and ay (0.29 px RMS through the published
//           camera's b2 = 4.4e-5, docs/BENCHMARKS.md) where no sigma can show it. Two uncertainties: the covariance scaled
//           by SSR / (m - n) (RESULT.json std_covariance; it assumes independent corner errors)
//           and, with 6 or more views, the jackknife over views (std_jackknife: each view left
//           out in turn). A detector's corner errors are correlated within a view, which the
//           covariance does not see; std is the larger of the two per parameter (std_method says
//           which rule), and the correlation matrix is the covariance's.
//   opencv  calibrateCamera alone (5-coefficient radial-tangential model), std from OpenCV
//           (4.6 inflates them by about sqrt(2)). Kept for comparison.
// The OpenCV model maps onto goniocal's: ax=fx, ay=fy, u0=cx, v0=cy, k1 k2 k3 as is,
// p1 = OpenCV p2, p2 = OpenCV p1, b1 = b2 = 0.
// Outlier views (RMS beyond outlier_ratio x the median and 0.3 px) are flagged, left out of the
// solve and re-posed under the final camera so their residuals are still reported.
//
// Entry point for callers (CLI, the run loop): fill CalibrationView per detected image, call
// calibrate_zhang; write the result, its exports and its report with calib::write_calibration
// (calib/writer.h; the report chooses the chessboard figures from the residual ids "view:corner").
#pragma once

#include <string>
#include <vector>

#include "calib/result.h"
#include "chessboard/detect.h"

namespace goniocal::chessboard {

struct CalibrationView {
  std::string name;  // the image's file name, used in residual ids "name:corner"
  cv::Size image_size;
  std::vector<DetectedCorner> corners;
};

enum class ZhangSolver { ceres, opencv };

struct ZhangOptions {
  ZhangSolver solver = ZhangSolver::ceres;
  // A view whose RMS exceeds this many times the median view RMS (and 0.3 px) is an outlier.
  double outlier_ratio = 3.0;
  // ceres: b2 (free_b2) and, with allow_b, b1 are tried free; each stays free only while its
  // correlation with another free parameter stays below b_max_correlation and the normal
  // equations are regular. b1 x_n rescales u like ax does, so on board views it is nearly
  // always held, and a b1 that slips past the test trades against ax: off by default. b2
  // (skew-like) is determined by tilted views.
  bool free_b2 = true;
  bool allow_b = false;
  double b_max_correlation = 0.999;
  // Camera data for RESULT.json's camera{} (0 when unknown; the solve does not need them).
  double pixel_pitch_um = 0;
  double focal_mm = 0;
};

struct ViewFit {
  std::string name;
  double rms_px = 0;  // per point (Euclidean)
  bool outlier = false;
  cv::Vec3d rvec, tvec_mm;  // board (mm) to camera frame, OpenCV's convention
};

struct ZhangCalibration {
  calib::CalibrationResult result;
  std::vector<ViewFit> views;  // the usable views, in input order
};

// Zhang's method needs at least this many views of the board.
inline constexpr std::size_t kMinCalibrationViews = 3;

// Throws Error(bad_input) naming the views for views of different sizes, Error(solve_failed)
// with fewer than kMinCalibrationViews usable views (naming the ones left out) or when the solve fails,
// Error(usage) when the board has no square size.
ZhangCalibration calibrate_zhang(const std::vector<CalibrationView>& views, const BoardSpec& board,
                                 const ZhangOptions& options = {});

// "ceres" / "opencv"; throws Error(usage) naming the text.
ZhangSolver parse_zhang_solver(const std::string& text);

}  // namespace goniocal::chessboard
