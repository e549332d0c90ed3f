// The renderer is the ground truth of every spot test: its flux and centre must be exact.
#include <gtest/gtest.h>

#include <cmath>

#include "io/error.h"
#include "vision/spot_render.h"

using namespace goniocal::vision;

TEST(SpotRender, GaussianFluxAndCentreAreExact) {
  SpotScene scene;
  scene.background = 0.0;
  scene.spots = {{100.3, 80.7, 5000.0, 1.7, SpotShape::gaussian}};
  const cv::Mat expected = render_expected(scene);
  double sum = 0.0, su = 0.0, sv = 0.0;
  for (int y = 0; y < expected.rows; ++y)
    for (int x = 0; x < expected.cols; ++x) {
      const double w = expected.at<double>(y, x);
      sum += w, su += w * x, sv += w * y;
    }
  EXPECT_NEAR(sum, 5000.0, 1e-6);
  EXPECT_NEAR(su / sum, 100.3, 1e-9);  // pixel integration keeps the first moment exact
  EXPECT_NEAR(sv / sum, 80.7, 1e-9);
}

TEST(SpotRender, DiscFluxIsConservedAndSlopeIsAboutTheCentre) {
  SpotScene scene;
  scene.width = 101;
  scene.height = 61;
  scene.background = 10.0;
  scene.slope_u = 0.1;
  scene.slope_v = -0.2;
  scene.spots = {{40.25, 30.5, 8000.0, 6.0, SpotShape::disc}};
  const cv::Mat expected = render_expected(scene);
  EXPECT_NEAR(expected.at<double>(30, 50), 10.0, 1e-12);  // (50, 30) is the image centre
  EXPECT_NEAR(expected.at<double>(0, 0), 10.0 - 5.0 + 6.0, 1e-12);
  double excess = cv::sum(expected)[0] - 10.0 * 101 * 61;  // the slope sums to zero
  EXPECT_NEAR(excess, 8000.0, 8000.0 * 0.003);
}

TEST(SpotRender, NoiseClipsAndRoundsIntoTheContainer) {
  SpotScene scene;
  scene.bits = 16;
  scene.full_scale = 4095;
  scene.background = 100.0;
  scene.read_noise = 3.0;
  scene.electrons_per_dn = 2.0;
  scene.spots = {{128, 128, 1e7, 1.0, SpotShape::gaussian}};
  const cv::Mat image = render_spot_image(scene);
  ASSERT_EQ(image.type(), CV_16U);
  double lo, hi;
  cv::minMaxLoc(image, &lo, &hi);
  EXPECT_EQ(hi, 4095.0);
  EXPECT_GT(lo, 50.0);
  cv::Scalar mean, stddev;
  cv::meanStdDev(image(cv::Rect(0, 0, 64, 64)), mean, stddev);
  EXPECT_NEAR(mean[0], 100.0, 0.5);
  EXPECT_NEAR(stddev[0], std::sqrt(9.0 + 100.0 / 2.0), 0.4);  // read + shot noise in DN
}

TEST(SpotRender, RejectsImpossibleScenes) {
  SpotScene scene;
  scene.bits = 12;
  EXPECT_THROW(render_expected(scene), goniocal::Error);
  scene.bits = 8;
  scene.full_scale = 4095;
  EXPECT_THROW(render_expected(scene), goniocal::Error);
}
