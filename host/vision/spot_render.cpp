#include "vision/spot_render.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "io/error.h"

namespace goniocal::vision {
namespace {

// Integral of a unit 1-D Gaussian (centre c, sigma s) over the pixel [x-0.5, x+0.5].
double gaussian_pixel_integral(double x, double c, double s) {
  const double k = 1.0 / (std::sqrt(2.0) * s);
  return 0.5 * (std::erf((x + 0.5 - c) * k) - std::erf((x - 0.5 - c) * k));
}

// Area fraction of a disc over one pixel by 16x16 supersampling, exact for pixels fully in or
// out (the edge pixels carry the sub-pixel information; 256 samples resolve 0.4 % of a pixel).
double disc_pixel_fraction(const RenderedSpot& spot, int x, int y) {
  const double r = spot.size;
  const double dx = std::abs(x - spot.u), dy = std::abs(y - spot.v);
  const double far = std::hypot(std::max(0.0, dx - 0.5), std::max(0.0, dy - 0.5));
  if (far >= r) return 0.0;
  const double area = M_PI * r * r;
  const double near = std::hypot(dx + 0.5, dy + 0.5);
  if (near <= r) return 1.0 / area;
  constexpr int n = 16;
  int inside = 0;
  for (int j = 0; j < n; ++j) {
    const double py = y - 0.5 + (j + 0.5) / n - spot.v;
    for (int i = 0; i < n; ++i) {
      const double px = x - 0.5 + (i + 0.5) / n - spot.u;
      if (px * px + py * py <= r * r) ++inside;
    }
  }
  return inside / double(n * n) / area;
}

void check_scene(const SpotScene& scene) {
  if (scene.width <= 0 || scene.height <= 0)
    throw Error(ErrorKind::bad_input, "spot render: image size must be positive");
  if (scene.bits != 8 && scene.bits != 16)
    throw Error(ErrorKind::bad_input, "spot render: bits must be 8 or 16");
  if (scene.full_scale <= 0 || scene.full_scale > (1 << scene.bits) - 1)
    throw Error(ErrorKind::bad_input, "spot render: full_scale does not fit the container");
  for (const auto& s : scene.spots)
    if (!(s.size > 0.0)) throw Error(ErrorKind::bad_input, "spot render: spot size must be > 0");
}

}  // namespace

double spot_pixel_fraction(const RenderedSpot& spot, int x, int y) {
  if (spot.shape == SpotShape::disc) return disc_pixel_fraction(spot, x, y);
  return gaussian_pixel_integral(x, spot.u, spot.size) * gaussian_pixel_integral(y, spot.v, spot.size);
}

cv::Mat render_expected(const SpotScene& scene) {
  check_scene(scene);
  cv::Mat image(scene.height, scene.width, CV_64F);
  const double cu = (scene.width - 1) / 2.0, cv_ = (scene.height - 1) / 2.0;
  for (int y = 0; y < scene.height; ++y) {
    auto* row = image.ptr<double>(y);
    for (int x = 0; x < scene.width; ++x)
      row[x] = scene.background + scene.slope_u * (x - cu) + scene.slope_v * (y - cv_);
  }
  for (const auto& spot : scene.spots) {
    // Only the pixels the spot can reach: 6 sigma for a Gaussian, the radius for a disc.
    const double reach = spot.shape == SpotShape::gaussian ? 6.0 * spot.size + 1.0 : spot.size + 1.0;
    const int x0 = std::max(0, int(std::floor(spot.u - reach)));
    const int x1 = std::min(scene.width - 1, int(std::ceil(spot.u + reach)));
    const int y0 = std::max(0, int(std::floor(spot.v - reach)));
    const int y1 = std::min(scene.height - 1, int(std::ceil(spot.v + reach)));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) image.at<double>(y, x) += spot.flux * spot_pixel_fraction(spot, x, y);
  }
  for (const auto& hot : scene.hot_pixels)
    if (hot.x >= 0 && hot.y >= 0 && hot.x < scene.width && hot.y < scene.height)
      image.at<double>(hot.y, hot.x) += hot.value;
  return image;
}

cv::Mat render_spot_image(const SpotScene& scene) {
  const cv::Mat expected = render_expected(scene);
  std::mt19937_64 rng(scene.seed);
  std::normal_distribution<double> read(0.0, 1.0);
  cv::Mat out(scene.height, scene.width, scene.bits == 8 ? CV_8U : CV_16U);
  for (int y = 0; y < scene.height; ++y) {
    const auto* in = expected.ptr<double>(y);
    for (int x = 0; x < scene.width; ++x) {
      double value = std::max(0.0, in[x]);
      if (scene.electrons_per_dn > 0.0 && value > 0.0) {
        std::poisson_distribution<long long> shot(value * scene.electrons_per_dn);
        value = double(shot(rng)) / scene.electrons_per_dn;
      }
      if (scene.read_noise > 0.0) value += scene.read_noise * read(rng);
      const double clipped = std::clamp(std::round(value), 0.0, double(scene.full_scale));
      if (scene.bits == 8)
        out.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(clipped);
      else
        out.at<std::uint16_t>(y, x) = static_cast<std::uint16_t>(clipped);
    }
  }
  return out;
}

}  // namespace goniocal::vision
