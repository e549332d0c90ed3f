// Step 2 of the detector: corner candidates (paper sections 3.2-3.4), with the 45-degree blind
// spot fixed. The published pre-selection compares the grey sums of the four axis-aligned
// quadrants around a pixel; a corner turned by 45 degrees in the image splits every quadrant
// half black, half white and scores zero. The same sums over the four quadrants turned by 45
// degrees (boxes on the axes instead of the diagonals) score fully there, so the two tests
// together see a corner at any angle (the weaker of the two never falls below ~70 % of the
// stronger's peak).
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "chessboard/detect_steps.h"

namespace goniocal::chessboard {

namespace {

constexpr double kMinResponse = 6.0;   // grey levels: below this nothing is a corner
constexpr double kMaxEntropyRatio = 0.6;
constexpr int kMaxEntropyHalfWidth = 12;  // the symmetry shows near the centre; wider costs time
constexpr std::size_t kMaxCandidates = 4000;
constexpr double kMinInnerFraction = 0.3;

}  // namespace

double symmetric_cross_entropy_ratio(const cv::Mat& grey, cv::Point c, int half_width) {
  // D(p, q) = sum p log(p/q) + q log(q/p) = sum (p - q) log(p / q), with +1 so that black
  // pixels (0) stay finite. Each pair of pixels mirrored through the centre is one term of
  // D13 + D24; the same pairs with the second pixel turned by 90 degrees give the reference.
  double symmetric = 0, turned = 0;
  auto at = [&](int x, int y) { return grey.at<double>(y, x) + 1.0; };
  for (int dy = -half_width; dy <= half_width; ++dy) {
    for (int dx = -half_width; dx <= half_width; ++dx) {
      if (dy < 0 || (dy == 0 && dx <= 0)) continue;  // each mirrored pair once
      double p = at(c.x + dx, c.y + dy);
      double q = at(c.x - dx, c.y - dy);
      double r = at(c.x - dy, c.y + dx);
      symmetric += (p - q) * std::log2(p / q);
      turned += (p - r) * std::log2(p / r);
    }
  }
  return turned > 0 ? symmetric / turned : 1e9;
}

namespace {

// Both quadrant tests at one pixel (integral-image coordinates) with boxes of side `side`
// starting `gap` from the centre; returns the better, mean grey levels per box.
double quadrant_response(const cv::Mat& sum, int cx, int cy, int gap, int side, bool& is_diagonal) {
  // box(x0, y0, x1, y1) sums pixels with x0 <= x <= x1, y0 <= y <= y1.
  auto box = [&](int x0, int y0, int x1, int y1) {
    return sum.at<double>(y1 + 1, x1 + 1) - sum.at<double>(y0, x1 + 1) -
           sum.at<double>(y1 + 1, x0) + sum.at<double>(y0, x0);
  };
  const int half = side / 2, gap_axis = std::max(gap, half);
  // Axis-aligned quadrants (the published test): boxes on the diagonals.
  double q1 = box(cx + gap, cy - gap - side + 1, cx + gap + side - 1, cy - gap);  // up-right
  double q2 = box(cx - gap - side + 1, cy - gap - side + 1, cx - gap, cy - gap);  // up-left
  double q3 = box(cx - gap - side + 1, cy + gap, cx - gap, cy + gap + side - 1);  // down-left
  double q4 = box(cx + gap, cy + gap, cx + gap + side - 1, cy + gap + side - 1);  // down-right
  double a = std::abs(q1 + q3 - q2 - q4) - std::abs(q1 - q3) - std::abs(q2 - q4);
  // Quadrants turned by 45 degrees: boxes on the axes.
  double up = box(cx - half, cy - gap_axis - side + 1, cx + half, cy - gap_axis);
  double down = box(cx - half, cy + gap_axis, cx + half, cy + gap_axis + side - 1);
  double left = box(cx - gap_axis - side + 1, cy - half, cx - gap_axis, cy + half);
  double right = box(cx + gap_axis, cy - half, cx + gap_axis + side - 1, cy + half);
  double b = std::abs(up + down - left - right) - std::abs(up - down) - std::abs(left - right);
  a /= double(side) * side;
  b /= double(2 * half + 1) * side;
  is_diagonal = b > a;
  return std::max(a, b);
}

}  // namespace

CornerResponseMap corner_response_map(const cv::Mat& grey, cv::Rect roi, ResponseWindow window) {
  CV_Assert(grey.type() == CV_64F);
  CornerResponseMap map;
  map.window = window;
  const int g = window.gap, s = window.side;
  const int reach = std::max(g, s / 2) + s;  // farthest pixel a box touches
  map.reach = reach;
  roi &= cv::Rect(reach, reach, grey.cols - 2 * reach, grey.rows - 2 * reach);
  map.roi = roi;
  if (roi.width <= 0 || roi.height <= 0) return map;

  // Integral image of the region plus its margin.
  cv::Rect outer(roi.x - reach, roi.y - reach, roi.width + 2 * reach, roi.height + 2 * reach);
  cv::integral(grey(outer), map.sum, CV_64F);
  map.score = cv::Mat(roi.size(), CV_32F, cv::Scalar(0));
  map.diagonal = cv::Mat(roi.size(), CV_8U, cv::Scalar(0));
  for (int y = 0; y < roi.height; ++y) {
    auto* out = map.score.ptr<float>(y);
    auto* diag_out = map.diagonal.ptr<unsigned char>(y);
    for (int x = 0; x < roi.width; ++x) {
      bool is_diagonal = false;
      out[x] = static_cast<float>(quadrant_response(map.sum, x + reach, y + reach, g, s, is_diagonal));
      diag_out[x] = is_diagonal;
    }
  }
  // For the non-maximum suppression over the (2s+1) window.
  cv::dilate(map.score, map.dilated, cv::getStructuringElement(cv::MORPH_RECT, {2 * s + 1, 2 * s + 1}));
  cv::minMaxLoc(map.score, nullptr, &map.max_score);
  return map;
}

std::vector<CornerCandidate> find_corner_candidates(const cv::Mat& grey, cv::Rect roi,
                                                    ResponseWindow window, double mu) {
  return select_corner_candidates(grey, corner_response_map(grey, roi, window), mu);
}

std::vector<CornerCandidate> select_corner_candidates(const cv::Mat& grey, const CornerResponseMap& map, double mu) {
  const cv::Rect roi = map.roi;
  if (roi.width <= 0 || roi.height <= 0) return {};
  const int g = map.window.gap, s = map.window.side, reach = map.reach;
  const double threshold = std::max(kMinResponse, mu * map.max_score);
  std::vector<CornerCandidate> found;
  for (int y = 0; y < roi.height; ++y) {
    const auto* sc = map.score.ptr<float>(y);
    const auto* di = map.dilated.ptr<float>(y);
    for (int x = 0; x < roi.width; ++x) {
      if (sc[x] >= threshold && sc[x] >= di[x]) {
        found.push_back({{double(x + roi.x), double(y + roi.y)}, sc[x], map.diagonal.at<unsigned char>(y, x) != 0});
      }
    }
  }
  std::sort(found.begin(), found.end(),
            [](const CornerCandidate& l, const CornerCandidate& r) { return l.score > r.score; });
  if (found.size() > kMaxCandidates) found.resize(kMaxCandidates);

  // Plateaus (equal maxima) leave neighbours; keep the first of any pair closer than s.
  std::vector<CornerCandidate> kept;
  for (const CornerCandidate& c : found) {
    bool near = false;
    for (const CornerCandidate& k : kept) near |= cv::norm(c.position - k.position) < s;
    if (near) continue;
    // The junction must reach into the centre: a white channel between two black regions
    // (a ridge) passes the outer test, but a small ring around its middle is all one colour.
    bool unused = false;
    int lx = static_cast<int>(c.position.x) - roi.x + reach, ly = static_cast<int>(c.position.y) - roi.y + reach;
    if (quadrant_response(map.sum, lx, ly, g, std::max(2, s / 3), unused) < kMinInnerFraction * c.score) continue;
    cv::Point p(static_cast<int>(c.position.x), static_cast<int>(c.position.y));
    if (symmetric_cross_entropy_ratio(grey, p, std::min(g + s, kMaxEntropyHalfWidth)) > kMaxEntropyRatio) continue;
    kept.push_back(c);
  }
  return kept;
}

}  // namespace goniocal::chessboard
