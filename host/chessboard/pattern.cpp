#include "chessboard/pattern.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>

#include "io/error.h"
#include "io/provenance.h"

namespace goniocal::chessboard {

namespace {

constexpr double kBarGap = 0.5;        // white gap between the content box and a bar, squares
constexpr double kBarThickness = 0.5;  // squares
constexpr double kPageMarginMm = 5.0;  // kept free for printers that cannot print to the edge

Polygon rect_polygon(const cv::Rect2d& r) {
  return {{{r.x, r.y}, {r.x + r.width, r.y}, {r.x + r.width, r.y + r.height}, {r.x, r.y + r.height}}};
}

std::string mm(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4f", v);
  std::string s = buf;
  while (!s.empty() && s.back() == '0') s.pop_back();
  if (!s.empty() && s.back() == '.') s.pop_back();
  return s == "-0" ? "0" : s;
}

}  // namespace

void ImprovedBoard::validate() const {
  if (cols < 3 || rows < 3 || cols > 100 || rows > 100) {
    throw Error(ErrorKind::bad_input, "improved board: " + std::to_string(cols) + "x" +
                                          std::to_string(rows) +
                                          " squares; need 3..100 columns and rows");
  }
  if (!(square_mm > 0.0) || !std::isfinite(square_mm)) {
    throw Error(ErrorKind::bad_input, "improved board: square size must be positive, got " +
                                          std::to_string(square_mm) + " mm");
  }
}

cv::Point2d ImprovedBoard::corner(int id) const {
  int c = id / inner_rows() + 1;
  int r = id % inner_rows() + 1;
  return {static_cast<double>(c), static_cast<double>(r)};
}

std::array<Bar, 4> ImprovedBoard::bars() const {
  cv::Rect2d box = content_box();
  double x0 = box.x, x1 = box.x + box.width, y0 = box.y, y1 = box.y + box.height;
  double g = kBarGap, t = kBarThickness;
  return {{{"top", {x0, y0 - g - t, box.width, t}},
           {"bottom", {x0, y1 + g, box.width, t}},
           {"left", {x0 - g - t, y0, t, box.height}},
           {"right", {x1 + g, y0, t, box.height}}}};
}

std::array<Polygon, 2> ImprovedBoard::hourglass() const {
  cv::Point2d o = origin();
  return {{{{{o.x - 0.5, o.y - 0.5}, {o.x + 0.5, o.y - 0.5}, o}},
           {{{o.x + 0.5, o.y + 0.5}, {o.x - 0.5, o.y + 0.5}, o}}}};
}

std::vector<Polygon> ImprovedBoard::black_polygons() const {
  std::vector<Polygon> out;
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      if ((c + r) % 2 == 0) out.push_back(rect_polygon({double(c), double(r), 1.0, 1.0}));
    }
  }
  for (const Polygon& p : hourglass()) out.push_back(p);
  for (const Bar& b : bars()) out.push_back(rect_polygon(b.rect));
  return out;
}

cv::Rect2d ImprovedBoard::extent() const {
  cv::Rect2d box = content_box();
  double m = kBarGap + kBarThickness;
  return {box.x - m, box.y - m, box.width + 2 * m, box.height + 2 * m};
}

bool ImprovedBoard::is_black(cv::Point2d p) const {
  if (p.x >= 0.0 && p.x < cols && p.y >= 0.0 && p.y < rows) {
    auto c = static_cast<int>(std::floor(p.x));
    auto r = static_cast<int>(std::floor(p.y));
    return (c + r) % 2 == 0;
  }
  for (const Bar& b : bars()) {
    if (b.rect.contains(p)) return true;
  }
  // Hourglass: |dx| <= |dy| <= 1/2 around the origin.
  cv::Point2d d = p - origin();
  return std::abs(d.y) <= 0.5 && std::abs(d.x) <= std::abs(d.y);
}

void PlainBoard::validate() const {
  if (inner_cols < 2 || inner_rows < 2 || inner_cols > 200 || inner_rows > 200) {
    throw Error(ErrorKind::bad_input, "plain board: " + std::to_string(inner_cols) + "x" +
                                          std::to_string(inner_rows) +
                                          " inner corners; need 2..200 in each direction");
  }
  if (square_mm < 0.0 || !std::isfinite(square_mm)) {
    throw Error(ErrorKind::bad_input, "plain board: square size must be positive");
  }
}

