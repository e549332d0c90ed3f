// ChArUco boards: the printable layout is OpenCV's (ids, positions, marker bits) in SVG and PDF,
// goniocal's refinement improves on OpenCV's corners, detection numbers corners absolutely under
// rotation and tilt, a partly covered board still gives true ids after either refinement, two
// boards and bad specs are refused with the field named, and partial views calibrate.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "chessboard/calibrate.h"
#include "io/error.h"
#include "scenes.h"

namespace goniocal::chessboard {
namespace {

CharucoBoard test_board() { return parse_charuco_board("5x7:40:30:DICT_4X4_50", "--board"); }

struct CharucoScene {
  cv::Mat image;
  std::vector<cv::Point2d> corners;  // truth, index = id
};

CharucoScene render_charuco(const CharucoBoard& board, cv::Size size, double scale, double roll_deg, double tilt_deg,
                            double tilt_axis_deg, cv::Point2d offset = {0, 0}) {
  const cv::Rect2d extent(0, 0, board.cols, board.rows);
  const cv::Point2d centre((size.width - 1) / 2.0 + offset.x, (size.height - 1) / 2.0 + offset.y);
  SceneBoard sb{printed_shape(board),
                std::make_shared<HomographyView>(make_board_homography(extent, centre, scale, roll_deg, tilt_deg, tilt_axis_deg)),
                true};
  RenderStyle style;
  style.blur_sigma = 0.8, style.noise_sigma = 1.5, style.supersampling = 4;
  return {render_scene(size, {sb}, style), true_corners(sb)};
}

TEST(Charuco, PatternIsOpenCvsLayout) {
  const CharucoBoard board = test_board();
  const auto j = nlohmann::json::parse(charuco_json(board, parse_page_size("A4")));
  EXPECT_EQ(j["kind"], "charuco");
  ASSERT_EQ(j["corners"].size(), 24u);
  const cv::Ptr<cv::aruco::CharucoBoard> cvb = cv::aruco::CharucoBoard::create(
      5, 7, 40.f, 30.f, cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50));
  const double ox = j["board_origin_mm"][0], oy = j["board_origin_mm"][1];
  for (std::size_t id = 0; id < 24; ++id) {
    EXPECT_EQ(j["corners"][id]["id"], id);
    EXPECT_NEAR(j["corners"][id]["x_mm"].get<double>() - ox, cvb->chessboardCorners[id].x, 1e-4);
    EXPECT_NEAR(j["corners"][id]["y_mm"].get<double>() - oy, cvb->chessboardCorners[id].y, 1e-4);
    EXPECT_NEAR(board.corner(static_cast<int>(id)).x * 40, cvb->chessboardCorners[id].x, 1e-4);
  }
  EXPECT_EQ(j["markers"].size(), 17u);
  const std::string svg = charuco_svg(board, parse_page_size("A4"));
  EXPECT_NE(svg.find("width=\"210mm\" height=\"297mm\""), std::string::npos);
  // The renderer's colour function is OpenCV's own drawing of the board, cell for cell.
  cv::Mat drawn;
  cvb->draw({600, 840}, drawn, 0, 1);  // 120 px squares: margins and marker cells are 15 px
  const PrintedShape shape = printed_shape(board);
  int differ = 0, black_pixels = 0;
  for (int y = 0; y < 840; ++y)
    for (int x = 0; x < 600; ++x) {
      const bool black = shape.is_black(shape.board, {(x + 0.5) / 120.0, (y + 0.5) / 120.0});
      differ += black != (drawn.at<uchar>(y, x) < 128);
      black_pixels += black;
    }
  EXPECT_EQ(differ, 0);
  EXPECT_GT(black_pixels, 600 * 840 / 3);
}

TEST(Charuco, PdfIsTheSvgsDrawingOnItsPage) {
  const CharucoBoard board = test_board();
  // 200 x 280 mm of board: an A4 page turned to portrait (595.2756 x 841.8898 pt).
  const std::string pdf = charuco_pdf(board, parse_page_size("A4"));
  EXPECT_EQ(pdf.rfind("%PDF-1.4", 0), 0u);
  EXPECT_NE(pdf.find("/MediaBox [0 0 595.2756 841.8898]"), std::string::npos);
  EXPECT_NE(pdf.find("%%EOF"), std::string::npos);
  const std::size_t xref = pdf.find("\nxref\n");
  ASSERT_NE(xref, std::string::npos);
  EXPECT_NE(pdf.find("startxref\n" + std::to_string(xref + 1)), std::string::npos);
  // Every black polygon of the SVG is one filled path of the PDF.
  const std::string svg = charuco_svg(board, parse_page_size("A4"));
  const auto count = [](const std::string& text, const std::string& what) {
    std::size_t n = 0;
    for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
    return n;
  };
  const std::size_t polygons = count(svg, "<polygon ");
  EXPECT_GT(polygons, 17u + 17u);  // 18 black squares and the markers' cells
  EXPECT_EQ(count(pdf, "h f\n"), polygons);
  // A page that is too small is refused with both sizes.
  try {
    charuco_pdf(board, parse_page_size("150x150"));
    ADD_FAILURE() << "a 200 x 280 mm board fitted a 150 mm page";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::bad_input);
    EXPECT_NE(std::string(e.what()).find("ChArUco board needs 210.0 x 290.0 mm"), std::string::npos) << e.what();
  }
}

