// Plain chessboards: found at any rotation; numbered uniquely when the colours allow it (a
// half turn swaps the colours when columns + rows is odd), otherwise flagged as ambiguous.
#include <gtest/gtest.h>

#include "scenes.h"

namespace goniocal::chessboard {
namespace {

struct Rendered {
  cv::Mat image;
  std::vector<cv::Point2d> truth;
};

Rendered render_plain(const PlainBoard& board, double roll, double tilt) {
  cv::Rect2d extent(0, 0, board.inner_cols + 1.0, board.inner_rows + 1.0);
  cv::Matx33d h = make_board_homography(extent, {399.5, 349.5}, 50, roll, tilt, 30);
  SceneBoard sb{printed_shape(board), std::make_shared<HomographyView>(h), true};
  RenderStyle style;
  style.blur_sigma = 0.8, style.noise_sigma = 2;
  return {render_scene({800, 700}, {sb}, style), true_corners(sb)};
}

class PlainRotation : public ::testing::TestWithParam<int> {};

TEST_P(PlainRotation, NineBySixHasOneOrderAtEveryAngle) {
  static const PlainBoard board{9, 6, 25};
  Rendered r = render_plain(board, GetParam(), 20);
  Detection det = detect_board(r.image, parse_board_spec("plain:9x6:25"));
  ASSERT_TRUE(det.ok) << det.reason;
  EXPECT_FALSE(det.order_ambiguous);
  ASSERT_EQ(det.corners.size(), 54u);
  for (const DetectedCorner& c : det.corners) {
    EXPECT_LT(cv::norm(c.position - r.truth[static_cast<std::size_t>(c.id)]), 0.05) << "id " << c.id;
  }
}

INSTANTIATE_TEST_SUITE_P(Degrees, PlainRotation, ::testing::Range(0, 360, 45));

TEST(Plain, SymmetricBoardSaysItsOrderIsAmbiguous) {
  static const PlainBoard board{7, 5, 25};  // 7 + 5 even: a half turn keeps the colours
  Rendered r = render_plain(board, 100, 10);
  Detection det = detect_board(r.image, parse_board_spec("plain:7x5"));
  ASSERT_TRUE(det.ok) << det.reason;
  EXPECT_TRUE(det.order_ambiguous);
  EXPECT_FALSE(det.note.empty());
  // Whichever order was chosen, every corner is on a true corner.
  for (const DetectedCorner& c : det.corners) {
    double best = 1e9;
    for (const cv::Point2d& t : r.truth) best = std::min(best, cv::norm(c.position - t));
    EXPECT_LT(best, 0.05);
  }
}

TEST(Plain, WrongSizeIsRefused) {
  static const PlainBoard board{9, 6, 25};
  Rendered r = render_plain(board, 30, 10);
  Detection det = detect_board(r.image, parse_board_spec("plain:8x6"));
  EXPECT_FALSE(det.ok);
  EXPECT_NE(det.reason.find("9x6"), std::string::npos) << det.reason;
}

}  // namespace
}  // namespace goniocal::chessboard
