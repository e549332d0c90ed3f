// ChArUco boards through OpenCV's aruco module (contrib 4.6): the layout and its marker bits (for
// the printable pattern and the renderer), and detection: markers, then the chessboard corners
// they number (cv::aruco::interpolateCornersCharuco, which places them with cornerSubPix), then
// goniocal's own sub-pixel refinement (edge model or Förstner, refine.cpp) in the improved board's
// window with the markers' pixels left out; a corner whose window is too small or whose fit fails
// keeps OpenCV's position, and the detection says how many were refined.
#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "chessboard/detect.h"
#include "chessboard/detect_steps.h"
#include "chessboard/pattern.h"
#include "io/error.h"

namespace goniocal::chessboard {

namespace {

// The refinement window's radius at most, pixels (the improved board's limit, detect.cpp).
constexpr double kMaxRefineRadius = 15.0;

struct NamedDictionary {
  const char* name;
  cv::aruco::PREDEFINED_DICTIONARY_NAME id;
};
constexpr NamedDictionary kDictionaries[] = {
    {"DICT_4X4_50", cv::aruco::DICT_4X4_50},     {"DICT_4X4_100", cv::aruco::DICT_4X4_100},
    {"DICT_4X4_250", cv::aruco::DICT_4X4_250},   {"DICT_4X4_1000", cv::aruco::DICT_4X4_1000},
    {"DICT_5X5_50", cv::aruco::DICT_5X5_50},     {"DICT_5X5_100", cv::aruco::DICT_5X5_100},
    {"DICT_5X5_250", cv::aruco::DICT_5X5_250},   {"DICT_5X5_1000", cv::aruco::DICT_5X5_1000},
    {"DICT_6X6_50", cv::aruco::DICT_6X6_50},     {"DICT_6X6_100", cv::aruco::DICT_6X6_100},
    {"DICT_6X6_250", cv::aruco::DICT_6X6_250},   {"DICT_6X6_1000", cv::aruco::DICT_6X6_1000},
    {"DICT_7X7_50", cv::aruco::DICT_7X7_50},     {"DICT_7X7_100", cv::aruco::DICT_7X7_100},
    {"DICT_7X7_250", cv::aruco::DICT_7X7_250},   {"DICT_7X7_1000", cv::aruco::DICT_7X7_1000},
    {"DICT_ARUCO_ORIGINAL", cv::aruco::DICT_ARUCO_ORIGINAL}};

// The dictionary's canonical name ("DICT_" optional, any case), or "" when unknown.
std::string canonical_dictionary(const std::string& text) {
  std::string t = text;
  std::transform(t.begin(), t.end(), t.begin(), [](unsigned char ch) { return std::toupper(ch); });
  if (t.rfind("DICT_", 0) != 0) t = "DICT_" + t;
  for (const auto& d : kDictionaries)
    if (t == d.name) return d.name;
  return "";
}

cv::Ptr<cv::aruco::Dictionary> dictionary_of(const CharucoBoard& board) {
  for (const auto& d : kDictionaries)
    if (board.dictionary == d.name) return cv::aruco::getPredefinedDictionary(d.id);
  throw Error(ErrorKind::bad_input, "charuco board: unknown dictionary '" + board.dictionary + "'");
}

cv::Ptr<cv::aruco::CharucoBoard> opencv_board(const CharucoBoard& board) {
  return cv::aruco::CharucoBoard::create(board.cols, board.rows, static_cast<float>(board.square_mm),
                                         static_cast<float>(board.marker_mm), dictionary_of(board));
}

// The board's ink in board units, with each marker's cells (border included) for is_black.
struct CharucoInk {
  CharucoBoard board;
  int cells = 0;                        // marker side in cells (bits + 2 border cells)
  std::vector<cv::Mat> marker_white;    // per marker: cells x cells, 1 = white
  std::vector<cv::Point2i> marker_square;  // the white square each marker sits in
  std::vector<int> marker_of_square;    // per square (row-major): marker index or -1

  double margin() const { return (1.0 - board.marker_mm / board.square_mm) / 2; }  // board units