// RMS distance to the truth of the corners' own ids.
double rms_error(const std::vector<DetectedCorner>& corners, const std::vector<cv::Point2d>& truth) {
  double sum = 0;
  for (const DetectedCorner& c : corners) {
    const double d = cv::norm(c.position - truth[static_cast<std::size_t>(c.id)]);
    sum += d * d;
  }
  return std::sqrt(sum / static_cast<double>(corners.size()));
}

TEST(Charuco, RefinementBeatsOpenCvsCorners) {
  const CharucoBoard board = test_board();
  const cv::Rect2d extent(0, 0, board.cols, board.rows);
  SceneBoard sb{printed_shape(board),
                std::make_shared<HomographyView>(make_board_homography(extent, {449.5, 449.5}, 110, 20, 30, 60)), true};
  RenderStyle style;
  style.blur_sigma = 2.0, style.noise_sigma = 6, style.supersampling = 4, style.seed = 17;
  const cv::Mat image = render_scene({900, 900}, {sb}, style);
  const std::vector<cv::Point2d> truth = true_corners(sb);
  // OpenCV's own corners (its cornerSubPix), in goniocal's pixel convention.
  const cv::Ptr<cv::aruco::CharucoBoard> cvb = cv::aruco::CharucoBoard::create(
      5, 7, 40.f, 30.f, cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50));
  std::vector<std::vector<cv::Point2f>> markers, rejected;
  std::vector<int> marker_ids, ids;
  std::vector<cv::Point2f> opencv_corners;
  cv::aruco::detectMarkers(image, cvb->dictionary, markers, marker_ids, cv::aruco::DetectorParameters::create(), rejected);
  cv::aruco::interpolateCornersCharuco(markers, marker_ids, image, cvb, opencv_corners, ids);
  ASSERT_EQ(ids.size(), 24u);
  std::vector<DetectedCorner> unrefined;
  for (std::size_t k = 0; k < ids.size(); ++k)
    unrefined.push_back({ids[k], cv::Point2d(opencv_corners[k]) - cv::Point2d(0.5, 0.5), 0});
  const double opencv_rms = rms_error(unrefined, truth);

  const BoardSpec spec = parse_board_spec("charuco:5x7:40:30");
  DetectorOptions options;  // the default: edge model
  const Detection edge = detect_board(image, spec, options);
  ASSERT_TRUE(edge.ok) << edge.reason;
  ASSERT_EQ(edge.corners.size(), 24u);
  EXPECT_EQ(edge.refinement, "edge-model");
  EXPECT_EQ(edge.refined_corners, 24);
  const double edge_rms = rms_error(edge.corners, truth);
  EXPECT_LT(edge_rms, 0.6 * opencv_rms) << "edge model " << edge_rms << " px, OpenCV " << opencv_rms << " px";
  for (const DetectedCorner& c : edge.corners) EXPECT_GT(c.sigma, 0) << "id " << c.id;

  options.refinement = Refinement::forstner;
  const Detection forstner = detect_board(image, spec, options);
  ASSERT_TRUE(forstner.ok) << forstner.reason;
  EXPECT_EQ(forstner.refinement, "forstner");
  EXPECT_EQ(forstner.refined_corners, 24);
  // Förstner's own window, not OpenCV's positions: the corners moved, and stay sub-pixel.
  double moved = 0;
  for (std::size_t k = 0; k < forstner.corners.size(); ++k)
    moved = std::max(moved, cv::norm(forstner.corners[k].position - edge.corners[k].position));
  EXPECT_GT(moved, 1e-3);
  EXPECT_LT(rms_error(forstner.corners, truth), 0.2);
}

