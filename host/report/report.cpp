// The report's figures. Colours (BGR): accepted blue, rejected red, model lines dark grey.
#include "report/report.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <set>
#include <sstream>
#include <tuple>

#include "io/atomic_file.h"
#include "io/error.h"
#include "report/plot.h"
#include "report/view_plots.h"

namespace goniocal::report {
namespace {

using calib::CalibrationResult;

const cv::Scalar kAccepted(180, 90, 20), kRejected(30, 30, 220), kModel(70, 70, 70), kOther(40, 150, 40);

// Arrow scale: the 95th percentile residual is drawn `target_px` long.
double arrow_scale(const CalibrationResult& r, double target_px) {
  std::vector<double> norms;
  for (const auto& o : r.residuals)
    if (!o.rejected) norms.push_back(std::hypot(o.du, o.dv));
  if (norms.empty()) return 1;
  std::sort(norms.begin(), norms.end());
  const double p95 = norms[static_cast<size_t>(0.95 * static_cast<double>(norms.size() - 1))];
  return p95 > 0 ? target_px / p95 : 1;
}

// The method's composite image: every spot the camera saw, on the sensor.
cv::Mat spots_plot(const CalibrationResult& r) {
  Canvas c(900, 900, 0, r.camera.width, 0, r.camera.height, true, "Spot positions (all table positions)");
  cv::rectangle(c.image(), c.frame(), {20, 20, 20}, cv::FILLED);
  for (const auto& o : r.residuals) c.dot(o.u, o.v, 2.5, o.rejected ? kRejected : cv::Scalar(255, 255, 255));
  c.axes("u [px]", "v [px]");
  c.legend(std::to_string(r.residuals.size()) + " observations, " + std::to_string(r.n_rejected) + " rejected (red)", 0);
  return c.image();
}

cv::Mat residuals_image_plot(const CalibrationResult& r) {
  Canvas c(900, 900, 0, r.camera.width, 0, r.camera.height, true, "Residuals over the image (predicted - observed)");
  const double scale = arrow_scale(r, 25);
  for (const auto& o : r.residuals) c.arrow(o.u, o.v, o.du * scale, o.dv * scale, o.rejected ? kRejected : kAccepted, 60);
  c.axes("u [px]", "v [px]");
  c.legend("arrow of 25 px = " + format_number(25 / scale, 2) + " px residual; red ringed: rejected, clipped", 0);
  c.legend("RMS u " + format_number(r.rms_u_px, 3) + " px, v " + format_number(r.rms_v_px, 3) + " px", 1);
  return c.image();
}

cv::Mat residuals_table_plot(const CalibrationResult& r) {
  double lo = 1e300, hi = -1e300;
  for (const auto& o : r.residuals) lo = std::min({lo, o.psi_deg, o.phi_deg}), hi = std::max({hi, o.psi_deg, o.phi_deg});
  const double pad = 0.05 * (hi - lo) + 0.5;
  Canvas c(900, 900, lo - pad, hi + pad, lo - pad, hi + pad, false, "Residuals over the table grid");
  const double scale = arrow_scale(r, 15);
  for (const auto& o : r.residuals)
    c.arrow(o.phi_deg, o.psi_deg, o.du * scale, o.dv * scale, o.rejected ? kRejected : kAccepted, 40);
  c.axes("phi (inner axis) [deg]", "psi (outer axis) [deg]");
  c.legend("arrow of 15 px = " + format_number(15 / scale, 2) + " px residual (u right, v down); red: rejected", 0);
  return c.image();
}

// Distortion: where the model puts a pixel minus where the pinhole would, over the image.
cv::Mat distortion_plot(const CalibrationResult& r) {
  using namespace model;
  const auto& in = r.intrinsics;
  Canvas c(900, 900, 0, r.camera.width, 0, r.camera.height, true, "Distortion (model - pinhole)");
  const int n = 17;
  std::vector<std::array<double, 4>> field;
  double largest = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const double u = (r.camera.width - 1.0) * i / (n - 1.0), v = (r.camera.height - 1.0) * j / (n - 1.0);
      Eigen::Vector3d ray;
      if (!unproject(in, u, v, &ray)) continue;
      const double pinhole_u = in[u0] + in[ax] * ray.x() / ray.z(), pinhole_v = in[v0] + in[ay] * ray.y() / ray.z();
      field.push_back({u, v, u - pinhole_u, v - pinhole_v});
      largest = std::max(largest, std::hypot(u - pinhole_u, v - pinhole_v));
    }
  const double scale = largest > 0 ? 40 / largest : 1;
  for (const auto& f : field) c.arrow(f[0], f[1], f[2] * scale, f[3] * scale, kAccepted);
  c.dot(in[u0], in[v0], 5, kRejected);
  c.axes("u [px]", "v [px]");
  c.legend("largest displacement " + format_number(largest, 3) + " px (arrow 40 px); red: principal point", 0);
  return c.image();
}

// Each parameter with its standard deviation, and the correlation matrix of the free ones.
cv::Mat uncertainty_plot(const CalibrationResult& r) {
  cv::Mat image(620, 1100, CV_8UC3, cv::Scalar(255, 255, 255));
  auto put = [&](const std::string& s, int x, int y, double scale = 0.5, cv::Scalar color = {0, 0, 0}) {
    cv::putText(image, s, {x, y}, cv::FONT_HERSHEY_SIMPLEX, scale, color, 1, cv::LINE_AA);
  };
  put("Parameters and 1-sigma uncertainties (" + r.model + " model)", 20, 30, 0.7);
  int y = 70;
  for (int i = 0; i < model::kIntrinsicCount; ++i) {
    const auto k = static_cast<size_t>(i);
    const bool held = std::find(r.held.begin(), r.held.end(), std::string(model::kIntrinsicNames[k])) != r.held.end();
    put(std::string(model::kIntrinsicNames[k]), 20, y);
    put(format_number(r.intrinsics[k], 8), 70, y);
    put(held ? "held" : (std::isfinite(r.std[k]) ? "+- " + format_number(r.std[k], 2) : "?"), 220, y);
    y += 28;
  }
  if (r.t_rc_mm) {
    put("t_RC [mm] " + format_number(r.t_rc_mm->x(), 3) + " " + format_number(r.t_rc_mm->y(), 3) + " " +
            format_number(r.t_rc_mm->z(), 3), 20, y);
    y += 28;
    if (r.t_rc_std_mm)
      put("   +- " + format_number(r.t_rc_std_mm->x(), 2) + " " + format_number(r.t_rc_std_mm->y(), 2) + " " +
              format_number(r.t_rc_std_mm->z(), 2), 20, y);
    y += 28;
  }
  put("angular RMS " + format_number(r.angular_rms_arcsec, 3) + " arcsec, predicted " +
          format_number(r.predicted_angular_error_arcsec, 3) + " arcsec", 20, y + 10, 0.45);
  // Correlation heat map: blue negative, red positive, white zero.
  const auto n = static_cast<int>(r.correlation_names.size());
  if (n > 0 && r.correlation.rows() == n) {
    const int cell = std::min(38, 480 / n), x0 = 560, y0 = 80;
    put("correlation of the free parameters", x0, 60, 0.5);
    for (int a = 0; a < n; ++a) {
      put(r.correlation_names[static_cast<size_t>(a)], x0 - 45, y0 + a * cell + cell / 2 + 5, 0.4);
      put(r.correlation_names[static_cast<size_t>(a)], x0 + a * cell + 2, y0 + n * cell + 15, 0.35);
      for (int b = 0; b < n; ++b) {
        const double v = std::clamp(r.correlation(a, b), -1.0, 1.0);
        const cv::Scalar color = v >= 0 ? cv::Scalar(255 * (1 - v), 255 * (1 - v), 255) : cv::Scalar(255, 255 * (1 + v), 255 * (1 + v));
        cv::rectangle(image, cv::Rect(x0 + b * cell, y0 + a * cell, cell, cell), color, cv::FILLED);
        if (std::abs(v) > 0.9 && a != b) put(format_number(v, 2), x0 + b * cell + 1, y0 + a * cell + cell / 2 + 4, 0.28);
      }
    }
    cv::rectangle(image, cv::Rect(x0, y0, n * cell, n * cell), {0, 0, 0}, 1);
  }
  return image;
}

cv::Mat focal_distance_plot(const CalibrationResult& r) {
  double dmin = 1e300, dmax = -1e300, amin = 1e300, amax = -1e300;
  for (const auto& f : r.per_point_fits) {
    dmin = std::min(dmin, f.distance_m), dmax = std::max(dmax, f.distance_m);
    for (double a : {f.intrinsics[model::ax], f.intrinsics[model::ay]}) amin = std::min(amin, a), amax = std::max(amax, a);
  }
  for (double a : {r.intrinsics[model::ax], r.intrinsics[model::ay]}) amin = std::min(amin, a), amax = std::max(amax, a);
  const double dpad = 0.1 * (dmax - dmin) + 0.1, apad = 0.15 * (amax - amin) + 0.2;
  Canvas c(900, 650, dmin - dpad, dmax + dpad, amin - apad, amax + apad, false, "Focal length against distance");
  for (const auto& f : r.per_point_fits) {
    for (int axis : {model::ax, model::ay}) {
      const auto k = static_cast<size_t>(axis);
      const cv::Scalar color = axis == model::ax ? kAccepted : kOther;
      c.dot(f.distance_m, f.intrinsics[k], 5, color);
      if (std::isfinite(f.std[k])) c.line(f.distance_m, f.intrinsics[k] - f.std[k], f.distance_m, f.intrinsics[k] + f.std[k], color, 2);
    }
  }
  c.line(dmin - dpad, r.intrinsics[model::ax], dmax + dpad, r.intrinsics[model::ax], kAccepted, 1);
  c.line(dmin - dpad, r.intrinsics[model::ay], dmax + dpad, r.intrinsics[model::ay], kOther, 1);
  c.axes("distance of the reference point [m]", "a [px]");
  c.legend("dots: paper model fitted per distance (t_RC = 0); blue ax, green ay", 0);
  c.legend("lines: " + r.model + " model over all points" + (r.t_rc_mm ? " (t_RC estimated)" : ""), 1);
  return c.image();
}

std::string summary_markdown(const CalibrationResult& r, const std::vector<std::string>& plots,
                             const std::vector<ViewSummary>& views) {
  std::ostringstream md;
  md << "# Calibration report\n\n";
  md << "Source: `" << r.source << "`; model **" << r.model << "**; camera " << r.camera.width << "x" << r.camera.height;
  // Pitch and lens only when given (a chessboard calibration does not need them).
  if (r.camera.pixel_pitch_um > 0) md << ", " << r.camera.pixel_pitch_um << " um pixels";
  if (r.camera.focal_mm > 0) md << ", " << r.camera.focal_mm << " mm lens";
  md << ".\n\n";
  md << "Residual RMS: u " << format_number(r.rms_u_px, 3) << " px, v " << format_number(r.rms_v_px, 3) << " px ("
     << format_number(r.angular_rms_arcsec, 3) << " arcsec per coordinate); predicted angular error of a measured direction "
     << format_number(r.predicted_angular_error_arcsec, 3) << " arcsec. Observations: " << r.n_observations << ", rejected "
     << r.n_rejected << ".\n\n";
  // Chessboard results carry the two estimates std is chosen from: shown beside it.
  const bool both = r.std_covariance && r.std_jackknife;
  auto cell = [](double v) { return std::isfinite(v) ? format_number(v, 3) : std::string("held"); };
  if (both) md << "std: " << r.std_method << " (the covariance assumes independent corner errors).\n\n";
  md << "| parameter | value | std |" << (both ? " std covariance | std jackknife |" : "") << "\n| --- | ---: | ---: |"
     << (both ? " ---: | ---: |" : "") << "\n";
  for (int i = 0; i < model::kIntrinsicCount; ++i) {
    const auto k = static_cast<size_t>(i);
    md << "| " << model::kIntrinsicNames[k] << " | " << format_number(r.intrinsics[k], 9) << " | " << cell(r.std[k]) << " |";
    if (both) md << " " << cell((*r.std_covariance)[k]) << " | " << cell((*r.std_jackknife)[k]) << " |";
    md << "\n";
  }
  if (r.t_rc_mm) md << "| t_RC [mm] | " << r.t_rc_mm->transpose() << " | " << (r.t_rc_std_mm ? *r.t_rc_std_mm : Eigen::Vector3d::Zero()).transpose() << " |\n";
  md << "\n";
  if (!r.warnings.empty()) {
    md << "## Warnings\n\n";
    for (const auto& w : r.warnings) md << "- " << w << "\n";
    md << "\n";
  }
  if (r.cross_validation) {
    md << "## Four interleaved subsets\n\n| group | n | ax | ay | u0 | v0 | k1 | RMS px | held-out px | held-out arcsec |\n"
          "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n";
    for (const auto& g : r.cross_validation->groups) {
      md << "| " << g.name << " | " << g.n_observations;
      for (int p : {model::ax, model::ay, model::u0, model::v0, model::k1})
        md << " | " << format_number(g.intrinsics[static_cast<size_t>(p)], 7);
      md << " | " << format_number(g.rms_px, 3) << " | " << format_number(g.heldout_rms_px, 3) << " | "
         << format_number(g.heldout_rms_arcsec, 3) << " |\n";
    }
    for (const auto& [label, values, digits] : {std::tuple{"mean", r.cross_validation->mean, 7}, std::tuple{"std", r.cross_validation->std_dev, 3}}) {
      md << "| " << label << " | ";
      for (int p : {model::ax, model::ay, model::u0, model::v0, model::k1})
        md << " | " << format_number(values[static_cast<size_t>(p)], digits);
      md << " | | | |\n";
    }
    md << "\nExtrapolation: fitted on the inner 2/3 of the table range, the outer ring (" << r.cross_validation->outer_ring_n
       << " positions) is predicted to " << format_number(r.cross_validation->outer_ring_rms_px, 3) << " px ("
       << format_number(r.cross_validation->outer_ring_rms_arcsec, 3) << " arcsec) per coordinate.\n\n";
  }
  if (!views.empty()) {
    md << "## Views\n\n| # | view | corners | RMS px | |\n| ---: | --- | ---: | ---: | --- |\n";
    for (size_t k = 0; k < views.size(); ++k)
      md << "| " << k << " | " << views[k].name << " | " << views[k].corners << " | " << format_number(views[k].rms_px, 3)
         << " | " << (views[k].rejected ? "outlier, left out" : "") << " |\n";
    md << "\n";
  }
  md << "## Plots\n\n";
  for (const auto& p : plots) md << "![" << p << "](" << p << ")\n\n";
  return md.str();
}

}  // namespace

