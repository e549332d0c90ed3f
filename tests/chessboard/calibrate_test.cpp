// Zhang calibration recovers a known camera from rendered views of the improved board.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>

#include "calib/simulate.h"
#include "chessboard/calibrate.h"
#include "io/error.h"
#include "scenes.h"

namespace goniocal::chessboard {
namespace {

TEST(Calibrate, RecoversAKnownCameraFromRenderedViews) {
  ImprovedBoard board;
  BoardSpec spec = parse_board_spec("improved");
  PinholeCamera cam;
  cam.fx = 820, cam.fy = 818, cam.cx = 405, cam.cy = 296, cam.k1 = -0.12, cam.k2 = 0.05;
  cam.p1 = 0.001, cam.p2 = -0.0005;
  RenderStyle style;
  style.blur_sigma = 0.8, style.noise_sigma = 1.0;
  std::vector<CalibrationView> views;
  const double poses[][6] = {{0.2, -0.1, 0.1, -150, -100, 900},  {-0.3, 0.2, 1.2, -120, -80, 950},
                             {0.1, 0.4, 2.5, -160, -90, 1000},   {0.45, 0.0, -0.4, -140, -110, 850},
                             {-0.2, -0.45, 3.0, -110, -60, 980}, {0.3, 0.3, -2.0, -170, -70, 1050},
                             {0.0, 0.0, 0.7, -150, -100, 800},   {-0.4, 0.1, 4.2, -130, -120, 900}};
  for (const auto& p : poses) {
    auto view = std::make_shared<CameraView>(cam, cv::Vec3d(p[0], p[1], p[2]), cv::Vec3d(p[3], p[4], p[5]), board.square_mm);
    SceneBoard sb{printed_shape(board), view, true};
    cv::Mat image = render_scene({800, 600}, {sb}, style);
    Detection det = detect_board(image, spec);
    if (!det.ok) continue;
    views.push_back({"view" + std::to_string(views.size()), image.size(), det.corners});
  }
  ASSERT_GE(views.size(), 6u);
  ZhangCalibration cal = calibrate_zhang(views, spec);
  const auto& in = cal.result.intrinsics;
  EXPECT_NEAR(in[model::ax], cam.fx, 4.0);
  EXPECT_NEAR(in[model::ay], cam.fy, 4.0);
  EXPECT_NEAR(in[model::u0], cam.cx, 4.0);
  EXPECT_NEAR(in[model::v0], cam.cy, 4.0);
  EXPECT_NEAR(in[model::k1], cam.k1, 0.03);
  EXPECT_LT(cal.result.rms_u_px, 0.1);
  EXPECT_EQ(cal.result.model, "zhang");
  EXPECT_EQ(cal.result.n_rejected, 0u);
  EXPECT_EQ(cal.result.residuals.size(), 20u * views.size());
}

TEST(Calibrate, FlagsAnOutlierView) {
  BoardSpec spec = parse_board_spec("improved");
  PinholeCamera cam;
  cam.fx = cam.fy = 800, cam.cx = 399.5, cam.cy = 299.5;
  std::vector<CalibrationView> views;
  const double poses[][6] = {{0.2, -0.1, 0.1, -150, -100, 900}, {-0.3, 0.2, 1.2, -120, -80, 950},
                             {0.1, 0.4, 2.5, -160, -90, 1000},  {0.45, 0.0, -0.4, -140, -110, 850},
                             {-0.2, -0.45, 3.0, -110, -60, 980}, {0.3, 0.3, -2.0, -170, -70, 1050}};
  ImprovedBoard board;
  for (const auto& p : poses) {
    CameraView view(cam, cv::Vec3d(p[0], p[1], p[2]), cv::Vec3d(p[3], p[4], p[5]), board.square_mm);
    CalibrationView v{"view" + std::to_string(views.size()), {800, 600}, {}};
    for (int id = 0; id < board.corner_count(); ++id) {
      cv::Point2d px;
      view.board_to_pixel(board.corner(id), px);
      v.corners.push_back({id, px, 0.0});
    }
    views.push_back(v);
  }
  for (auto& c : views[3].corners) c.position.x += (c.id % 2 ? 3.0 : -3.0);  // a bad view
  ZhangCalibration cal = calibrate_zhang(views, spec);
  ASSERT_EQ(cal.views.size(), 6u);
  EXPECT_TRUE(cal.views[3].outlier);
  for (int i : {0, 1, 2, 4, 5}) EXPECT_FALSE(cal.views[i].outlier) << i;
  EXPECT_NEAR(cal.result.intrinsics[model::ax], 800, 0.5);
  EXPECT_EQ(cal.result.n_rejected, 20u);
}

// The board's centre `ahead_mm` in front of the camera at (`ox_mm`, `oy_mm`), turned by rvec.
CalibrationView published_camera_view(const model::Intrinsics& in, const ImprovedBoard& board, const BoardSpec& spec,
                                      cv::Vec3d rvec, double ox_mm, double oy_mm, double ahead_mm, const RenderStyle& style,
                                      const std::string& name) {
  cv::Matx33d r;
  cv::Rodrigues(rvec, r);
  const cv::Vec3d centre(board.cols / 2.0 * board.square_mm, board.rows / 2.0 * board.square_mm, 0);
  const cv::Vec3d t = cv::Vec3d(ox_mm, oy_mm, ahead_mm) - r * centre;
  auto view = std::make_shared<ModelCameraView>(in, rvec, t, board.square_mm);
  const calib::CameraSpec cam = calib::published_camera();
  cv::Mat image = render_scene({cam.width, cam.height}, {SceneBoard{printed_shape(board), view, true}}, style);
  Detection det = detect_board(image, spec);
  EXPECT_TRUE(det.ok) << name << ": " << det.reason;
  return {name, image.size(), det.corners};
}

// Rendered through the published camera (goniocal's model, b2 included): the bundle adjustment
// finds every free intrinsic within 3 sigma of the truth, with sigmas that are neither zero nor
// useless, and the OpenCV solve on the same views is there for comparison.
TEST(Calibrate, CeresRecoversThePublishedCameraWithinThreeSigma) {
  const model::Intrinsics truth = calib::published_intrinsics();
  ImprovedBoard board{9, 7, 30.0};
  const BoardSpec spec = parse_board_spec("improved:9x7:30");
  RenderStyle style;
  style.blur_sigma = 1.0, style.noise_sigma = 2.0, style.supersampling = 4;
  const double poses[][6] = {  // rvec, board centre offset x/y, distance (mm)
      {0.55, 0.0, 0.0, 0, 0, 1250},     {-0.55, 0.1, 0.3, 20, -10, 1250}, {0.0, 0.6, 1.4, -30, 20, 1250},
      {0.1, -0.6, -0.8, 10, 30, 1250},  {0.45, 0.45, 2.6, 40, 30, 1300},  {-0.4, 0.4, -2.2, -70, 60, 1300},
      {0.4, -0.4, 0.9, 70, -60, 1300},  {-0.45, -0.4, 3.9, -70, -60, 1300}};
  std::vector<CalibrationView> views;
  for (const auto& p : poses)
    views.push_back(published_camera_view(truth, board, spec, {p[0], p[1], p[2]}, p[3], p[4], p[5], style,
                                          "view" + std::to_string(views.size()) + ".png"));
  ZhangOptions free_b;  // b2 is not zero in the published camera: let the solve try both
  free_b.allow_b = true;
  ZhangCalibration cal = calibrate_zhang(views, spec, free_b);
  const auto& r = cal.result;
  EXPECT_EQ(r.model, "zhang");
  // b1 only rescales u like ax: the degeneracy test holds it, b2 (skew-like) is determined.
  EXPECT_EQ(r.held, std::vector<std::string>{"b1"});
  EXPECT_EQ(r.n_rejected, 0u);
  EXPECT_LT(std::max(r.rms_u_px, r.rms_v_px), 0.1);
  for (int k = 0; k < model::kIntrinsicCount; ++k) {
    const auto i = static_cast<std::size_t>(k);
    const std::string name(model::kIntrinsicNames[i]);
    if (std::find(r.held.begin(), r.held.end(), name) != r.held.end()) {
      EXPECT_EQ(r.intrinsics[i], 0.0) << name;
      continue;
    }
    ASSERT_TRUE(std::isfinite(r.std[i]) && r.std[i] > 0) << name;
    EXPECT_LT(std::abs(r.intrinsics[i] - truth[i]), 3 * r.std[i]) << name << " " << r.intrinsics[i] << " +- " << r.std[i];
  }
  // Sane sigmas: focal length and principal point to a few pixels, not to nothing.
  EXPECT_LT(r.std[model::ax], 0.005 * truth[model::ax]);
  EXPECT_LT(r.std[model::u0], 20.0);
  EXPECT_GT(r.std[model::ax], 0.01);
  EXPECT_GT(r.predicted_angular_error_arcsec, 0.0);
  EXPECT_EQ(r.correlation_names.size(), static_cast<std::size_t>(model::kIntrinsicCount) - r.held.size());
  ASSERT_EQ(cal.views.size(), views.size());

  ZhangOptions opencv;
  opencv.solver = ZhangSolver::opencv;
  ZhangCalibration alt = calibrate_zhang(views, spec, opencv);
  EXPECT_EQ(alt.result.model, "zhang-opencv");
  EXPECT_NEAR(alt.result.intrinsics[model::ax], truth[model::ax], 5 * r.std[model::ax] + 20);
}

TEST(Calibrate, TooFewViewsAndMixedSizesNameTheViews) {
  BoardSpec spec = parse_board_spec("improved");
  ImprovedBoard board;
  PinholeCamera cam;
  cam.fx = cam.fy = 800, cam.cx = 399.5, cam.cy = 299.5;
  std::vector<CalibrationView> views;
  const double poses[][6] = {{0.2, -0.1, 0.1, -150, -100, 900}, {-0.3, 0.2, 1.2, -120, -80, 950},
                             {0.1, 0.4, 2.5, -160, -90, 1000}, {0.45, 0.0, -0.4, -140, -110, 850}};
  for (const auto& p : poses) {
    CameraView view(cam, cv::Vec3d(p[0], p[1], p[2]), cv::Vec3d(p[3], p[4], p[5]), board.square_mm);
    CalibrationView v{"view" + std::to_string(views.size()) + ".png", {800, 600}, {}};
    for (int id = 0; id < board.corner_count(); ++id) {
      cv::Point2d px;
      view.board_to_pixel(board.corner(id), px);
      v.corners.push_back({id, px, 0.0});
    }
    views.push_back(v);
  }
  auto message = [&](const std::vector<CalibrationView>& vs, ErrorKind kind) {
    try {
      calibrate_zhang(vs, spec);
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), kind) << e.what();
      return std::string(e.what());
    }
    ADD_FAILURE() << "accepted";
    return std::string();
  };
  std::vector<CalibrationView> two(views.begin(), views.begin() + 2);
  two.push_back(views[2]);
  two.back().corners.resize(4);
  const std::string few = message(two, ErrorKind::solve_failed);
  EXPECT_NE(few.find("2 usable views of 3"), std::string::npos) << few;
  EXPECT_NE(few.find("view2.png (4 corners)"), std::string::npos) << few;
  std::vector<CalibrationView> mixed = views;
  mixed[3].image_size = {1024, 768};
  const std::string sizes = message(mixed, ErrorKind::bad_input);
  EXPECT_NE(sizes.find("view3.png is 1024x768, unlike view0.png (800x600)"), std::string::npos) << sizes;
  BoardSpec no_size = parse_board_spec("plain:9x6");
  EXPECT_THROW(calibrate_zhang(views, no_size), Error);
  EXPECT_THROW(parse_zhang_solver("lm"), Error);
}

}  // namespace
}  // namespace goniocal::chessboard
