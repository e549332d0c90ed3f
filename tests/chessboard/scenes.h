// Rendered test scenes shared by the chessboard tests: the published board under a homography.
#pragma once

#include <memory>
#include <vector>

#include "chessboard/detect.h"
#include "chessboard/render.h"

namespace goniocal::chessboard::testing {

struct Scene {
  cv::Mat image;
  std::vector<cv::Point2d> corners;  // ground truth, index = id
  cv::Point2d origin;
};

inline SceneBoard improved_scene_board(const ImprovedBoard& board, const cv::Matx33d& h) {
  return {printed_shape(board), std::make_shared<HomographyView>(h), true};
}

// The board centred in a `size` image, `scale` pixels per square, turned and tilted.
inline Scene render_improved(const ImprovedBoard& board, cv::Size size, double scale, double roll_deg,
                             double tilt_deg = 0, double tilt_axis_deg = 0, RenderStyle style = {},
                             cv::Point2d centre_offset = {0, 0}) {
  cv::Point2d centre((size.width - 1) / 2.0 + centre_offset.x, (size.height - 1) / 2.0 + centre_offset.y);
  cv::Matx33d h = make_board_homography(board.extent(), centre, scale, roll_deg, tilt_deg, tilt_axis_deg);
  SceneBoard sb = improved_scene_board(board, h);
  Scene scene;
  scene.image = render_scene(size, {sb}, style);
  scene.corners = true_corners(sb);
  sb.view->board_to_pixel(board.origin(), scene.origin);
  return scene;
}

}  // namespace goniocal::chessboard::testing