TEST(Charuco, DetectsAbsoluteIdsUnderRotationAndTilt) {
  const CharucoBoard board = test_board();
  BoardSpec spec = parse_board_spec("charuco:5x7:40:30");
  for (double roll : {0.0, 100.0, 225.0}) {
    CharucoScene scene = render_charuco(board, {900, 800}, 90, roll, 35, roll / 2 + 20);
    Detection det = detect_board(scene.image, spec);
    ASSERT_TRUE(det.ok) << roll << ": " << det.reason;
    EXPECT_FALSE(det.partial) << det.note;
    ASSERT_EQ(det.corners.size(), 24u);
    for (const DetectedCorner& c : det.corners)
      EXPECT_LT(cv::norm(c.position - scene.corners[static_cast<std::size_t>(c.id)]), 0.1) << roll << " id " << c.id;
  }
}

TEST(Charuco, PartlyCoveredBoardKeepsTrueIds) {
  const CharucoBoard board = test_board();
  BoardSpec spec = parse_board_spec("charuco:5x7:40:30");
  CharucoScene scene = render_charuco(board, {900, 800}, 90, 30, 20, 70);
  // Cover the left half of the image.
  cv::rectangle(scene.image, cv::Rect(0, 0, 450, 800), cv::Scalar(120), cv::FILLED);
  // Both refinements keep the absolute ids: every corner lands on the true corner of its own id.
  for (Refinement refinement : {Refinement::edge_model, Refinement::forstner}) {
    DetectorOptions options;
    options.refinement = refinement;
    Detection det = detect_board(scene.image, spec, options);
    ASSERT_TRUE(det.ok) << det.reason;
    EXPECT_TRUE(det.partial);
    EXPECT_GE(det.corners.size(), 6u);
    EXPECT_LT(det.corners.size(), 24u);
    EXPECT_EQ(det.refined_corners, static_cast<int>(det.corners.size())) << det.refinement;
    EXPECT_NE(det.note.find("ids are absolute"), std::string::npos) << det.note;
    for (const DetectedCorner& c : det.corners) {
      EXPECT_GT(c.position.x, 450);
      EXPECT_LT(cv::norm(c.position - scene.corners[static_cast<std::size_t>(c.id)]), 0.15)
          << det.refinement << " id " << c.id;
    }
  }
}

