// Bad frames get a flag or an error, never a silently wrong centre.
#include <gtest/gtest.h>

#include <cmath>

#include "io/error.h"
#include "vision/spot.h"
#include "vision/spot_render.h"

using namespace goniocal::vision;

namespace {

SpotScene base_scene() {
  SpotScene scene;
  scene.width = 200;
  scene.height = 150;
  scene.background = 20.0;
  scene.read_noise = 1.5;
  scene.seed = 11;
  return scene;
}

RenderedSpot spot_at(double u, double v, double peak = 150.0, double sigma = 1.5) {
  return {u, v, peak * 2 * M_PI * sigma * sigma, sigma, SpotShape::gaussian};
}

TEST(SpotFlags, AllDarkFrameHasNoSpot) {
  const SpotResult r = find_spot(render_spot_image(base_scene()));
  EXPECT_EQ(r.flags, spot_none);
  EXPECT_FALSE(r.has_centre());
  EXPECT_TRUE(std::isnan(r.u));
  EXPECT_EQ(spot_flag_names(r.flags), std::vector<std::string>{"no_spot"});
}

TEST(SpotFlags, BlackAndWhiteFrames) {
  const SpotResult black = find_spot(cv::Mat(100, 100, CV_8U, cv::Scalar(0)));
  EXPECT_EQ(black.flags, spot_none);
  const SpotResult white = find_spot(cv::Mat(100, 100, CV_16U, cv::Scalar(65535)));
  EXPECT_EQ(white.flags, spot_none | spot_saturated);
  SpotOptions twelve_bit;
  twelve_bit.full_scale = 4095;
  EXPECT_EQ(find_spot(cv::Mat(100, 100, CV_16U, cv::Scalar(4095)), twelve_bit).flags, spot_none | spot_saturated);
}

TEST(SpotFlags, TwoSpotsAreFlaggedWithoutACentre) {
  SpotScene scene = base_scene();
  scene.spots = {spot_at(60, 70), spot_at(140, 80, 60.0)};
  const SpotResult r = find_spot(render_spot_image(scene));
  EXPECT_TRUE(r.flags & spot_multiple);
  EXPECT_EQ(r.candidates, 2);
  EXPECT_FALSE(r.has_centre());
  EXPECT_TRUE(std::isnan(r.u));
}

TEST(SpotFlags, SaturatedSpotKeepsACentreButIsNotUsable) {
  SpotScene scene = base_scene();
  scene.spots = {spot_at(100.3, 75.6, 900.0, 2.0)};
  const SpotResult r = find_spot(render_spot_image(scene));
  EXPECT_EQ(r.flags, spot_saturated);
  EXPECT_TRUE(r.has_centre());
  EXPECT_FALSE(r.usable());
  // The fit leaves saturated pixels out, so the centre still holds.
  EXPECT_NEAR(r.u, 100.3, 0.05);
  EXPECT_NEAR(r.v, 75.6, 0.05);
}

TEST(SpotFlags, SpotAtTheFrameEdgeIsTruncated) {
  SpotScene scene = base_scene();
  scene.spots = {spot_at(0.8, 70.0)};
  const SpotResult r = find_spot(render_spot_image(scene));
  EXPECT_TRUE(r.flags & spot_truncated);
  EXPECT_FALSE(r.has_centre());
}

TEST(SpotFlags, HotPixelsAndCosmicRaysAreRejected) {
  SpotScene scene = base_scene();
  scene.spots = {spot_at(90.2, 60.7)};
  scene.hot_pixels = {{20, 20, 200.0}, {150, 120, 120.0}, {91, 63, 80.0}};  // one right beside the spot
  cv::Mat image = render_spot_image(scene);
  image(cv::Rect(170, 30, 2, 1)).setTo(230);  // a two-pixel cosmic-ray hit
  const SpotResult r = find_spot(image);
  ASSERT_TRUE(r.usable()) << r.flags;
  EXPECT_GE(r.hot_pixels_removed, 2);
  EXPECT_EQ(r.candidates, 1);
  EXPECT_NEAR(r.u, 90.2, 0.1);
  EXPECT_NEAR(r.v, 60.7, 0.1);
}

TEST(SpotFlags, FaintSpotBelowMinimumSnrIsNoSpot) {
  SpotScene scene = base_scene();
  scene.spots = {spot_at(100, 75, 9.0)};  // peak 6 sigma
  EXPECT_EQ(find_spot(render_spot_image(scene)).flags, spot_none);
  SpotOptions lenient;
  lenient.min_snr = 4.0;
  lenient.detect_sigma = 3.0;
  EXPECT_TRUE(find_spot(render_spot_image(scene), lenient).has_centre());
}

TEST(SpotFlags, WrongFormatsThrowBadInput) {
  try {
    find_spot(cv::Mat(10, 10, CV_8UC3, cv::Scalar(0)));
    FAIL() << "a colour image was accepted";
  } catch (const goniocal::Error& e) {
    EXPECT_EQ(e.kind(), goniocal::ErrorKind::bad_input);
    EXPECT_NE(std::string(e.what()).find("3 channel"), std::string::npos);
  }
  EXPECT_THROW(find_spot(cv::Mat()), goniocal::Error);
  EXPECT_THROW(find_spot(cv::Mat(10, 10, CV_32F, cv::Scalar(0))), goniocal::Error);
  SpotOptions too_high;
  too_high.full_scale = 4095;
  EXPECT_THROW(find_spot(cv::Mat(10, 10, CV_8U, cv::Scalar(0)), too_high), goniocal::Error);
}

TEST(SpotFlags, TinyFramesDoNotCrash) {
  EXPECT_EQ(find_spot(cv::Mat(1, 1, CV_8U, cv::Scalar(7))).flags, spot_none);
  cv::Mat strip(1, 50, CV_8U, cv::Scalar(10));
  EXPECT_EQ(find_spot(strip).flags, spot_none);
}

}  // namespace
