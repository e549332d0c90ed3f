#include "report/plot.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>

#include "imageio/image_codec.h"

namespace goniocal::report {
namespace {

constexpr int kTitleBaseline = 28, kLegendTop = 52, kLegendRow = 20;
constexpr int kLeft = 95, kRight = 30, kBottom = 62, kBarColumn = 110;
constexpr int kMaxFrameHeight = 900;
const auto kFont = cv::FONT_HERSHEY_SIMPLEX;

int legend_baseline(int row) { return kLegendTop + kLegendRow * row; }

int top_margin(int legend_rows) { return legend_baseline(legend_rows) - 4; }

// Text turned 90 degrees anticlockwise (a y-axis label), its left edge at x, centred on y_centre.
void vertical_text(cv::Mat& image, const std::string& s, int x, int y_centre, double scale) {
  int baseline = 0;
  const cv::Size size = cv::getTextSize(s, kFont, scale, 1, &baseline);
  cv::Mat strip(size.height + baseline + 4, size.width + 4, CV_8UC3, cv::Scalar(255, 255, 255));
  cv::putText(strip, s, {2, size.height + 2}, kFont, scale, {0, 0, 0}, 1, cv::LINE_AA);
  cv::Mat turned;
  cv::rotate(strip, turned, cv::ROTATE_90_COUNTERCLOCKWISE);
  const int y = std::clamp(y_centre - turned.rows / 2, 0, std::max(0, image.rows - turned.rows));
  const cv::Rect target(x, y, std::min(turned.cols, image.cols - x), std::min(turned.rows, image.rows - y));
  if (target.width > 0 && target.height > 0) turned(cv::Rect(0, 0, target.width, target.height)).copyTo(image(target));
}

cv::Scalar lerp(const cv::Scalar& a, const cv::Scalar& b, double t) { return a * (1 - t) + b * t; }

}  // namespace

cv::Scalar viridis(double t) {
  // Five anchors of the viridis map (BGR), linearly interpolated.
  static const std::array<cv::Scalar, 5> anchors = {cv::Scalar(84, 1, 68), cv::Scalar(141, 82, 59), cv::Scalar(142, 145, 33),
                                                    cv::Scalar(98, 201, 94), cv::Scalar(37, 231, 253)};
  t = std::clamp(std::isfinite(t) ? t : 0.0, 0.0, 1.0) * (anchors.size() - 1);
  const auto k = std::min(static_cast<size_t>(t), anchors.size() - 2);
  return lerp(anchors[k], anchors[k + 1], t - static_cast<double>(k));
}

cv::Scalar diverging(double t) {
  t = std::clamp(std::isfinite(t) ? t : 0.5, 0.0, 1.0);
  const cv::Scalar blue(255, 0, 0), white(255, 255, 255), red(0, 0, 255);
  return t < 0.5 ? lerp(blue, white, t / 0.5) : lerp(white, red, (t - 0.5) / 0.5);
}

Canvas::Canvas(int width, int height, double x0, double x1, double y0, double y1, const std::string& title,
               CanvasOptions options)
    : x0_(x0), x1_(x1), y0_(y0), y1_(y1), options_(options) {
  const int top = top_margin(options.legend_rows);
  const int right = kRight + (options.colour_bar ? kBarColumn : 0);
  int frame_width = width - kLeft - right;
  int frame_height = height - top - kBottom;
  if (options.equal_aspect) {
    frame_height = static_cast<int>(std::lround(frame_width * (y1 - y0) / (x1 - x0)));
    if (frame_height > kMaxFrameHeight) {
      frame_height = kMaxFrameHeight;
      frame_width = static_cast<int>(std::lround(frame_height * (x1 - x0) / (y1 - y0)));
    }
    height = top + frame_height + kBottom;
  }
  image_ = cv::Mat(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  frame_ = cv::Rect(kLeft, top, frame_width, frame_height);
  cv::putText(image_, title, {kLeft, kTitleBaseline}, kFont, 0.7, {0, 0, 0}, 2, cv::LINE_AA);
}

Canvas::Canvas(int width, int height, const std::string& title) : options_{} {
  image_ = cv::Mat(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  frame_ = cv::Rect(0, 0, 0, 0);
  cv::putText(image_, title, {20, kTitleBaseline}, kFont, 0.7, {0, 0, 0}, 2, cv::LINE_AA);
}

cv::Point2d Canvas::to_pixel(double x, double y) const {
  const double fx = (x - x0_) / (x1_ - x0_);
  double fy = (y - y0_) / (y1_ - y0_);
  if (!options_.y_down) fy = 1 - fy;
  return {frame_.x + fx * frame_.width, frame_.y + fy * frame_.height};
}

double Canvas::unit_aspect() const {
  const double x_unit = frame_.width / (x1_ - x0_), y_unit = frame_.height / (y1_ - y0_);
  return x_unit / y_unit;
}

void Canvas::axes(const std::string& x_label, const std::string& y_label) {
  cv::rectangle(image_, frame_, {0, 0, 0}, 1);
  const int bottom = frame_.y + frame_.height;
  x_ticks_ = nice_ticks(std::min(x0_, x1_), std::max(x0_, x1_), 6);
  y_ticks_ = nice_ticks(std::min(y0_, y1_), std::max(y0_, y1_), 6);
  const double x_step = x_ticks_.size() > 1 ? x_ticks_[1] - x_ticks_[0] : 1;
  const double y_step = y_ticks_.size() > 1 ? y_ticks_[1] - y_ticks_[0] : 1;
  for (double x : x_ticks_) {
    const int px = static_cast<int>(std::lround(to_pixel(x, y0_).x));
    cv::line(image_, {px, bottom}, {px, bottom + 5}, {0, 0, 0});
    const std::string s = tick_label(x, x_step);
    const cv::Size size = cv::getTextSize(s, kFont, 0.4, 1, nullptr);
    text(s, {px - size.width / 2, bottom + 20}, 0.4);
  }
  for (double y : y_ticks_) {
    const int py = static_cast<int>(std::lround(to_pixel(x0_, y).y));
    cv::line(image_, {frame_.x - 5, py}, {frame_.x, py}, {0, 0, 0});
    const std::string s = tick_label(y, y_step);
    const cv::Size size = cv::getTextSize(s, kFont, 0.4, 1, nullptr);
    text(s, {frame_.x - 8 - size.width, py + 4}, 0.4);
  }
  const cv::Size x_size = cv::getTextSize(x_label, kFont, 0.5, 1, nullptr);
  text(x_label, {frame_.x + frame_.width / 2 - x_size.width / 2, bottom + 45}, 0.5);
  vertical_text(image_, y_label, 4, frame_.y + frame_.height / 2, 0.5);
}

void Canvas::arrow(double x, double y, double dx_px, double dy_px, const cv::Scalar& color, double max_px) {
  const cv::Point2d a = to_pixel(x, y);
  const double length = std::hypot(dx_px, dy_px);
  if (length > max_px) {
    // Clipped (an outlier): drawn at max_px with a ring so it is not read to scale.
    dx_px *= max_px / length, dy_px *= max_px / length;
    cv::circle(image_, a, 4, color, 1, cv::LINE_AA);
  }
  cv::arrowedLine(image_, a, a + cv::Point2d(dx_px, dy_px), color, 1, cv::LINE_AA, 0, 0.25);
}

void Canvas::dot(double x, double y, double radius_px, const cv::Scalar& color, bool filled) {
  cv::circle(image_, to_pixel(x, y), static_cast<int>(std::lround(radius_px)), color, filled ? cv::FILLED : 1, cv::LINE_AA);
}

void Canvas::line(double xa, double ya, double xb, double yb, const cv::Scalar& color, int thickness) {
  cv::line(image_, to_pixel(xa, ya), to_pixel(xb, yb), color, thickness, cv::LINE_AA);
}

void Canvas::text(const std::string& s, cv::Point at, double scale, const cv::Scalar& color) {
  cv::putText(image_, s, at, kFont, scale, color, 1, cv::LINE_AA);
}

void Canvas::legend(const std::string& s, int row) {
  const int left = frame_.width > 0 ? frame_.x : 20;
  const cv::Point at(left, legend_baseline(row));
  int baseline = 0;
  const cv::Size size = cv::getTextSize(s, kFont, 0.5, 1, &baseline);
  text(s, at, 0.5);
  legend_boxes_.emplace_back(at.x, at.y - size.height, size.width, size.height + baseline);
  if (legend_right_.size() <= static_cast<size_t>(row)) legend_right_.resize(static_cast<size_t>(row) + 1, left);
  legend_right_[static_cast<size_t>(row)] = std::max(legend_right_[static_cast<size_t>(row)], at.x + size.width);
}

void Canvas::reference_arrow(double value, double px_per_unit, const std::string& unit, const cv::Scalar& color, int row) {
  const int left = frame_.width > 0 ? frame_.x : 20;
  const int x = (static_cast<size_t>(row) < legend_right_.size() ? legend_right_[static_cast<size_t>(row)] : left) + 24;
  const int y = legend_baseline(row) - 5;
  const double length = value * px_per_unit;
  ReferenceArrow ref{{x, y}, {x + static_cast<int>(std::lround(length)), y}, value, length, unit};
  cv::arrowedLine(image_, ref.from, ref.to, color, 2, cv::LINE_AA, 0, std::min(0.4, 8.0 / std::max(length, 1.0)));
  const std::string s = "= " + format_number(value, 3) + " " + unit;
  text(s, {ref.to.x + 8, legend_baseline(row)}, 0.5);
  const cv::Size size = cv::getTextSize(s, kFont, 0.5, 1, nullptr);
  legend_boxes_.emplace_back(x, y - 8, ref.to.x + 8 + size.width - x, 16);
  reference_ = ref;
}

void Canvas::colour_bar(double lo, double hi, const ColourMap& map, const std::string& label, std::optional<cv::Rect> rect) {
  ColourBar bar;
  bar.rect = rect ? *rect : cv::Rect(frame_.x + frame_.width + 22, frame_.y, 18, frame_.height);
  bar.lo = lo, bar.hi = hi > lo ? hi : lo + 1, bar.label = label;
  for (int row = 0; row < bar.rect.height; ++row) {
    const double t = 1 - (row + 0.5) / bar.rect.height;  // high values on top
    cv::line(image_, {bar.rect.x, bar.rect.y + row}, {bar.rect.x + bar.rect.width - 1, bar.rect.y + row}, map(t));
  }
  cv::rectangle(image_, bar.rect, {0, 0, 0}, 1);
  bar.ticks = nice_ticks(bar.lo, bar.hi, 5);
  const double step = bar.ticks.size() > 1 ? bar.ticks[1] - bar.ticks[0] : 1;
  int widest = 0;
  for (double v : bar.ticks) {
    const int y = bar.rect.y + static_cast<int>(std::lround((1 - (v - bar.lo) / (bar.hi - bar.lo)) * bar.rect.height));
    const int right = bar.rect.x + bar.rect.width;
    cv::line(image_, {right, y}, {right + 4, y}, {0, 0, 0});
    const std::string s = tick_label(v, step);
    widest = std::max(widest, cv::getTextSize(s, kFont, 0.4, 1, nullptr).width);
    text(s, {right + 7, y + 4}, 0.4);
  }
  vertical_text(image_, label, bar.rect.x + bar.rect.width + 12 + widest, bar.rect.y + bar.rect.height / 2, 0.5);
  colour_bars_.push_back(bar);
}

void Canvas::shade_outside(const std::vector<cv::Point2d>& polygon, const std::string& legend_text, int row) {
  cv::Mat outside(frame_.size(), CV_8U, cv::Scalar(255));
  if (polygon.size() >= 3) {
    std::vector<cv::Point> corners;
    for (const auto& p : polygon) corners.emplace_back(cv::Point(to_pixel(p.x, p.y)) - frame_.tl());
    cv::fillPoly(outside, std::vector<std::vector<cv::Point>>{corners}, cv::Scalar(0), cv::LINE_AA);
  }
  cv::Mat roi = image_(frame_);
  cv::Mat hatch(frame_.size(), CV_8UC3, cv::Scalar(215, 215, 215));
  for (int k = -frame_.height; k < frame_.width; k += 14)
    cv::line(hatch, {k, frame_.height}, {k + frame_.height, 0}, {170, 170, 170}, 1, cv::LINE_AA);
  hatch.copyTo(roi, outside);
  shaded_ = true;
  legend(legend_text, row);
  const cv::Rect swatch(legend_right_[static_cast<size_t>(row)] + 10, legend_baseline(row) - 12, 30, 14);
  cv::rectangle(image_, swatch, {215, 215, 215}, cv::FILLED);
  cv::rectangle(image_, swatch, {170, 170, 170}, 1);
  legend_right_[static_cast<size_t>(row)] = swatch.x + swatch.width;
}

double nice_number(double value) {
  if (!(value > 0) || !std::isfinite(value)) return 1;
  const double magnitude = std::pow(10.0, std::floor(std::log10(value)));
  const double f = value / magnitude;
  // Boundaries at the geometric means of 1-2, 2-5 and 5-10.
  const double m = f < std::sqrt(2.0) ? 1 : f < std::sqrt(10.0) ? 2 : f < std::sqrt(50.0) ? 5 : 10;
  return m * magnitude;
}

std::vector<double> nice_ticks(double lo, double hi, int target) {
  if (!(hi > lo) || !std::isfinite(lo) || !std::isfinite(hi)) return {lo};
  double step = nice_number((hi - lo) / std::max(1, target - 1));
  std::vector<double> ticks;
  for (int attempt = 0; attempt < 4; ++attempt) {
    ticks.clear();
    const double first = std::ceil(lo / step - 1e-9), last = std::floor(hi / step + 1e-9);
    for (double k = first; k <= last; ++k) ticks.push_back(k * step == 0 ? 0 : k * step);
    if (ticks.size() >= 2) break;
    // A smaller round step: 5 -> 2 -> 1 -> 0.5 ... (the mantissa drops one place).
    const double mantissa = step / std::pow(10.0, std::floor(std::log10(step) + 1e-9));
    step *= mantissa > 4 ? 0.4 : 0.5;
  }
  return ticks;
}

std::string tick_label(double value, double step) {
  char buffer[64];
  if (std::abs(value) >= 1e6 || (step < 1e-4 && value != 0)) {
    std::snprintf(buffer, sizeof buffer, "%.3g", value);
  } else {
    const int decimals = std::max(0, static_cast<int>(std::ceil(-std::log10(step) - 1e-9)));
    std::snprintf(buffer, sizeof buffer, "%.*f", decimals, value);
  }
  return buffer;
}

std::string format_number(double value, int significant) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*g", significant, value);
  return buffer;
}

void save_png(const cv::Mat& image, const std::string& path) { imageio::write_image(path, image); }

}  // namespace goniocal::report
