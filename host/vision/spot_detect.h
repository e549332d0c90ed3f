// Detection: the connected groups of pixels above background + threshold, found from the sparse
// list of bright pixels (a 2048x2048 frame holds a few hundred) instead of labelling every pixel.
// Isolated bright pixels (hot pixels, one-pixel cosmic-ray hits) are dropped on the way.
#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "vision/spot_background.h"

namespace goniocal::vision {

struct SpotComponent {
  cv::Rect box;            // region coordinates
  int pixels = 0;          // 8-connected pixels above the threshold
  double peak = 0.0;       // brightest pixel above background, DN
  bool saturated = false;  // some pixel at full scale
};

struct Detection {
  std::vector<SpotComponent> components;
  int isolated_removed = 0;
};

// `raw` is CV_8U or CV_16U. A bright pixel whose 8 neighbours all stay below `isolated_ratio`
// times its own excess is isolated and not part of any component.
Detection detect_components(const cv::Mat& raw, const BackgroundPlane& plane, double threshold,
                            double isolated_ratio, int full_scale);

}  // namespace goniocal::vision
