// `goniocal camera grab` against Aravis's fake GigE Vision camera (the real GVCP/GVSP on
// loopback): a free-running frame whose rendered spot is where it was drawn.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>

#include "camera/fake_gige_camera.h"
#include "child_process.h"
#include "imageio/image_codec.h"
#include "vision/spot_render.h"

using goniocal::testing::run_command;
using goniocal::testing::TempDir;

namespace {

TEST(CameraGrabGigE, AFreeRunningFrameWithTheSpotWhereItWasDrawn) {
  goniocal::testing::FakeGigECamera fake("WEB");
  fake.paint_with([](std::uint8_t* data, std::size_t size, int width, int height, ArvPixelFormat format, double) {
    if (format != ARV_PIXEL_FORMAT_MONO_8) return;
    goniocal::vision::SpotScene scene;
    scene.width = width;
    scene.height = height;
    scene.background = 15;
    scene.read_noise = 1.0;
    scene.spots = {{width * 0.3 + 0.4, height * 0.6 + 0.2, 150.0 * 2 * M_PI * 2.0 * 2.0, 2.0,
                    goniocal::vision::SpotShape::gaussian}};
    const cv::Mat image = goniocal::vision::render_spot_image(scene);
    if (size >= image.total()) std::memcpy(data, image.data, image.total());
  });
  TempDir dir;
  const auto r = run_command({GONIOCAL_EXE, "camera", "grab", "--camera", "aravis:" + fake.serial(), "-o",
                              (dir / "frame.png").string()});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  const cv::Mat frame = goniocal::imageio::read_image(dir / "frame.png");
  ASSERT_EQ(frame.type(), CV_8UC1);
  const auto spot = run_command({GONIOCAL_EXE, "spot", "--json", (dir / "frame.png").string()});
  ASSERT_EQ(spot.exit_code, 0) << spot.err;
  const auto records = nlohmann::json::parse(spot.out);
  EXPECT_NEAR(records[0]["u"].get<double>(), frame.cols * 0.3 + 0.4, 0.1) << spot.out;
  EXPECT_NEAR(records[0]["v"].get<double>(), frame.rows * 0.6 + 0.2, 0.1) << spot.out;
}

}  // namespace
