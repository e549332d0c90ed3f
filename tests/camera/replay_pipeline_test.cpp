// The replay backend and the spot pipeline on recorded (rendered) frames.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <unistd.h>

#include "camera/camera.h"
#include "camera/spot_pipeline.h"
#include "imageio/image_codec.h"
#include "io/error.h"
#include "vision/spot_average.h"
#include "vision/spot_render.h"

using namespace goniocal;
using namespace goniocal::camera;
namespace fs = std::filesystem;

namespace {

class RecordedRun : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("goniocal-replay-" + std::to_string(getpid()) + "-" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Frame i shows the spot at (40 + 6 i, 30 + 3 i) + sub-pixel offsets; 16-bit 12-bit data.
  void record(int n) {
    for (int i = 0; i < n; ++i) {
      vision::SpotScene scene;
      scene.width = 128;
      scene.height = 96;
      scene.bits = 16;
      scene.full_scale = 4095;
      scene.background = 200;
      scene.read_noise = 8;
      scene.seed = 100 + std::uint64_t(i);
      scene.spots = {{truth_u(i), truth_v(i), 2000.0 * 2 * M_PI * 1.6 * 1.6, 1.6, vision::SpotShape::gaussian}};
      char name[32];
      std::snprintf(name, sizeof name, "frame%03d.png", i);
      imageio::write_image((dir_ / name).string(), vision::render_spot_image(scene));
    }
  }
  static double truth_u(int i) { return 40.0 + 6.0 * i + 0.31; }
  static double truth_v(int i) { return 30.0 + 3.0 * i + 0.77; }
  fs::path dir_;
};

TEST_F(RecordedRun, ReplayFreeRunsInNameOrder) {
  record(3);
  auto camera = open_camera("replay:" + dir_.string());
  EXPECT_EQ(camera->info().backend, "replay");
  EXPECT_FALSE(camera->info().hardware_trigger);
  camera->configure({});
  camera->start();
  for (int i = 0; i < 3; ++i) {
    std::optional<Frame> f = camera->next_frame(std::chrono::milliseconds(100));
    ASSERT_TRUE(f);
    EXPECT_EQ(f->frame_id, std::uint64_t(i));
    EXPECT_EQ(f->image.type(), CV_16U);
  }
  EXPECT_FALSE(camera->next_frame(std::chrono::milliseconds(10)));  // the recording is over
  EXPECT_EQ(camera->stats().frames, 3u);
}

TEST_F(RecordedRun, ReplayInSoftwareTriggerModeWaitsForTriggers) {
  record(2);
  auto camera = open_camera("replay:" + dir_.string());
  CameraConfig config;
  config.trigger.mode = TriggerMode::software;
  camera->configure(config);
  camera->start();
  EXPECT_FALSE(camera->next_frame(std::chrono::milliseconds(10)));
  camera->software_trigger();
  EXPECT_TRUE(camera->next_frame(std::chrono::milliseconds(10)));
  EXPECT_FALSE(camera->next_frame(std::chrono::milliseconds(10)));
  config.trigger.mode = TriggerMode::hardware;
  EXPECT_THROW(camera->configure(config), Error);
}

TEST_F(RecordedRun, ReplayOfNothingOrOfBadFilesFailsClearly) {
  EXPECT_THROW(open_camera("replay:" + (dir_ / "missing").string()), Error);
  EXPECT_THROW(open_camera("replay:" + dir_.string()), Error);  // empty directory
  std::FILE* f = std::fopen((dir_ / "broken.png").c_str(), "w");
  std::fputs("not a png", f);
  std::fclose(f);
  auto camera = open_camera("replay:" + dir_.string());
  camera->configure({});
  camera->start();
  try {
    camera->next_frame(std::chrono::milliseconds(10));
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::bad_input);
    EXPECT_NE(std::string(e.what()).find("broken.png"), std::string::npos);
  }
}

TEST_F(RecordedRun, PipelineMeasuresEveryFrameInOrderWithTwoWorkers) {
  const int n = 10;
  record(n);
  auto camera = open_camera("replay:" + dir_.string());
  camera->configure({});
  camera->start();
  PipelineOptions options;
  options.workers = 2;
  options.queue_capacity = 64;  // a replay must not drop: everything fits
  options.spot.full_scale = 4095;
  SpotPipeline pipeline(*camera, options);
  for (int i = 0; i < n; ++i) {
    std::optional<SpotMeasurement> m = pipeline.next(std::chrono::milliseconds(5000));
    ASSERT_TRUE(m) << "frame " << i;
    EXPECT_EQ(m->frame_id, std::uint64_t(i));
    ASSERT_TRUE(m->spot.usable());
    EXPECT_NEAR(m->spot.u, truth_u(i), 0.05);
    EXPECT_NEAR(m->spot.v, truth_v(i), 0.05);
  }
  EXPECT_FALSE(pipeline.next(std::chrono::milliseconds(50)));
  const PipelineStats stats = pipeline.stats();
  EXPECT_EQ(stats.grabbed, std::uint64_t(n));
  EXPECT_EQ(stats.dropped, 0u);
  EXPECT_EQ(stats.measured, std::uint64_t(n));
}

