// Centre accuracy on rendered spots of known centre: every estimator, both shapes and depths.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "vision/spot.h"
#include "vision/spot_render.h"

using namespace goniocal::vision;

namespace {

struct Case {
  SpotEstimator estimator;
  SpotShape shape;
  double size;
  int bits;
  double max_bias;     // px, mean error over sub-pixel phases
  double max_scatter;  // px, rms error
};

SpotScene noisy_scene(int bits, SpotShape shape, double size, double u, double v, std::uint64_t seed) {
  SpotScene scene;
  scene.width = 160;
  scene.height = 120;
  scene.bits = bits;
  scene.full_scale = bits == 8 ? 255 : 4095;
  const double scale = bits == 8 ? 1.0 : 16.0;
  scene.background = 30.0 * scale;
  scene.slope_u = 0.05 * scale;
  scene.slope_v = -0.03 * scale;
  scene.read_noise = 1.5 * scale;
  scene.electrons_per_dn = 4.0 / scale;
  const double peak_fraction = shape == SpotShape::gaussian ? 1.0 / (2 * M_PI * size * size) : 1.0 / (M_PI * size * size);
  scene.spots = {{u, v, 150.0 * scale / peak_fraction, size, shape}};
  scene.seed = seed;
  return scene;
}

class SpotAccuracy : public ::testing::TestWithParam<Case> {};

TEST_P(SpotAccuracy, BiasAndScatterAcrossSubPixelPhase) {
  const Case c = GetParam();
  SpotOptions options;
  options.estimator = c.estimator;
  options.full_scale = c.bits == 8 ? 255 : 4095;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> phase(0.0, 1.0);
  double sum_du = 0.0, sum_dv = 0.0, sum_sq = 0.0;
  const int n = 40;
  for (int i = 0; i < n; ++i) {
    const double u = 70.0 + phase(rng), v = 55.0 + phase(rng);
    const SpotResult r = find_spot(render_spot_image(noisy_scene(c.bits, c.shape, c.size, u, v, 100 + i)), options);
    ASSERT_TRUE(r.usable()) << "flags " << r.flags;
    sum_du += r.u - u;
    sum_dv += r.v - v;
    sum_sq += (r.u - u) * (r.u - u) + (r.v - v) * (r.v - v);
    EXPECT_NEAR(r.background, 30.0 * (c.bits == 8 ? 1 : 16) + (r.u - 79.5) * 0.05 * (c.bits == 8 ? 1 : 16) -
                                  (r.v - 59.5) * 0.03 * (c.bits == 8 ? 1 : 16),
                1.0 * (c.bits == 8 ? 1 : 16));
  }
  EXPECT_LT(std::abs(sum_du / n), c.max_bias);
  EXPECT_LT(std::abs(sum_dv / n), c.max_bias);
  EXPECT_LT(std::sqrt(sum_sq / n / 2), c.max_scatter);
}

INSTANTIATE_TEST_SUITE_P(
    Estimators, SpotAccuracy,
    ::testing::Values(Case{SpotEstimator::gaussian_fit, SpotShape::gaussian, 1.2, 8, 0.02, 0.05},
                      Case{SpotEstimator::gaussian_fit, SpotShape::gaussian, 2.5, 16, 0.02, 0.05},
                      Case{SpotEstimator::iterative_weighted, SpotShape::gaussian, 1.5, 8, 0.03, 0.06},
                      Case{SpotEstimator::thresholded_centroid, SpotShape::gaussian, 1.5, 8, 0.05, 0.10},
                      Case{SpotEstimator::thresholded_centroid, SpotShape::disc, 6.0, 16, 0.03, 0.06},
                      Case{SpotEstimator::gaussian_fit, SpotShape::disc, 4.0, 8, 0.03, 0.08}));

TEST(SpotAccuracy, NoiselessGaussianFitIsExact) {
  SpotScene scene;
  scene.bits = 16;
  scene.full_scale = 65535;
  scene.background = 1000.0;
  scene.slope_u = 0.4;
  scene.spots = {{120.37, 99.81, 4e5, 1.3, SpotShape::gaussian}};
  const SpotResult r = find_spot(render_spot_image(scene));
  ASSERT_TRUE(r.usable());
  EXPECT_NEAR(r.u, 120.37, 0.005);
  EXPECT_NEAR(r.v, 99.81, 0.005);
  EXPECT_NEAR(r.size, 1.3, 0.01);
  EXPECT_NEAR(r.flux, 4e5, 4e5 * 0.01);
}

TEST(SpotAccuracy, RoiModeMatchesFullFrameAndFallsBackWhenTheSpotMoved) {
  SpotScene scene = noisy_scene(8, SpotShape::gaussian, 1.5, 40.4, 90.2, 3);
  const cv::Mat image = render_spot_image(scene);
  const SpotResult full = find_spot(image);
  SpotOptions roi;
  roi.predicted = cv::Point2d(43, 88);
  roi.search_radius = 12;
  const SpotResult near = find_spot(image, roi);
  ASSERT_TRUE(near.usable());
  EXPECT_EQ(near.searched.width, 25);
  EXPECT_NEAR(near.u, full.u, 0.02);
  EXPECT_NEAR(near.v, full.v, 0.02);
  roi.predicted = cv::Point2d(120, 20);  // far off: the whole frame is searched instead
  const SpotResult moved = find_spot(image, roi);
  ASSERT_TRUE(moved.usable());
  EXPECT_EQ(moved.searched, cv::Rect(0, 0, 160, 120));
  EXPECT_NEAR(moved.u, 40.4, 0.1);
}

TEST(SpotAccuracy, TrackerFollowsAMovingSpot) {
  SpotTracker tracker;
  for (int i = 0; i < 5; ++i) {
    const double u = 30.0 + 17.3 * i, v = 40.0 + 9.1 * i;
    const SpotResult r = tracker.measure(render_spot_image(noisy_scene(8, SpotShape::gaussian, 1.5, u, v, 50 + i)));
    ASSERT_TRUE(r.usable());
    EXPECT_NEAR(r.u, u, 0.1);
    EXPECT_NEAR(r.v, v, 0.1);
    if (i > 0) {
      EXPECT_LT(r.searched.width, 160);  // ROI, not the full frame
    }
    tracker.expect_motion(17.3, 9.1);
  }
}

}  // namespace
