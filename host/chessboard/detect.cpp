// Step 3 and the whole pipeline: the bar frame's four orientation hypotheses, matching,
// colour checks, refinement and numbering (paper section 4, made exact by the frame).
//
// Sorting. The paper fits lines through the corners, finds the long line L that holds one point
// more (the origin mark) and numbers by distances to the origin and to L. Here the same rule is
// applied through the board's geometry: the bar frame fixes a homography up to which bar is
// "top" (4 hypotheses, a quarter turn apart); each predicts all corners and the origin mark,
// and only the true one puts every prediction on a corner candidate with the right colours
// around it (the content box is 1.5 squares wider on the origin's side, so the half-turned
// hypothesis puts corners on square centres). The ids then follow from the board position of
// each matched corner, which is the published numbering. A board is returned only when every
// corner and the origin are found, the colours agree, and the winning hypothesis is unique.
#include "chessboard/detect.h"

#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "chessboard/detect_steps.h"
#include "imageio/image_codec.h"
#include "io/error.h"

namespace goniocal::chessboard {

namespace {

constexpr double kMatchRadius = 0.3;  // squares: a prediction meets a candidate this close
// Refinement windows stop growing here: beyond ~700 pixels the fit costs more than it gains.
constexpr double kMaxRefineRadius = 15.0;
// Pixels around the bar frames that the candidate windows and refinements may read.
constexpr int kRegionMargin = 96;

cv::Point2d apply(const cv::Matx33d& h, cv::Point2d p) { return apply_homography(h, p); }

double signed_area(const std::array<cv::Point2d, 4>& q) {
  double a = 0;
  for (int i = 0; i < 4; ++i) a += q[i].x * q[(i + 1) % 4].y - q[(i + 1) % 4].x * q[i].y;
  return a / 2;
}

// The bar frame's corners in board units: where the bars' centre lines meet, top-left first,
// in the order top, right, bottom, left bars.
std::array<cv::Point2d, 4> frame_corners_board(const ImprovedBoard& board) {
  auto bars = board.bars();
  double yt = bars[0].rect.y + bars[0].rect.height / 2, yb = bars[1].rect.y + bars[1].rect.height / 2;
  double xl = bars[2].rect.x + bars[2].rect.width / 2, xr = bars[3].rect.x + bars[3].rect.width / 2;
  return {{{xr, yt}, {xr, yb}, {xl, yb}, {xl, yt}}};
}

// Pixels per board unit at a board point (the shorter of the two axes' images).
double local_scale(const cv::Matx33d& h, cv::Point2d p) {
  cv::Point2d o = apply(h, p);
  return std::min(cv::norm(apply(h, p + cv::Point2d(1, 0)) - o),
                  cv::norm(apply(h, p + cv::Point2d(0, 1)) - o));
}

struct Hypothesis {
  cv::Matx33d h;
  int shift = 0;  // image frame corner (k + shift) % 4 is board frame corner k
  std::vector<int> match;  // candidate index per corner id, -1 when none; last = origin
  int matched = 0;
};

// Matches predictions to candidates, refits the homography on the matches and matches again.
Hypothesis match_hypothesis(const cv::Matx33d& h0, const std::vector<cv::Point2d>& board_points,
                            const std::vector<CornerCandidate>& candidates) {
  Hypothesis hyp{h0, 0, {}, 0};
  for (int round = 0; round < 3; ++round) {
    hyp.match.assign(board_points.size(), -1);
    hyp.matched = 0;
    std::vector<cv::Point2f> src, dst;
    for (std::size_t i = 0; i < board_points.size(); ++i) {
      cv::Point2d pred = apply(hyp.h, board_points[i]);
      double radius = kMatchRadius * local_scale(hyp.h, board_points[i]);
      double best = radius;
      for (std::size_t c = 0; c < candidates.size(); ++c) {
        double d = cv::norm(candidates[c].position - pred);
        if (d < best) best = d, hyp.match[i] = static_cast<int>(c);
      }
      if (hyp.match[i] >= 0) {
        ++hyp.matched;
        src.emplace_back(board_points[i]);
        dst.emplace_back(candidates[hyp.match[i]].position);
      }
    }
    if (src.size() < 6) break;
    cv::Mat refit = cv::findHomography(src, dst, 0);
    if (refit.empty()) break;
    hyp.h = cv::Matx33d(refit);
  }
  return hyp;
}

// The colours around the matched corners agree with the board: every black square's centre is
// darker than every white one's, and the hourglass is black above and below its centre.
bool colours_agree(const cv::Mat& grey, const ImprovedBoard& board, const cv::Matx33d& h,
                   std::string& why) {
  std::vector<double> black, white;
  for (int r = 0; r < board.rows; ++r) {
    for (int c = 0; c < board.cols; ++c) {
      cv::Point2d centre(c + 0.5, r + 0.5);
      int half = std::max(1, static_cast<int>(0.1 * local_scale(h, centre)));
      double v = patch_mean(grey, apply(h, centre), half);
      if (std::isnan(v)) continue;  // off the image: the corner checks decide
      ((c + r) % 2 == 0 ? black : white).push_back(v);
    }
  }
  cv::Point2d o = board.origin();
  int half = std::max(1, static_cast<int>(0.06 * local_scale(h, o)));
  double hg_black = std::max(patch_mean(grey, apply(h, o + cv::Point2d(0, -0.3)), half),
                             patch_mean(grey, apply(h, o + cv::Point2d(0, 0.3)), half));
  double hg_white = std::min(patch_mean(grey, apply(h, o + cv::Point2d(-0.3, 0)), half),
                             patch_mean(grey, apply(h, o + cv::Point2d(0.3, 0)), half));
  if (black.empty() || white.empty() || std::isnan(hg_black) || std::isnan(hg_white)) {
    why = "the board's squares are not in the image";
    return false;
  }
  double darkest_white = *std::min_element(white.begin(), white.end());
  double lightest_black = *std::max_element(black.begin(), black.end());
  if (!(lightest_black < darkest_white)) {
    why = "square colours do not match the board (covered, or another pattern)";
    return false;
  }
  if (!(hg_black < hg_white)) {
    why = "the origin mark's colours do not match (covered?)";
    return false;
  }
  return true;
}

// Neighbouring corners form straight, evenly spaced rows: the second difference along each row
// and column is a small fraction of the spacing (lens distortion bends them only slowly).
bool grid_is_regular(const std::vector<DetectedCorner>& corners, const ImprovedBoard& board,
                     std::string& why) {
  auto at = [&](int c, int r) { return corners[board.corner_id(c, r)].position; };
  for (int r = 1; r <= board.inner_rows(); ++r) {
    for (int c = 1; c <= board.inner_cols(); ++c) {
      for (int axis = 0; axis < 2; ++axis) {
        int dc = axis == 0, dr = axis == 1;
        int c0 = c - dc, r0 = r - dr, c1 = c + dc, r1 = r + dr;
        if (c0 < 1 || r0 < 1 || c1 > board.inner_cols() || r1 > board.inner_rows()) continue;
        cv::Point2d mid = (at(c0, r0) + at(c1, r1)) * 0.5;
        double spacing = cv::norm(at(c1, r1) - at(c0, r0)) / 2;
        if (cv::norm(at(c, r) - mid) > 0.15 * spacing) {
          why = "corner " + std::to_string(board.corner_id(c, r)) +
                " is off its row (a wrong match or a bent board)";
          return false;
        }
      }
    }
  }
  return true;
}

struct FrameAttempt {
  Detection detection;
  int matched = 0;
};

FrameAttempt try_frame(const cv::Mat& grey, const ImprovedBoard& board, const BarFrame& frame,
                       const DetectorOptions& options) {
  FrameAttempt attempt;
  Detection& det = attempt.detection;
  std::array<cv::Point2d, 4> image_corners = frame.corners;
  std::array<cv::Point2d, 4> board_corners = frame_corners_board(board);
  std::array<BarCandidate, 4> frame_bars = frame.bars;
  if ((signed_area(image_corners) > 0) != (signed_area(board_corners) > 0)) {
    std::reverse(image_corners.begin(), image_corners.end());
    // Corner k sat between bars k and k+1; reversed, corner k sits between bars 3-k and 2-k.
    std::array<BarCandidate, 4> reordered;
    for (int k = 0; k < 4; ++k) reordered[k] = frame_bars[(4 - k) % 4];
    frame_bars = reordered;
  }

  // Corner candidates inside the frame, at a scale set by the bars (half a square thick).
  double thickness = 1e9;
  for (const BarCandidate& b : frame.bars) thickness = std::min(thickness, b.thickness);
  double square_px = 2 * thickness;
  ResponseWindow window;
  window.side = std::clamp(static_cast<int>(std::lround(0.3 * square_px)), 2, 25);
  window.gap = std::clamp(static_cast<int>(std::lround(0.08 * square_px)), 1, 6);
  std::vector<cv::Point> quad;
  for (const cv::Point2d& p : image_corners) quad.emplace_back(p);
  cv::Rect roi = cv::boundingRect(quad) & cv::Rect(0, 0, grey.cols, grey.rows);
  std::vector<CornerCandidate> all = find_corner_candidates(grey, roi, window, options.preselect_mu);
  std::vector<cv::Point2f> quadf(image_corners.begin(), image_corners.end());
  std::vector<CornerCandidate> candidates;
  for (const CornerCandidate& c : all) {
    if (cv::pointPolygonTest(quadf, cv::Point2f(c.position), false) > 0) candidates.push_back(c);
  }
  det.candidates = static_cast<int>(candidates.size());

  std::vector<cv::Point2d> board_points;
  for (int id = 0; id < board.corner_count(); ++id) board_points.push_back(board.corner(id));
  board_points.push_back(board.origin());
  const int wanted = static_cast<int>(board_points.size());

  // The four quarter-turn hypotheses.
  std::vector<Hypothesis> hyps;
  for (int shift = 0; shift < 4; ++shift) {
    std::vector<cv::Point2f> src, dst;
    for (int k = 0; k < 4; ++k) {
      src.emplace_back(board_corners[k]);
      dst.emplace_back(image_corners[(k + shift) % 4]);
    }
    cv::Matx33d h(cv::getPerspectiveTransform(src, dst));
    hyps.push_back(match_hypothesis(h, board_points, candidates));
    hyps.back().shift = shift;
  }
  std::sort(hyps.begin(), hyps.end(),
            [](const Hypothesis& a, const Hypothesis& b) { return a.matched > b.matched; });
  const Hypothesis& best = hyps[0];
  attempt.matched = best.matched;
  if (best.matched < wanted) {
    std::ostringstream why;
    why << "bars found, but only " << best.matched << " of " << wanted
        << " corners and origin mark were found where the board puts them (partly hidden, "
           "too blurred, or a board of another size than "
        << board.cols << "x" << board.rows << ")";
    det.reason = why.str();
    return attempt;
  }
  if (hyps[1].matched == wanted) {
    det.reason = "ambiguous: two orientations of the board fit the corners";
    return attempt;
  }
  std::string why;
  if (!colours_agree(grey, board, best.h, why)) {
    det.reason = why;
    return attempt;
  }
  // Corners inside the bars that the board does not have: a board of another size, or a
  // second pattern in the fenced area. Weak responses (edges of squares) are ignored.
  std::vector<double> matched_scores;
  for (int m : best.match) matched_scores.push_back(candidates[m].score);
  std::sort(matched_scores.begin(), matched_scores.end());
  double weakest_real = matched_scores.front();
  int extra = 0;
  for (std::size_t c = 0; c < candidates.size(); ++c) {
    bool used = std::find(best.match.begin(), best.match.end(), static_cast<int>(c)) != best.match.end();
    if (!used && candidates[c].score > 0.5 * weakest_real) ++extra;
  }
  if (extra > 0) {
    det.reason = std::to_string(extra) +
                 " corner-like points inside the bars that the board does not have (a board of "
                 "another size than " + std::to_string(board.cols) + "x" +
                 std::to_string(board.rows) + ", or something on the board)";
    return attempt;
  }

  // Refinement, at each corner's own scale and edge directions.
  auto refine = [&](cv::Point2d board_point, cv::Point2d start, bool hourglass, DetectedCorner& out) {
    double scale = local_scale(best.h, board_point);
    cv::Point2d o = apply(best.h, board_point);
    cv::Point2d ex = apply(best.h, board_point + cv::Point2d(0.1, 0)) - o;
    cv::Point2d ey = apply(best.h, board_point + cv::Point2d(0, 0.1)) - o;
    cv::Point2d d1 = hourglass ? ex + ey : ex, d2 = hourglass ? ex - ey : ey;
    double radius = std::clamp((hourglass ? 0.3 : 0.4) * scale, 3.0, kMaxRefineRadius);
    RefinedCorner r = options.refinement == Refinement::edge_model
                          ? refine_edge_model(grey, start, d1, d2, radius)
                          : refine_forstner(grey, start, std::min(radius, 0.25 * scale));
    out.position = r.position;
    out.sigma = r.sigma;
    return r.ok;
  };
  for (int id = 0; id < board.corner_count(); ++id) {
    DetectedCorner corner;
    corner.id = id;
    if (!refine(board_points[id], apply(best.h, board_points[id]), false, corner)) {
      det.reason = "corner " + std::to_string(id) + " could not be located to sub-pixel accuracy";
      det.corners.clear();
      return attempt;
    }
    det.corners.push_back(corner);
  }
  DetectedCorner origin;
  if (!refine(board.origin(), apply(best.h, board.origin()), true, origin)) {
    det.reason = "the origin mark could not be located to sub-pixel accuracy";
    det.corners.clear();
    return attempt;
  }
  det.origin = origin;
  if (!grid_is_regular(det.corners, board, why)) {
    det.reason = why;
    det.corners.clear();
    return attempt;
  }
  static const char* names[4] = {"top", "right", "bottom", "left"};
  // Board bar k (top, right, bottom, left) is image bar k + shift.
  for (int k = 0; k < 4; ++k) det.bars.push_back({names[k], frame_bars[(k + best.shift) % 4].rect});
  det.ok = true;
  return attempt;
}

// `image` is the input (8- or 16-bit); the floating-point copy the later steps read is made only
// for the frames' region (a 2048x2048 frame as doubles is 32 MB: converting all of it cost more
// than finding the bars, and nothing outside the frames is read).
Detection detect_improved(const cv::Mat& image, const cv::Mat& grey8, const ImprovedBoard& board,
                          const DetectorOptions& options) {
  Detection det;
  int cut_by_border = 0;
  std::vector<BarCandidate> bars = find_bar_candidates(grey8, &cut_by_border);
  std::vector<BarFrame> frames = find_bar_frames(bars);
  if (frames.empty()) {
    det.reason = "no board: the four bars around the board were not found (" +
                 std::to_string(bars.size()) + " bar-like shapes";
    if (cut_by_border > 0) {
      det.reason += ", " + std::to_string(cut_by_border) +
                    " more cut by the image border: is the board partly outside the image?";
    }
    det.reason += ")";
    return det;
  }
  cv::Rect region;
  for (const BarFrame& frame : frames) {
    std::vector<cv::Point> pts;
    for (const cv::Point2d& p : frame.corners) pts.emplace_back(p);
    for (const BarCandidate& b : frame.bars) pts.emplace_back(b.end(-1)), pts.emplace_back(b.end(1));
    const cv::Rect r = cv::boundingRect(pts);
    region |= cv::Rect(r.x - kRegionMargin, r.y - kRegionMargin, r.width + 2 * kRegionMargin, r.height + 2 * kRegionMargin);
  }
  region &= cv::Rect(0, 0, image.cols, image.rows);
  cv::Mat grey(image.size(), CV_64F);  // left unset outside `region`, which no step reads
  cv::Mat inside = grey(region);
  image(region).convertTo(inside, CV_64F);
  std::vector<FrameAttempt> attempts;
  for (const BarFrame& frame : frames) attempts.push_back(try_frame(grey, board, frame, options));
  int good = 0;
  for (const FrameAttempt& a : attempts) good += a.detection.ok;
  if (good > 1) {
    det.reason = "two boards: " + std::to_string(good) + " complete boards in one image";
    return det;
  }
  auto best = std::max_element(attempts.begin(), attempts.end(), [](const auto& a, const auto& b) {
    return std::make_pair(int(a.detection.ok), a.matched) < std::make_pair(int(b.detection.ok), b.matched);
  });
  return best->detection;
}

}  // namespace

std::string BoardSpec::text() const {
  std::ostringstream s;
  if (improved) {
    s << "improved:" << improved_board.cols << "x" << improved_board.rows << ":" << improved_board.square_mm;
  } else if (charuco) {
    s << "charuco:" << charuco_board.cols << "x" << charuco_board.rows << ":" << charuco_board.square_mm << ":"
      << charuco_board.marker_mm << ":" << charuco_board.dictionary;
  } else {
    s << "plain:" << plain_board.inner_cols << "x" << plain_board.inner_rows;
    if (plain_board.square_mm > 0) s << ":" << plain_board.square_mm;
  }
  return s.str();
}

BoardSpec parse_board_spec(const std::string& text) {
  auto fail = [&] {
    return Error(ErrorKind::usage, "--board: expected improved[:COLSxROWS[:SQUARE_MM]], "
                                   "plain:COLSxROWS[:SQUARE_MM] or charuco:COLSxROWS:SQUARE_MM:MARKER_MM[:DICT], got '" +
                                   text + "'");
  };
  BoardSpec spec;
  std::string kind = text.substr(0, text.find(':'));
  if (kind == "charuco") {
    spec.improved = false;
    spec.charuco = true;
    spec.charuco_board = parse_charuco_board(text.size() > kind.size() ? text.substr(kind.size() + 1) : "", "--board");
    return spec;
  }
  if (kind != "improved" && kind != "plain") throw fail();
  spec.improved = kind == "improved";
  std::string rest = text.size() > kind.size() ? text.substr(kind.size() + 1) : "";
  int cols = spec.improved ? 6 : 0, rows = spec.improved ? 5 : 0;
  double square = spec.improved ? 40.0 : 0.0;
  if (!rest.empty()) {
    std::istringstream in(rest);
    char x = 0, colon = 0;
    if (!(in >> cols >> x >> rows) || (x != 'x' && x != 'X')) throw fail();
    if (in >> colon) {
      if (colon != ':' || !(in >> square)) throw fail();
    }
    if (!in.eof() && in.peek() != EOF) throw fail();
  } else if (!spec.improved) {
    throw fail();
  }
  if (spec.improved) {
    spec.improved_board = {cols, rows, square};
    spec.improved_board.validate();
  } else {
    spec.plain_board = {cols, rows, square};
    spec.plain_board.validate();
  }
  return spec;
}

Detection detect_board(const cv::Mat& image, const BoardSpec& board, const DetectorOptions& options) {
  Detection det;
  if (image.empty()) {
    det.reason = "empty image";
    return det;
  }
  if (image.channels() != 1 || (image.depth() != CV_8U && image.depth() != CV_16U)) {
    det.reason = "expected a single-channel 8- or 16-bit grey image";
    return det;
  }
  if (image.cols < 32 || image.rows < 32) {
    det.reason = "image too small (" + std::to_string(image.cols) + "x" + std::to_string(image.rows) + ")";
    return det;
  }
  cv::Mat grey8;
  if (image.depth() == CV_8U) {
    grey8 = image;
  } else {
    double max_value = 0;
    cv::minMaxLoc(image, nullptr, &max_value);
    image.convertTo(grey8, CV_8U, 255.0 / std::max(1.0, max_value));
  }
  if (board.improved) return detect_improved(image, grey8, board.improved_board, options);
  cv::Mat grey;
  image.convertTo(grey, CV_64F);
  if (board.charuco) return detect_charuco(grey, grey8, board.charuco_board, options);
  return detect_plain(grey, board.plain_board, options);
}

cv::Mat load_grey_image(const std::filesystem::path& path) {
  cv::Mat image = imageio::read_image(path);
  switch (image.channels()) {
    case 1: return image;
    case 2: {  // grey + alpha
      cv::Mat grey;
      cv::extractChannel(image, grey, 0);
      return grey;
    }
    default: {
      cv::Mat grey;
      cv::cvtColor(image, grey, image.channels() == 3 ? cv::COLOR_BGR2GRAY : cv::COLOR_BGRA2GRAY);
      return grey;
    }
  }
}

}  // namespace goniocal::chessboard
