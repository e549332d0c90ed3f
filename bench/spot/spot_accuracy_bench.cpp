// Spot centre accuracy across sub-pixel phase: bias (pixel-locking) and scatter of each
// estimator, against the Cramer-Rao bound and a plain cv::moments centroid.
// lock0_px: worst |error| over 20 phases without noise; bias_px: worst mean error over 10 phases
// with noise (its floor is ~2 rms/sqrt(trials)); rms_px: scatter of u; CRB: the bound on u.
//   bench_spot_accuracy [trials_per_phase]
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "vision/spot.h"
#include "vision/spot_render.h"

using namespace goniocal::vision;

namespace {

struct Setup {
  const char* name;
  SpotShape shape;
  double size;
};

SpotScene scene_for(const Setup& s, double u, double v, std::uint64_t seed) {
  SpotScene scene;
  scene.width = 96;
  scene.height = 96;
  scene.bits = 16;
  scene.full_scale = 4095;
  scene.background = 200.0;
  scene.slope_u = 0.5;
  scene.slope_v = -0.3;
  scene.read_noise = 5.0;
  scene.electrons_per_dn = 1.0;
  const double peak = 2000.0;  // DN at the centre, about half of full scale
  const double flux = s.shape == SpotShape::gaussian ? peak * 2 * M_PI * s.size * s.size : peak * M_PI * s.size * s.size;
  scene.spots = {{u, v, flux, s.size, s.shape}};
  scene.seed = seed;
  return scene;
}

// Cramer-Rao bound on u for this scene (read + shot noise), from the expected image's derivative.
// The disc renderer samples each pixel 16x16, so its derivative needs a step of a few samples.
double cramer_rao_u(const Setup& s, double u, double v) {
  const double h = s.shape == SpotShape::disc ? 0.125 : 1e-4;
  const cv::Mat plus = render_expected(scene_for(s, u + h, v, 0));
  const cv::Mat minus = render_expected(scene_for(s, u - h, v, 0));
  const cv::Mat mean = render_expected(scene_for(s, u, v, 0));
  const SpotScene sc = scene_for(s, u, v, 0);
  double fisher = 0.0;
  for (int y = 0; y < mean.rows; ++y)
    for (int x = 0; x < mean.cols; ++x) {
      const double d = (plus.at<double>(y, x) - minus.at<double>(y, x)) / (2 * h);
      const double variance = sc.read_noise * sc.read_noise + mean.at<double>(y, x) / sc.electrons_per_dn;
      fisher += d * d / variance;
    }
  return 1.0 / std::sqrt(fisher);
}

// The naive baseline: cv::moments of the raw pixels in a 25x25 window around the brightest pixel.
cv::Point2d moments_centroid(const cv::Mat& image) {
  cv::Point peak;
  cv::minMaxLoc(image, nullptr, nullptr, nullptr, &peak);
  const cv::Rect window = cv::Rect(peak.x - 12, peak.y - 12, 25, 25) & cv::Rect(0, 0, image.cols, image.rows);
  cv::Mat f;
  image(window).convertTo(f, CV_32F);
  const cv::Moments m = cv::moments(f);
  return {window.x + m.m10 / m.m00, window.y + m.m01 / m.m00};
}

// Pixel-locking without noise: the largest |u error| over 20 phases of a noise-free frame
// (quantised to whole DN like a camera's).
double noiseless_lock(const Setup& s, int k, const SpotEstimator* estimators) {
  double worst = 0.0;
  for (int p = 0; p < 20; ++p) {
    const double u = 48.0 + p / 20.0, v = 48.3;
    SpotScene scene = scene_for(s, u, v, 0);
    scene.read_noise = 0.0;
    scene.electrons_per_dn = 0.0;
    const cv::Mat image = render_spot_image(scene);
    double eu;
    if (k < 3) {
      SpotOptions options;
      options.estimator = estimators[k];
      options.full_scale = 4095;
      eu = find_spot(image, options).u - u;
    } else {
      eu = moments_centroid(image).x - u;
    }
    worst = std::max(worst, std::abs(eu));
  }
  return worst;
}

struct Errors {
  std::vector<double> bias_by_phase;  // mean u error at each phase
  double sum_sq = 0.0;
  int n = 0;
  int failures = 0;
};

}  // namespace

int main(int argc, char** argv) {
  const int trials = argc > 1 ? std::atoi(argv[1]) : 40;
  const int phases = 10;
  const Setup setups[] = {{"gaussian s=0.7", SpotShape::gaussian, 0.7},
                          {"gaussian s=1.0", SpotShape::gaussian, 1.0},
                          {"gaussian s=1.5", SpotShape::gaussian, 1.5},
                          {"gaussian s=2.5", SpotShape::gaussian, 2.5},
                          {"disc r=4", SpotShape::disc, 4.0}};
  const SpotEstimator estimators[] = {SpotEstimator::thresholded_centroid, SpotEstimator::iterative_weighted,
                                      SpotEstimator::gaussian_fit};
  std::printf("# %d phases x %d noise trials; 96x96, 12-bit, peak 2000 DN on 200 DN, read 5 DN, 1 e-/DN, slope\n",
              phases, trials);
  std::printf("%-16s %-10s %12s %12s %12s %10s %8s\n", "spot", "estimator", "lock0_px", "bias_px", "rms_px",
              "rms/CRB", "fail");
  for (const Setup& s : setups) {
    double crb = 0.0;
    for (int p = 0; p < phases; ++p) crb += cramer_rao_u(s, 48.0 + p / double(phases), 48.3) / phases;
    std::vector<Errors> errors(4);
    for (auto& e : errors) e.bias_by_phase.assign(phases, 0.0);
    for (int p = 0; p < phases; ++p) {
      const double u = 48.0 + p / double(phases), v = 48.3;
      for (int t = 0; t < trials; ++t) {
        const cv::Mat image = render_spot_image(scene_for(s, u, v, std::uint64_t(1 + p * 1000 + t)));
        for (int k = 0; k < 4; ++k) {
          double eu;
          if (k < 3) {
            SpotOptions options;
            options.estimator = estimators[k];
            options.full_scale = 4095;
            const SpotResult r = find_spot(image, options);
            if (!r.usable()) {
              ++errors[k].failures;
              continue;
            }
            eu = r.u - u;
          } else {
            eu = moments_centroid(image).x - u;
          }
          errors[k].bias_by_phase[p] += eu / trials;
          errors[k].sum_sq += eu * eu;
          ++errors[k].n;
        }
      }
    }
    for (int k = 0; k < 4; ++k) {
      const Errors& e = errors[k];
      double lock = 0.0;
      for (double b : e.bias_by_phase) lock = std::max(lock, std::abs(b));
      const double rms = std::sqrt(e.sum_sq / std::max(1, e.n));
      std::printf("%-16s %-10s %12.4f %12.4f %12.4f %10.2f %8d\n", s.name,
                  k < 3 ? to_string(estimators[k]) : "cv::moments", noiseless_lock(s, k, estimators), lock, rms,
                  rms / crb, e.failures);
    }
    std::printf("%-16s %-10s %12s %12s %12.4f\n", s.name, "CRB", "", "", crb);
  }
  return 0;
}
