// Exports of a CalibrationResult to the formats other tools read: OpenCV FileStorage YAML and
// mrcal's .cameramodel. Neither holds b1/b2, so the export is a least-squares fit of the OpenCV
// model to the goniocal model's projections over the calibrated field, and its error is stated.
#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/core.hpp>
#include <sstream>

#include "calib/result.h"
#include "io/atomic_file.h"
#include "io/error.h"

namespace goniocal::calib {
namespace {

// OpenCV's projection of a normalized point; params = fx fy cx cy k1 k2 p1 p2 k3.
template <typename T>
void opencv_project(const T* q, double x, double y, T* uv) {
  const T r2 = T(x * x + y * y);
  const T radial = T(1) + r2 * (q[4] + r2 * (q[5] + r2 * q[8]));
  const T xd = T(x) * radial + T(2) * q[6] * T(x * y) + q[7] * (r2 + T(2 * x * x));
  const T yd = T(y) * radial + q[6] * (r2 + T(2 * y * y)) + T(2) * q[7] * T(x * y);
  uv[0] = q[0] * xd + q[2];
  uv[1] = q[1] * yd + q[3];
}

struct OpenCvFitError {
  double x, y, u, v;
  template <typename T>
  bool operator()(const T* q, T* residual) const {
    T uv[2];
    opencv_project(q, x, y, uv);
    residual[0] = uv[0] - T(u);
    residual[1] = uv[1] - T(v);
    return true;
  }
};

struct FieldSample {
  double x, y, u, v;  // normalized undistorted ray and the goniocal model's pixel
};

// A 41x41 grid over the calibrated field: the bounding box of the observations when the result
// carries them, else the whole image.
std::vector<FieldSample> field_samples(const CalibrationResult& r) {
  double umin = 0, umax = r.camera.width - 1.0, vmin = 0, vmax = r.camera.height - 1.0;
  if (!r.residuals.empty()) {
    umin = vmin = 1e300;
    umax = vmax = -1e300;
    for (const auto& o : r.residuals) {
      umin = std::min(umin, o.u), umax = std::max(umax, o.u);
      vmin = std::min(vmin, o.v), vmax = std::max(vmax, o.v);
    }
  }
  std::vector<FieldSample> samples;
  const int n = 41;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      const double u = umin + (umax - umin) * i / (n - 1.0);
      const double v = vmin + (vmax - vmin) * j / (n - 1.0);
      Eigen::Vector3d ray;
      if (!model::unproject(r.intrinsics, u, v, &ray)) continue;
      samples.push_back({ray.x() / ray.z(), ray.y() / ray.z(), u, v});
    }
  }
  return samples;
}

}  // namespace

OpenCvFit fit_opencv_model(const CalibrationResult& r) {
  using namespace model;
  const auto& in = r.intrinsics;
  // goniocal p1 multiplies (r^2 + 2x^2) in x: that is OpenCV's p2, and vice versa.
  std::array<double, 9> q = {in[ax], in[ay], in[u0], in[v0], in[k1], in[k2], in[p2], in[p1], in[k3]};
  const auto samples = field_samples(r);
  if (samples.size() < 20) throw Error(ErrorKind::solve_failed, "export: the model cannot be inverted over the field");
  ceres::Problem problem;
  for (const auto& s : samples) {
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<OpenCvFitError, 2, 9>(new OpenCvFitError{s.x, s.y, s.u, s.v}),
                             nullptr, q.data());
  }
  ceres::Solver::Options options;
  options.max_num_iterations = 100;
  options.function_tolerance = 1e-14;
  options.parameter_tolerance = 1e-14;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);

  OpenCvFit fit;
  fit.fx = q[0], fit.fy = q[1], fit.cx = q[2], fit.cy = q[3];
  fit.distortion = {q[4], q[5], q[6], q[7], q[8]};
  double sum2 = 0;
  for (const auto& s : samples) {
    double uv[2];
    opencv_project(q.data(), s.x, s.y, uv);
    const double e = std::hypot(uv[0] - s.u, uv[1] - s.v);
    sum2 += e * e;
    fit.max_error_px = std::max(fit.max_error_px, e);
  }
  fit.rms_error_px = std::sqrt(sum2 / static_cast<double>(samples.size()));
  char note[400];
  std::snprintf(note, sizeof note,
                "OpenCV/mrcal models have no b1 (x-only scale) or b2 (skew-like) term and swap p1/p2; "
                "fitted over the calibrated field (%zu samples): projection error RMS %.2g px, max %.2g px",
                samples.size(), fit.rms_error_px, fit.max_error_px);
  fit.note = note;
  return fit;
}

void export_opencv_yaml(const CalibrationResult& r, const OpenCvFit& fit, const std::filesystem::path& path) {
  cv::FileStorage fs(".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
  fs << "image_width" << r.camera.width;
  fs << "image_height" << r.camera.height;
  cv::Mat camera = (cv::Mat_<double>(3, 3) << fit.fx, 0, fit.cx, 0, fit.fy, fit.cy, 0, 0, 1);
  cv::Mat distortion(1, 5, CV_64F);
  for (int i = 0; i < 5; ++i) distortion.at<double>(0, i) = fit.distortion[static_cast<size_t>(i)];
  fs << "camera_matrix" << camera;
  fs << "distortion_coefficients" << distortion;
  fs << "goniocal_model" << r.model;
  fs << "conversion_rms_error_px" << fit.rms_error_px;
  fs << "conversion_max_error_px" << fit.max_error_px;
  fs << "conversion_note" << fit.note;
  io::write_file_atomically(path, fs.releaseAndGetString());
}

void export_mrcal_cameramodel(const CalibrationResult& r, const OpenCvFit& fit, const std::filesystem::path& path) {
  std::ostringstream out;
  out.precision(17);
  out << "# generated by goniocal from a '" << r.model << "' calibration\n";
  out << "# " << fit.note << "\n";
  out << "{\n    'lensmodel': 'LENSMODEL_OPENCV8',\n    'intrinsics': [ " << fit.fx << ", " << fit.fy << ", "
      << fit.cx << ", " << fit.cy;
  for (double d : fit.distortion) out << ", " << d;
  out << ", 0, 0, 0 ],\n";
  out << "    'imagersize': [ " << r.camera.width << ", " << r.camera.height << " ],\n";
  out << "    'extrinsics': [ 0, 0, 0, 0, 0, 0 ],\n}\n";
  io::write_file_atomically(path, out.str());
}

}  // namespace goniocal::calib
