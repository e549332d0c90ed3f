// `goniocal camera grab` against the replay camera: the frame written as it was recorded, in the
// format the extension names or as PNG on stdout; bad cameras and outputs refused with their exit codes.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "child_process.h"
#include "imageio/image_codec.h"
#include "vision/spot_render.h"

using goniocal::testing::run_command;
using goniocal::testing::TempDir;

namespace {

cv::Mat spot_frame(double u, double v) {
  goniocal::vision::SpotScene scene;
  scene.width = 160;
  scene.height = 120;
  scene.background = 20;
  scene.read_noise = 1.0;
  scene.spots = {{u, v, 150.0 * 2 * M_PI * 1.5 * 1.5, 1.5, goniocal::vision::SpotShape::gaussian}};
  return goniocal::vision::render_spot_image(scene);
}

bool same_pixels(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::countNonZero(a != b) == 0;
}

TEST(CameraGrab, WritesTheReplayedFrameAsPngTiffAndPgm) {
  TempDir dir;
  std::filesystem::create_directories(dir / "frames");
  const cv::Mat first = spot_frame(61.3, 47.8);
  goniocal::imageio::write_image(dir / "frames/000.png", first);
  goniocal::imageio::write_image(dir / "frames/001.png", spot_frame(20, 20));
  for (const std::string name : {"grab.png", "grab.tif", "grab.pgm"}) {
    const auto r = run_command({GONIOCAL_EXE, "camera", "grab", "--camera", "replay:" + (dir / "frames").string(), "-o",
                                (dir / name).string()});
    ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
    EXPECT_NE(r.err.find("160x120, 8 bits"), std::string::npos) << r.err;
    EXPECT_TRUE(same_pixels(goniocal::imageio::read_image(dir / name), first)) << name;
  }
  // The grabbed frame is a frame like any other: goniocal spot finds the rendered spot in it.
  const auto spot = run_command({GONIOCAL_EXE, "spot", "--json", (dir / "grab.png").string()});
  ASSERT_EQ(spot.exit_code, 0) << spot.err;
  const auto records = nlohmann::json::parse(spot.out);
  EXPECT_NEAR(records[0]["u"].get<double>(), 61.3, 0.05) << spot.out;
  EXPECT_NEAR(records[0]["v"].get<double>(), 47.8, 0.05) << spot.out;
}

TEST(CameraGrab, DashOWritesPngToStdout) {
  TempDir dir;
  const cv::Mat frame = spot_frame(80, 60);
  goniocal::imageio::write_image(dir / "one.png", frame);
  const auto r = run_command({GONIOCAL_EXE, "camera", "grab", "--camera", "replay:" + (dir / "one.png").string(), "-o", "-"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ASSERT_GT(r.out.size(), 8u);
  EXPECT_EQ(r.out.substr(1, 3), "PNG");
  EXPECT_TRUE(same_pixels(goniocal::imageio::decode_image(r.out, "stdout"), frame));
}

TEST(CameraGrab, BadCameraSettingsAndOutputsAreRefusedWithTheirExitCodes) {
  TempDir dir;
  goniocal::imageio::write_image(dir / "one.png", spot_frame(80, 60));
  const std::string replay = "replay:" + (dir / "one.png").string();
  // A camera that does not exist: device (4), naming it.
  auto r = run_command({GONIOCAL_EXE, "camera", "grab", "--camera", "replay:" + (dir / "none").string(), "-o",
                        (dir / "x.png").string()});
  EXPECT_EQ(r.exit_code, 4) << r.err;
  EXPECT_NE(r.err.find((dir / "none").string()), std::string::npos) << r.err;
  // A setting this camera cannot take: bad input (3), naming what.
  r = run_command({GONIOCAL_EXE, "camera", "grab", "--camera", replay, "--exposure-us", "100", "-o", (dir / "x.png").string()});
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_NE(r.err.find("exposure"), std::string::npos) << r.err;
  // Flags checked at the flag: usage (2).
  r = run_command({GONIOCAL_EXE, "camera", "grab", "--camera", replay, "--timeout-s", "-1", "-o", (dir / "x.png").string()});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("--timeout-s"), std::string::npos) << r.err;
  r = run_command({GONIOCAL_EXE, "camera", "grab", "-o", (dir / "x.png").string()});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("--camera"), std::string::npos) << r.err;
  // An output that cannot be written: io (9), nothing left behind.
  r = run_command({GONIOCAL_EXE, "camera", "grab", "--camera", replay, "-o", (dir / "no/such/dir/x.png").string()});
  EXPECT_EQ(r.exit_code, 9) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "x.png"));
}

}  // namespace