TEST(Charuco, TwoBoardsAndBadSpecsAreRefused) {
  const CharucoBoard board = test_board();
  const cv::Rect2d extent(0, 0, board.cols, board.rows);
  std::vector<SceneBoard> boards;
  for (double x : {230.0, 670.0})
    boards.push_back({printed_shape(board),
                      std::make_shared<HomographyView>(make_board_homography(extent, {x, 400}, 55, 10, 0, 0)), true});
  RenderStyle style;
  style.blur_sigma = 0.8, style.supersampling = 4;
  Detection det = detect_board(render_scene({900, 800}, boards, style), parse_board_spec("charuco:5x7:40:30"));
  EXPECT_FALSE(det.ok);
  EXPECT_NE(det.reason.find("two boards"), std::string::npos) << det.reason;
  Detection none = detect_board(cv::Mat(600, 800, CV_8UC1, cv::Scalar(128)), parse_board_spec("charuco:5x7:40:30"));
  EXPECT_FALSE(none.ok);
  EXPECT_NE(none.reason.find("no board"), std::string::npos) << none.reason;
  for (const char* bad : {"charuco", "charuco:5x7", "charuco:5x7:40", "charuco:5x7:40:45", "charuco:5x7:40:30:DICT_9X9",
                          "charuco:2x7:40:30", "charuco:20x20:40:30:DICT_4X4_50"}) {
    try {
      parse_board_spec(bad);
      ADD_FAILURE() << bad << " accepted";
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::usage) << bad;
      EXPECT_NE(std::string(e.what()).find("--board"), std::string::npos) << e.what();
    }
  }
  EXPECT_EQ(parse_board_spec("charuco:5x7:40:30:5x5_100").text(), "charuco:5x7:40:30:DICT_5X5_100");
  // The message names the option, the field and the value that is wrong.
  const auto message = [](const std::string& text, const std::string& option) {
    try {
      parse_charuco_board(text, option);
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::usage) << text;
      return std::string(e.what());
    }
    ADD_FAILURE() << text << " accepted";
    return std::string();
  };
  std::string why = message("5x7:40:40", "--charuco");
  EXPECT_NE(why.find("--charuco"), std::string::npos) << why;
  EXPECT_NE(why.find("the marker (40 mm) must be positive and smaller than the square (40 mm)"), std::string::npos) << why;
  why = message("5x7:40:30:DICT_9X9_50", "--board");
  EXPECT_NE(why.find("unknown dictionary 'DICT_9X9_50'"), std::string::npos) << why;
  why = message("20x20:40:30:DICT_4X4_50", "--board");
  EXPECT_NE(why.find("need 200 markers; DICT_4X4_50 has 50"), std::string::npos) << why;
}

TEST(Charuco, PartialViewsCalibrate) {
  const CharucoBoard board = test_board();
  BoardSpec spec = parse_board_spec("charuco:5x7:40:30");
  PinholeCamera cam;
  cam.fx = cam.fy = 900, cam.cx = 399.5, cam.cy = 299.5, cam.k1 = -0.08;
  RenderStyle style;
  style.blur_sigma = 0.8, style.noise_sigma = 1, style.supersampling = 4;
  // rvec, then where the board's centre goes (mm, camera frame): some views see part of it.
  const double poses[][6] = {{0.2, -0.1, 0.1, 0, 0, 750},      {-0.3, 0.2, 1.2, 170, 0, 750},
                             {0.1, 0.4, 2.5, 0, 120, 800},     {0.45, 0.0, -0.4, -160, -40, 700},
                             {-0.2, -0.45, 3.0, 40, -110, 760}, {0.3, 0.3, -2.0, 0, 0, 820}};
  std::vector<CalibrationView> views;
  std::size_t partial = 0;
  for (const auto& p : poses) {
    cv::Matx33d r;
    cv::Rodrigues(cv::Vec3d(p[0], p[1], p[2]), r);
    const cv::Vec3d t = cv::Vec3d(p[3], p[4], p[5]) - r * cv::Vec3d(100, 140, 0);
    auto view = std::make_shared<CameraView>(cam, cv::Vec3d(p[0], p[1], p[2]), t, 40.0);
    cv::Mat image = render_scene({800, 600}, {SceneBoard{printed_shape(board), view, true}}, style);
    Detection det = detect_board(image, spec);
    ASSERT_TRUE(det.ok) << det.reason;
    partial += det.partial;
    views.push_back({"view" + std::to_string(views.size()), image.size(), det.corners});
  }
  EXPECT_GT(partial, 0u);  // some views see only part of the board
  ZhangCalibration cal = calibrate_zhang(views, spec);
  EXPECT_NEAR(cal.result.intrinsics[model::ax], 900, 5);
  EXPECT_NEAR(cal.result.intrinsics[model::k1], -0.08, 0.02);
  EXPECT_LT(cal.result.rms_u_px, 0.1);
}

}  // namespace
}  // namespace goniocal::chessboard
