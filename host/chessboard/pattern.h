// The improved chessboard (Zhao & Zhou 2015): a chessboard fenced by four long bars, with an
// hourglass mark on the extension of one long row of inner corners that fixes the origin of the
// numbering, so corner ids do not depend on the board's in-plane rotation.
//
// Board frame ("board units"): x along the board's width (columns), y along its height (rows),
// origin at the chessboard's top-left outer corner, unit = one square. Page frame: millimetres,
// origin at the page's top-left corner, y down (the SVG frame).
//
// Layout, in board units (S = square size, C = columns, R = rows of squares):
//   squares  [0, C] x [0, R], square (c, r) black when c + r is even (top-left square black)
//   corners  inner grid points (c, r), c = 1..C-1, r = 1..R-1
//   line L   the inner row r = 1; the hourglass's centre (the origin) sits on it at x = -1
//   hourglass two black triangles of base 1 and height 1/2 whose apexes meet at the origin
//   bars     four black rectangles of thickness 1/2, half a square outside the content box
//            [-1.5, C] x [0, R]; they do not touch each other (gaps at the frame's corners)
// Numbering (the published rule, generalised): along L, corners get ids 0, n, 2n, ... by
// distance from the origin (n = R-1, the corners of one short line); from each of them, the
// corners of its short line follow by distance from L. So id = (c-1)*(R-1) + (r-1).
#pragma once

#include <array>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>
#include <opencv2/core/types.hpp>

namespace goniocal::chessboard {

// A black convex polygon of the pattern, vertices in board units, counter-clockwise in the
// y-down frame is not required (any consistent order).
struct Polygon {
  std::vector<cv::Point2d> vertices;
};

struct Bar {
  std::string name;  // "top", "bottom", "left", "right"
  cv::Rect2d rect;   // board units
};

struct ImprovedBoard {
  int cols = 6;  // squares along the width (the long side of the published board)
  int rows = 5;  // squares along the height
  double square_mm = 40.0;

  int inner_cols() const { return cols - 1; }  // corners on a long line (L and its parallels)
  int inner_rows() const { return rows - 1; }  // corners on a short line
  int corner_count() const { return inner_cols() * inner_rows(); }

  // Throws Error(bad_input) when the board cannot be drawn or numbered (fewer than 3x3 squares).
  void validate() const;

  // Board-unit position of corner `id` and the id of grid point (c, r).
  cv::Point2d corner(int id) const;
  int corner_id(int c, int r) const { return (c - 1) * inner_rows() + (r - 1); }
  cv::Point2d origin() const { return {-1.0, 1.0}; }

  std::array<Bar, 4> bars() const;
  // Every black polygon: squares, the two hourglass triangles, the bars.
  std::vector<Polygon> black_polygons() const;
  std::array<Polygon, 2> hourglass() const;
  // The content box the bars fence (squares + hourglass), board units.
  cv::Rect2d content_box() const { return {-1.5, 0.0, cols + 1.5, static_cast<double>(rows)}; }
  // Everything black, board units (bars included).
  cv::Rect2d extent() const;

  // True when the board-unit point is black (the renderer's reference colour function).
  bool is_black(cv::Point2d p) const;
};

// A classic chessboard given by its inner corners (OpenCV's convention): (inner_cols+1) x
// (inner_rows+1) squares, top-left square black, corner (c, r) at board point (c, r) for
// c = 1..inner_cols, r = 1..inner_rows, id = (r-1)*inner_cols + (c-1) (row-major).
struct PlainBoard {
  int inner_cols = 9;
  int inner_rows = 6;
  double square_mm = 0.0;  // 0 when unknown (detection needs none; calibration does)

  int corner_count() const { return inner_cols * inner_rows; }
  cv::Point2d corner(int id) const {
    return {static_cast<double>(id % inner_cols + 1), static_cast<double>(id / inner_cols + 1)};
  }
  void validate() const;
};

// A ChArUco board as OpenCV's aruco module (4.6) lays it out, in board units (squares, y down,
// origin at the top-left outer corner): cols x rows squares, square (c, r) black when c and r
// have the same parity (top-left black), an ArUco marker of side marker_mm centred in every white
// square, marker ids 0, 1, ... row-major over the white squares; inner corner (c, r), c = 1..cols-1,
// r = 1..rows-1, has id (r-1)*(cols-1) + (c-1) (OpenCV's chessboardCorners order). The markers
// make every corner's id absolute, so a partly hidden board still numbers its visible corners.
struct CharucoBoard {
  int cols = 5;
  int rows = 7;
  double square_mm = 40.0;
  double marker_mm = 30.0;
  std::string dictionary = "DICT_4X4_50";  // one of OpenCV's predefined dictionaries

