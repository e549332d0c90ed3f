// The background under a spot: a plane fitted robustly to tile medians (level and slope, blind
// to the spot and to hot pixels), and the noise from neighbour differences (blind to slopes).
#pragma once

#include <opencv2/core.hpp>

namespace goniocal::vision {

struct BackgroundPlane {
  double level = 0.0;    // at the region's origin pixel (0, 0)
  double slope_u = 0.0;  // DN per pixel
  double slope_v = 0.0;
  double noise = 0.0;    // DN rms of one pixel
  double at(double u, double v) const { return level + slope_u * u + slope_v * v; }
  // The same plane in the coordinates of a sub-region whose origin is (x, y) here.
  BackgroundPlane shifted(int x, int y) const { return {at(x, y), slope_u, slope_v, noise}; }
};

// `region` is CV_8U, CV_16U or CV_32F. Noise is floored at the quantisation noise 1/sqrt(12) DN.
BackgroundPlane estimate_background(const cv::Mat& region);

// Subtracts the plane in place (coordinates relative to the region's origin).
void subtract_background(cv::Mat& region, const BackgroundPlane& plane);

}  // namespace goniocal::vision
