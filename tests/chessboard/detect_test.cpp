// Detection and sorting of the improved board on exact renders.
#include <gtest/gtest.h>

#include <cmath>

#include "scenes.h"

namespace goniocal::chessboard {
namespace {

using testing::render_improved;
using testing::Scene;

double max_error(const Detection& det, const Scene& scene) {
  double worst = 0;
  for (const DetectedCorner& c : det.corners) {
    worst = std::max(worst, cv::norm(c.position - scene.corners[static_cast<std::size_t>(c.id)]));
  }
  return worst;
}

BoardSpec published_board() { return parse_board_spec("improved"); }

class EveryRotation : public ::testing::TestWithParam<int> {};

TEST_P(EveryRotation, FindsEveryCornerWithItsPublishedId) {
  ImprovedBoard board;
  RenderStyle style;
  style.blur_sigma = 0.7;  // a sharp lens; unblurred renders are covered in the benchmark
  Scene scene = render_improved(board, {640, 640}, 45.0, GetParam(), 0, 0, style);
  Detection det = detect_board(scene.image, published_board());
  ASSERT_TRUE(det.ok) << det.reason;
  ASSERT_EQ(det.corners.size(), 20u);
  for (std::size_t i = 0; i < det.corners.size(); ++i) EXPECT_EQ(det.corners[i].id, static_cast<int>(i));
  EXPECT_LT(max_error(det, scene), 0.03);
  ASSERT_TRUE(det.origin.has_value());
  EXPECT_LT(cv::norm(det.origin->position - scene.origin), 0.05);
}

INSTANTIATE_TEST_SUITE_P(Degrees, EveryRotation, ::testing::Range(0, 360, 15));

struct Condition {
  const char* name;
  double roll, tilt, tilt_axis, blur, noise, black, white, vignetting;
  double max_error_px;
};

class Conditions : public ::testing::TestWithParam<Condition> {};

TEST_P(Conditions, DetectsWithCorrectIdsAndBoundedError) {
  const Condition& c = GetParam();
  ImprovedBoard board;
  RenderStyle style;
  style.blur_sigma = c.blur, style.noise_sigma = c.noise, style.black = c.black;
  style.white = c.white, style.vignetting = c.vignetting, style.seed = 7;
  Scene scene = render_improved(board, {800, 800}, 55.0, c.roll, c.tilt, c.tilt_axis, style);
  Detection det = detect_board(scene.image, published_board());
  ASSERT_TRUE(det.ok) << det.reason;
  for (std::size_t i = 0; i < det.corners.size(); ++i) EXPECT_EQ(det.corners[i].id, static_cast<int>(i));
  EXPECT_LT(max_error(det, scene), c.max_error_px);
  // The stated uncertainty is of the right size: the errors are within 5 sigma.
  for (const DetectedCorner& corner : det.corners) {
    double err = cv::norm(corner.position - scene.corners[static_cast<std::size_t>(corner.id)]);
    if (c.noise > 0) {
      EXPECT_LT(err, 5 * std::sqrt(2.0) * corner.sigma + 0.01) << "corner " << corner.id;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(
    Renders, Conditions,
    ::testing::Values(Condition{"tilt40", 20, 40, 30, 0.8, 0, 30, 220, 0, 0.05},
                      Condition{"tilt60", 200, 60, 100, 0.8, 0, 30, 220, 0, 0.1},
                      Condition{"noise5", 70, 20, 0, 1.0, 5, 30, 220, 0, 0.1},
                      Condition{"blur3noise12", 130, 10, 45, 3.0, 12, 30, 220, 0, 0.4},
                      Condition{"lowcontrast", 250, 15, 80, 1.0, 2, 100, 150, 0, 0.1},
                      Condition{"vignetting", 300, 25, 60, 1.0, 2, 30, 220, 0.5, 0.1}),
    [](const ::testing::TestParamInfo<Condition>& param) { return std::string(param.param.name); });

}  // namespace
}  // namespace goniocal::chessboard
