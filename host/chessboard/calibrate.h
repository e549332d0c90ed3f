// Zhang's calibration from detected chessboard views (OpenCV calibrateCamera on the sorted
// corners, 5-coefficient radial-tangential model), with per-view residuals and outlier views
// flagged and left out, handed back as the same CalibrationResult the rotary-table solver
// produces (so RESULT.json, the exports and the report are shared). The OpenCV model maps onto
// goniocal's: ax=fx, ay=fy, u0=cx, v0=cy, k1 k2 k3 as is, p1 = OpenCV p2, p2 = OpenCV p1,
// b1 = b2 = 0 (held).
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

struct ZhangOptions {
  // A view whose RMS exceeds this many times the median view RMS (and 0.3 px) is an outlier.
  double outlier_ratio = 3.0;
};

struct ViewFit {
  std::string name;
  double rms_px = 0;  // per point
  bool outlier = false;
};

struct ZhangCalibration {
  calib::CalibrationResult result;
  std::vector<ViewFit> views;
};

// Throws Error(bad_input) for views of different sizes, Error(solve_failed) with fewer than 3
// usable views or when OpenCV's solve fails.
ZhangCalibration calibrate_zhang(const std::vector<CalibrationView>& views, const BoardSpec& board,
                                 const ZhangOptions& options = {});

}  // namespace goniocal::chessboard
