// The figures of calibrations from board views (chessboard / Zhang): which views a residual
// belongs to (its id is "view:corner"), the corner coverage map and the per-view RMS chart.
#include "report/view_plots.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <opencv2/imgproc.hpp>

#include "report/figures.h"
#include "report/plot.h"

namespace goniocal::report {

std::vector<ViewSummary> view_summaries(const calib::CalibrationResult& r) {
  std::vector<ViewSummary> views;
  std::map<std::string, std::size_t> index;
  for (const auto& o : r.residuals) {
    if (std::isfinite(o.psi_deg) || std::isfinite(o.phi_deg)) return {};
    const auto colon = o.point.rfind(':');
    if (colon == std::string::npos || colon == 0) return {};
    const std::string name = o.point.substr(0, colon);
    auto [it, inserted] = index.emplace(name, views.size());
    if (inserted) views.push_back({name, 0, 0, false});
    ViewSummary& v = views[it->second];
    v.rms_px += o.du * o.du + o.dv * o.dv;  // sum for now
    ++v.corners;
    v.rejected = v.rejected || o.rejected;
  }
  for (auto& v : views) v.rms_px = std::sqrt(v.rms_px / static_cast<double>(std::max<std::size_t>(1, v.corners)));
  return views;
}

namespace {

// Distinct colours for views (BGR), cycled.
cv::Scalar view_colour(std::size_t k) {
  static const cv::Scalar palette[] = {{180, 90, 20}, {40, 150, 40}, {30, 30, 220},  {150, 40, 150}, {20, 140, 200},
                                       {120, 120, 0}, {200, 60, 120}, {60, 60, 60},  {0, 100, 200},  {160, 160, 60}};
  return palette[k % (sizeof palette / sizeof palette[0])];
}

}  // namespace

Canvas coverage_plot(const calib::CalibrationResult& r, const std::vector<ViewSummary>& views) {
  Canvas c = image_canvas(r, "Corner coverage (all views)");
  std::map<std::string, std::size_t> index;
  for (std::size_t k = 0; k < views.size(); ++k) index[views[k].name] = k;
  // Coverage by cells: the share of an 8x8 grid of the image that holds at least one corner.
  const int cells = 8;
  std::vector<int> hit(cells * cells, 0);
  for (const auto& o : r.residuals) {
    const std::string name = o.point.substr(0, o.point.rfind(':'));
    const std::size_t k = index[name];
    c.dot(o.u, o.v, 3, view_colour(k), !o.rejected);
    if (o.rejected) continue;
    const int i = std::clamp(static_cast<int>(o.u / r.camera.width * cells), 0, cells - 1);
    const int j = std::clamp(static_cast<int>(o.v / r.camera.height * cells), 0, cells - 1);
    hit[static_cast<std::size_t>(j * cells + i)] = 1;
  }
  for (int k = 1; k < cells; ++k) {
    c.line(r.camera.width * k / double(cells), 0, r.camera.width * k / double(cells), r.camera.height, {220, 220, 220});
    c.line(0, r.camera.height * k / double(cells), r.camera.width, r.camera.height * k / double(cells), {220, 220, 220});
  }
  c.axes("u [px]", "v [px]");
  const int covered = static_cast<int>(std::count(hit.begin(), hit.end(), 1));
  c.legend(std::to_string(views.size()) + " views, " + std::to_string(r.residuals.size()) + " corners (one colour per view; rings: left out)", 0);
  c.legend("cells of an 8x8 grid holding a corner: " + std::to_string(covered) + " of 64", 1);
  return c;
}

Canvas view_rms_plot(const std::vector<ViewSummary>& views) {
  double largest = 0;
  for (const auto& v : views) largest = std::max(largest, v.rms_px);
  const double n = static_cast<double>(views.size());
  Canvas c(900, 600, 0, n, 0, largest > 0 ? 1.15 * largest : 1, "RMS residual per view", {.legend_rows = 1});
  for (std::size_t k = 0; k < views.size(); ++k) {
    const cv::Point2d a = c.to_pixel(static_cast<double>(k) + 0.15, 0), b = c.to_pixel(static_cast<double>(k) + 0.85, views[k].rms_px);
    cv::rectangle(c.image(), cv::Point(a), cv::Point(b), views[k].rejected ? cv::Scalar(30, 30, 220) : cv::Scalar(180, 90, 20),
                  cv::FILLED);
    if (views.size() <= 40) c.text(std::to_string(k), {static_cast<int>((a.x + b.x) / 2) - 6, c.frame().y + c.frame().height - 4}, 0.35, {255, 255, 255});
  }
  c.axes("view (index in the report's table)", "RMS [px]");
  c.legend("red: outlier views, left out of the solve", 0);
  return c;
}

}  // namespace goniocal::report