PrintedShape printed_shape(const ImprovedBoard& board) {
  PrintedShape shape;
  shape.ink = board.black_polygons();
  cv::Rect2d ext = board.extent();
  shape.paper = {ext.x - 0.5, ext.y - 0.5, ext.width + 1.0, ext.height + 1.0};
  for (int id = 0; id < board.corner_count(); ++id) shape.corners.push_back(board.corner(id));
  shape.has_origin = true;
  shape.origin = board.origin();
  shape.board = &board;
  shape.is_black = [](const void* b, cv::Point2d p) {
    return static_cast<const ImprovedBoard*>(b)->is_black(p);
  };
  return shape;
}

PrintedShape printed_shape(const PlainBoard& board) {
  PrintedShape shape;
  int cols = board.inner_cols + 1, rows = board.inner_rows + 1;
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      if ((c + r) % 2 == 0) shape.ink.push_back(rect_polygon({double(c), double(r), 1.0, 1.0}));
    }
  }
  shape.paper = {-0.75, -0.75, cols + 1.5, rows + 1.5};
  for (int id = 0; id < board.corner_count(); ++id) shape.corners.push_back(board.corner(id));
  shape.board = &board;
  shape.is_black = [](const void* b, cv::Point2d p) {
    const auto* plain = static_cast<const PlainBoard*>(b);
    if (p.x < 0.0 || p.y < 0.0 || p.x >= plain->inner_cols + 1 || p.y >= plain->inner_rows + 1) {
      return false;
    }
    return (static_cast<int>(std::floor(p.x)) + static_cast<int>(std::floor(p.y))) % 2 == 0;
  };
  return shape;
}

PageSize parse_page_size(const std::string& text) {
  std::string t = text;
  std::transform(t.begin(), t.end(), t.begin(), [](unsigned char ch) { return std::toupper(ch); });
  if (t == "A3") return {420.0, 297.0};
  if (t == "A4") return {297.0, 210.0};
  double w = 0, h = 0;
  char x = 0;
  std::istringstream in(t);
  if (in >> w >> x >> h && x == 'X' && in.peek() == EOF && w > 0 && h > 0) return {w, h};
  throw Error(ErrorKind::usage,
              "--page: expected A3, A4 or WIDTHxHEIGHT in millimetres, got '" + text + "'");
}

PageSize turn_page_to_fit(double width_mm, double height_mm, PageSize page, const std::string& what) {
  const double need_w = width_mm + 2 * kPageMarginMm, need_h = height_mm + 2 * kPageMarginMm;
  double w = std::max(page.width_mm, page.height_mm), h = std::min(page.width_mm, page.height_mm);
  if (need_w > w || need_h > h) std::swap(w, h);  // try portrait
  if (need_w > w || need_h > h) {
    char buf[240];
    std::snprintf(buf, sizeof buf,
                  "pattern: %s needs %.1f x %.1f mm (margins included) and does not fit "
                  "a %.1f x %.1f mm page; choose smaller squares or a larger --page",
                  what.c_str(), need_w, need_h, page.width_mm, page.height_mm);
    throw Error(ErrorKind::bad_input, buf);
  }
  return {w, h};
}

PagedBoard place_on_page(const ImprovedBoard& board, PageSize page) {
  board.validate();
  cv::Rect2d ext = board.extent();
  const PageSize turned = turn_page_to_fit(ext.width * board.square_mm, ext.height * board.square_mm, page, "the board");
  const double w = turned.width_mm, h = turned.height_mm;
  PagedBoard paged{board, w, h, {}};
  cv::Point2d ext_centre(ext.x + ext.width / 2, ext.y + ext.height / 2);
  paged.board_origin_mm = cv::Point2d(w / 2, h / 2) - ext_centre * board.square_mm;
  return paged;
}

