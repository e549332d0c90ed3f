#include "chessboard/calibrate.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <opencv2/calib3d.hpp>

#include "io/error.h"

namespace goniocal::chessboard {

namespace {

constexpr double kArcsecPerRadian = 180.0 / CV_PI * 3600.0;
constexpr int kMinViews = 3;

struct Solve {
  cv::Matx33d k;
  cv::Mat dist, std_intrinsics;
  std::vector<cv::Mat> rvecs, tvecs;
  double rms = 0;
};

Solve solve(const std::vector<std::vector<cv::Point3f>>& object,
            const std::vector<std::vector<cv::Point2f>>& image, cv::Size size) {
  Solve s;
  cv::Mat k, std_extrinsics, per_view;
  try {
    s.rms = cv::calibrateCamera(object, image, size, k, s.dist, s.rvecs, s.tvecs, s.std_intrinsics,
                                std_extrinsics, per_view, 0,
                                cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-12));
  } catch (const cv::Exception& e) {
    throw Error(ErrorKind::solve_failed, std::string("chessboard calibrate: OpenCV failed: ") + e.what());
  }
  s.k = cv::Matx33d(k);
  return s;
}

}  // namespace

ZhangCalibration calibrate_zhang(const std::vector<CalibrationView>& views, const BoardSpec& board,
                                 const ZhangOptions& options) {
  auto start = std::chrono::steady_clock::now();
  if (board.square_mm() <= 0) {
    throw Error(ErrorKind::usage, "chessboard calibrate: the board's square size is needed (--board ...:SQUARE_MM)");
  }
  std::vector<const CalibrationView*> usable;
  for (const CalibrationView& v : views) {
    if (v.corners.size() < 6) continue;
    if (!usable.empty() && v.image_size != usable.front()->image_size) {
      throw Error(ErrorKind::bad_input, "chessboard calibrate: " + v.name + " is " +
                                            std::to_string(v.image_size.width) + "x" +
                                            std::to_string(v.image_size.height) + ", unlike " +
                                            usable.front()->name);
    }
    usable.push_back(&v);
  }
  if (usable.size() < kMinViews) {
    throw Error(ErrorKind::solve_failed, "chessboard calibrate: " + std::to_string(usable.size()) +
                                             " usable views; at least 3 are needed");
  }
  const cv::Size size = usable.front()->image_size;
  auto points_of = [&](const CalibrationView& v, std::vector<cv::Point3f>& obj, std::vector<cv::Point2f>& img) {
    for (const DetectedCorner& c : v.corners) {
      cv::Point2d b = board.corner(c.id) * board.square_mm();
      obj.emplace_back(static_cast<float>(b.x), static_cast<float>(b.y), 0.f);
      img.emplace_back(c.position);
    }
  };

  // First solve on every view, then again without the outlier views.
  std::vector<bool> outlier(usable.size(), false);
  Solve s;
  std::vector<double> view_rms(usable.size(), 0.0);
  for (int round = 0; round < 2; ++round) {
    std::vector<std::vector<cv::Point3f>> object;
    std::vector<std::vector<cv::Point2f>> image;
    std::vector<std::size_t> index;
    for (std::size_t i = 0; i < usable.size(); ++i) {
      if (outlier[i]) continue;
      object.emplace_back(), image.emplace_back();
      points_of(*usable[i], object.back(), image.back());
      index.push_back(i);
    }
    if (object.size() < kMinViews) {
      throw Error(ErrorKind::solve_failed, "chessboard calibrate: too few consistent views");
    }
    s = solve(object, image, size);
    // Every view's RMS under the current camera (outliers re-posed with solvePnP).
    for (std::size_t i = 0; i < usable.size(); ++i) {
      std::vector<cv::Point3f> obj;
      std::vector<cv::Point2f> img, proj;
      points_of(*usable[i], obj, img);
      cv::Mat rvec, tvec;
      auto it = std::find(index.begin(), index.end(), i);
      if (it != index.end()) {
        rvec = s.rvecs[static_cast<std::size_t>(it - index.begin())];
        tvec = s.tvecs[static_cast<std::size_t>(it - index.begin())];
      } else {
        cv::solvePnP(obj, img, s.k, s.dist, rvec, tvec);
      }
      cv::projectPoints(obj, rvec, tvec, s.k, s.dist, proj);
      double sum = 0;
      for (std::size_t p = 0; p < img.size(); ++p) {
        cv::Point2f d = proj[p] - img[p];
        sum += d.x * d.x + d.y * d.y;
      }
      view_rms[i] = std::sqrt(sum / static_cast<double>(img.size()));
    }
    if (round == 1) break;
    std::vector<double> sorted = view_rms;
    std::sort(sorted.begin(), sorted.end());
    double median = sorted[sorted.size() / 2];
    bool any = false;
    for (std::size_t i = 0; i < usable.size(); ++i) {
      outlier[i] = view_rms[i] > std::max(0.3, options.outlier_ratio * median);
      any |= outlier[i];
    }
    if (!any) break;
  }

  ZhangCalibration out;
  calib::CalibrationResult& r = out.result;
  r.model = "zhang";
  r.camera.width = size.width;
  r.camera.height = size.height;
  const double* d = s.dist.ptr<double>();
  r.intrinsics.fill(0.0);
  r.intrinsics[model::ax] = s.k(0, 0);
  r.intrinsics[model::ay] = s.k(1, 1);
  r.intrinsics[model::u0] = s.k(0, 2);
  r.intrinsics[model::v0] = s.k(1, 2);
  r.intrinsics[model::k1] = d[0];
  r.intrinsics[model::k2] = d[1];
  r.intrinsics[model::p1] = d[3];  // goniocal p1 multiplies r^2 + 2x^2: OpenCV's p2
  r.intrinsics[model::p2] = d[2];
  r.intrinsics[model::k3] = d[4];
  r.std.fill(NAN);
  const double* sd = s.std_intrinsics.ptr<double>();  // fx fy cx cy k1 k2 p1 p2 k3 ...
  r.std[model::ax] = sd[0], r.std[model::ay] = sd[1], r.std[model::u0] = sd[2], r.std[model::v0] = sd[3];
  r.std[model::k1] = sd[4], r.std[model::k2] = sd[5], r.std[model::p1] = sd[7], r.std[model::p2] = sd[6];
  r.std[model::k3] = sd[8];
  r.held = {"b1", "b2"};
  r.warnings.push_back("std: OpenCV 4.6 stdDeviationsIntrinsics, known to be inflated by about sqrt(2)");

  double su = 0, sv = 0;
  std::size_t accepted = 0;
  for (std::size_t i = 0; i < usable.size(); ++i) {
    out.views.push_back({usable[i]->name, view_rms[i], outlier[i]});
    if (outlier[i]) {
      r.warnings.push_back("outlier view left out: " + usable[i]->name + " (RMS " +
                           std::to_string(view_rms[i]) + " px)");
    }
    std::vector<cv::Point3f> obj;
    std::vector<cv::Point2f> img, proj;
    points_of(*usable[i], obj, img);
    cv::Mat rvec, tvec;
    cv::solvePnP(obj, img, s.k, s.dist, rvec, tvec);
    cv::projectPoints(obj, rvec, tvec, s.k, s.dist, proj);
    for (std::size_t p = 0; p < img.size(); ++p) {
      calib::ObservationResidual res;
      res.point = usable[i]->name + ":" + std::to_string(usable[i]->corners[p].id);
      res.psi_deg = res.phi_deg = NAN;
      res.u = img[p].x, res.v = img[p].y;
      res.du = proj[p].x - img[p].x, res.dv = proj[p].y - img[p].y;
      res.rejected = outlier[i];
      if (!outlier[i]) su += res.du * res.du, sv += res.dv * res.dv, ++accepted;
      if (outlier[i]) ++r.n_rejected;
      r.residuals.push_back(res);
    }
  }
  r.n_observations = r.residuals.size();
  r.rms_u_px = std::sqrt(su / static_cast<double>(std::max<std::size_t>(1, accepted)));
  r.rms_v_px = std::sqrt(sv / static_cast<double>(std::max<std::size_t>(1, accepted)));
  double f = (r.intrinsics[model::ax] + r.intrinsics[model::ay]) / 2;
  r.angular_rms_arcsec = std::atan(std::hypot(r.rms_u_px, r.rms_v_px) / std::sqrt(2.0) / f) * kArcsecPerRadian;
  r.solver.converged = true;
  r.solver.final_cost = s.rms;
  r.solver.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  r.source = "chessboard " + board.text() + ", " + std::to_string(usable.size()) + " views";
  return out;
}

}  // namespace goniocal::chessboard
