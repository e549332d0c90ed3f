#include "report/plot.h"

#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>

#include "imageio/image_codec.h"

namespace goniocal::report {

Canvas::Canvas(int width, int height, double x0, double x1, double y0, double y1, bool y_down, const std::string& title)
    : image_(height, width, CV_8UC3, cv::Scalar(255, 255, 255)),
      frame_(80, 70, width - 110, height - 130),
      x0_(x0), x1_(x1), y0_(y0), y1_(y1), y_down_(y_down) {
  cv::putText(image_, title, {frame_.x, 28}, cv::FONT_HERSHEY_SIMPLEX, 0.7, {0, 0, 0}, 2, cv::LINE_AA);
}

cv::Point2d Canvas::to_pixel(double x, double y) const {
  const double fx = (x - x0_) / (x1_ - x0_);
  double fy = (y - y0_) / (y1_ - y0_);
  if (!y_down_) fy = 1 - fy;
  return {frame_.x + fx * frame_.width, frame_.y + fy * frame_.height};
}

void Canvas::axes(const std::string& x_label, const std::string& y_label) {
  cv::rectangle(image_, frame_, {0, 0, 0}, 1);
  for (int k = 0; k <= 4; ++k) {
    const double x = x0_ + (x1_ - x0_) * k / 4.0, y = y0_ + (y1_ - y0_) * k / 4.0;
    const cv::Point2d px = to_pixel(x, y0_), py = to_pixel(x0_, y);
    const int bottom = frame_.y + frame_.height;
    cv::line(image_, {static_cast<int>(px.x), bottom}, {static_cast<int>(px.x), bottom + 5}, {0, 0, 0});
    text(format_number(x), {static_cast<int>(px.x) - 20, bottom + 20}, 0.4);
    cv::line(image_, {frame_.x - 5, static_cast<int>(py.y)}, {frame_.x, static_cast<int>(py.y)}, {0, 0, 0});
    text(format_number(y), {5, static_cast<int>(py.y) + 4}, 0.4);
  }
  text(x_label, {frame_.x + frame_.width / 2 - 40, frame_.y + frame_.height + 45}, 0.5);
  text(y_label, {5, frame_.y - 12}, 0.5);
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
  cv::putText(image_, s, at, cv::FONT_HERSHEY_SIMPLEX, scale, color, 1, cv::LINE_AA);
}

void Canvas::legend(const std::string& s, int row) {
  cv::Point at(frame_.x + 8, frame_.y + 20 + 20 * row);
  const cv::Size size = cv::getTextSize(s, cv::FONT_HERSHEY_SIMPLEX, 0.5, 1, nullptr);
  cv::rectangle(image_, at + cv::Point(-3, 5), at + cv::Point(size.width + 3, -size.height - 4), {255, 255, 255}, cv::FILLED);
  text(s, at, 0.5);
}

std::string format_number(double value, int significant) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*g", significant, value);
  return buffer;
}

void save_png(const cv::Mat& image, const std::string& path) { imageio::write_image(path, image); }

}  // namespace goniocal::report
