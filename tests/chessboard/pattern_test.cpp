// The printable pattern: SVG, JSON and PDF agree with each other and with the numbering rule.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <regex>

#include "chessboard/pattern.h"
#include "io/error.h"

namespace goniocal::chessboard {
namespace {

PagedBoard published() { return place_on_page(ImprovedBoard{}, parse_page_size("A3")); }

TEST(Pattern, JsonHoldsThePublishedBoard) {
  auto j = nlohmann::json::parse(pattern_json(published()));
  EXPECT_EQ(j["cols"], 6);
  EXPECT_EQ(j["rows"], 5);
  EXPECT_EQ(j["square_mm"], 40.0);
  ASSERT_EQ(j["corners"].size(), 20u);
  EXPECT_EQ(j["bars"].size(), 4u);
  EXPECT_DOUBLE_EQ(j["page"]["width_mm"], 420.0);
}

// The published rule: the corners of line L (through the origin) are 0, 4, 8, 12, 16 by
// distance from the origin; each short line continues by distance from L.
TEST(Pattern, NumberingFollowsThePublishedRule) {
  auto j = nlohmann::json::parse(pattern_json(published()));
  cv::Point2d origin(j["origin"]["x_mm"], j["origin"]["y_mm"]);
  std::vector<cv::Point2d> c;
  for (const auto& corner : j["corners"]) c.emplace_back(corner["x_mm"], corner["y_mm"]);
  cv::Point2d along = (c[16] - c[0]) / cv::norm(c[16] - c[0]);
  for (int k = 0; k < 5; ++k) {
    cv::Point2d p = c[4 * k] - origin;
    EXPECT_NEAR(p.x * along.y - p.y * along.x, 0.0, 1e-9) << "corner " << 4 * k << " is on L";
    if (k > 0) {
      EXPECT_GT(cv::norm(c[4 * k] - origin), cv::norm(c[4 * (k - 1)] - origin));
    }
    for (int r = 1; r < 4; ++r) {
      cv::Point2d q = c[4 * k + r] - c[4 * k];
      double dist_l = std::abs(q.x * along.y - q.y * along.x);
      EXPECT_NEAR(dist_l, 40.0 * r, 1e-9);
      EXPECT_NEAR(q.dot(along), 0.0, 1e-9);
    }
  }
  EXPECT_NEAR(cv::norm(c[0] - origin), 80.0, 1e-9);
}

TEST(Pattern, SvgIsInMillimetresAndMatchesTheJson) {
  PagedBoard paged = published();
  std::string svg = pattern_svg(paged);
  EXPECT_NE(svg.find("width=\"420mm\" height=\"297mm\" viewBox=\"0 0 420 297\""), std::string::npos);
  // Every corner of the JSON is a vertex shared by two black squares in the SVG.
  auto j = nlohmann::json::parse(pattern_json(paged));
  for (const auto& corner : j["corners"]) {
    char needle[64];
    std::snprintf(needle, sizeof needle, "%g,%g", double(corner["x_mm"]), double(corner["y_mm"]));
    std::size_t count = 0;
    for (std::size_t pos = svg.find(needle); pos != std::string::npos; pos = svg.find(needle, pos + 1)) ++count;
    EXPECT_EQ(count, 2u) << needle;
  }
  std::regex polygon("<polygon ");
  auto n = std::distance(std::sregex_iterator(svg.begin(), svg.end(), polygon), std::sregex_iterator());
  EXPECT_EQ(n, 15 + 2 + 4 + 1 + 11);  // black squares, hourglass triangles, bars, the check bar and its ticks
}

TEST(Pattern, PdfIsOnePageOfTheRightSize) {
  std::string pdf = pattern_pdf(published());
  EXPECT_EQ(pdf.rfind("%PDF-1.4", 0), 0u);
  EXPECT_NE(pdf.find("/MediaBox [0 0 1190.5512 841.8898]"), std::string::npos);
  EXPECT_NE(pdf.find("%%EOF"), std::string::npos);
  std::size_t xref = pdf.find("\nxref\n");
  ASSERT_NE(xref, std::string::npos);
  EXPECT_NE(pdf.find("startxref\n" + std::to_string(xref + 1)), std::string::npos);
}

TEST(Pattern, ColourFunctionAgreesWithPolygons) {
  ImprovedBoard b;
  EXPECT_TRUE(b.is_black({0.5, 0.5}));
  EXPECT_FALSE(b.is_black({1.5, 0.5}));
  EXPECT_TRUE(b.is_black({-1.0, 0.7}));   // hourglass, upper triangle
  EXPECT_FALSE(b.is_black({-1.3, 1.0}));  // hourglass, white side
  EXPECT_TRUE(b.is_black({2.0, -0.75}));  // top bar
}

TEST(Pattern, OtherSizesAndPagesAndRefusals) {
  PagedBoard a4 = place_on_page(ImprovedBoard{8, 6, 20}, parse_page_size("A4"));
  EXPECT_EQ(nlohmann::json::parse(pattern_json(a4))["corners"].size(), 35u);
  EXPECT_THROW(place_on_page(ImprovedBoard{6, 5, 60}, parse_page_size("A4")), Error);
  EXPECT_THROW(parse_page_size("B5"), Error);
  EXPECT_THROW(place_on_page(ImprovedBoard{2, 5, 40}, parse_page_size("A3")), Error);
  PageSize custom = parse_page_size("500x400");
  EXPECT_DOUBLE_EQ(custom.width_mm, 500);
}

}  // namespace
}  // namespace goniocal::chessboard