std::string drawing_svg(const PageDrawing& drawing) {
  std::ostringstream svg;
  svg << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << mm(drawing.width_mm)
      << "mm\" height=\"" << mm(drawing.height_mm) << "mm\" viewBox=\"0 0 "
      << mm(drawing.width_mm) << ' ' << mm(drawing.height_mm) << "\">\n"
      << "<!-- goniocal " << drawing.description << "; print at 100% scale -->\n"
      << "<rect x=\"0\" y=\"0\" width=\"" << mm(drawing.width_mm) << "\" height=\""
      << mm(drawing.height_mm) << "\" fill=\"#fff\"/>\n<g fill=\"#000\" shape-rendering=\"crispEdges\">\n";
  for (const Polygon& poly : drawing.ink) {
    svg << "<polygon points=\"";
    for (std::size_t i = 0; i < poly.vertices.size(); ++i) {
      cv::Point2d p = drawing.to_page_mm(poly.vertices[i]);
      svg << (i ? " " : "") << mm(p.x) << ',' << mm(p.y);
    }
    svg << "\"/>\n";
  }
  for (const Polygon& poly : drawing.page_ink) {
    svg << "<polygon points=\"";
    for (std::size_t i = 0; i < poly.vertices.size(); ++i) {
      svg << (i ? " " : "") << mm(poly.vertices[i].x) << ',' << mm(poly.vertices[i].y);
    }
    svg << "\"/>\n";
  }
  svg << "</g>\n";
  for (const SheetText& t : drawing.texts) {
    svg << "<text x=\"" << mm(t.at_mm.x) << "\" y=\"" << mm(t.at_mm.y) << "\" font-size=\"" << mm(t.size_mm)
        << "\" font-family=\"DejaVu Sans, Helvetica, Arial, sans-serif\" fill=\"#000\"";
    if (t.vertical) svg << " transform=\"rotate(-90 " << mm(t.at_mm.x) << ' ' << mm(t.at_mm.y) << ")\"";
    svg << '>';
    for (char c : t.text) {
      if (c == '&') svg << "&amp;";
      else if (c == '<') svg << "&lt;";
      else if (c == '>') svg << "&gt;";
      else svg << c;
    }
    svg << "</text>\n";
  }
  svg << "</svg>\n";
  return svg.str();
}

namespace {

// The bounding box of the board's ink on the page, millimetres.
cv::Rect2d ink_box_mm(const PageDrawing& d) {
  double x0 = d.width_mm, y0 = d.height_mm, x1 = 0, y1 = 0;
  for (const Polygon& poly : d.ink) {
    for (const cv::Point2d& v : poly.vertices) {
      const cv::Point2d p = d.to_page_mm(v);
      x0 = std::min(x0, p.x), y0 = std::min(y0, p.y), x1 = std::max(x1, p.x), y1 = std::max(y1, p.y);
    }
  }
  return {x0, y0, x1 - x0, y1 - y0};
}

}  // namespace

double PageDrawing::board_margin_mm() const {
  const cv::Rect2d box = ink_box_mm(*this);
  return std::min({box.x, box.y, width_mm - box.x - box.width, height_mm - box.y - box.height});
}

void add_sheet_marks(PageDrawing& d, const std::string& spec, const std::string& what) {
  const cv::Rect2d box = ink_box_mm(d);
  constexpr double m = kSheetMarginMm, clearance = 4.0, text = 3.0, tick = 2.0, bar = 1.0, tick_width = 0.5;
  const std::string label = "goniocal " + io::build_info().version + "  |  --board " + spec + "  |  " + what +
                            "  |  print at 100 %: the bar is 100 mm long";
  const double below = d.height_mm - box.y - box.height, left = box.x, right = d.width_mm - box.x - box.width;
  const double need_below = m + clearance + text + 1.0 + tick + bar, need_left = m + clearance + text,
               need_right = m + clearance + tick + bar;
  // Both are centred on the board's side: their ends stay far from the corners where the board's
  // bars meet, so the detector never takes them for one of its four bars.
  const double label_mm = 0.52 * text * static_cast<double>(label.size());  // about, in a sans-serif font
  if (below >= need_below && d.width_mm - 2 * m >= kCheckBarMm) {
    // Below the board: the bar on the bottom margin, its ticks every 10 mm above it, the label above them.
    const double centre = box.x + box.width / 2;
    const double bx = std::clamp(centre - kCheckBarMm / 2, m, d.width_mm - m - kCheckBarMm), by = d.height_mm - m - bar;
    d.check_bar = CheckBar{{bx, by, kCheckBarMm, bar}, false};
    d.page_ink.push_back(rect_polygon(d.check_bar->rect_mm));
    for (int k = 0; k <= 10; ++k) {
      const double x = bx + 10.0 * k - (k == 0 ? 0 : k == 10 ? tick_width : tick_width / 2);
      d.page_ink.push_back(rect_polygon({x, by - tick, tick_width, tick}));
    }
    d.texts.push_back({label, {std::max(m, centre - label_mm / 2), by - tick - 1.0}, text, false});
    return;
  }
  if (left >= need_left && right >= need_right && d.height_mm - 2 * m >= kCheckBarMm) {
    // Beside it: the bar along the right margin with its ticks towards the board, the label
    // along the left margin reading upwards.
    const double centre = box.y + box.height / 2, bx = d.width_mm - m - bar;
    const double bottom = std::clamp(centre + kCheckBarMm / 2, m + kCheckBarMm, d.height_mm - m);
    d.check_bar = CheckBar{{bx, bottom - kCheckBarMm, bar, kCheckBarMm}, true};
    d.page_ink.push_back(rect_polygon(d.check_bar->rect_mm));
    for (int k = 0; k <= 10; ++k) {
      const double y = bottom - 10.0 * k - (k == 0 ? tick_width : k == 10 ? 0 : tick_width / 2);
      d.page_ink.push_back(rect_polygon({bx - tick, y, tick, tick_width}));
    }
    d.texts.push_back({label, {m + 0.8 * text, std::min(d.height_mm - m, centre + label_mm / 2)}, text, true});
    return;
  }
  char buf[400];
  std::snprintf(buf, sizeof buf,
                "no room for the label and the 100 mm check bar %g mm from the page's edges: the board leaves %.1f mm "
                "below it and %.1f / %.1f mm beside it (needed: %.1f below, or %.1f and %.1f beside); smaller squares "
                "or a larger --page make room",
                m, below, left, right, need_below, need_left, need_right);
  d.marks_note = buf;
}

