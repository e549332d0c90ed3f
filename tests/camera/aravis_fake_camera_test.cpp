// The Aravis backend against Aravis's own fake GigE Vision camera on loopback, in trigger mode.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>

#include "camera/camera.h"
#include "camera/exposure_control.h"
#include "camera/spot_pipeline.h"
#include "fake_gige_camera.h"
#include "io/error.h"
#include "vision/spot_render.h"

using namespace goniocal;
using namespace goniocal::camera;
using goniocal::testing::FakeGigECamera;

namespace {

// How long a triggered frame may take to arrive; sanitizer builds (several times slower, the fake
// camera included) stretch it by GONIOCAL_TEST_TIME_SCALE from their test presets.
const std::chrono::milliseconds frame_timeout = [] {
  const char* scale = std::getenv("GONIOCAL_TEST_TIME_SCALE");
  return std::chrono::milliseconds(2000) * (scale != nullptr ? std::max(1, std::atoi(scale)) : 1);
}();

CameraConfig software_triggered(PixelFormat format = PixelFormat::mono8) {
  CameraConfig config;
  config.pixel_format = format;
  config.roi = cv::Rect(0, 0, 320, 240);
  config.exposure_us = 1000.0;
  config.trigger.mode = TriggerMode::software;
  config.buffer_count = 8;
  return config;
}

// One software-triggered frame. A trigger sent in the first instants after AcquisitionStart is
// occasionally lost on loopback: retrying is what the acquisition does too.
std::optional<Frame> triggered_frame(Camera& camera) {
  std::optional<Frame> frame;
  for (int attempt = 0; attempt < 3 && !frame; ++attempt) {
    camera.software_trigger();
    frame = camera.next_frame(std::chrono::milliseconds(1000));
  }
  return frame;
}

// Triggering a camera that is gone must end in Error(device) saying so, within a few tries.
void expect_vanished(Camera& camera) {
  try {
    for (int i = 0; i < 10; ++i) {
      camera.software_trigger();
      camera.next_frame(std::chrono::milliseconds(300));
    }
    FAIL() << "no error from a camera that is gone";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::device);
    EXPECT_NE(std::string(e.what()).find("vanished mid-stream"), std::string::npos) << e.what();
  }
}

TEST(AravisFakeCamera, DiscoveryListsItAndItOpensBySerialAndAddress) {
  FakeGigECamera fake("GCD");
  bool listed = false;
  for (const CameraInfo& c : list_cameras())
    if (c.serial == fake.serial()) {
      listed = true;
      EXPECT_EQ(c.backend, "aravis");
      EXPECT_EQ(c.address, fake.address());
      EXPECT_EQ(c.protocol, "GigEVision");
      EXPECT_TRUE(c.hardware_trigger);
    }
  EXPECT_TRUE(listed);
  EXPECT_EQ(open_camera(fake.serial())->info().serial, fake.serial());
  EXPECT_EQ(open_camera("aravis:" + fake.address())->info().serial, fake.serial());
  EXPECT_EQ(open_camera("aravis:" + fake.device_id())->info().serial, fake.serial());
  try {
    open_camera("aravis:no-such-camera");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::device);
    EXPECT_NE(std::string(e.what()).find(fake.device_id()), std::string::npos) << e.what();
  }
}

TEST(AravisFakeCamera, SoftwareTriggerGivesOneFrameEachAndUnwrapsTheFrameId) {
  FakeGigECamera fake("GCT");
  auto camera = open_camera(fake.serial());
  camera->configure(software_triggered());
  camera->start();
  // No trigger, no frame; a poll (zero timeout) of the empty stream is not counted as a timeout.
  EXPECT_FALSE(camera->next_frame(std::chrono::milliseconds(300)));
  EXPECT_FALSE(camera->next_frame(std::chrono::milliseconds(0)));
  EXPECT_EQ(camera->stats().timeouts, 1u);
  // The fake camera starts its 16-bit block id near 65400: 200 frames cross the wrap.
  std::optional<std::uint64_t> first, previous;
  for (int i = 0; i < 200; ++i) {
    camera->software_trigger();
    std::optional<Frame> frame = camera->next_frame(frame_timeout);
    ASSERT_TRUE(frame) << "trigger " << i << " gave no frame";
    EXPECT_EQ(frame->image.size(), cv::Size(320, 240));
    EXPECT_EQ(frame->image.type(), CV_8U);
    EXPECT_GT(frame->host_timestamp_ns, 0);
    if (previous) {
      EXPECT_EQ(frame->frame_id, *previous + 1);
    }
    if (!first) first = frame->frame_id;
    previous = frame->frame_id;
  }
  EXPECT_LT(*first, 65536u);
  EXPECT_GT(*previous, 65536u);  // crossed the wrap
  const StreamStats stats = camera->stats();
  EXPECT_EQ(stats.frames, 200u);
  EXPECT_EQ(stats.lost_frame_ids, 0u);
  EXPECT_EQ(stats.failed_frames, 0u);
  EXPECT_GE(stats.timeouts, 1u);
  camera->stop();
}

TEST(AravisFakeCamera, Mono16FramesCarrySixteenBits) {
  FakeGigECamera fake("GCM");
  auto camera = open_camera(fake.serial());
  camera->configure(software_triggered(PixelFormat::mono16));
  camera->start();
  const std::optional<Frame> frame = triggered_frame(*camera);
  ASSERT_TRUE(frame);
  EXPECT_EQ(frame->image.type(), CV_16U);
  EXPECT_EQ(frame->bits, 16);
}

