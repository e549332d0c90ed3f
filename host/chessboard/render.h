// An exact renderer of printed boards, for tests and benchmarks: every pixel's value is the
// area-average of the scene over the pixel's square (adaptive supersampling where an edge
// crosses the pixel, a single exact sample elsewhere), then optional blur, vignetting and noise.
// Pixel centres are at integer coordinates: pixel (i, j) covers [i-0.5, i+0.5] x [j-0.5, j+0.5].
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <random>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "chessboard/pattern.h"
#include "model/camera_model.h"
#include "model/opencv_model.h"

namespace goniocal::chessboard {

// How board points (board units) land in the image.
class BoardView {
 public:
  virtual ~BoardView() = default;
  // False when the point does not reach the image (behind the camera).
  virtual bool board_to_pixel(cv::Point2d board, cv::Point2d& pixel) const = 0;
  virtual bool pixel_to_board(cv::Point2d pixel, cv::Point2d& board) const = 0;
};

// A plane-to-image homography (board units to pixels).
class HomographyView : public BoardView {
 public:
  explicit HomographyView(const cv::Matx33d& board_to_pixel);
  bool board_to_pixel(cv::Point2d board, cv::Point2d& pixel) const override;
  bool pixel_to_board(cv::Point2d pixel, cv::Point2d& board) const override;
  const cv::Matx33d& matrix() const { return h_; }

 private:
  cv::Matx33d h_, h_inv_;
};

// A pinhole camera with OpenCV's radial-tangential distortion (k1, k2, p1, p2, k3, in OpenCV's
// meaning: model/opencv_model.h) looking at the board, whose points are (u, v, 0) * square_mm in
// the board's frame.
struct PinholeCamera {
  double fx = 1000, fy = 1000, cx = 0, cy = 0;
  double k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0;
  cv::Matx33d camera_matrix() const { return {fx, 0, cx, 0, fy, cy, 0, 0, 1}; }
  std::vector<double> distortion() const { return {k1, k2, p1, p2, k3}; }
  model::opencv::Params params() const { return {fx, fy, cx, cy, k1, k2, p1, p2, k3}; }
};

class CameraView : public BoardView {
 public:
  // rvec/tvec: board frame (mm) to camera frame, OpenCV's convention.
  CameraView(const PinholeCamera& camera, cv::Vec3d rvec, cv::Vec3d tvec, double square_mm);
  bool board_to_pixel(cv::Point2d board, cv::Point2d& pixel) const override;
  bool pixel_to_board(cv::Point2d pixel, cv::Point2d& board) const override;

 private:
  model::opencv::Params params_;
  cv::Matx33d rotation_;
  cv::Vec3d translation_;
  double square_mm_;
};

// A camera of goniocal's own model (model/camera_model.h, b1 and b2 included) looking at the
// board: the ground truth for calibrations on that model.
class ModelCameraView : public BoardView {
 public:
  // rvec/tvec: board frame (mm) to camera frame, OpenCV's convention.
  ModelCameraView(const model::Intrinsics& intrinsics, cv::Vec3d rvec, cv::Vec3d tvec, double square_mm);
  bool board_to_pixel(cv::Point2d board, cv::Point2d& pixel) const override;
  bool pixel_to_board(cv::Point2d pixel, cv::Point2d& board) const override;

 private:
  model::Intrinsics intrinsics_;
  cv::Matx33d rotation_;
  cv::Vec3d translation_;
  double square_mm_;
};

// Builds the homography that shows the board's `extent` centred at `centre`, `scale` pixels per
// board unit, turned by `roll_deg` in the image plane and tilted by `tilt_deg` about an axis
// at `tilt_axis_deg` (a camera of focal length `focal_px` looking at the tilted plane).
cv::Matx33d make_board_homography(cv::Rect2d extent, cv::Point2d centre, double scale,
                                  double roll_deg, double tilt_deg, double tilt_axis_deg,
                                  double focal_px = 2000.0);

struct RenderStyle {
  double black = 30.0;  // grey levels of the ink and the paper
  double white = 220.0;
  double background = 110.0;  // the scene outside the paper
  double blur_sigma = 0.0;  // Gaussian blur of the optics, pixels
  double noise_sigma = 0.0;  // additive Gaussian noise, grey levels
  double vignetting = 0.0;  // fractional loss of light at the image corners (0.3 = 30 %)
  int supersampling = 8;  // N x N samples in a pixel an edge crosses
  std::uint64_t seed = 1;
};

// One printed board in the scene. Boards are painted in order (later ones on top).
struct SceneBoard {
  PrintedShape shape;
  std::shared_ptr<const BoardView> view;
  bool paper = true;  // false: only the ink is painted (e.g. a texture on the background)
};

// Renders the scene as an 8-bit grey image (values rounded and clamped).
cv::Mat render_scene(cv::Size size, const std::vector<SceneBoard>& boards, const RenderStyle& style);
// The same before quantisation, CV_64F.
cv::Mat render_scene_exact(cv::Size size, const std::vector<SceneBoard>& boards,
                           const RenderStyle& style);

// A random calibration view through `intrinsics` (calibration_bench and the calibration tests):
// the board's centre 1.25 m +- 60 mm ahead and within 50 mm of the optical axis in x and y,
// tilted 14-36 degrees about a random axis, any roll. Draws 7 uniform numbers from rng.
std::shared_ptr<ModelCameraView> random_calibration_view(const model::Intrinsics& intrinsics, const ImprovedBoard& board,
                                                         std::mt19937& rng);

// Ground truth: the image positions of the shape's corners (index = id) and of its origin.
std::vector<cv::Point2d> true_corners(const SceneBoard& board);

struct BoardSpec;  // detect.h
// The printed shape of any board `goniocal chessboard --board` names; it owns its board.
PrintedShape printed_shape(const BoardSpec& spec);

// A photo of a board through a camera of goniocal's model (`goniocal chessboard render`): the
// paper's centre `distance_mm` ahead of the camera, moved by `offset_mm` across the optical axis,
// the board turned by rotation_xyz_deg(`rotation_deg`) from facing the camera squarely (its x
// along the image's x, its y along the image's y), as the emulator's board scene places it.
struct BoardPose {
  double distance_mm = 0;  // 0: where the paper spans 70 % of the image's shorter side
  Eigen::Vector3d rotation_deg = Eigen::Vector3d::Zero();
  cv::Point2d offset_mm;
};
struct BoardPhoto {
  cv::Mat image;                       // CV_8U
  std::vector<cv::Point2d> corners;    // image positions, index = id (NaN behind the camera)
  std::optional<cv::Point2d> origin;   // the origin mark's centre, for boards that have one
  double distance_mm = 0;              // the pose's distance, as used
};
BoardPhoto render_board_photo(const BoardSpec& spec, const model::Intrinsics& intrinsics, cv::Size size,
                              const BoardPose& pose, const RenderStyle& style);

}  // namespace goniocal::chessboard