void add_sheet_marks_json(nlohmann::ordered_json& j, const PageDrawing& drawing) {
  if (drawing.check_bar) {
    const cv::Rect2d& r = drawing.check_bar->rect_mm;
    j["check_bar"] = {{"length_mm", kCheckBarMm}, {"vertical", drawing.check_bar->vertical}, {"x_mm", r.x},
                      {"y_mm", r.y},             {"width_mm", r.width},                     {"height_mm", r.height}};
  }
  if (!drawing.texts.empty()) j["label"] = drawing.texts.front().text;
  j["board_margin_mm"] = drawing.board_margin_mm();
}


PageDrawing page_drawing(const PagedBoard& paged) {
  const ImprovedBoard& b = paged.board;
  const std::string squares = std::to_string(b.cols) + "x" + std::to_string(b.rows) + " squares of " + mm(b.square_mm) + " mm";
  PageDrawing drawing{paged.page_width_mm, paged.page_height_mm, paged.board_origin_mm, b.square_mm, b.black_polygons(),
                      "improved chessboard: " + squares, {}, {}, {}, {}};
  add_sheet_marks(drawing, "improved:" + std::to_string(b.cols) + "x" + std::to_string(b.rows) + ":" + mm(b.square_mm),
                  "improved chessboard, " + squares);
  return drawing;
}

std::string pattern_svg(const PagedBoard& paged) { return drawing_svg(page_drawing(paged)); }

nlohmann::ordered_json pattern_json_head(const std::string& kind, int cols, int rows) {
  nlohmann::ordered_json j;
  j["format"] = "goniocal-chessboard-pattern";
  j["version"] = 1;
  j["kind"] = kind;
  j["units"] = "mm, SVG frame: origin at the page's top-left corner, x right, y down";
  j["cols"] = cols;
  j["rows"] = rows;
  return j;
}

std::string pattern_json(const PagedBoard& paged) {
  const ImprovedBoard& b = paged.board;
  nlohmann::ordered_json j = pattern_json_head("improved", b.cols, b.rows);
  j["inner_cols"] = b.inner_cols();
  j["inner_rows"] = b.inner_rows();
  j["square_mm"] = b.square_mm;
  j["page"] = {{"width_mm", paged.page_width_mm}, {"height_mm", paged.page_height_mm}};
  j["numbering"] =
      "line L is the long row through the origin mark; its corners get ids 0, " +
      std::to_string(b.inner_rows()) + ", ... by distance from the origin; from each, the corners "
      "of its short line follow by distance from L: id = (c-1)*" + std::to_string(b.inner_rows()) +
      " + (r-1)";
  nlohmann::ordered_json corners = nlohmann::ordered_json::array();
  for (int id = 0; id < b.corner_count(); ++id) {
    cv::Point2d p = paged.to_page_mm(b.corner(id));
    corners.push_back({{"id", id}, {"x_mm", p.x}, {"y_mm", p.y}});
  }
  j["corners"] = corners;
  cv::Point2d o = paged.to_page_mm(b.origin());
  j["origin"] = {{"x_mm", o.x}, {"y_mm", o.y}, {"hourglass_side_mm", b.square_mm}};
  nlohmann::ordered_json bars = nlohmann::ordered_json::array();
  for (const Bar& bar : b.bars()) {
    cv::Point2d tl = paged.to_page_mm(bar.rect.tl());
    bars.push_back({{"name", bar.name},
                    {"x_mm", tl.x},
                    {"y_mm", tl.y},
                    {"width_mm", bar.rect.width * b.square_mm},
                    {"height_mm", bar.rect.height * b.square_mm}});
  }
  j["bars"] = bars;
  add_sheet_marks_json(j, page_drawing(paged));
  return j.dump(2) + "\n";
}

