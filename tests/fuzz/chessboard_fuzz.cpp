// libFuzzer target: the chessboard detector (host/chessboard/detect*.cpp) on small random
// images, improved and plain boards, both refinements.
//
// Input: width (byte 0 % 96 + 8), height (byte 1 % 96 + 8), byte 2 selects the board (bit 0:
// plain 4x3 instead of improved 3x3) and refinement (bit 1: Foerstner); pixels follow
// (repeated when short), nearest-neighbour upscaled by 1 + byte 3 % 4 so that structures larger
// than a pixel appear, less where that would pass 40,000 pixels. A detection must be
// consistent: ok with every corner numbered once and inside the image, or not ok with a reason.
#include <cmath>
#include <cstdint>
#include <set>

#include <opencv2/imgproc.hpp>

#include "chessboard/detect.h"
#include "fuzz_support.h"

using namespace goniocal;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 6) return 0;
  const int width = data[0] % 96 + 8, height = data[1] % 96 + 8;
  const bool plain = data[2] & 1u;
  chessboard::DetectorOptions options;
  options.refinement = data[2] & 2u ? chessboard::Refinement::forstner : chessboard::Refinement::edge_model;
  // At most 40,000 pixels (200 x 200): time per input grows with the pixel count (68 ms for the
  // fifth of a 600 s run's corpus at or above 20,000 px, 10 ms below), and the detector's
  // branches, pyramid levels included, are all reached at this size, so the cap buys executions.
  int scale = 1 + data[3] % 4;
  while (scale > 1 && width * scale * height * scale > 40000) --scale;
  const uint8_t* pixels = data + 4;
  const size_t n = size - 4;
  cv::Mat small(height, width, CV_8UC1);
  for (int i = 0; i < width * height; ++i) small.data[i] = pixels[size_t(i) % n];
  cv::Mat image;
  cv::resize(small, image, cv::Size(), scale, scale, cv::INTER_NEAREST);
  static const chessboard::BoardSpec improved = chessboard::parse_board_spec("improved:3x3:40");
  static const chessboard::BoardSpec plain4x3 = chessboard::parse_board_spec("plain:4x3:40");
  const chessboard::BoardSpec& board = plain ? plain4x3 : improved;
  chessboard::Detection d;
  if (!fuzz::accepts([&] { d = chessboard::detect_board(image, board, options); })) return 0;
  if (!d.ok) {
    if (d.reason.empty()) fuzz::fail("a failed detection without a reason");
    return 0;
  }
  if (static_cast<int>(d.corners.size()) != board.corner_count()) fuzz::fail("ok with the wrong number of corners");
  std::set<int> ids;
  for (const auto& c : d.corners) {
    if (!ids.insert(c.id).second || c.id < 0 || c.id >= board.corner_count()) fuzz::fail("corner ids not unique");
    if (!std::isfinite(c.position.x) || !std::isfinite(c.position.y) || c.position.x < -0.5 ||
        c.position.y < -0.5 || c.position.x > image.cols - 0.5 || c.position.y > image.rows - 0.5)
      fuzz::fail("corner outside the image");
  }
  return 0;
}