TEST(AravisFakeCamera, UnsupportedSettingsNameTheFeature) {
  FakeGigECamera fake("GCU");
  auto camera = open_camera(fake.serial());
  CameraConfig config;
  config.pixel_format = PixelFormat::mono12_packed;  // the fake camera offers Mono8 and Mono16
  try {
    camera->configure(config);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::bad_input);
    EXPECT_NE(std::string(e.what()).find("Mono12Packed"), std::string::npos) << e.what();
  }
  CameraConfig hardware;
  hardware.trigger.mode = TriggerMode::hardware;
  hardware.trigger.line = 0;
  EXPECT_NO_THROW(camera->configure(hardware));  // TriggerSource=Line0 exists
  hardware.trigger.line = 7;
  EXPECT_THROW(camera->configure(hardware), Error);
}

TEST(AravisFakeCamera, PacketLossIsCountedAndSurvived) {
  FakeGigECamera fake("GCL", 0.01);  // 1 % of GVSP packets dropped by the camera
  auto camera = open_camera(fake.serial());
  camera->configure(software_triggered());
  camera->start();
  int frames = 0;
  for (int i = 0; i < 40; ++i) {
    camera->software_trigger();
    if (camera->next_frame(std::chrono::milliseconds(300))) ++frames;
  }
  const StreamStats stats = camera->stats();
  // ~55 packets a frame: without resends about 40 % of the frames would arrive whole.
  EXPECT_GE(frames, 10);
  EXPECT_GT(stats.missing_packets + stats.resent_packets + stats.failed_frames, 0u);
  EXPECT_EQ(stats.frames, std::uint64_t(frames));
}

TEST(AravisFakeCamera, ACameraThatVanishesGivesADeviceError) {
  auto fake = std::make_unique<FakeGigECamera>("GCV");
  auto camera = open_camera(fake->serial());
  camera->configure(software_triggered());
  camera->start();
  ASSERT_TRUE(triggered_frame(*camera));
  fake->vanish();
  expect_vanished(*camera);
}

TEST(AravisFakeCamera, RenderedSpotThroughGigEIsMeasuredByThePipeline) {
  FakeGigECamera fake("GCS");
  vision::SpotScene scene;
  scene.width = 320;
  scene.height = 240;
  scene.background = 15.0;
  scene.read_noise = 1.0;
  scene.spots = {{141.3, 97.6, 150.0 * 2 * M_PI * 2.0 * 2.0, 2.0, vision::SpotShape::gaussian}};
  const cv::Mat spot = vision::render_spot_image(scene);
  fake.paint_with([&](std::uint8_t* data, std::size_t size, int width, int height, ArvPixelFormat, double) {
    if (width == spot.cols && height == spot.rows && size >= spot.total()) std::memcpy(data, spot.data, spot.total());
  });
  auto camera = open_camera(fake.serial());
  camera->configure(software_triggered());
  camera->start();
  SpotPipeline pipeline(*camera, PipelineOptions{});
  for (int i = 0; i < 5; ++i) {
    camera->software_trigger();
    std::optional<SpotMeasurement> m = pipeline.next(frame_timeout);
    ASSERT_TRUE(m);
    ASSERT_TRUE(m->spot.usable()) << m->spot.flags;
    EXPECT_NEAR(m->spot.u, 141.3, 0.1);
    EXPECT_NEAR(m->spot.v, 97.6, 0.1);
  }
  pipeline.stop();
  EXPECT_EQ(pipeline.stats().measured, 5u);
}

}  // namespace

namespace {

TEST(AravisFakeCamera, ExposureControlSettlesThroughTheCamera) {
  FakeGigECamera fake("GCE");
  // The painted spot's peak grows with the exposure the host sets: 0.1 DN per microsecond.
  fake.paint_with([](std::uint8_t* data, std::size_t size, int width, int height, ArvPixelFormat, double exposure_us) {
    vision::SpotScene scene;
    scene.width = width;
    scene.height = height;
    scene.background = 10.0;
    scene.read_noise = 1.0;
    const double peak = 0.1 * exposure_us;
    scene.spots = {{150.4, 110.8, peak * 2 * M_PI * 1.8 * 1.8, 1.8, vision::SpotShape::gaussian}};
    const cv::Mat image = vision::render_spot_image(scene);
    if (size >= image.total()) std::memcpy(data, image.data, image.total());
  });
  auto camera = open_camera(fake.serial());
  camera->configure(software_triggered());
  camera->start();
  const ExposureOutcome outcome = settle_exposure(*camera, TriggerMode::software, 100.0, vision::SpotOptions{});
  EXPECT_TRUE(outcome.settled);
  EXPECT_FALSE(outcome.last.flags & vision::spot_saturated);
  EXPECT_NEAR((outcome.last.background + outcome.last.peak) / 255.0, 0.6, 0.08);
  EXPECT_NEAR(outcome.exposure_us, (0.6 * 255 - 10) / 0.1, 300.0);
  EXPECT_LE(outcome.steps, 6);
}

}  // namespace

namespace {

TEST(AravisFakeCameraProcess, KilledCameraProgramGivesADeviceError) {
  goniocal::testing::FakeGigECameraProcess fake("GCK");
  auto camera = open_camera(fake.serial());
  camera->configure(software_triggered());
  camera->start();
  ASSERT_TRUE(triggered_frame(*camera)) << "the stand-alone fake camera sent no frame";
  fake.kill_now();
  expect_vanished(*camera);
}

}  // namespace
