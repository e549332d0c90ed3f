// `goniocal live` against the replay camera: the JSON API's spot numbers match the rendered truth,
// state changes need the token header, and the page shows the same numbers in headless Chromium.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <string>

#include "child_process.h"
#include "imageio/image_codec.h"
#include "browser.h"
#include "raw_http.h"
#include "vision/spot_render.h"

using goniocal::testing::ChildProcess;
using goniocal::testing::TempDir;

namespace {

constexpr double truth_u = 123.37, truth_v = 77.81;

using goniocal::testing::http;

class Live : public ::testing::Test {
 protected:
  void SetUp() override {
    std::filesystem::create_directories(dir_ / "frames");
    goniocal::vision::SpotScene scene;
    scene.width = 320;
    scene.height = 240;
    scene.background = 20;
    scene.read_noise = 1.0;
    scene.spots = {{truth_u, truth_v, 150.0 * 2 * M_PI * 1.6 * 1.6, 1.6, goniocal::vision::SpotShape::gaussian}};
    goniocal::imageio::write_image(dir_ / "frames/000.png", goniocal::vision::render_spot_image(scene));
    live_ = std::make_unique<ChildProcess>(std::vector<std::string>{
        GONIOCAL_EXE, "live", "--camera", "replay:" + (dir_ / "frames").string(), "--listen", "127.0.0.1:0"});
    const auto url = live_->wait_for_line("live ", std::chrono::seconds(20));
    ASSERT_TRUE(url) << "goniocal live printed no URL";
    url_ = *url;
    std::smatch m;
    ASSERT_TRUE(std::regex_search(url_, m, std::regex(":([0-9]+)/"))) << url_;
    port_ = std::stoi(m[1]);
    const auto token = live_->wait_for_line("token ", std::chrono::seconds(5));
    ASSERT_TRUE(token);
    token_ = *token;
    // The one replayed frame measured.
    for (int i = 0; i < 200; ++i) {
      const auto [status, body] = http(port_, "GET", "/api/spot");
      if (status == 200 && !nlohmann::json::parse(body)["frame"].is_null()) return;
      usleep(20000);
    }
    FAIL() << "no frame measured";
  }
  void TearDown() override {
    if (!live_) return;
    live_->kill(SIGTERM);
    const auto status = live_->wait(std::chrono::seconds(10));
    EXPECT_EQ(status, 0) << "goniocal live did not stop cleanly on SIGTERM";
  }
  TempDir dir_;
  std::unique_ptr<ChildProcess> live_;
  std::string url_, token_;
  int port_ = 0;
};

TEST_F(Live, TheApiShowsTheSpotWhereItWasRendered) {
  const auto [status, body] = http(port_, "GET", "/api/spot");
  ASSERT_EQ(status, 200) << body;
  const auto j = nlohmann::json::parse(body);
  EXPECT_NEAR(j["spot"]["u"].get<double>(), truth_u, 0.1) << body;
  EXPECT_NEAR(j["spot"]["v"].get<double>(), truth_v, 0.1) << body;
  EXPECT_EQ(j["spot"]["saturated"], false);
  EXPECT_GT(j["spot"]["snr"].get<double>(), 50);
  EXPECT_EQ(j["frame"]["width"], 320);
  EXPECT_EQ(j["frame"]["full_scale"], 255);
  EXPECT_TRUE(j["spot"]["flags"].empty()) << body;
  // The images: PNG, the zoom at full resolution around the spot.
  const auto frame = http(port_, "GET", "/api/frame.png");
  ASSERT_EQ(frame.first, 200);
  EXPECT_EQ(goniocal::imageio::decode_image(frame.second, "frame.png").cols, 320);
  const auto zoom = http(port_, "GET", "/api/zoom.png");
  ASSERT_EQ(zoom.first, 200);
  EXPECT_EQ(goniocal::imageio::decode_image(zoom.second, "zoom.png").cols, 97);
  EXPECT_EQ(http(port_, "GET", "/api/status").first, 200);
}

TEST_F(Live, AStateChangeNeedsAPostWithTheTokenHeader) {
  const std::string json = "Content-Type: application/json\r\n";
  const std::string body = "{\"exposure_us\": 1000}";
  EXPECT_EQ(http(port_, "POST", "/api/camera", json, body).first, 401);
  EXPECT_EQ(http(port_, "POST", "/api/camera?token=" + token_, json, body).first, 401);
  EXPECT_EQ(http(port_, "POST", "/api/camera", "X-Goniocal-Token: " + token_ + "\r\n" + json + "Origin: http://evil.example\r\n", body).first, 403);
  EXPECT_EQ(http(port_, "GET", "/api/camera").first, 405);
  // With the token the request reaches the camera, and the replay camera's refusal comes back named.
  const auto [status, answer] = http(port_, "POST", "/api/camera", "X-Goniocal-Token: " + token_ + "\r\n" + json, body);
  EXPECT_EQ(status, 409) << answer;
  EXPECT_NE(answer.find("exposure"), std::string::npos) << answer;
  EXPECT_EQ(http(port_, "POST", "/api/camera", "X-Goniocal-Token: " + token_ + "\r\n" + json, "{\"exposure_us\": -1}").first, 400);
  EXPECT_EQ(http(port_, "POST", "/api/camera", "X-Goniocal-Token: " + token_ + "\r\n" + json, "{\"shutter\": 1}").first, 400);
}

TEST_F(Live, HeadlessChromiumShowsTheSpotNumbers) {
  if (!std::filesystem::exists(goniocal::testing::kChromium)) GTEST_SKIP() << "chromium is not installed (tools/setup)";
  const auto r = goniocal::testing::headless_dom(url_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(r.out, m, std::regex("<td id=\"u\">([-0-9.]+)</td>"))) << r.out.substr(0, 3000);
  EXPECT_NEAR(std::stod(m[1]), truth_u, 0.1);
  ASSERT_TRUE(std::regex_search(r.out, m, std::regex("<td id=\"v\">([-0-9.]+)</td>")));
  EXPECT_NEAR(std::stod(m[1]), truth_v, 0.1);
  EXPECT_NE(r.out.find("<span id=\"status\">live</span>"), std::string::npos) << r.out.substr(0, 3000);
  EXPECT_NE(r.out.find("<td id=\"flags\" colspan=\"3\" class=\"\">none</td>"), std::string::npos) << r.out.substr(0, 3000);
  std::ofstream(std::string(GONIOCAL_BINARY_DIR) + "/web_live_dom.html") << r.out;  // kept as the test's artefact
}

}  // namespace