  bool is_black(cv::Point2d p) const {
    if (p.x < 0 || p.y < 0 || p.x >= board.cols || p.y >= board.rows) return false;
    const int c = static_cast<int>(std::floor(p.x)), r = static_cast<int>(std::floor(p.y));
    if (c % 2 == r % 2) return true;
    const int m = marker_of_square[static_cast<std::size_t>(r * board.cols + c)];
    if (m < 0) return false;
    const double side = board.marker_mm / board.square_mm;
    const double x = (p.x - c - margin()) / side, y = (p.y - r - margin()) / side;
    if (x < 0 || y < 0 || x >= 1 || y >= 1) return false;
    const int i = std::min(cells - 1, static_cast<int>(x * cells)), j = std::min(cells - 1, static_cast<int>(y * cells));
    return marker_white[static_cast<std::size_t>(m)].at<uchar>(j, i) == 0;
  }
};

std::shared_ptr<CharucoInk> make_ink(const CharucoBoard& board) {
  board.validate();
  auto ink = std::make_shared<CharucoInk>();
  ink->board = board;
  const cv::Ptr<cv::aruco::Dictionary> dict = dictionary_of(board);
  ink->cells = dict->markerSize + 2;
  ink->marker_of_square.assign(static_cast<std::size_t>(board.cols * board.rows), -1);
  int id = 0;
  for (int r = 0; r < board.rows; ++r)
    for (int c = 0; c < board.cols; ++c) {
      if (c % 2 == r % 2) continue;  // black square, no marker (OpenCV's layout)
      cv::Mat white = cv::Mat::zeros(ink->cells, ink->cells, CV_8U);
      const cv::Mat bits = cv::aruco::Dictionary::getBitsFromByteList(dict->bytesList.rowRange(id, id + 1), dict->markerSize);
      bits.copyTo(white(cv::Rect(1, 1, dict->markerSize, dict->markerSize)));
      ink->marker_white.push_back(white);
      ink->marker_square.emplace_back(c, r);
      ink->marker_of_square[static_cast<std::size_t>(r * board.cols + c)] = id;
      ++id;
    }
  return ink;
}

Polygon rectangle(double x, double y, double w, double h) { return {{{x, y}, {x + w, y}, {x + w, y + h}, {x, y + h}}}; }

// Black squares, then each marker's black cells merged into horizontal runs.
std::vector<Polygon> ink_polygons(const CharucoInk& ink) {
  std::vector<Polygon> out;
  const CharucoBoard& b = ink.board;
  for (int r = 0; r < b.rows; ++r)
    for (int c = 0; c < b.cols; ++c)
      if (c % 2 == r % 2) out.push_back(rectangle(c, r, 1, 1));
  const double side = b.marker_mm / b.square_mm, cell = side / ink.cells;
  for (std::size_t m = 0; m < ink.marker_white.size(); ++m) {
    const double x0 = ink.marker_square[m].x + ink.margin(), y0 = ink.marker_square[m].y + ink.margin();
    for (int j = 0; j < ink.cells; ++j) {
      for (int i = 0; i < ink.cells;) {
        if (ink.marker_white[m].at<uchar>(j, i) != 0) {
          ++i;
          continue;
        }
        int end = i;
        while (end < ink.cells && ink.marker_white[m].at<uchar>(j, end) == 0) ++end;
        out.push_back(rectangle(x0 + i * cell, y0 + j * cell, (end - i) * cell, cell));
        i = end;
      }
    }
  }
  return out;
}

}  // namespace

void CharucoBoard::validate() const {
  char buf[200];
  if (cols < 3 || rows < 3) {
    std::snprintf(buf, sizeof buf, "charuco board: %dx%d squares; at least 3x3 are needed", cols, rows);
    throw Error(ErrorKind::bad_input, buf);
  }
  if (!(square_mm > 0) || !(marker_mm > 0) || marker_mm >= square_mm) {
    std::snprintf(buf, sizeof buf, "charuco board: the marker (%g mm) must be positive and smaller than the square (%g mm)",
                  marker_mm, square_mm);
    throw Error(ErrorKind::bad_input, buf);
  }
  const int available = dictionary_of(*this)->bytesList.rows;
  if (marker_count() > available) {
    std::snprintf(buf, sizeof buf, "charuco board: %dx%d squares need %d markers; %s has %d", cols, rows, marker_count(),
                  dictionary.c_str(), available);
    throw Error(ErrorKind::bad_input, buf);
  }
}

CharucoBoard parse_charuco_board(const std::string& text, const std::string& option) {
  auto fail = [&](const std::string& why) {
    return Error(ErrorKind::usage, option + ": expected charuco:COLSxROWS:SQUARE_MM:MARKER_MM[:DICT], got 'charuco:" + text +
                                       "'" + (why.empty() ? "" : ": " + why));
  };
  CharucoBoard b;
  std::istringstream in(text);
  char x = 0, c1 = 0, c2 = 0;
  if (!(in >> b.cols >> x >> b.rows >> c1 >> b.square_mm >> c2 >> b.marker_mm) || (x != 'x' && x != 'X') || c1 != ':' ||
      c2 != ':')
    throw fail("");
  std::string rest;
  std::getline(in, rest);
  if (!rest.empty()) {
    if (rest[0] != ':') throw fail("");
    b.dictionary = canonical_dictionary(rest.substr(1));
    if (b.dictionary.empty()) throw fail("unknown dictionary '" + rest.substr(1) + "' (e.g. DICT_4X4_50, DICT_5X5_100)");
  }
  try {
    b.validate();
  } catch (const Error& e) {
    throw fail(e.what());
  }
  return b;
}

PrintedShape printed_shape(const CharucoBoard& board) {
  const std::shared_ptr<CharucoInk> ink = make_ink(board);
  PrintedShape shape;
  shape.ink = ink_polygons(*ink);
  shape.paper = {-0.75, -0.75, board.cols + 1.5, board.rows + 1.5};
  for (int id = 0; id < board.corner_count(); ++id) shape.corners.push_back(board.corner(id));
  shape.board = ink.get();
  shape.keep_alive = ink;
  shape.is_black = [](const void* b, cv::Point2d p) { return static_cast<const CharucoInk*>(b)->is_black(p); };
  return shape;
}

PageDrawing charuco_drawing(const CharucoBoard& board, PageSize page) {
  board.validate();
  const double bw = board.cols * board.square_mm, bh = board.rows * board.square_mm;
  const PageSize p = turn_page_to_fit(bw, bh, page, "the ChArUco board");
  char what[160];
  std::snprintf(what, sizeof what, "ChArUco board: %dx%d squares of %g mm, markers %g mm, %s", board.cols, board.rows,
                board.square_mm, board.marker_mm, board.dictionary.c_str());
  PageDrawing drawing{p.width_mm, p.height_mm, {(p.width_mm - bw) / 2, (p.height_mm - bh) / 2}, board.square_mm,
                      ink_polygons(*make_ink(board)), what, {}, {}, {}, {}};
  char spec[160];
  std::snprintf(spec, sizeof spec, "charuco:%dx%d:%g:%g:%s", board.cols, board.rows, board.square_mm, board.marker_mm,
                board.dictionary.c_str());
  add_sheet_marks(drawing, spec, what);
  return drawing;
}

std::string charuco_svg(const CharucoBoard& board, PageSize page) { return drawing_svg(charuco_drawing(board, page)); }
std::string charuco_pdf(const CharucoBoard& board, PageSize page) { return drawing_pdf(charuco_drawing(board, page)); }

std::string charuco_json(const CharucoBoard& board, PageSize page) {
  const PageDrawing paged = charuco_drawing(board, page);
  const cv::Ptr<cv::aruco::CharucoBoard> cvb = opencv_board(board);
  nlohmann::ordered_json j = pattern_json_head("charuco", board.cols, board.rows);
  j["square_mm"] = board.square_mm;
  j["marker_mm"] = board.marker_mm;
  j["dictionary"] = board.dictionary;
  j["page"] = {{"width_mm", paged.width_mm}, {"height_mm", paged.height_mm}};
  j["board_origin_mm"] = {paged.origin_mm.x, paged.origin_mm.y};
  j["numbering"] = "OpenCV's (aruco 4.6): inner corner (c, r), c = 1.." + std::to_string(board.cols - 1) + ", r = 1.." +
                   std::to_string(board.rows - 1) + " from the top-left, id = (r-1)*" + std::to_string(board.cols - 1) +
                   " + (c-1); top-left square black; markers 0, 1, ... row-major in the white squares";
  nlohmann::ordered_json corners = nlohmann::ordered_json::array();
  for (std::size_t id = 0; id < cvb->chessboardCorners.size(); ++id) {
    const cv::Point3f& p = cvb->chessboardCorners[id];
    corners.push_back({{"id", id}, {"x_mm", paged.origin_mm.x + p.x}, {"y_mm", paged.origin_mm.y + p.y}});
  }
  j["corners"] = corners;
  nlohmann::ordered_json markers = nlohmann::ordered_json::array();
  for (std::size_t m = 0; m < cvb->objPoints.size(); ++m) {
    nlohmann::ordered_json pts = nlohmann::ordered_json::array();
    for (const cv::Point3f& p : cvb->objPoints[m]) pts.push_back({paged.origin_mm.x + p.x, paged.origin_mm.y + p.y});
    markers.push_back({{"id", cvb->ids[m]}, {"corners_mm", pts}});
  }
  j["markers"] = markers;
  add_sheet_marks_json(j, paged);
  return j.dump(2) + "\n";
}

Detection detect_charuco(const cv::Mat& grey, const cv::Mat& grey8, const CharucoBoard& board,
                         const DetectorOptions& options) {
  Detection det;
  const cv::Ptr<cv::aruco::CharucoBoard> cvb = opencv_board(board);
  std::vector<std::vector<cv::Point2f>> marker_corners, rejected;
  std::vector<int> marker_ids;
  cv::Ptr<cv::aruco::DetectorParameters> params = cv::aruco::DetectorParameters::create();
  params->cornerRefinementMethod = cv::aruco::CORNER_REFINE_NONE;  // the chessboard corners are refined instead
  cv::aruco::detectMarkers(grey8, cvb->dictionary, marker_corners, marker_ids, params, rejected);
  // Markers of another board (ids beyond this board's) are not ours.
  std::vector<std::vector<cv::Point2f>> ours;
  std::vector<int> our_ids;
  for (std::size_t k = 0; k < marker_ids.size(); ++k)
    if (marker_ids[k] < board.marker_count()) ours.push_back(marker_corners[k]), our_ids.push_back(marker_ids[k]);
  if (std::count_if(our_ids.begin(), our_ids.end(), [&](int id) { return std::count(our_ids.begin(), our_ids.end(), id) > 1; })) {
    det.reason = "a marker id appears twice: two boards of this layout in the image";
    return det;
  }
  if (ours.empty()) {
    det.reason = "no board: no " + board.dictionary + " marker of this board found" +
                 (marker_ids.empty() ? "" : " (" + std::to_string(marker_ids.size()) + " markers of other ids)");
    return det;
  }
  std::vector<cv::Point2f> corners;
  std::vector<int> ids;
  cv::aruco::interpolateCornersCharuco(ours, our_ids, grey8, cvb, corners, ids, cv::noArray(), cv::noArray(), 2);
  // OpenCV 4.6 returns these corners with the top-left pixel's centre at (0.5, 0.5) (its cornerSubPix
  // result shifted by half a pixel, opencv_contrib PR 3024); goniocal's pixel centres are at integers.
  for (cv::Point2f& p : corners) p -= cv::Point2f(0.5f, 0.5f);
  det.candidates = static_cast<int>(ours.size());
  if (ids.size() < 4) {
    det.reason = "too few corners: " + std::to_string(ids.size()) + " ChArUco corners from " + std::to_string(ours.size()) +
                 " markers (4 needed)";
    return det;
  }
  // The board-to-image homography of the found corners gives each corner its line directions
  // and its local scale.
  std::vector<cv::Point2f> board_pts;
  for (int id : ids) {
    const cv::Point2d b = board.corner(id);
    board_pts.emplace_back(static_cast<float>(b.x), static_cast<float>(b.y));
  }
  const cv::Mat hm = cv::findHomography(board_pts, corners, 0);
  const cv::Matx33d h = hm.empty() ? cv::Matx33d::eye() : cv::Matx33d(hm);
  const double margin = (1.0 - board.marker_mm / board.square_mm) / 2;  // board units
  // The markers are left out of the refinement windows (where the homography puts them and where
  // they were found, widened by a quarter of the white gap around them, at least 2 px), so the
  // windows reach along the edges past them, as far as on the improved board.
  cv::Mat usable(grey.size(), CV_8U, cv::Scalar(1));
  const double side = board.marker_mm / board.square_mm;  // board units
  const auto leave_out = [&](const std::array<cv::Point2d, 4>& quad) {
    const cv::Point2d centre = (quad[0] + quad[1] + quad[2] + quad[3]) / 4;
    double perimeter = 0;
    for (int i = 0; i < 4; ++i) perimeter += cv::norm(quad[static_cast<std::size_t>((i + 1) % 4)] - quad[static_cast<std::size_t>(i)]);
    const double grow = std::max(2.0, 0.25 * margin / side * perimeter / 4);  // pixels
    std::vector<cv::Point> pts;
    for (const cv::Point2d& q : quad) {
      const cv::Point2d out = q + (q - centre) * (grow * std::sqrt(2.0) / std::max(1e-9, cv::norm(q - centre)));
      pts.emplace_back(static_cast<int>(std::lround(out.x)), static_cast<int>(std::lround(out.y)));
    }
    cv::fillConvexPoly(usable, pts, cv::Scalar(0));
  };
  if (!hm.empty())
    for (int r = 0; r < board.rows; ++r)
      for (int c = 0; c < board.cols; ++c) {
        if (c % 2 == r % 2) continue;  // black square, no marker
        const cv::Point2d o(c + margin, r + margin);
        leave_out({apply_homography(h, o), apply_homography(h, o + cv::Point2d(side, 0)),
                   apply_homography(h, o + cv::Point2d(side, side)), apply_homography(h, o + cv::Point2d(0, side))});
      }
  for (const std::vector<cv::Point2f>& m : ours)
    leave_out({cv::Point2d(m[0]) - cv::Point2d(0.5, 0.5), cv::Point2d(m[1]) - cv::Point2d(0.5, 0.5),
               cv::Point2d(m[2]) - cv::Point2d(0.5, 0.5), cv::Point2d(m[3]) - cv::Point2d(0.5, 0.5)});
  const bool edge = options.refinement == Refinement::edge_model;
  det.refinement = edge ? "edge-model" : "forstner";
  det.refined_corners = 0;
  for (std::size_t k = 0; k < ids.size(); ++k) {
    DetectedCorner c;
    c.id = ids[k];
    c.position = corners[k];
    if (!hm.empty()) {
      const cv::Point2d b = board.corner(ids[k]);
      const cv::Point2d p = apply_homography(h, b);
      const cv::Point2d d1 = apply_homography(h, b + cv::Point2d(margin, 0)) - p;
      const cv::Point2d d2 = apply_homography(h, b + cv::Point2d(0, margin)) - p;
      const double scale = std::min(cv::norm(d1), cv::norm(d2)) / margin;  // pixels per square
      const double radius = std::min(0.4 * scale, kMaxRefineRadius);
      if (radius >= 3.0) {
        const RefinedCorner r = edge ? refine_edge_model(grey, c.position, d1, d2, radius, usable)
                                     : refine_forstner(grey, c.position, std::min(radius, 0.25 * scale), usable);
        if (r.ok && cv::norm(r.position - c.position) < 1.5) {
          c.position = r.position, c.sigma = r.sigma;
          ++det.refined_corners;
        }
      }
    }
    det.corners.push_back(c);
  }
  std::sort(det.corners.begin(), det.corners.end(), [](const auto& a, const auto& b) { return a.id < b.id; });
  det.ok = true;
  det.partial = static_cast<int>(det.corners.size()) < board.corner_count();
  if (det.partial)
    det.note = std::to_string(det.corners.size()) + " of " + std::to_string(board.corner_count()) +
               " corners seen (ids are absolute)";
  return det;
}

}  // namespace goniocal::chessboard
