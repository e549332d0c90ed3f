// What the detector must refuse, with a reason: no board, two boards, a board of another size,
// a hidden corner, clutter outside the bars (accepted), bad files.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgproc.hpp>

#include "io/error.h"
#include "scenes.h"

namespace goniocal::chessboard {
namespace {

using testing::improved_scene_board;

BoardSpec published_board() { return parse_board_spec("improved"); }

RenderStyle soft() {
  RenderStyle s;
  s.blur_sigma = 1.0;
  s.noise_sigma = 2.0;
  return s;
}

// Chessboard-like texture on the background (a plain board printed without paper).
SceneBoard clutter(cv::Point2d centre, double scale, double roll) {
  static const PlainBoard plain{7, 5, 0};
  cv::Matx33d h = make_board_homography({0, 0, 8, 6}, centre, scale, roll, 20, 10);
  return {printed_shape(plain), std::make_shared<HomographyView>(h), false};
}

cv::Matx33d board_at(cv::Point2d centre, double scale, double roll) {
  return make_board_homography(ImprovedBoard{}.extent(), centre, scale, roll, 15, 30);
}

TEST(Reject, FrameWithOnlyClutterHasNoBoard) {
  cv::Mat image = render_scene({800, 600}, {clutter({400, 300}, 40, 10)}, soft());
  Detection det = detect_board(image, published_board());
  EXPECT_FALSE(det.ok);
  EXPECT_NE(det.reason.find("no board"), std::string::npos) << det.reason;
}

TEST(Reject, BlankFrameHasNoBoard) {
  cv::Mat image(480, 640, CV_8U, cv::Scalar(128));
  Detection det = detect_board(image, published_board());
  EXPECT_FALSE(det.ok);
  EXPECT_NE(det.reason.find("no board"), std::string::npos) << det.reason;
}

TEST(Accept, ClutterOutsideTheBarsIsIgnored) {
  ImprovedBoard board;
  SceneBoard sb = improved_scene_board(board, board_at({560, 400}, 40, 25));
  cv::Mat image = render_scene({1100, 800}, {clutter({130, 150}, 22, 35), clutter({150, 650}, 25, 80), sb}, soft());
  Detection det = detect_board(image, published_board());
  ASSERT_TRUE(det.ok) << det.reason;
  std::vector<cv::Point2d> truth = true_corners(sb);
  for (const DetectedCorner& c : det.corners) EXPECT_LT(cv::norm(c.position - truth[c.id]), 0.1);
}

TEST(Reject, TwoBoardsAreRefused) {
  ImprovedBoard board;
  cv::Mat image = render_scene({1400, 600},
                               {improved_scene_board(board, board_at({350, 300}, 36, 10)),
                                improved_scene_board(board, board_at({1050, 300}, 36, 200))},
                               soft());
  Detection det = detect_board(image, published_board());
  EXPECT_FALSE(det.ok);
  EXPECT_NE(det.reason.find("two boards"), std::string::npos) << det.reason;
}

TEST(Reject, BoardOfAnotherSizeIsRefused) {
  ImprovedBoard seven_by_five{7, 5, 40};
  cv::Mat image = render_scene({900, 700}, {improved_scene_board(seven_by_five, board_at({450, 350}, 40, 30))}, soft());
  Detection det = detect_board(image, published_board());
  EXPECT_FALSE(det.ok);
  EXPECT_FALSE(det.reason.empty());
  // The same image is found when the right size is asked for.
  Detection right = detect_board(image, parse_board_spec("improved:7x5:40"));
  EXPECT_TRUE(right.ok) << right.reason;
  EXPECT_EQ(right.corners.size(), 24u);
}

TEST(Reject, HiddenCornerIsRefusedNotMisnumbered) {
  ImprovedBoard board;
  SceneBoard sb = improved_scene_board(board, board_at({450, 350}, 45, 40));
  cv::Mat image = render_scene({900, 700}, {sb}, soft());
  // A grey blob over corner 9.
  cv::Point2d c9 = true_corners(sb)[9];
  cv::circle(image, cv::Point(c9), 14, cv::Scalar(128), cv::FILLED);
  Detection det = detect_board(image, published_board());
  EXPECT_FALSE(det.ok);
  EXPECT_TRUE(det.corners.empty());
  EXPECT_FALSE(det.reason.empty());
}

TEST(Reject, HiddenOriginIsRefused) {
  ImprovedBoard board;
  SceneBoard sb = improved_scene_board(board, board_at({450, 350}, 45, 140));
  cv::Mat image = render_scene({900, 700}, {sb}, soft());
  cv::Point2d o;
  sb.view->board_to_pixel(board.origin(), o);
  cv::circle(image, cv::Point(o), 12, cv::Scalar(220), cv::FILLED);
  Detection det = detect_board(image, published_board());
  EXPECT_FALSE(det.ok);
  EXPECT_FALSE(det.reason.empty());
}

TEST(Reject, EmptyImage) {
  Detection det = detect_board(cv::Mat(), published_board());
  EXPECT_FALSE(det.ok);
  EXPECT_EQ(det.reason, "empty image");
}

TEST(BadFiles, NotAnImageEmptyFileAndMissingFileNameTheFile) {
  auto dir = std::filesystem::temp_directory_path() / "goniocal_chessboard_badfiles";
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "text.png") << "this is not a PNG";
  std::ofstream(dir / "empty.png");
  for (const char* name : {"text.png", "empty.png", "missing.png"}) {
    try {
      load_grey_image(dir / name);
      ADD_FAILURE() << name << " was accepted";
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::bad_input);
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  }
  std::filesystem::remove_all(dir);
}

TEST(BoardSpec, ParsesAndRefuses) {
  EXPECT_EQ(parse_board_spec("improved").text(), "improved:6x5:40");
  EXPECT_EQ(parse_board_spec("improved:8x6:25").improved_board.corner_count(), 35);
  EXPECT_EQ(parse_board_spec("plain:9x6:20").plain_board.corner_count(), 54);
  for (const char* bad : {"", "plain", "improved:6x", "plain:9by6", "circles:4x4", "improved:2x2"}) {
    EXPECT_THROW(parse_board_spec(bad), Error) << bad;
  }
}

}  // namespace
}  // namespace goniocal::chessboard