// A one-page PDF 1.4 with the polygons filled in black: simple enough to write directly,
// which avoids a converter dependency. Coordinates in points, y up.
std::string drawing_pdf(const PageDrawing& drawing) {
  constexpr double kPointsPerMm = 72.0 / 25.4;
  std::ostringstream content;
  content << "0 g\n";
  for (const Polygon& poly : drawing.ink) {
    for (std::size_t i = 0; i < poly.vertices.size(); ++i) {
      cv::Point2d p = drawing.to_page_mm(poly.vertices[i]);
      content << mm(p.x * kPointsPerMm) << ' ' << mm((drawing.height_mm - p.y) * kPointsPerMm)
              << (i ? " l\n" : " m\n");
    }
    content << "h f\n";
  }
  for (const Polygon& poly : drawing.page_ink) {
    for (std::size_t i = 0; i < poly.vertices.size(); ++i) {
      const cv::Point2d& p = poly.vertices[i];
      content << mm(p.x * kPointsPerMm) << ' ' << mm((drawing.height_mm - p.y) * kPointsPerMm) << (i ? " l\n" : " m\n");
    }
    content << "h f\n";
  }
  for (const SheetText& t : drawing.texts) {
    std::string escaped;
    for (char c : t.text) {
      if (c == '(' || c == ')' || c == '\\') escaped += '\\';
      escaped += c;
    }
    const std::string x = mm(t.at_mm.x * kPointsPerMm), y = mm((drawing.height_mm - t.at_mm.y) * kPointsPerMm);
    content << "BT /F1 " << mm(t.size_mm * kPointsPerMm) << " Tf " << (t.vertical ? "0 1 -1 0 " : "1 0 0 1 ") << x << ' '
            << y << " Tm (" << escaped << ") Tj ET\n";
  }
  std::string stream = content.str();

  std::vector<std::string> objects = {
      "<< /Type /Catalog /Pages 2 0 R >>",
      "<< /Type /Pages /Kids [3 0 R] /Count 1 >>",
      "<< /Type /Page /Parent 2 0 R /MediaBox [0 0 " + mm(drawing.width_mm * kPointsPerMm) +
          " " + mm(drawing.height_mm * kPointsPerMm) + "] /Contents 4 0 R /Resources << /Font << /F1 5 0 R >> >> >>",
      "<< /Length " + std::to_string(stream.size()) + " >>\nstream\n" + stream + "endstream",
      "<< /Type /Font /Subtype /Type1 /BaseFont /Helvetica /Encoding /WinAnsiEncoding >>",
  };
  std::string pdf = "%PDF-1.4\n";
  std::vector<std::size_t> offsets;
  for (std::size_t i = 0; i < objects.size(); ++i) {
    offsets.push_back(pdf.size());
    pdf += std::to_string(i + 1) + " 0 obj\n" + objects[i] + "\nendobj\n";
  }
  std::size_t xref = pdf.size();
  pdf += "xref\n0 " + std::to_string(objects.size() + 1) + "\n0000000000 65535 f \n";
  for (std::size_t off : offsets) {
    char line[24];
    std::snprintf(line, sizeof line, "%010zu 00000 n \n", off);
    pdf += line;
  }
  pdf += "trailer\n<< /Size " + std::to_string(objects.size() + 1) + " /Root 1 0 R >>\nstartxref\n" +
         std::to_string(xref) + "\n%%EOF\n";
  return pdf;
}

std::string pattern_pdf(const PagedBoard& paged) { return drawing_pdf(page_drawing(paged)); }

}  // namespace goniocal::chessboard
