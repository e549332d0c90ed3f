// Real photos: OpenCV's 13 sample photos of a 9x6 board (Debian's opencv-doc, left01..left14.jpg;
// tools/setup installs it, and a missing package fails these tests). Every photo is found, each
// corner with OpenCV's id (up to OpenCV's choice of end) and numbered from the same printed
// corner in all of them; the calibration from all 13 agrees with OpenCV's calibrateCamera within
// OpenCV's sigma; with the board painted over, nothing is found.
//
// OpenCV's classic corners (findChessboardCorners + cornerSubPix) are not the truth here: on
// left02, left07 and left09 some lie 1-6 px off the grid the other 53 make (calibrateCamera on
// them leaves 0.41 px RMS and 1.2 px on left02; on goniocal's corners 0.16 px, every view under
// 0.25 px). So positions are checked against the calibrated camera, and OpenCV's calibration of
// its own corners is held to 3 of its sigmas (it comes out 1.7 sigma away in fx, 2.3 in p1).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numeric>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "chessboard/calibrate.h"
#include "chessboard/detect.h"

namespace goniocal::chessboard {
namespace {

namespace fs = std::filesystem;

const fs::path kPhotoDir = "/usr/share/doc/opencv-doc/examples/data";
const cv::Size kPattern(9, 6);

std::vector<fs::path> sample_photos() {
  std::vector<fs::path> out;
  for (int i = 1; i <= 14; ++i) {
    char name[16];
    std::snprintf(name, sizeof name, "left%02d.jpg", i);
    if (fs::exists(kPhotoDir / name)) out.push_back(kPhotoDir / name);
  }
  return out;
}

struct Photo {
  fs::path path;
  cv::Mat image;
  Detection det;
  std::vector<cv::Point2f> opencv;  // findChessboardCorners + cornerSubPix, OpenCV's order
};

const std::vector<Photo>& photos() {
  static const std::vector<Photo> all = [] {
    std::vector<Photo> out;
    for (const fs::path& p : sample_photos()) {
      Photo photo{p, load_grey_image(p), {}, {}};
      photo.det = detect_board(photo.image, parse_board_spec("plain:9x6"));
      if (cv::findChessboardCorners(photo.image, kPattern, photo.opencv)) {
        cv::cornerSubPix(photo.image, photo.opencv, {11, 11}, {-1, -1},
                         {cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 30, 0.01});
      }
      out.push_back(std::move(photo));
    }
    return out;
  }();
  return all;
}

TEST(Photos, TheThirteenSamplePhotosAreInstalled) {
  EXPECT_EQ(sample_photos().size(), 13u) << "OpenCV's sample photos are missing from " << kPhotoDir
                                         << ": install Debian's opencv-doc (tools/setup does)";
}

TEST(Photos, EveryPhotoIsFoundInThePrintedOrder) {
  ASSERT_EQ(photos().size(), 13u);
  for (const Photo& photo : photos()) {
    SCOPED_TRACE(photo.path.filename().string());
    ASSERT_TRUE(photo.det.ok) << photo.det.reason;
    ASSERT_EQ(photo.det.corners.size(), 54u);
    EXPECT_FALSE(photo.det.order_ambiguous);  // 10x7 squares: a half turn swaps the colours
    ASSERT_EQ(photo.opencv.size(), 54u) << "OpenCV found no board";
    // OpenCV numbers from either end of the board; ours is one of its two orders: every corner
    // is within a quarter square of OpenCV's corner of the same id.
    auto distance = [&](bool reversed) {
      double worst = 0;
      for (const DetectedCorner& c : photo.det.corners) {
        const cv::Point2f o = photo.opencv[static_cast<std::size_t>(reversed ? 53 - c.id : c.id)];
        worst = std::max(worst, cv::norm(c.position - cv::Point2d(o)));
      }
      return worst;
    };
    const double square = cv::norm(photo.opencv[1] - photo.opencv[0]);
    EXPECT_LT(std::min(distance(false), distance(true)), 0.25 * square);
    // The printed order, checked on the image: corner 1 follows corner 0 along a row and corner
    // 9 along a column with the image's handedness, and the square they span is the black one.
    auto at = [&](int id) { return photo.det.corners[static_cast<std::size_t>(id)].position; };
    const cv::Point2d ex = at(1) - at(0), ey = at(9) - at(0);
    EXPECT_GT(ex.x * ey.y - ex.y * ey.x, 0);
    auto grey_at = [&](cv::Point2d p) { return cv::mean(photo.image(cv::Rect(cv::Point(p) - cv::Point(2, 2), cv::Size(5, 5))))[0]; };
    const double black = grey_at((at(0) + at(1) + at(9) + at(10)) / 4), white = grey_at((at(1) + at(2) + at(10) + at(11)) / 4);
    EXPECT_LT(black + 50, white);
  }
}

struct OpenCvCalibration {
  double rms = 0;
  cv::Mat k, dist, std_intrinsics, per_view;
};

OpenCvCalibration opencv_calibration(const std::vector<std::vector<cv::Point2f>>& corners, cv::Size size) {
  std::vector<cv::Point3f> board;
  for (int id = 0; id < 54; ++id) board.emplace_back(static_cast<float>(25 * (id % 9)), static_cast<float>(25 * (id / 9)), 0.0f);
  const std::vector<std::vector<cv::Point3f>> object(corners.size(), board);
  OpenCvCalibration c;
  cv::Mat std_extrinsics;
  std::vector<cv::Mat> rvecs, tvecs;
  c.rms = cv::calibrateCamera(object, corners, size, c.k, c.dist, rvecs, tvecs, c.std_intrinsics, std_extrinsics, c.per_view);
  return c;
}

// |goniocal - OpenCV| per intrinsic, in OpenCV's sigmas.
std::vector<std::pair<std::string, double>> sigmas_apart(const calib::CalibrationResult& ours, const OpenCvCalibration& cv) {
  const auto& in = ours.intrinsics;
  // OpenCV's order: fx fy cx cy k1 k2 p1 p2 k3; goniocal's p1/p2 are OpenCV's p2/p1.
  const double values[][2] = {{in[model::ax], cv.k.at<double>(0, 0)}, {in[model::ay], cv.k.at<double>(1, 1)},
                              {in[model::u0], cv.k.at<double>(0, 2)}, {in[model::v0], cv.k.at<double>(1, 2)},
                              {in[model::k1], cv.dist.at<double>(0)}, {in[model::k2], cv.dist.at<double>(1)},
                              {in[model::p2], cv.dist.at<double>(2)}, {in[model::p1], cv.dist.at<double>(3)},
                              {in[model::k3], cv.dist.at<double>(4)}};
  const char* names[] = {"fx", "fy", "cx", "cy", "k1", "k2", "p1 (OpenCV's)", "p2 (OpenCV's)", "k3"};
  std::vector<std::pair<std::string, double>> out;
  for (int i = 0; i < 9; ++i) {
    out.emplace_back(std::string(names[i]) + ": goniocal " + std::to_string(values[i][0]) + ", OpenCV " +
                         std::to_string(values[i][1]) + " +- " + std::to_string(cv.std_intrinsics.at<double>(i)),
                     std::abs(values[i][0] - values[i][1]) / cv.std_intrinsics.at<double>(i));
  }
  return out;
}

TEST(Photos, CalibrationAgreesWithOpenCvWithinItsSigma) {
  ASSERT_EQ(photos().size(), 13u);
  const BoardSpec spec = parse_board_spec("plain:9x6:25");
  std::vector<CalibrationView> views;
  std::vector<std::vector<cv::Point2f>> ours, theirs;
  for (const Photo& photo : photos()) {
    ASSERT_TRUE(photo.det.ok) << photo.path << ": " << photo.det.reason;
    ASSERT_EQ(photo.opencv.size(), 54u);
    views.push_back({photo.path.filename().string(), photo.image.size(), photo.det.corners});
    ours.emplace_back();
    for (const DetectedCorner& c : photo.det.corners) ours.back().emplace_back(c.position);
    theirs.push_back(photo.opencv);
  }
  const ZhangCalibration cal = calibrate_zhang(views, spec);
  EXPECT_EQ(cal.views.size(), 13u);
  for (const ViewFit& v : cal.views) EXPECT_FALSE(v.outlier) << v.name;
  // goniocal's calibration against calibrateCamera on the same photos' corners: within 1 sigma.
  const OpenCvCalibration on_ours = opencv_calibration(ours, photos()[0].image.size());
  for (const auto& [what, apart] : sigmas_apart(cal.result, on_ours)) EXPECT_LT(apart, 1.0) << what;
  // Every corner lies on the calibrated camera's image of the board: no view leaves more than
  // 0.3 px RMS (OpenCV's own corners leave 1.2 px on left02).
  for (int v = 0; v < on_ours.per_view.rows; ++v) EXPECT_LT(on_ours.per_view.at<double>(v), 0.3) << views[static_cast<std::size_t>(v)].name;
  // OpenCV's whole pipeline on the same photos: its corners fit its own camera worse than ours
  // fit it, and its calibration is within 3 of its sigmas of goniocal's.
  const OpenCvCalibration on_theirs = opencv_calibration(theirs, photos()[0].image.size());
  EXPECT_LT(on_ours.rms, on_theirs.rms);
  for (const auto& [what, apart] : sigmas_apart(cal.result, on_theirs)) EXPECT_LT(apart, 3.0) << what;
}

TEST(Photos, NothingIsFoundOnTheirBackgrounds) {
  ASSERT_EQ(photos().size(), 13u);
  for (const Photo& photo : photos()) {
    SCOPED_TRACE(photo.path.filename().string());
    ASSERT_EQ(photo.opencv.size(), 54u);
    // The board painted over: the hull of its corners, grown by 1.5 squares, in a flat grey.
    std::vector<cv::Point2f> hull;
    cv::convexHull(photo.opencv, hull);
    const cv::Point2f centre = std::accumulate(hull.begin(), hull.end(), cv::Point2f()) / static_cast<float>(hull.size());
    const double square = cv::norm(photo.opencv[1] - photo.opencv[0]);
    std::vector<cv::Point> cover;
    for (const cv::Point2f& p : hull) {
      const cv::Point2f out = p - centre;
      cover.emplace_back(p + out * static_cast<float>(1.5 * square / std::max(1.0, cv::norm(out))));
    }
    cv::Mat image = photo.image.clone();
    cv::fillConvexPoly(image, cover, cv::Scalar(128));
    for (const char* spec : {"plain:9x6", "improved"}) {
      const Detection det = detect_board(image, parse_board_spec(spec));
      EXPECT_FALSE(det.ok) << spec;
      EXPECT_FALSE(det.reason.empty()) << spec;
    }
  }
}

}  // namespace
}  // namespace goniocal::chessboard
