// The report's figures keep the properties a reader relies on (issue 16, "Pictures a user
// trusts"): image plots have the sensor's aspect, ticks are round numbers, legends lie off the
// data, colour has a colour bar, vector plots a drawn reference arrow, and the distortion map
// hatches where no observation was. Results come from real simulated solves of a 640x480 camera.
#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/core.hpp>
#include <string>

#include "calib/rotary_solver.h"
#include "calib/simulate.h"
#include "report/figures.h"
#include "report/plot.h"

namespace goniocal::report {
namespace {

// A 640x480 camera (25 mm, 5.5 um: +-4 degrees across) seen over +-`half_range_deg` of the table.
calib::CalibrationResult solve_vga(double half_range_deg, double step_deg) {
  calib::SimulationConfig config;
  config.camera = {640, 480, 5.5, 25};
  config.intrinsics = model::nominal_intrinsics(640, 480, 5.5, 25);
  config.intrinsics[model::k1] = -0.3;
  config.intrinsics[model::u0] += 3.0;
  config.psi = config.phi = calib::AngleGrid{-half_range_deg, half_range_deg, step_deg};
  config.noise_px = 0.05;
  const calib::Simulation sim = calib::simulate(config);
  calib::SolveOptions options;
  options.allow_b1 = false;
  return calib::solve_rotary(calib::ObservationSet{"vga", sim.observations}, config.camera, options);
}

const calib::CalibrationResult& full_field() {
  static const calib::CalibrationResult r = solve_vga(3.0, 0.5);
  return r;
}

const Figure& figure(const std::vector<Figure>& figures, const std::string& file) {
  for (const auto& f : figures)
    if (f.file == file) return f;
  throw std::runtime_error("no figure " + file);
}

bool is_round_step(double step) {
  const double mantissa = step / std::pow(10.0, std::floor(std::log10(step) + 1e-12));
  return std::abs(mantissa - 1) < 1e-9 || std::abs(mantissa - 2) < 1e-9 || std::abs(mantissa - 5) < 1e-9;
}

void expect_round_ticks(const std::vector<double>& ticks, const std::string& what) {
  ASSERT_GE(ticks.size(), 2u) << what;
  const double step = ticks[1] - ticks[0];
  EXPECT_TRUE(is_round_step(step)) << what << ": step " << step;
  for (double t : ticks) {
    const double k = t / step;
    EXPECT_NEAR(k, std::round(k), 1e-9) << what << ": tick " << t << " is not a multiple of " << step;
  }
}

TEST(ReportFigures, NiceTicksAreRoundNumbersInsideTheRange) {
  EXPECT_EQ(nice_ticks(-0.5, 639.5, 6), (std::vector<double>{0, 100, 200, 300, 400, 500, 600}));
  EXPECT_EQ(nice_ticks(-0.5, 2047.5, 6), (std::vector<double>{0, 500, 1000, 1500, 2000}));
  for (auto [lo, hi] : {std::pair{-12.6, 12.6}, std::pair{4544.1, 4547.3}, std::pair{0.0, 0.00037}, std::pair{-1.0, 1.0},
                        std::pair{3.1, 3.2}}) {
    const auto ticks = nice_ticks(lo, hi, 5);
    expect_round_ticks(ticks, std::to_string(lo) + ".." + std::to_string(hi));
    for (double t : ticks) EXPECT_TRUE(t >= lo && t <= hi) << t;
  }
  EXPECT_EQ(tick_label(100, 100), "100");
  EXPECT_EQ(tick_label(0.30000000000000004, 0.1), "0.3");
  EXPECT_EQ(tick_label(4545, 0.5), "4545.0");
  EXPECT_EQ(nice_number(0.037), 0.05);
  EXPECT_EQ(nice_number(0.013), 0.01);
}

TEST(ReportFigures, ImagePlotsHaveTheSensorsAspect) {
  const auto figures = draw_figures(full_field());
  for (const char* file : {"spots.png", "residuals_image.png", "distortion.png"}) {
    const Canvas& c = figure(figures, file).canvas;
    EXPECT_NEAR(c.unit_aspect(), 1.0, 0.01) << file;
    EXPECT_NEAR(static_cast<double>(c.frame().width) / c.frame().height, 640.0 / 480.0, 0.01) << file;
    EXPECT_LE(c.frame().y + c.frame().height, c.image().rows) << file;
  }
}

TEST(ReportFigures, EveryAxisHasRoundTicksAndEveryLegendIsOffTheData) {
  const auto figures = draw_figures(full_field());
  for (const auto& f : figures) {
    const Canvas& c = f.canvas;
    if (c.frame().area() > 0) {
      expect_round_ticks(c.x_ticks(), f.file + " x");
      expect_round_ticks(c.y_ticks(), f.file + " y");
    }
    EXPECT_FALSE(c.legend_boxes().empty()) << f.file;
    for (const cv::Rect& box : c.legend_boxes()) {
      EXPECT_EQ((box & c.frame()).area(), 0) << f.file << ": a legend covers the data";
      EXPECT_TRUE((box & cv::Rect(0, 0, c.image().cols, c.image().rows)) == box) << f.file << ": a legend leaves the image";
    }
  }
}

TEST(ReportFigures, VectorPlotsDrawAReferenceArrowOfARoundLength) {
  const auto figures = draw_figures(full_field());
  for (const char* file : {"residuals_image.png", "residuals_table.png", "distortion.png"}) {
    const Canvas& c = figure(figures, file).canvas;
    ASSERT_TRUE(c.reference()) << file;
    const ReferenceArrow& ref = *c.reference();
    EXPECT_TRUE(is_round_step(ref.value)) << file << ": key " << ref.value;
    EXPECT_EQ(ref.unit, "px");
    EXPECT_NEAR(ref.to.x - ref.from.x, ref.length_px, 0.5) << file;
    EXPECT_GE(ref.length_px, 10) << file;
    EXPECT_EQ((cv::Rect(ref.from, ref.to + cv::Point(1, 1)) & c.frame()).area(), 0) << file;
    // It is drawn: the pixels along it are not background.
    int drawn = 0;
    for (int x = ref.from.x; x < ref.to.x; ++x) drawn += c.image().at<cv::Vec3b>(ref.from.y, x) != cv::Vec3b(255, 255, 255);
    EXPECT_GE(drawn, ref.to.x - ref.from.x - 2) << file;
  }
}

TEST(ReportFigures, TheCorrelationMapHasAColourBarFromMinusOneToOne) {
  const auto figures = draw_figures(full_field());
  const Canvas& c = figure(figures, "uncertainty.png").canvas;
  ASSERT_EQ(c.colour_bars().size(), 1u);
  const ColourBar& bar = c.colour_bars()[0];
  EXPECT_EQ(bar.lo, -1);
  EXPECT_EQ(bar.hi, 1);
  expect_round_ticks(bar.ticks, "colour bar");
  // The top of the bar is the colour of +1, the bottom that of -1, the middle white.
  auto at = [&](double t) {
    const int y = bar.rect.y + static_cast<int>((1 - t) * (bar.rect.height - 1));
    return c.image().at<cv::Vec3b>(std::clamp(y, bar.rect.y + 1, bar.rect.y + bar.rect.height - 2), bar.rect.x + bar.rect.width / 2);
  };
  auto near = [](cv::Vec3b a, cv::Scalar b) { return std::abs(a[0] - b[0]) + std::abs(a[1] - b[1]) + std::abs(a[2] - b[2]) < 30; };
  EXPECT_TRUE(near(at(1), diverging(1)));
  EXPECT_TRUE(near(at(0), diverging(0)));
  EXPECT_TRUE(near(at(0.5), diverging(0.5)));
}

// The share of a frame patch painted with the hatch's background grey.
double hatched_share(const Canvas& c, double u0, double v0, double u1, double v1) {
  const cv::Point a(c.to_pixel(u0, v0)), b(c.to_pixel(u1, v1));
  int grey = 0, all = 0;
  for (int y = a.y; y < b.y; ++y)
    for (int x = a.x; x < b.x; ++x, ++all) grey += c.image().at<cv::Vec3b>(y, x) == cv::Vec3b(215, 215, 215);
  return all > 0 ? static_cast<double>(grey) / all : 0;
}

TEST(ReportFigures, TheDistortionMapHatchesWhereTheDataNeverReached) {
  // +-1.5 degrees of table: the spots cover the middle half of the 640x480 image only.
  const calib::CalibrationResult centre = solve_vga(1.5, 0.25);
  const auto figures = draw_figures(centre);
  const Canvas& c = figure(figures, "distortion.png").canvas;
  EXPECT_TRUE(c.shaded());
  EXPECT_GT(hatched_share(c, 0, 0, 80, 60), 0.6) << "the top-left corner had no observations";
  EXPECT_GT(hatched_share(c, 560, 420, 639, 479), 0.6) << "the bottom-right corner had no observations";
  EXPECT_LT(hatched_share(c, 280, 200, 360, 280), 0.01) << "the centre is where the data were";
  // Observations over the whole image: nothing is hatched there.
  const auto full_figures = draw_figures(full_field());
  const Canvas& full = figure(full_figures, "distortion.png").canvas;
  EXPECT_LT(hatched_share(full, 100, 100, 540, 380), 0.01);
}

}  // namespace
}  // namespace goniocal::report
