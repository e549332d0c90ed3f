// Detection and sorting of the improved chessboard (and of plain chessboards) in one image.
//
// Pipeline (improved board), each step in its own file:
//   bars.cpp          binarise, contours, the four bars by aspect ratio / fill / area, and the
//                     frame they make (4 bar ends meeting pairwise) -> the fenced region
//   corner_response.cpp  quadrant grey sums in a (2s+1) window from one integral image, both
//                     axis-aligned and 45-degree-rotated quadrants (so every in-plane angle
//                     scores), point-symmetry (cross-entropy) filter, non-maximum suppression
//   detect.cpp        the four orientation hypotheses of the frame predict every corner and the
//                     origin mark; the one whose predictions all meet candidates with the right
//                     colours wins; corners are refined, checked and numbered
//   refine.cpp        sub-pixel refinement: the published Förstner operator, and an edge-model
//                     fit (blurred X-junction, 7 parameters) with a per-corner uncertainty
// Plain boards: plain_detect.cpp (the same candidates and refinement, no bars or origin).
// ChArUco boards: charuco.cpp (OpenCV aruco markers -> interpolateCornersCharuco -> the chosen
// refinement, edge model or Förstner, with the markers' pixels left out of its window). Partly
// hidden ChArUco boards are `ok` with `partial` set and absolute ids.
// Entry point for callers (CLI, the run loop): detect_board(image, parse_board_spec(text)).
// Pixel centres are at integer coordinates.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "chessboard/pattern.h"

namespace goniocal::chessboard {

enum class Refinement { forstner, edge_model };

// Which board to look for: "improved[:COLSxROWS[:SQUARE_MM]]" (squares, default 6x5:40),
// "plain:COLSxROWS[:SQUARE_MM]" (inner corners) or
// "charuco:COLSxROWS:SQUARE_MM:MARKER_MM[:DICT]" (squares; DICT e.g. DICT_4X4_50, the default).
struct BoardSpec {
  bool improved = true;
  bool charuco = false;  // then improved is false
  ImprovedBoard improved_board;
  PlainBoard plain_board;
  CharucoBoard charuco_board;
  std::string text() const;
  int corner_count() const {
    return improved ? improved_board.corner_count() : charuco ? charuco_board.corner_count() : plain_board.corner_count();
  }
  double square_mm() const {
    return improved ? improved_board.square_mm : charuco ? charuco_board.square_mm : plain_board.square_mm;
  }
  cv::Point2d corner(int id) const {
    return improved ? improved_board.corner(id) : charuco ? charuco_board.corner(id) : plain_board.corner(id);
  }
};
// Throws Error(usage) naming the text.
BoardSpec parse_board_spec(const std::string& text);

struct DetectorOptions {
  Refinement refinement = Refinement::edge_model;
  double preselect_mu = 0.2;  // pre-selection threshold, fraction of the strongest response
};

struct DetectedCorner {
  int id = -1;
  cv::Point2d position;
  double sigma = 0;  // 1-sigma uncertainty per coordinate, pixels (0 when not estimated)
};

struct DetectedBar {
  std::string name;  // top, bottom, left, right (board frame)
  cv::RotatedRect rect;
};

// ChArUco boards may be partly hidden: `ok` with the corners that were seen (at least 4, each
// with its absolute id), `partial` when some are missing.
struct Detection {
  bool ok = false;
  bool partial = false;
  std::string reason;  // why not, when !ok ("" when ok)
  std::vector<DetectedCorner> corners;  // sorted by id when ok
  std::optional<DetectedCorner> origin;
  std::vector<DetectedBar> bars;
  // Set for plain boards whose numbering is ambiguous under rotation (square or symmetric
  // boards): the ids are one of several equally valid orders.
  bool order_ambiguous = false;
  std::string note;
  // ChArUco: the sub-pixel method applied to OpenCV's corners ("edge-model", "forstner") and on
  // how many of them it succeeded (the others keep OpenCV's cornerSubPix positions).
  std::string refinement;
  int refined_corners = 0;
  int candidates = 0;  // corner candidates that survived the filters (diagnostics)
};

Detection detect_board(const cv::Mat& image, const BoardSpec& board,
                       const DetectorOptions& options = {});

// Reads an image as single-channel 8- or 16-bit grey. Throws Error(bad_input) naming the file
// when it is missing, not an image, or empty.
cv::Mat load_grey_image(const std::filesystem::path& path);

}  // namespace goniocal::chessboard
