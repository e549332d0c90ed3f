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
#include "report/figures.h"
#include "report/plot.h"
#include "report/projection_uncertainty.h"
#include "report/view_plots.h"

namespace goniocal::report {
namespace {

using calib::CalibrationResult;

const cv::Scalar kAccepted(180, 90, 20), kRejected(30, 30, 220), kModel(70, 70, 70), kOther(40, 150, 40);

// The key of a residual plot: a round residual near the 95th percentile, drawn `target_px` long.
// Returns the key's value in px of residual; px of drawing per px of residual is target_px / it.
double residual_key(const CalibrationResult& r) {
  std::vector<double> norms;
  for (const auto& o : r.residuals)
    if (!o.rejected) norms.push_back(std::hypot(o.du, o.dv));
  if (norms.empty()) return 1;
  std::sort(norms.begin(), norms.end());
  const double p95 = norms[static_cast<size_t>(0.95 * static_cast<double>(norms.size() - 1))];
  return nice_number(p95 > 0 ? p95 : 1);
}

std::vector<cv::Point2d> region_polygon(const CalibrationResult& r) {
  std::vector<cv::Point2d> polygon;
  for (const auto& p : calib::observed_region(r)) polygon.emplace_back(p[0], p[1]);
  return polygon;
}

// The method's composite image: every spot the camera saw, on the sensor.
Canvas spots_plot(const CalibrationResult& r) {
  Canvas c = image_canvas(r, "Spot positions (all table positions)", {.legend_rows = 1});
  cv::rectangle(c.image(), c.frame(), {20, 20, 20}, cv::FILLED);
  for (const auto& o : r.residuals) c.dot(o.u, o.v, 2.5, o.rejected ? kRejected : cv::Scalar(255, 255, 255));
  c.axes("u [px]", "v [px]");
  c.legend(std::to_string(r.residuals.size()) + " observations, " + std::to_string(r.n_rejected) + " rejected (red)", 0);
  return c;
}

Canvas residuals_image_plot(const CalibrationResult& r) {
  Canvas c = image_canvas(r, "Residuals over the image (predicted - observed)");
  const double key = residual_key(r), scale = 25 / key;
  for (const auto& o : r.residuals) c.arrow(o.u, o.v, o.du * scale, o.dv * scale, o.rejected ? kRejected : kAccepted, 60);
  c.axes("u [px]", "v [px]");
  c.legend("RMS u " + format_number(r.rms_u_px, 3) + " px, v " + format_number(r.rms_v_px, 3) + " px; red ringed: rejected, clipped", 0);
  c.legend("residual", 1);
  c.reference_arrow(key, scale, "px", kAccepted, 1);
  return c;
}

Canvas residuals_table_plot(const CalibrationResult& r) {
  double lo = 1e300, hi = -1e300;
  for (const auto& o : r.residuals) lo = std::min({lo, o.psi_deg, o.phi_deg}), hi = std::max({hi, o.psi_deg, o.phi_deg});
  const double pad = 0.05 * (hi - lo) + 0.5;
  Canvas c(900, 0, lo - pad, hi + pad, lo - pad, hi + pad, "Residuals over the table grid", {.equal_aspect = true});
  const double key = residual_key(r), scale = 15 / key;
  for (const auto& o : r.residuals)
    c.arrow(o.phi_deg, o.psi_deg, o.du * scale, o.dv * scale, o.rejected ? kRejected : kAccepted, 40);
  c.axes("phi (inner axis) [deg]", "psi (outer axis) [deg]");
  c.legend("arrows in pixels: u right, v down; red: rejected", 0);
  c.legend("residual", 1);
  c.reference_arrow(key, scale, "px", kAccepted, 1);
  return c;
}

// Distortion: where the model puts a pixel minus where the pinhole would, over the image, with
// the part no observation reached hatched (the polynomial is extrapolated there).
Canvas distortion_plot(const CalibrationResult& r) {
  using namespace model;
  const auto& in = r.intrinsics;
  Canvas c = image_canvas(r, "Distortion (model - pinhole)", {.legend_rows = 3});
  const auto region = region_polygon(r);
  if (!region.empty()) c.shade_outside(region, "no observations here (extrapolated)", 0);
  std::vector<cv::Point2f> contour;
  for (const auto& p : region) contour.emplace_back(static_cast<float>(p.x), static_cast<float>(p.y));
  auto observed = [&](double u, double v) {
    return contour.size() < 3 || cv::pointPolygonTest(contour, cv::Point2f(static_cast<float>(u), static_cast<float>(v)), false) >= 0;
  };
  const int n = 17;
  std::vector<std::array<double, 4>> field;
  double largest_inside = 0, largest = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const double u = (r.camera.width - 1.0) * i / (n - 1.0), v = (r.camera.height - 1.0) * j / (n - 1.0);
      Eigen::Vector3d ray;
      if (!unproject(in, u, v, &ray)) continue;
      const double pinhole_u = in[u0] + in[ax] * ray.x() / ray.z(), pinhole_v = in[v0] + in[ay] * ray.y() / ray.z();
      field.push_back({u, v, u - pinhole_u, v - pinhole_v});
      const double size = std::hypot(u - pinhole_u, v - pinhole_v);
      largest = std::max(largest, size);
      if (observed(u, v)) largest_inside = std::max(largest_inside, size);
    }
  // Scaled to what the data reached; extrapolated arrows longer than that are clipped and ringed.
  const double reach = largest_inside > 0 ? largest_inside : largest;
  const double key = nice_number(reach > 0 ? reach / 2 : 1), scale = 20 / key;
  for (const auto& f : field) c.arrow(f[0], f[1], f[2] * scale, f[3] * scale, kAccepted, 45);
  c.dot(in[u0], in[v0], 5, kRejected);
  c.axes("u [px]", "v [px]");
  c.legend("largest " + format_number(largest_inside, 3) + " px where observed, " + format_number(largest, 3) +
               " px over the image (ringed: clipped); red: principal point", 1);
  c.legend("displacement", 2);
  c.reference_arrow(key, scale, "px", kAccepted, 2);
  return c;
}

// Each parameter with its standard deviation, and the correlation matrix of the free ones.
Canvas uncertainty_plot(const CalibrationResult& r) {
  Canvas c(1100, 640, "Parameters and 1-sigma uncertainties (" + r.model + " model)");
  cv::Mat& image = c.image();
  auto put = [&](const std::string& s, int x, int y, double scale = 0.5, cv::Scalar color = {0, 0, 0}) {
    cv::putText(image, s, {x, y}, cv::FONT_HERSHEY_SIMPLEX, scale, color, 1, cv::LINE_AA);
  };
  int y = 90;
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
  c.legend("angular RMS " + format_number(r.angular_rms_arcsec, 3) + " arcsec, predicted " +
               format_number(r.predicted_angular_error_arcsec, 3) + " arcsec", 0);
  // Correlation heat map: blue -1, white 0, red +1, with its colour bar.
  const auto n = static_cast<int>(r.correlation_names.size());
  if (n > 0 && r.correlation.rows() == n) {
    const int cell = std::min(38, 480 / n), x0 = 560, y0 = 100;
    put("correlation of the free parameters", x0, 84, 0.5);
    for (int a = 0; a < n; ++a) {
      put(r.correlation_names[static_cast<size_t>(a)], x0 - 45, y0 + a * cell + cell / 2 + 5, 0.4);
      put(r.correlation_names[static_cast<size_t>(a)], x0 + a * cell + 2, y0 + n * cell + 15, 0.35);
      for (int b = 0; b < n; ++b) {
        const double v = std::clamp(r.correlation(a, b), -1.0, 1.0);
        cv::rectangle(image, cv::Rect(x0 + b * cell, y0 + a * cell, cell, cell), diverging((v + 1) / 2), cv::FILLED);
        if (std::abs(v) > 0.9 && a != b) put(format_number(v, 2), x0 + b * cell + 1, y0 + a * cell + cell / 2 + 4, 0.28);
      }
    }
    cv::rectangle(image, cv::Rect(x0, y0, n * cell, n * cell), {0, 0, 0}, 1);
    c.colour_bar(-1, 1, diverging, "correlation", cv::Rect(x0 + n * cell + 20, y0, 18, n * cell));
  }
  return c;
}

// The projection uncertainty across the image (report/projection_uncertainty.h), as a colour
// map with contours at the colour bar's ticks and the outline of where the observations were.
Canvas projection_uncertainty_plot(const CalibrationResult& r, const ProjectionUncertainty& p) {
  const UncertaintyGrid g = uncertainty_grid(p, r.camera, 48);
  Canvas c = image_canvas(r, "Projection uncertainty (1 sigma, worst direction)", {.legend_rows = 3, .colour_bar = true});
  const auto region = region_polygon(r);
  std::vector<cv::Point2f> contour;
  for (const auto& q : region) contour.emplace_back(static_cast<float>(q.x), static_cast<float>(q.y));
  double worst = 0, worst_inside = 0, best = 1e300;
  for (Eigen::Index j = 0; j < g.stdev_px.rows(); ++j)
    for (Eigen::Index i = 0; i < g.stdev_px.cols(); ++i) {
      const double s = g.stdev_px(j, i);
      if (!std::isfinite(s)) continue;
      worst = std::max(worst, s), best = std::min(best, s);
      const cv::Point2f at(static_cast<float>(g.u[static_cast<size_t>(i)]), static_cast<float>(g.v[static_cast<size_t>(j)]));
      if (contour.size() < 3 || cv::pointPolygonTest(contour, at, false) >= 0) worst_inside = std::max(worst_inside, s);
    }
  // The colour range: 0 to three times the worst where observed (beyond: the top colour), round.
  double hi = std::min(worst, 3 * (worst_inside > 0 ? worst_inside : worst));
  if (!(hi > 0)) hi = 1;
  const double step = nice_number(hi / 5);
  hi = std::ceil(hi / step - 1e-9) * step;
  cv::Mat values(static_cast<int>(g.stdev_px.rows()), static_cast<int>(g.stdev_px.cols()), CV_64F);
  for (int j = 0; j < values.rows; ++j)
    for (int i = 0; i < values.cols; ++i) {
      const double s = g.stdev_px(j, i);
      values.at<double>(j, i) = std::isfinite(s) ? std::min(s, hi) : hi;
    }
  // The grid spans pixel centres 0..W-1; the frame spans -0.5..W-0.5 (half a pixel more).
  cv::Mat fine;
  cv::resize(values, fine, c.frame().size(), 0, 0, cv::INTER_LINEAR);
  cv::Mat roi = c.image()(c.frame());
  for (int y = 0; y < fine.rows; ++y)
    for (int x = 0; x < fine.cols; ++x) {
      const cv::Scalar colour = viridis(fine.at<double>(y, x) / hi);
      roi.at<cv::Vec3b>(y, x) = cv::Vec3b(cv::saturate_cast<uchar>(colour[0]), cv::saturate_cast<uchar>(colour[1]),
                                          cv::saturate_cast<uchar>(colour[2]));
    }
  c.colour_bar(0, hi, viridis, "worst-direction 1-sigma [px]");
  for (double level : c.colour_bars().back().ticks) {
    if (level <= 0 || level >= hi) continue;
    cv::Mat above = fine > level;
    std::vector<std::vector<cv::Point>> lines;
    cv::findContours(above, lines, cv::RETR_LIST, cv::CHAIN_APPROX_SIMPLE);
    cv::drawContours(roi, lines, -1, {0, 0, 0}, 1, cv::LINE_AA);
  }
  if (region.size() >= 3) {
    std::vector<cv::Point> outline;
    for (const auto& q : region) outline.emplace_back(c.to_pixel(q.x, q.y));
    cv::polylines(c.image(), outline, true, {255, 255, 255}, 2, cv::LINE_AA);
  }
  c.axes("u [px]", "v [px]");
  const auto d = p.distance_m();
  c.legend(std::string(d ? "a table-fixed point " + format_number(*d, 3) + " m away" : "a table-fixed direction") +
               " at each pixel (R_RC takes up a common rotation)", 0);
  c.legend("white: where observations were; contours at the bar's ticks", 1);
  c.legend(format_number(best, 2) + " px best, " + format_number(worst_inside, 2) + " px worst observed, " +
               format_number(worst, 2) + " px worst in the image", 2);
  return c;
}

Canvas focal_distance_plot(const CalibrationResult& r) {
  double dmin = 1e300, dmax = -1e300, amin = 1e300, amax = -1e300;
  for (const auto& f : r.per_point_fits) {
    dmin = std::min(dmin, f.distance_m), dmax = std::max(dmax, f.distance_m);
    for (double a : {f.intrinsics[model::ax], f.intrinsics[model::ay]}) amin = std::min(amin, a), amax = std::max(amax, a);
  }
  for (double a : {r.intrinsics[model::ax], r.intrinsics[model::ay]}) amin = std::min(amin, a), amax = std::max(amax, a);
  const double dpad = 0.1 * (dmax - dmin) + 0.1, apad = 0.15 * (amax - amin) + 0.2;
  Canvas c(900, 650, dmin - dpad, dmax + dpad, amin - apad, amax + apad, "Focal length against distance");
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
  return c;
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
  if (parameter_covariance(r)) {
    const ProjectionUncertainty p(r);
    md << "Projection uncertainty (1 sigma, worst direction; projection_uncertainty.png): "
       << format_number(p.worst_direction_stdev(r.intrinsics[model::u0], r.intrinsics[model::v0]), 2)
       << " px at the principal point, " << format_number(p.worst_direction_stdev(0, 0), 2) << " px at the top-left corner.\n\n";
  }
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

Canvas image_canvas(const CalibrationResult& r, const std::string& title, CanvasOptions options) {
  options.y_down = true;
  options.equal_aspect = true;
  return Canvas(900, 0, -0.5, r.camera.width - 0.5, -0.5, r.camera.height - 0.5, title, options);
}

std::vector<Figure> draw_figures(const CalibrationResult& r) {
  if (r.camera.width <= 0 || r.camera.height <= 0) throw Error(ErrorKind::bad_input, "report: the result has no camera size");
  std::vector<Figure> figures;
  const std::vector<ViewSummary> views = view_summaries(r);
  if (views.empty()) figures.push_back({"spots.png", spots_plot(r)});
  else figures.push_back({"coverage.png", coverage_plot(r, views)});
  figures.push_back({"residuals_image.png", residuals_image_plot(r)});
  if (!views.empty()) figures.push_back({"view_rms.png", view_rms_plot(views)});
  const bool table_angles = !r.residuals.empty() && std::all_of(r.residuals.begin(), r.residuals.end(), [](const auto& o) {
    return std::isfinite(o.psi_deg) && std::isfinite(o.phi_deg);
  });
  if (table_angles) figures.push_back({"residuals_table.png", residuals_table_plot(r)});
  figures.push_back({"distortion.png", distortion_plot(r)});
  figures.push_back({"uncertainty.png", uncertainty_plot(r)});
  if (parameter_covariance(r)) figures.push_back({"projection_uncertainty.png", projection_uncertainty_plot(r, ProjectionUncertainty(r))});
  if (r.per_point_fits.size() >= 2) figures.push_back({"focal_vs_distance.png", focal_distance_plot(r)});
  return figures;
}

ReportFiles write_report(const CalibrationResult& r, const std::filesystem::path& directory) {
  if (r.camera.width <= 0 || r.camera.height <= 0) throw Error(ErrorKind::bad_input, "report: the result has no camera size");
  const std::vector<Figure> figures = draw_figures(r);
  io::create_directories_durably(directory);
  ReportFiles files;
  std::vector<std::string> names;
  for (const Figure& f : figures) {
    save_png(f.canvas.image(), (directory / f.file).string());
    files.plots.push_back(directory / f.file);
    names.push_back(f.file);
  }
  files.summary = directory / "report.md";
  io::write_file_atomically(files.summary, summary_markdown(r, names, view_summaries(r)));
  return files;
}

}  // namespace goniocal::report
