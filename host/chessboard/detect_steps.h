// The detector's steps (internal to goniocal_chessboard; tests use them one by one).
#pragma once

#include <array>
#include <vector>

#include <cmath>
#include <opencv2/core.hpp>

namespace goniocal::chessboard {

struct Detection;
struct DetectorOptions;
struct PlainBoard;
struct CharucoBoard;

// --- shared helpers -------------------------------------------------------------------------
inline cv::Point2d apply_homography(const cv::Matx33d& h, cv::Point2d p) {
  cv::Vec3d q = h * cv::Vec3d(p.x, p.y, 1.0);
  return {q[0] / q[2], q[1] / q[2]};
}

// Mean grey level of the (2r+1)^2 patch around p; NaN when it leaves the image.
inline double patch_mean(const cv::Mat& grey, cv::Point2d p, int r) {
  int x = static_cast<int>(std::lround(p.x)), y = static_cast<int>(std::lround(p.y));
  if (x - r < 0 || y - r < 0 || x + r >= grey.cols || y + r >= grey.rows) return NAN;
  return cv::mean(grey(cv::Rect(x - r, y - r, 2 * r + 1, 2 * r + 1)))[0];
}

// --- plain_detect.cpp -----------------------------------------------------------------------
Detection detect_plain(const cv::Mat& grey, const PlainBoard& board, const DetectorOptions& options);

// --- charuco.cpp ----------------------------------------------------------------------------
Detection detect_charuco(const cv::Mat& grey, const cv::Mat& grey8, const CharucoBoard& board,
                         const DetectorOptions& options);

// --- bars.cpp -------------------------------------------------------------------------------
struct BarCandidate {
  cv::RotatedRect rect;
  cv::Point2d centre, axis;  // axis: unit vector along the bar's length
  double length = 0, thickness = 0;
  cv::Point2d end(int sign) const { return centre + axis * (sign * length / 2); }
};

// Four bars that close a frame, in cyclic order; corner k is where the centre lines of bars k
// and k+1 meet. The order turns the same way as the board's top, right, bottom, left.
struct BarFrame {
  std::array<BarCandidate, 4> bars;
  std::array<cv::Point2d, 4> corners;
};

// `cut_by_border` (optional) counts bar-shaped blobs dropped because they touch the border.
std::vector<BarCandidate> find_bar_candidates(const cv::Mat& grey8, int* cut_by_border = nullptr);
// Every frame the candidates close; frames that share a bar are resolved to the tighter one.
std::vector<BarFrame> find_bar_frames(const std::vector<BarCandidate>& bars);

// --- corner_response.cpp --------------------------------------------------------------------
struct CornerCandidate {
  cv::Point2d position;  // pixel
  double score = 0;      // response after the symmetry penalty, grey levels
  bool diagonal = false;  // the 45-degree-rotated quadrant test scored higher
};

struct ResponseWindow {
  int gap = 1;   // quadrant boxes start this far from the centre (ignores the blurred core)
  int side = 5;  // s: side of each quadrant box
};

// Quadrant test at every pixel of `roi` (a CV_64F integral image of the grey image is built
// inside), symmetric-quadrant filter, non-maximum suppression over (2s+1)^2, threshold at
// `mu` times the strongest response. Sorted by score, strongest first.
std::vector<CornerCandidate> find_corner_candidates(const cv::Mat& grey, cv::Rect roi,
                                                    ResponseWindow window, double mu);

// The same in two steps, for thresholding one region's response at several `mu`: the response
// map (integral image, scores, the dilated scores, the strongest), then the candidates above
// mu x the strongest. select_corner_candidates(grey, corner_response_map(grey, roi, w), mu) is
// find_corner_candidates(grey, roi, w, mu).
struct CornerResponseMap {
  cv::Rect roi;  // clipped to where every box fits; empty: no candidates
  int reach = 0;
  ResponseWindow window;
  cv::Mat sum, score, diagonal, dilated;
  double max_score = 0;
};
CornerResponseMap corner_response_map(const cv::Mat& grey, cv::Rect roi, ResponseWindow window);
std::vector<CornerCandidate> select_corner_candidates(const cv::Mat& grey, const CornerResponseMap& map, double mu);

// The published cross-entropy of the two pairs of opposite quadrants (D13 + D24), divided by
// the same measure between the window and its copy turned by 90 degrees: ~0 at an X-junction
// (point-symmetric, colours swap under a quarter turn), ~1 or more at edges and texture.
double symmetric_cross_entropy_ratio(const cv::Mat& grey, cv::Point centre, int half_width);

// --- refine.cpp -----------------------------------------------------------------------------
struct RefinedCorner {
  bool ok = false;
  cv::Point2d position;
  double sigma = 0;  // 1-sigma per coordinate from the fit's covariance (0 for Förstner)
  double contrast = 0;  // fitted amplitude (grey levels; signed)
  double blur = 0;  // fitted edge blur sigma, pixels
};

// Förstner operator (the paper's equations 5-6) iterated over a circular window.
RefinedCorner refine_forstner(const cv::Mat& grey, cv::Point2d start, double radius);

// Least-squares fit of a blurred X-junction m + a*erf(d1/(sqrt2*b))*erf(d2/(sqrt2*b)), d1, d2
// the signed distances to two lines through the corner, over a circular window. `dir1`, `dir2`
// are the expected line directions (pixels).
RefinedCorner refine_edge_model(const cv::Mat& grey, cv::Point2d start, cv::Point2d dir1,
                                cv::Point2d dir2, double radius);
// The same two fits on the pixels where `usable` (CV_8U, the image's size) is not 0: ChArUco's
// markers are left out, so the window can reach along the edges past them.
RefinedCorner refine_forstner(const cv::Mat& grey, cv::Point2d start, double radius, const cv::Mat& usable);
RefinedCorner refine_edge_model(const cv::Mat& grey, cv::Point2d start, cv::Point2d dir1, cv::Point2d dir2,
                                double radius, const cv::Mat& usable);

}  // namespace goniocal::chessboard
