// `goniocal spot IMAGE... --json` on rendered PNG, TIFF and PGM files at 8 and 16 bits.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sys/wait.h>
#include <unistd.h>

#include "imageio/image_codec.h"
#include "vision/spot_render.h"

using namespace goniocal::vision;
namespace fs = std::filesystem;

namespace {

struct CommandRun {
  int exit_code;
  std::string out;
};

CommandRun run_goniocal(const std::string& args) {
  const std::string command = std::string(GONIOCAL_EXE) + " " + args + " 2>&1";
  FILE* pipe = popen(command.c_str(), "r");
  std::string out;
  std::array<char, 4096> chunk;
  while (std::size_t n = std::fread(chunk.data(), 1, chunk.size(), pipe)) out.append(chunk.data(), n);
  const int status = pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

class SpotCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("goniocal-spot-cli-" + std::to_string(getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string write(const std::string& name, int bits, std::vector<RenderedSpot> spots) {
    SpotScene scene;
    scene.width = 120;
    scene.height = 90;
    scene.bits = bits;
    scene.full_scale = bits == 8 ? 255 : 65535;
    scene.background = bits == 8 ? 20 : 2000;
    scene.read_noise = bits == 8 ? 1.0 : 60.0;
    scene.spots = std::move(spots);
    const std::string path = (dir_ / name).string();
    goniocal::imageio::write_image(path, render_spot_image(scene));
    return path;
  }
  fs::path dir_;
};

RenderedSpot gaussian(double u, double v, double peak) { return {u, v, peak * 2 * M_PI * 2.25, 1.5, SpotShape::gaussian}; }

TEST_F(SpotCli, OneRecordPerImageWithCentreOrFlags) {
  const std::string png8 = write("a.png", 8, {gaussian(50.3, 40.6, 150)});
  const std::string tif16 = write("b.tif", 16, {gaussian(70.8, 30.2, 20000)});
  const std::string pgm16 = write("c.pgm", 16, {gaussian(20.5, 60.5, 20000)});
  const std::string dark = write("dark.png", 8, {});
  const std::string two = write("two.png", 8, {gaussian(30, 30, 150), gaussian(90, 60, 150)});
  const std::string white = (dir_ / "white.png").string();
  goniocal::imageio::write_image(white, cv::Mat(50, 50, CV_8U, cv::Scalar(255)));
  const CommandRun run = run_goniocal("spot --json " + png8 + " " + tif16 + " " + pgm16 + " " + dark + " " + two + " " + white);
  ASSERT_EQ(run.exit_code, 0) << run.out;
  const nlohmann::json records = nlohmann::json::parse(run.out);
  ASSERT_EQ(records.size(), 6u);
  const double truth[3][2] = {{50.3, 40.6}, {70.8, 30.2}, {20.5, 60.5}};
  for (int i = 0; i < 3; ++i) {
    const auto& r = records[i];
    EXPECT_TRUE(r["flags"].empty()) << r.dump();
    EXPECT_NEAR(r["u"].get<double>(), truth[i][0], 0.05) << r.dump();
    EXPECT_NEAR(r["v"].get<double>(), truth[i][1], 0.05) << r.dump();
    EXPECT_NEAR(r["size"].get<double>(), 1.5, 0.1);
    EXPECT_GT(r["snr"].get<double>(), 50.0);
    EXPECT_GT(r["peak"].get<double>(), 0.0);
  }
  EXPECT_EQ(records[0]["image"], png8);
  EXPECT_EQ(records[3]["flags"], nlohmann::json({"no_spot"}));
  EXPECT_TRUE(records[3]["u"].is_null());
  EXPECT_EQ(records[4]["flags"], nlohmann::json({"multiple_spots"}));
  EXPECT_TRUE(records[4]["v"].is_null());
  EXPECT_EQ(records[5]["flags"], nlohmann::json({"no_spot", "saturated"}));
}

TEST_F(SpotCli, UnreadableFilesAreBadInputNamingTheFile) {
  const std::string missing = (dir_ / "missing.png").string();
  CommandRun run = run_goniocal("spot --json " + missing);
  EXPECT_EQ(run.exit_code, 3);
  EXPECT_NE(run.out.find("missing.png: no such image file"), std::string::npos) << run.out;
  const std::string garbage = (dir_ / "garbage.png").string();
  std::FILE* f = std::fopen(garbage.c_str(), "w");
  std::fputs("this is not an image", f);
  std::fclose(f);
  run = run_goniocal("spot " + garbage);
  EXPECT_EQ(run.exit_code, 3);
  EXPECT_NE(run.out.find("garbage.png: not a readable image"), std::string::npos) << run.out;
  const std::string colour = (dir_ / "colour.png").string();
  goniocal::imageio::write_image(colour, cv::Mat(10, 10, CV_8UC3, cv::Scalar(1, 2, 3)));
  run = run_goniocal("spot " + colour);
  EXPECT_EQ(run.exit_code, 3);
  EXPECT_NE(run.out.find("3 channels"), std::string::npos) << run.out;
  EXPECT_EQ(run_goniocal("spot --estimator nonsense " + colour).exit_code, 2);
  EXPECT_EQ(run_goniocal("spot").exit_code, 2);
}

TEST_F(SpotCli, OneImageWithoutASpotIsAFailureThatSaysWhy) {
  const std::string dark = write("dark.png", 8, {});
  const std::string out = (dir_ / "dark.json").string();
  CommandRun run = run_goniocal("spot --json -o " + out + " " + dark);
  EXPECT_EQ(run.exit_code, 3) << run.out;
  EXPECT_NE(run.out.find("dark.png: no spot centre: nothing reached the minimum SNR of 10"), std::string::npos) << run.out;
  std::ifstream in(out);  // the record is still written: its flags are the detail
  EXPECT_EQ(nlohmann::json::parse(in)[0]["flags"], nlohmann::json({"no_spot"}));
  const std::string tiny = (dir_ / "tiny.png").string();
  goniocal::imageio::write_image(tiny, cv::Mat(1, 1, CV_8U, cv::Scalar(0)));
  run = run_goniocal("spot " + tiny);
  EXPECT_EQ(run.exit_code, 3) << run.out;
  EXPECT_NE(run.out.find("tiny.png: no spot centre"), std::string::npos) << run.out;
  const std::string two = write("two.png", 8, {gaussian(30, 30, 150), gaussian(90, 60, 150)});
  run = run_goniocal("spot " + two);
  EXPECT_EQ(run.exit_code, 3) << run.out;
  EXPECT_NE(run.out.find("2 spots above the minimum SNR"), std::string::npos) << run.out;
  // Over several images a missing spot is one record's flag, not a failure of the command.
  const std::string spot = write("spot.png", 8, {gaussian(50.3, 40.6, 150)});
  EXPECT_EQ(run_goniocal("spot " + dark + " " + spot).exit_code, 0);
}

TEST_F(SpotCli, EstimatorAndOutputFile) {
  const std::string png = write("a.png", 8, {gaussian(60.25, 45.75, 150)});
  const std::string out = (dir_ / "spots.json").string();
  const CommandRun run = run_goniocal("spot --estimator centroid -o " + out + " " + png);
  ASSERT_EQ(run.exit_code, 0) << run.out;
  EXPECT_NE(run.out.find("u 60.2"), std::string::npos) << run.out;
  std::FILE* f = std::fopen(out.c_str(), "r");
  ASSERT_TRUE(f);
  std::fclose(f);
  std::ifstream in(out);
  const nlohmann::json records = nlohmann::json::parse(in);
  EXPECT_NEAR(records[0]["u"].get<double>(), 60.25, 0.1);
}

}  // namespace
