// A small plotting canvas on cv::Mat: a data rectangle mapped into pixels, axes with ticks,
// arrows, text. Only what the report's figures need.
#pragma once

#include <opencv2/core.hpp>
#include <string>

namespace goniocal::report {

class Canvas {
 public:
  // x in [x0, x1], y in [y0, y1] (y_down: y grows downwards like image rows).
  Canvas(int width, int height, double x0, double x1, double y0, double y1, bool y_down, const std::string& title);
  cv::Point2d to_pixel(double x, double y) const;
  void axes(const std::string& x_label, const std::string& y_label);
  // dx, dy in canvas pixels; longer arrows are clipped to max_px and ringed.
  void arrow(double x, double y, double dx_px, double dy_px, const cv::Scalar& color, double max_px = 1e9);
  void dot(double x, double y, double radius_px, const cv::Scalar& color, bool filled = true);
  void line(double xa, double ya, double xb, double yb, const cv::Scalar& color, int thickness = 1);
  void text(const std::string& s, cv::Point at, double scale = 0.5, const cv::Scalar& color = {0, 0, 0});
  void legend(const std::string& s, int row);  // below the title, in the top-left of the frame
  cv::Mat& image() { return image_; }
  const cv::Rect& frame() const { return frame_; }

 private:
  cv::Mat image_;
  cv::Rect frame_;
  double x0_, x1_, y0_, y1_;
  bool y_down_;
};

std::string format_number(double value, int significant = 4);
// PNG-encodes and writes atomically.
void save_png(const cv::Mat& image, const std::string& path);

}  // namespace goniocal::report
