// Renders images of light spots with known centres: the ground truth for the spot tests and
// benchmarks, and the LED image the emulator's virtual camera serves. Pixel centres sit at integer
// coordinates: pixel (x, y) covers [x-0.5, x+0.5] x [y-0.5, y+0.5].
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

namespace goniocal::vision {

enum class SpotShape {
  gaussian,  // focused spot: a circular Gaussian of standard deviation `size`, integrated per pixel
  disc,      // defocused spot: a uniform disc of radius `size`, integrated per pixel
};

struct RenderedSpot {
  double u = 0.0, v = 0.0;   // centre, pixels
  double flux = 10000.0;     // total signal above background, DN
  double size = 1.5;         // Gaussian sigma or disc radius, pixels
  SpotShape shape = SpotShape::gaussian;
};

struct HotPixel {
  int x = 0, y = 0;
  double value = 0.0;  // DN added to the pixel
};

struct SpotScene {
  int width = 256, height = 256;
  int bits = 8;                  // 8 or 16-bit container (CV_8U / CV_16U)
  int full_scale = 255;          // largest value the sensor delivers (e.g. 4095 for 12-bit data)
  double background = 20.0;      // DN at the image centre
  double slope_u = 0.0, slope_v = 0.0;  // background gradient, DN per pixel
  std::vector<RenderedSpot> spots;
  std::vector<HotPixel> hot_pixels;
  double read_noise = 0.0;       // DN rms, Gaussian
  double electrons_per_dn = 0.0; // conversion gain for shot noise; 0 = no shot noise
  std::uint64_t seed = 1;
};

// The noise-free expected image in DN (CV_64F), without quantisation or clipping.
cv::Mat render_expected(const SpotScene& scene);

// The expected image with shot and read noise, hot pixels, rounding and clipping at full scale,
// as CV_8U (bits == 8) or CV_16U (bits == 16). Deterministic for a given seed.
cv::Mat render_spot_image(const SpotScene& scene);

// Fraction of a unit-flux spot of this shape centred at (u, v) that falls on pixel (x, y).
double spot_pixel_fraction(const RenderedSpot& spot, int x, int y);

}  // namespace goniocal::vision
