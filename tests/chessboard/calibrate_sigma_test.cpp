// The chessboard calibration's sigmas are honest: over a fixed-seed set of synthetic calibrations
// through the published camera, the errors against the truth scatter as the reported std says,
// both when the corner errors are independent and when they are correlated within a view (as a
// detector's are), where the covariance alone is optimistic.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <opencv2/calib3d.hpp>
#include <random>

#include "calib/result.h"
#include "calib/simulate.h"
#include "chessboard/calibrate.h"
#include "chessboard/render.h"

namespace goniocal::chessboard {
namespace {

// Corner error model: i.i.d. Gaussian `iid_px` per coordinate plus, per view, a random affine
// field over the board (2x2 matrix with N(0, affine_px) entries, per board square from the
// board's centre): the kind of error a view shares through its blur, tilt and sampling.
struct ErrorModel {
  double iid_px = 0;
  double affine_px = 0;
};

// Per parameter (ax, ay, u0, v0), the RMS over `trials` of (estimate - truth) / sigma, for the
// reported std and the covariance's.
struct Scatter {
  double reported = 0, covariance = 0, jackknife = 0;
};

// Ten random views of the 9x7 board of 30 mm through the published camera (b2 = 4.4e-5), the
// true corners moved by `errors`.
std::vector<CalibrationView> views_with(const ErrorModel& errors, std::mt19937& rng, const std::string& trial) {
  const model::Intrinsics truth = calib::published_intrinsics();
  const calib::CameraSpec camera = calib::published_camera();
  const ImprovedBoard board{9, 7, 30.0};
  std::normal_distribution<double> gauss(0, 1);
  std::vector<CalibrationView> views;
  for (int k = 0; k < 10; ++k) {
    const auto view = random_calibration_view(truth, board, rng);
    const cv::Matx22d affine(gauss(rng), gauss(rng), gauss(rng), gauss(rng));
    CalibrationView v{trial + "v" + std::to_string(k), {camera.width, camera.height}, {}};
    for (int id = 0; id < board.corner_count(); ++id) {
      const cv::Point2d b = board.corner(id);
      cv::Point2d px;
      if (!view->board_to_pixel(b, px)) continue;
      const cv::Vec2d field = affine * cv::Vec2d(b.x - board.cols / 2.0, b.y - board.rows / 2.0) * errors.affine_px;
      px += cv::Point2d(field[0] + errors.iid_px * gauss(rng), field[1] + errors.iid_px * gauss(rng));
      v.corners.push_back({id, px, 0.0});
    }
    views.push_back(v);
  }
  return views;
}

const BoardSpec& board_spec() {
  static const BoardSpec spec = parse_board_spec("improved:9x7:30");
  return spec;
}

Scatter scatter(const ErrorModel& errors, int trials, unsigned seed) {
  const model::Intrinsics truth = calib::published_intrinsics();
  std::mt19937 rng(seed);
  double z_reported = 0, z_covariance = 0, z_jackknife = 0;
  int n = 0;
  for (int t = 0; t < trials; ++t) {
    const std::vector<CalibrationView> views = views_with(errors, rng, "t" + std::to_string(t));
    const calib::CalibrationResult r = calibrate_zhang(views, board_spec()).result;
    EXPECT_TRUE(r.std_covariance && r.std_jackknife) << "trial " << t;
    if (!r.std_covariance || !r.std_jackknife) continue;
    for (int p : {model::ax, model::ay, model::u0, model::v0}) {
      const auto i = static_cast<std::size_t>(p);
      const double e = r.intrinsics[i] - truth[i];
      z_reported += std::pow(e / r.std[i], 2);
      z_covariance += std::pow(e / (*r.std_covariance)[i], 2);
      z_jackknife += std::pow(e / (*r.std_jackknife)[i], 2);
      ++n;
    }
  }
  const Scatter out{std::sqrt(z_reported / n), std::sqrt(z_covariance / n), std::sqrt(z_jackknife / n)};
  std::printf("RMS error/sigma over %d trials x 4 parameters: reported %.3f, covariance %.3f, jackknife %.3f\n", trials,
              out.reported, out.covariance, out.jackknife);
  return out;
}

// Independent corner errors: the covariance is right, and the reported std (the larger of it and
// the jackknife) is not needlessly pessimistic either.
TEST(CalibrateSigma, IndependentCornerErrorsScatterAsReported) {
  const Scatter s = scatter({0.02, 0.0}, 12, 11);
  EXPECT_GT(s.covariance, 0.6);
  EXPECT_LT(s.covariance, 1.5);
  EXPECT_GT(s.reported, 0.5);
  EXPECT_LT(s.reported, 1.4);
}

// Errors shared within a view: the covariance sigma is optimistic by about 2 or more (the
// failure this test guards against), the reported std is not.
TEST(CalibrateSigma, CorrelatedCornerErrorsScatterAsReported) {
  const Scatter s = scatter({0.005, 0.01}, 12, 12);
  EXPECT_GT(s.covariance, 2.0) << "the error model no longer defeats the covariance: the test lost its point";
  EXPECT_GT(s.reported, 0.5);
  EXPECT_LT(s.reported, 1.5);
}

// The published camera has b2 = 4.4e-5: holding b2 at 0 (the default before issue 7's
// measurements) biases the focal length by far more than any sigma says, even from nearly exact
// corners; the default tries b2 free and recovers it.
TEST(CalibrateSigma, HoldingB2BiasesTheFocalLengthTheDefaultFreesIt) {
  std::mt19937 rng(5);
  const std::vector<CalibrationView> views = views_with({0.0005, 0.0}, rng, "exact");
  const model::Intrinsics truth = calib::published_intrinsics();
  const calib::CalibrationResult def = calibrate_zhang(views, board_spec()).result;
  EXPECT_EQ(def.held, std::vector<std::string>{"b1"});
  EXPECT_NEAR(def.intrinsics[model::b2], truth[model::b2], 1e-6);
  EXPECT_NEAR(def.intrinsics[model::ax], truth[model::ax], 0.02);
  EXPECT_NEAR(def.intrinsics[model::ay], truth[model::ay], 0.02);
  ZhangOptions held;
  held.free_b2 = false;
  const calib::CalibrationResult h = calibrate_zhang(views, board_spec(), held).result;
  EXPECT_EQ(h.held, (std::vector<std::string>{"b1", "b2"}));
  EXPECT_GT(std::abs(h.intrinsics[model::ax] - truth[model::ax]), 0.1);
}

// The two estimates behind std reach RESULT.json and come back.
TEST(CalibrateSigma, BothEstimatesRoundTripThroughResultJson) {
  calib::CalibrationResult r;
  r.model = "zhang";
  r.std.fill(0.5);
  model::Intrinsics cov, jack;
  cov.fill(0.25), jack.fill(0.5);
  cov[model::b1] = jack[model::b1] = NAN;
  r.std_covariance = cov, r.std_jackknife = jack;
  r.std_method = "max(covariance, jackknife over views)";
  const calib::CalibrationResult back = calib::result_from_json(calib::result_to_json(r), "test");
  ASSERT_TRUE(back.std_covariance && back.std_jackknife);
  EXPECT_EQ((*back.std_covariance)[model::ax], 0.25);
  EXPECT_EQ((*back.std_jackknife)[model::ay], 0.5);
  EXPECT_TRUE(std::isnan((*back.std_jackknife)[model::b1]));
  EXPECT_EQ(back.std_method, r.std_method);
  calib::CalibrationResult rotary;
  rotary.model = "paper";
  const calib::CalibrationResult plain = calib::result_from_json(calib::result_to_json(rotary), "test");
  EXPECT_FALSE(plain.std_covariance || plain.std_jackknife);
}

}  // namespace
}  // namespace goniocal::chessboard
