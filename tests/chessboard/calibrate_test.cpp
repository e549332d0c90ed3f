// Zhang calibration recovers a known camera from rendered views of the improved board.
#include <gtest/gtest.h>

#include "chessboard/calibrate.h"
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

}  // namespace
}  // namespace goniocal::chessboard
