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
#include "model/opencv_model.h"

namespace goniocal::calib {
namespace {

// OpenCV's projection (model/opencv_model.h) of a normalized point x, y.
template <typename T>
void opencv_project(const T* q, double x, double y, T* uv) {
  const T p[3] = {T(x), T(y), T(1)};
  model::opencv::project(q, p, uv);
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

// A 41x41 grid over the calibrated field.
std::vector<FieldSample> field_samples(const CalibrationResult& r) {
  const PixelBox field = calibrated_field(r);
  std::vector<FieldSample> samples;
  const int n = 41;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      const double u = field.u_min + (field.u_max - field.u_min) * i / (n - 1.0);
      const double v = field.v_min + (field.v_max - field.v_min) * j / (n - 1.0);
      Eigen::Vector3d ray;
      if (!model::unproject(r.intrinsics, u, v, &ray)) continue;
      samples.push_back({ray.x() / ray.z(), ray.y() / ray.z(), u, v});
    }
  }
  return samples;
}

// Distance from p to the segment a-b.
double segment_distance(const std::array<double, 2>& p, const std::array<double, 2>& a, const std::array<double, 2>& b) {
  const double ex = b[0] - a[0], ey = b[1] - a[1], length2 = ex * ex + ey * ey;
  const double t = length2 > 0 ? std::clamp(((p[0] - a[0]) * ex + (p[1] - a[1]) * ey) / length2, 0.0, 1.0) : 0;
  return std::hypot(p[0] - a[0] - t * ex, p[1] - a[1] - t * ey);
}

// The warning a user of the export needs when the data covered under half of the image.
std::string extrapolation_warning(const CalibrationResult& r) {
  const auto region = observed_region(r);
  const double image_area = static_cast<double>(r.camera.width) * r.camera.height;
  if (r.residuals.empty() || image_area <= 0) return "";
  double area = 0;
  for (size_t k = 0; k + 1 < region.size(); ++k) area += region[k][0] * region[k + 1][1] - region[k + 1][0] * region[k][1];
  const double fraction = std::abs(area) / 2 / image_area;
  if (fraction >= 0.5) return "";
  double farthest = 0;  // how far the image corners lie outside the region
  for (const std::array<double, 2> corner : {std::array<double, 2>{-0.5, -0.5}, std::array<double, 2>{r.camera.width - 0.5, -0.5},
                                             std::array<double, 2>{-0.5, r.camera.height - 0.5},
                                             std::array<double, 2>{r.camera.width - 0.5, r.camera.height - 0.5}}) {
    double nearest = region.empty() ? std::hypot(r.camera.width, r.camera.height) : 1e300;
    for (size_t k = 0; k + 1 < region.size(); ++k) nearest = std::min(nearest, segment_distance(corner, region[k], region[k + 1]));
    farthest = std::max(farthest, nearest);
  }
  char text[320];
  std::snprintf(text, sizeof text,
                "the observations cover %.0f %% of the image (valid_intrinsics_region: their convex hull); beyond it, "
                "up to %.0f px to the image corners, the polynomial is extrapolated: do not trust projections there",
                100 * fraction, farthest);
  return text;
}

}  // namespace

std::vector<std::array<double, 2>> observed_region(const CalibrationResult& r) {
  // Andrew's monotone chain over the accepted observations.
  std::vector<std::array<double, 2>> points;
  for (const auto& o : r.residuals)
    if (!o.rejected && std::isfinite(o.u) && std::isfinite(o.v)) points.push_back({o.u, o.v});
  std::sort(points.begin(), points.end());
  points.erase(std::unique(points.begin(), points.end()), points.end());
  if (points.size() < 3) return {};
  auto cross = [](const std::array<double, 2>& o, const std::array<double, 2>& a, const std::array<double, 2>& b) {
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
  };
  std::vector<std::array<double, 2>> hull(2 * points.size());
  size_t k = 0;
  for (const auto& p : points) {
    while (k >= 2 && cross(hull[k - 2], hull[k - 1], p) <= 0) --k;
    hull[k++] = p;
  }
  for (size_t i = points.size() - 1, lower = k + 1; i-- > 0;) {
    while (k >= lower && cross(hull[k - 2], hull[k - 1], points[i]) <= 0) --k;
    hull[k++] = points[i];
  }
  hull.resize(k);  // closed: the last vertex is the first again
  if (hull.size() < 4) return {};
  return hull;
}

OpenCvFit fit_opencv_model(const CalibrationResult& r) {
  model::opencv::Params q = model::opencv::from_goniocal(r.intrinsics);
  const auto samples = field_samples(r);
  if (samples.size() < 20) throw Error(ErrorKind::solve_failed, "export: the model cannot be inverted over the field");
  ceres::Problem problem;
  for (const auto& s : samples) {
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<OpenCvFitError, 2, model::opencv::kParamCount>(new OpenCvFitError{s.x, s.y, s.u, s.v}),
                             nullptr, q.data());
  }
  ceres::Solver::Options options;
  options.max_num_iterations = 100;
  options.function_tolerance = 1e-14;
  options.parameter_tolerance = 1e-14;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);

  OpenCvFit fit;
  fit.fx = q[model::opencv::fx], fit.fy = q[model::opencv::fy], fit.cx = q[model::opencv::cx], fit.cy = q[model::opencv::cy];
  fit.distortion = model::opencv::distortion_coefficients(q);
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
  fit.extrapolation = extrapolation_warning(r);
  if (!fit.extrapolation.empty()) fit.note += "; " + fit.extrapolation;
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
  // Where the observations were (the .cameramodel's valid_intrinsics_region): N x 2, closed.
  const auto region = observed_region(r);
  if (!region.empty()) {
    cv::Mat contour(static_cast<int>(region.size()), 2, CV_64F);
    for (int k = 0; k < contour.rows; ++k)
      contour.at<double>(k, 0) = region[static_cast<size_t>(k)][0], contour.at<double>(k, 1) = region[static_cast<size_t>(k)][1];
    fs << "valid_intrinsics_region" << contour;
  }
  io::write_file_atomically(path, fs.releaseAndGetString());
}

void export_mrcal_cameramodel(const CalibrationResult& r, const OpenCvFit& fit, const std::filesystem::path& path) {
  std::ostringstream out;
  out.precision(17);
  out << "# generated by goniocal from a '" << r.model << "' calibration\n";
  out << "# " << fit.note << "\n";
  if (!fit.extrapolation.empty()) out << "# WARNING: " << fit.extrapolation << "\n";
  out << "{\n    'lensmodel': 'LENSMODEL_OPENCV8',\n    'intrinsics': [ " << fit.fx << ", " << fit.fy << ", "
      << fit.cx << ", " << fit.cy;
  for (double d : fit.distortion) out << ", " << d;
  out << ", 0, 0, 0 ],\n";
  out << "    'imagersize': [ " << r.camera.width << ", " << r.camera.height << " ],\n";
  // Where the observations were (mrcal-show-* draw it; projections outside it are extrapolated).
  const auto region = observed_region(r);
  if (!region.empty()) {
    out << "    'valid_intrinsics_region': [\n";
    for (const auto& p : region) out << "        [ " << p[0] << ", " << p[1] << " ],\n";
    out << "    ],\n";
  }
  out << "    'extrinsics': [ 0, 0, 0, 0, 0, 0 ],\n}\n";
  io::write_file_atomically(path, out.str());
}

}  // namespace goniocal::calib
