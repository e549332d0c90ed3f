// A small plotting canvas on cv::Mat: a data rectangle mapped into pixels, axes with round ticks,
// arrows, text, colour bars. Only what the report's figures need. Every canvas keeps a record of
// its layout (frame, ticks, legend boxes, colour bars, reference arrow) so tests can check the
// properties a reader relies on: equal aspect for image plots, legends off the data, round ticks.
#pragma once

#include <functional>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

namespace goniocal::report {

// Colour of a value's position t in [0, 1] along a colour bar (BGR).
using ColourMap = std::function<cv::Scalar(double t)>;
cv::Scalar viridis(double t);      // sequential (a magnitude): dark blue -> yellow
cv::Scalar diverging(double t);    // blue (t = 0) -> white (0.5) -> red (1)

struct ColourBar {
  cv::Rect rect;       // the bar itself, in image pixels
  double lo = 0, hi = 1;
  std::vector<double> ticks;
  std::string label;
};

// The key of a vector plot: an arrow drawn `length_px` long that stands for `value` in `unit`.
struct ReferenceArrow {
  cv::Point from, to;
  double value = 0;
  double length_px = 0;
  std::string unit;
};

struct CanvasOptions {
  bool y_down = false;       // y grows downwards like image rows
  bool equal_aspect = false; // one data unit is as long in x as in y (image plots)
  int legend_rows = 2;       // lines reserved between the title and the frame
  bool colour_bar = false;   // reserve a column right of the frame for a colour bar
};

class Canvas {
 public:
  // x in [x0, x1], y in [y0, y1]. `width` is the image width; the height is `height`, or with
  // equal_aspect whatever the data's aspect needs (the frame fills the width).
  Canvas(int width, int height, double x0, double x1, double y0, double y1, const std::string& title,
         CanvasOptions options = {});
  // A canvas with no data frame (tables, matrices): legends and colour bars only.
  Canvas(int width, int height, const std::string& title);
  cv::Point2d to_pixel(double x, double y) const;
  // The frame, a black rectangle, with round ticks (1, 2 or 5 times a power of ten) on both axes.
  void axes(const std::string& x_label, const std::string& y_label);
  // dx, dy in canvas pixels; longer arrows are clipped to max_px and ringed.
  void arrow(double x, double y, double dx_px, double dy_px, const cv::Scalar& color, double max_px = 1e9);
  void dot(double x, double y, double radius_px, const cv::Scalar& color, bool filled = true);
  void line(double xa, double ya, double xb, double yb, const cv::Scalar& color, int thickness = 1);
  void text(const std::string& s, cv::Point at, double scale = 0.5, const cv::Scalar& color = {0, 0, 0});
  // In the band between the title and the frame (never over the data), row 0 first.
  void legend(const std::string& s, int row);
  // Draws the key of a vector plot in the legend band at `row`, right of any text: an arrow of
  // `value * px_per_unit` pixels labelled "value unit".
  void reference_arrow(double value, double px_per_unit, const std::string& unit, const cv::Scalar& color, int row);
  // A colour bar right of the frame (or at `rect` for a frameless canvas) with round ticks.
  void colour_bar(double lo, double hi, const ColourMap& map, const std::string& label,
                  std::optional<cv::Rect> rect = std::nullopt);
  // Greys out (hatched) the part of the frame outside `polygon` (data coordinates, closed or not).
  void shade_outside(const std::vector<cv::Point2d>& polygon, const std::string& legend_text, int row);
  cv::Mat& image() { return image_; }
  const cv::Mat& image() const { return image_; }
  const cv::Rect& frame() const { return frame_; }
  // Width over height of one data unit in pixels (1 for an equal-aspect canvas).
  double unit_aspect() const;
  const std::vector<double>& x_ticks() const { return x_ticks_; }
  const std::vector<double>& y_ticks() const { return y_ticks_; }
  const std::vector<cv::Rect>& legend_boxes() const { return legend_boxes_; }
  const std::vector<ColourBar>& colour_bars() const { return colour_bars_; }
  const std::optional<ReferenceArrow>& reference() const { return reference_; }
  bool shaded() const { return shaded_; }

 private:
  cv::Mat image_;
  cv::Rect frame_;
  double x0_ = 0, x1_ = 1, y0_ = 0, y1_ = 1;
  CanvasOptions options_;
  std::vector<double> x_ticks_, y_ticks_;
  std::vector<cv::Rect> legend_boxes_;
  std::vector<int> legend_right_;  // right end of each legend row's text, pixels
  std::vector<ColourBar> colour_bars_;
  std::optional<ReferenceArrow> reference_;
  bool shaded_ = false;
};

// Round tick values in [lo, hi]: multiples of a step of 1, 2 or 5 times a power of ten, about
// `target` of them (at least two where the range allows).
std::vector<double> nice_ticks(double lo, double hi, int target = 5);
// The round number (1, 2 or 5 times a power of ten) nearest to `value` > 0 on a log scale.
double nice_number(double value);
// A tick label: no more decimals than the step needs ("100", "0.25", "-5e-05").
std::string tick_label(double value, double step);

std::string format_number(double value, int significant = 4);
// PNG-encodes and writes atomically.
void save_png(const cv::Mat& image, const std::string& path);

}  // namespace goniocal::report