  int corner_count() const { return (cols - 1) * (rows - 1); }
  int marker_count() const { return (cols * rows) / 2; }
  cv::Point2d corner(int id) const {
    return {static_cast<double>(id % (cols - 1) + 1), static_cast<double>(id / (cols - 1) + 1)};
  }
  // Throws Error(bad_input) for fewer than 3x3 squares, a marker that does not fit its square, an
  // unknown dictionary or one with fewer markers than the board needs.
  void validate() const;
};
// Parses "COLSxROWS:SQUARE_MM:MARKER_MM[:DICT]" and validates; throws Error(usage) naming
// `option` and the text.
CharucoBoard parse_charuco_board(const std::string& text, const std::string& option);

// What a renderer needs to draw a board: its black polygons (whose edges are the only places
// where the colour changes), the white paper it is printed on, and the exact colour function.
struct PrintedShape {
  std::vector<Polygon> ink;
  cv::Rect2d paper;  // board units
  std::vector<cv::Point2d> corners;  // board units, index = id
  bool has_origin = false;
  cv::Point2d origin;
  bool (*is_black)(const void* board, cv::Point2d p) = nullptr;
  const void* board = nullptr;  // the board `is_black` reads; must outlive the shape
  std::shared_ptr<const void> keep_alive;  // owns what `board` points to, when the shape made it
};
PrintedShape printed_shape(const ImprovedBoard& board);
PrintedShape printed_shape(const PlainBoard& board);
PrintedShape printed_shape(const CharucoBoard& board);  // owns its marker bits

// Where the board sits on a page.
struct PagedBoard {
  ImprovedBoard board;
  double page_width_mm = 420.0;
  double page_height_mm = 297.0;
  cv::Point2d board_origin_mm;  // page position of board point (0, 0)

  cv::Point2d to_page_mm(cv::Point2d board_units) const {
    return board_origin_mm + board_units * board.square_mm;
  }
};

// Parses "A3", "A4" (either orientation is chosen to fit) or "WxH" in millimetres.
// Throws Error(usage) naming the text when it is none of these.
struct PageSize {
  double width_mm;
  double height_mm;
};
PageSize parse_page_size(const std::string& text);

// The page (landscape, else portrait) that holds `width_mm` x `height_mm` of content plus the
// printer margins; throws Error(bad_input) naming `what` and both sizes when neither fits.
PageSize turn_page_to_fit(double width_mm, double height_mm, PageSize page, const std::string& what);

// Centres the board on the page, turning the page to landscape or portrait as needed.
// Throws Error(bad_input) when the board does not fit, with both sizes in the message.
PagedBoard place_on_page(const ImprovedBoard& board, PageSize page);

// What every printed sheet carries beside its board, at least kSheetMarginMm from the page's
// edges: a label (goniocal's version, the --board spec that detects it, the squares) and a
// 100 mm check bar to verify the print's scale, below the board or, where there is no room
// there, the label along its left side and the bar along its right.
inline constexpr double kSheetMarginMm = 10.0;
inline constexpr double kCheckBarMm = 100.0;
struct SheetText {
  std::string text;
  cv::Point2d at_mm;      // the baseline's start, page millimetres
  double size_mm = 3.0;   // font size
  bool vertical = false;  // reads bottom to top
};
struct CheckBar {
  cv::Rect2d rect_mm;  // the solid bar, kCheckBarMm long (horizontal or vertical), page millimetres
  bool vertical = false;
};

// A page of black polygons: what the SVG and PDF writers draw, for every kind of board.
struct PageDrawing {
  double width_mm = 0, height_mm = 0;
  cv::Point2d origin_mm;     // page position of board point (0, 0)
  double mm_per_unit = 1.0;  // one board unit (a square) on paper
  std::vector<Polygon> ink;  // board units
  std::string description;   // for the SVG's comment, e.g. "improved chessboard: 6x5 squares of 40 mm"
  std::vector<Polygon> page_ink;  // page millimetres: the check bar and its ticks
  std::vector<SheetText> texts;   // the label
  std::optional<CheckBar> check_bar;
  std::string marks_note;  // why there is no label and check bar (no room), else empty

  cv::Point2d to_page_mm(cv::Point2d board_units) const { return origin_mm + board_units * mm_per_unit; }
  // The smallest distance from the board's ink to the page's edges, millimetres.
  double board_margin_mm() const;
};
// Adds the label (`spec`: the --board text, `what`: the squares in words) and the check bar;
// when neither layout fits with the margins, adds neither and says why in marks_note.
void add_sheet_marks(PageDrawing& drawing, const std::string& spec, const std::string& what);
// board.json's "check_bar" and "label".
void add_sheet_marks_json(nlohmann::ordered_json& j, const PageDrawing& drawing);
// SVG with viewBox and size in millimetres; one-page PDF 1.4 of the same size (points, y up).
std::string drawing_svg(const PageDrawing& drawing);
std::string drawing_pdf(const PageDrawing& drawing);

// The keys every pattern JSON (board.json) starts with: format, version, kind, units, and the
// board's columns and rows of squares.
nlohmann::ordered_json pattern_json_head(const std::string& kind, int cols, int rows);

PageDrawing page_drawing(const PagedBoard& paged);
std::string pattern_svg(const PagedBoard& paged);
std::string pattern_json(const PagedBoard& paged);
std::string pattern_pdf(const PagedBoard& paged);

// A ChArUco board centred on a page: SVG in millimetres, the same drawing as a PDF, and JSON with
// corners [{id, x_mm, y_mm}] in OpenCV's ids, markers [{id, corners_mm}], squares, sizes and
// dictionary. Throws Error(bad_input) when it does not fit the page.
PageDrawing charuco_drawing(const CharucoBoard& board, PageSize page);
std::string charuco_svg(const CharucoBoard& board, PageSize page);
std::string charuco_pdf(const CharucoBoard& board, PageSize page);
std::string charuco_json(const CharucoBoard& board, PageSize page);

}  // namespace goniocal::chessboard
