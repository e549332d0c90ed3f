// libFuzzer target: the spot centroider (host/vision/spot*.cpp) on small raw images.
//
// Input: width-1 (byte 0 % 64 + 1), height (byte 1 % 64 + 1), byte 2 selects depth (bit 0:
// 16-bit), estimator (bits 1-2), ROI mode (bit 3, predicted centre from bytes 3-4), full scale
// (bit 4: 1000 DN); the pixels follow (repeated when short). find_spot must not crash, and
// what it reports must be consistent: a centre inside the image when it has one, finite
// statistics, flags within the documented set.
#include <cmath>
#include <cstdint>
#include <cstring>

#include <opencv2/core.hpp>

#include "fuzz_support.h"
#include "vision/spot.h"

using namespace goniocal;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 6) return 0;
  const int width = data[0] % 64 + 1, height = data[1] % 64 + 1;
  const uint8_t mode = data[2];
  const bool deep = mode & 1u;
  vision::SpotOptions options;
  const vision::SpotEstimator estimators[] = {vision::SpotEstimator::thresholded_centroid,
                                              vision::SpotEstimator::iterative_weighted,
                                              vision::SpotEstimator::gaussian_fit,
                                              vision::SpotEstimator::gaussian_fit};
  options.estimator = estimators[(mode >> 1) & 3u];
  if (mode & 8u) options.predicted = cv::Point2d(data[3] % 80 - 8, data[4] % 80 - 8);
  if (mode & 16u) options.full_scale = 1000;
  const uint8_t* pixels = data + 5;
  const size_t n = size - 5;
  cv::Mat image(height, width, deep ? CV_16UC1 : CV_8UC1);
  size_t at = 0;
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      if (deep) {
        const uint16_t v = uint16_t(pixels[at % n] | pixels[(at + 1) % n] << 8);
        image.at<uint16_t>(y, x) = v;
        at += 2;
      } else {
        image.at<uint8_t>(y, x) = pixels[at++ % n];
      }
    }
  }
  vision::SpotResult r;
  if (!fuzz::accepts([&] { r = vision::find_spot(image, options); })) return 0;
  const uint32_t all_flags = vision::spot_none | vision::spot_saturated | vision::spot_truncated |
                             vision::spot_multiple | vision::spot_fit_failed | vision::spot_bad_frame;
  if (r.flags & ~all_flags) fuzz::fail("undocumented spot flags");
  if (r.has_centre()) {
    if (!std::isfinite(r.u) || !std::isfinite(r.v)) fuzz::fail("a centre that is not finite");
    if (r.u < -0.5 || r.v < -0.5 || r.u > width - 0.5 || r.v > height - 0.5) fuzz::fail("a centre outside the image");
    if (!std::isfinite(r.snr) || !std::isfinite(r.peak) || !std::isfinite(r.size)) fuzz::fail("non-finite statistics");
  }
  if (r.pixels < 0 || r.candidates < 0 || r.hot_pixels_removed < 0) fuzz::fail("negative counts");
  return 0;
}