TEST_F(RecordedRun, AFrameOfTheWrongSizeIsFlaggedAndTheSequenceStaysWhole) {
  record(3);
  imageio::write_image((dir_ / "frame001.png").string(), cv::Mat(50, 60, CV_16U, cv::Scalar(100)));  // replaces frame 1
  auto camera = open_camera("replay:" + dir_.string());
  camera->configure({});
  camera->start();
  SpotPipeline pipeline(*camera, PipelineOptions{});
  std::vector<std::uint32_t> flags;
  for (int i = 0; i < 3; ++i) {
    std::optional<SpotMeasurement> m = pipeline.next(std::chrono::milliseconds(5000));
    ASSERT_TRUE(m);
    EXPECT_EQ(m->frame_id, std::uint64_t(i));
    flags.push_back(m->spot.flags);
  }
  EXPECT_EQ(flags, (std::vector<std::uint32_t>{0, vision::spot_bad_frame, 0}));
  EXPECT_EQ(pipeline.stats().bad_frames, 1u);
  EXPECT_EQ(vision::spot_flag_names(flags[1]), std::vector<std::string>{"bad_frame"});
}

TEST_F(RecordedRun, PipelineRethrowsTheGrabErrorAfterTheGoodFrames) {
  record(2);
  std::FILE* f = std::fopen((dir_ / "frame999.png").c_str(), "w");
  std::fputs("truncated", f);
  std::fclose(f);
  auto camera = open_camera("replay:" + dir_.string());
  camera->configure({});
  camera->start();
  SpotPipeline pipeline(*camera, PipelineOptions{});
  EXPECT_TRUE(pipeline.next(std::chrono::milliseconds(5000)));
  EXPECT_TRUE(pipeline.next(std::chrono::milliseconds(5000)));
  EXPECT_THROW(pipeline.next(std::chrono::milliseconds(5000)), Error);
}

TEST(SpotAverage, MeanScatterAndRejectedExposures) {
  std::vector<vision::SpotResult> exposures(4);
  const double us[] = {10.0, 10.2, 9.8, 50.0};
  for (int i = 0; i < 4; ++i) {
    exposures[i].u = us[i];
    exposures[i].v = 5.0;
    exposures[i].flags = vision::spot_ok;
  }
  exposures[3].flags = vision::spot_saturated;
  const vision::SpotAverage a = vision::average_spots(exposures);
  EXPECT_EQ(a.used, 3);
  EXPECT_EQ(a.rejected, 1);
  EXPECT_EQ(a.rejected_flags, std::uint32_t(vision::spot_saturated));
  EXPECT_NEAR(a.u, 10.0, 1e-12);
  EXPECT_NEAR(a.std_u, 0.2, 1e-12);
  EXPECT_NEAR(a.sem_u, 0.2 / std::sqrt(3.0), 1e-12);
  EXPECT_EQ(a.std_v, 0.0);
  const vision::SpotAverage none = vision::average_spots(std::span(exposures).subspan(3));
  EXPECT_EQ(none.flags, std::uint32_t(vision::spot_none));
  EXPECT_TRUE(std::isnan(none.u));
}

// What the run loop journals for a position of several exposures: peak, SNR and size are means
// like the centre (not the first exposure's), and a used exposure's flag is kept.
TEST(SpotAverage, PeakSnrAndSizeAreMeansAndUsedFlagsAreKept) {
  std::vector<vision::SpotResult> exposures(3);
  const double peaks[] = {100, 130, 160}, snrs[] = {40, 50, 60}, sizes[] = {3.0, 3.5, 4.0};
  for (int i = 0; i < 3; ++i) {
    exposures[i].u = 10.0;
    exposures[i].v = 5.0;
    exposures[i].peak = peaks[i];
    exposures[i].snr = snrs[i];
    exposures[i].size = sizes[i];
    exposures[i].flags = vision::spot_ok;
  }
  exposures[2].flags = vision::spot_fit_failed;  // usable: the centroid stands
  const vision::SpotAverage a = vision::average_spots(exposures);
  EXPECT_EQ(a.used, 3);
  EXPECT_DOUBLE_EQ(a.peak, 130.0);
  EXPECT_DOUBLE_EQ(a.snr, 50.0);
  EXPECT_DOUBLE_EQ(a.size, 3.5);
  EXPECT_EQ(a.flags, std::uint32_t(vision::spot_fit_failed));
}

}  // namespace