ReportFiles write_report(const CalibrationResult& r, const std::filesystem::path& directory) {
  io::create_directories_durably(directory);
  if (r.camera.width <= 0 || r.camera.height <= 0) throw Error(ErrorKind::bad_input, "report: the result has no camera size");
  ReportFiles files;
  std::vector<std::string> names;
  auto emit = [&](const std::string& name, const cv::Mat& image) {
    save_png(image, (directory / name).string());
    files.plots.push_back(directory / name);
    names.push_back(name);
  };
  const std::vector<ViewSummary> views = view_summaries(r);
  if (views.empty()) emit("spots.png", spots_plot(r));
  else emit("coverage.png", coverage_plot(r, views));
  emit("residuals_image.png", residuals_image_plot(r));
  if (!views.empty()) emit("view_rms.png", view_rms_plot(views));
  const bool table_angles = !r.residuals.empty() && std::all_of(r.residuals.begin(), r.residuals.end(), [](const auto& o) {
    return std::isfinite(o.psi_deg) && std::isfinite(o.phi_deg);
  });
  if (table_angles) emit("residuals_table.png", residuals_table_plot(r));
  emit("distortion.png", distortion_plot(r));
  emit("uncertainty.png", uncertainty_plot(r));
  if (r.per_point_fits.size() >= 2) emit("focal_vs_distance.png", focal_distance_plot(r));
  files.summary = directory / "report.md";
  io::write_file_atomically(files.summary, summary_markdown(r, names, views));
  return files;
}

}  // namespace goniocal::report
