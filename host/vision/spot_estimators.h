// Sub-pixel centre estimators working on a background-subtracted CV_32F window whose pixel (0, 0)
// sits at window_origin in the frame. Each returns centre and size in frame coordinates.
#pragma once

#include <opencv2/core.hpp>

namespace goniocal::vision {

struct CentreEstimate {
  double u = 0.0, v = 0.0;
  double size = 0.0;   // Gaussian-sigma-equivalent radius, pixels
  bool converged = true;
};

// The method's estimator: intensity-weighted centroid of the pixels above `threshold`, each
// weighted by its background-subtracted value.
CentreEstimate thresholded_centroid(const cv::Mat& window, cv::Point origin, double threshold);

// Centroid under a Gaussian weight that follows the spot, iterated to a fixed point.
CentreEstimate iterative_weighted_centroid(const cv::Mat& window, cv::Point origin, CentreEstimate start);

// Least-squares fit of offset + flux x pixel-integrated circular Gaussian (Levenberg-Marquardt).
// Pixels where `valid` is zero (saturated) are left out; `valid` may be empty. Pixels far above
// the fitted model (relative to the background `noise`) are rejected once and the fit repeated.
CentreEstimate gaussian_fit(const cv::Mat& window, const cv::Mat& valid, cv::Point origin, CentreEstimate start,
                            double noise);

}  // namespace goniocal::vision
