// Exposure control steps toward the target and never settles on a saturated frame.
#include <gtest/gtest.h>

#include <cmath>

#include "camera/exposure_control.h"
#include "vision/spot_render.h"

using namespace goniocal;
using namespace goniocal::camera;

namespace {

// A simulated sensor: the spot's signal is proportional to exposure, the background is not.
vision::SpotResult spot_at_exposure(double exposure_us) {
  vision::SpotScene scene;
  scene.width = scene.height = 96;
  scene.bits = 16;
  scene.full_scale = 4095;
  scene.background = 100;
  scene.read_noise = 4;
  const double peak = 2.0 * exposure_us;  // DN per microsecond at the spot's centre
  scene.spots = {{47.3, 50.6, peak * 2 * M_PI * 1.5 * 1.5, 1.5, vision::SpotShape::gaussian}};
  vision::SpotOptions options;
  options.full_scale = 4095;
  return vision::find_spot(vision::render_spot_image(scene), options);
}

TEST(ExposureControl, ConvergesFromBelowAndFromSaturation) {
  for (double start : {5.0, 20000.0}) {
    double exposure = start;
    bool settled = false;
    int steps = 0;
    for (; steps < 12 && !settled; ++steps) {
      const vision::SpotResult spot = spot_at_exposure(exposure);
      const ExposureStep step = next_exposure(exposure, spot, 4095);
      settled = step.settled;
      if (settled) {
        EXPECT_FALSE(spot.flags & vision::spot_saturated);
        EXPECT_NEAR((spot.background + spot.peak) / 4095.0, 0.6, 0.08);
      }
      exposure = step.exposure_us;
    }
    EXPECT_TRUE(settled) << "from " << start << " us";
    EXPECT_LE(steps, 8);
  }
}

TEST(ExposureControl, SaturationAlwaysShortensAndLimitsAreReported) {
  vision::SpotResult saturated;
  saturated.flags = vision::spot_saturated;
  EXPECT_LT(next_exposure(1000, saturated, 4095).exposure_us, 1000);
  vision::SpotResult dark;
  dark.flags = vision::spot_none;
  ExposureOptions options;
  options.max_us = 1500;
  const ExposureStep step = next_exposure(1000, dark, 4095, options);
  EXPECT_EQ(step.exposure_us, 1500);
  EXPECT_TRUE(step.at_limit);
}

}  // namespace
