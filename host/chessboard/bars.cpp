// Step 1 of the detector: the four bars that fence the improved board (paper section 3.5).
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "chessboard/detect_steps.h"

namespace goniocal::chessboard {

namespace {

constexpr double kMinAspect = 3.0;   // bars are 10-15 times longer than thick; squares are 1
constexpr double kMinFill = 0.7;     // contour area / rotated-rectangle area (trapezoids pass)
constexpr double kMinAreaPx = 150.0;

// Where two centre lines meet; false when nearly parallel.
bool intersect(cv::Point2d p, cv::Point2d d, cv::Point2d q, cv::Point2d e, cv::Point2d& out) {
  double den = d.x * e.y - d.y * e.x;
  if (std::abs(den) < 0.2) return false;  // less than ~12 degrees apart
  cv::Point2d w = q - p;
  double s = (w.x * e.y - w.y * e.x) / den;
  out = p + d * s;
  return true;
}

// How well bar a's end `sign_a` meets bar b's end `sign_b`: the centre lines cross just beyond
// both ends (the frame's corner gap). Returns the mismatch in thicknesses, or a large number.
double meeting_cost(const BarCandidate& a, int sign_a, const BarCandidate& b, int sign_b,
                    cv::Point2d& corner) {
  if (!intersect(a.centre, a.axis, b.centre, b.axis, corner)) return 1e9;
  double t = std::max(a.thickness, b.thickness);
  double da = cv::norm(corner - a.end(sign_a)), db = cv::norm(corner - b.end(sign_b));
  // The corner lies outside each bar, beyond the chosen end.
  if ((corner - a.centre).dot(a.axis) * sign_a < a.length / 2 - t) return 1e9;
  if ((corner - b.centre).dot(b.axis) * sign_b < b.length / 2 - t) return 1e9;
  double limit = 4.0 * t;
  if (da > limit || db > limit) return 1e9;
  return (da + db) / t;
}

}  // namespace

std::vector<BarCandidate> find_bar_candidates(const cv::Mat& grey8, int* cut_by_border) {
  if (cut_by_border) *cut_by_border = 0;
  cv::Mat smooth, black;
  cv::GaussianBlur(grey8, smooth, cv::Size(), 1.0);
  int block = std::max(31, (std::min(grey8.cols, grey8.rows) / 6) | 1);
  cv::adaptiveThreshold(smooth, black, 255, cv::ADAPTIVE_THRESH_MEAN_C, cv::THRESH_BINARY_INV,
                        block, 8);
  std::vector<std::vector<cv::Point>> contours;
  std::vector<cv::Vec4i> hierarchy;
  cv::findContours(black, contours, hierarchy, cv::RETR_CCOMP, cv::CHAIN_APPROX_SIMPLE);
  std::vector<BarCandidate> bars;
  for (std::size_t i = 0; i < contours.size(); ++i) {
    if (hierarchy[i][3] >= 0) continue;  // a hole, not a black blob
    double area = cv::contourArea(contours[i]);
    if (area < kMinAreaPx) continue;
    // A bar of a board that is wholly in the image never touches its border; strips of dark
    // background cut by the border often look like bars and would steal a bar's partner.
    cv::Rect box = cv::boundingRect(contours[i]);
    bool on_border = box.x <= 0 || box.y <= 0 || box.x + box.width >= grey8.cols || box.y + box.height >= grey8.rows;
    cv::RotatedRect rect = cv::minAreaRect(contours[i]);
    double w = rect.size.width, h = rect.size.height;
    double length = std::max(w, h), thickness = std::min(w, h);
    if (thickness < 2.0 || length < kMinAspect * thickness) continue;
    if (area < kMinFill * w * h) continue;
    if (on_border) {
      if (cut_by_border) ++*cut_by_border;
      continue;
    }
    BarCandidate bar;
    bar.rect = rect;
    bar.centre = rect.center;
    cv::Point2f v[4];
    rect.points(v);
    cv::Point2d e1 = v[1] - v[0], e2 = v[2] - v[1];
    cv::Point2d along = cv::norm(e1) >= cv::norm(e2) ? e1 : e2;
    bar.axis = along / cv::norm(along);
    bar.length = length;
    bar.thickness = area / length;  // mean thickness (a trapezoid under perspective)
    bars.push_back(bar);
  }
  return bars;
}

std::vector<BarFrame> find_bar_frames(const std::vector<BarCandidate>& bars) {
  // For every bar end, its best partner end: the pairing is a graph of degree <= 1 per end.
  const int n = static_cast<int>(bars.size());
  struct Link {
    int bar = -1, sign = 0;
    double cost = 1e9;
    cv::Point2d corner;
  };
  std::vector<std::array<Link, 2>> links(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    for (int si = 0; si < 2; ++si) {
      for (int j = 0; j < n; ++j) {
        if (j == i) continue;
        for (int sj = 0; sj < 2; ++sj) {
          cv::Point2d corner;
          double c = meeting_cost(bars[i], si ? 1 : -1, bars[j], sj ? 1 : -1, corner);
          Link& best = links[i][si];
          if (c < best.cost) best = {j, sj, c, corner};
        }
      }
    }
  }
  // Walk the 4-cycles: from bar i's end +1 to a partner, out of its other end, and so on.
  std::vector<BarFrame> frames;
  std::vector<bool> used(static_cast<std::size_t>(n), false);
  for (int start = 0; start < n; ++start) {
    if (used[start]) continue;
    BarFrame frame;
    int bar = start, exit_end = 1;
    bool closed = false;
    std::array<int, 4> members{};
    for (int k = 0; k < 4; ++k) {
      const Link& l = links[bar][exit_end];
      if (l.bar < 0) break;
      const Link& back = links[l.bar][l.sign];  // mutual best partners only
      if (back.bar != bar || back.sign != exit_end) break;
      members[k] = bar;
      frame.bars[k] = bars[bar];
      frame.corners[k] = l.corner;
      // Orient the bar so that its axis points from its entry end to its exit end.
      if (exit_end == 0) frame.bars[k].axis = -frame.bars[k].axis;
      bar = l.bar;
      exit_end = 1 - l.sign;
      if (k == 3) closed = bar == start && exit_end == 1;  // re-entered through end 0
    }
    if (!closed) continue;
    bool distinct = true;
    for (int a = 0; a < 4; ++a) {
      for (int b = a + 1; b < 4; ++b) distinct &= members[a] != members[b];
    }
    if (!distinct) continue;
    for (int m : members) used[m] = true;
    frames.push_back(frame);
  }
  return frames;
}

}  // namespace goniocal::chessboard
