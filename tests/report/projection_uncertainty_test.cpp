// The projection-uncertainty map (report/projection_uncertainty.h) is right where it matters: it
// is lowest where the data were dense, and at a few pixels its worst-direction sigma matches the
// scatter of seeded Monte-Carlo re-solves (new noise each time) of where the solved camera
// projects a table-fixed point, with the solved R_RC, relative to where it truly appears.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <cmath>
#include <cstdio>

#include "calib/rotary_solver.h"
#include "calib/simulate.h"
#include "report/figures.h"
#include "report/projection_uncertainty.h"

namespace goniocal::report {
namespace {

calib::CalibrationResult solve(const calib::SimulationConfig& config) {
  const calib::Simulation sim = calib::simulate(config);
  calib::SolveOptions options;
  options.allow_b1 = false;
  return calib::solve_rotary(calib::ObservationSet{"mc", sim.observations}, config.camera, options);
}

TEST(ProjectionUncertainty, IsLowestWhereTheDataWereDense) {
  // psi from -12 to +2 degrees: the spots fill the top of the 2048x2048 image (v up to ~1200).
  calib::SimulationConfig config;
  config.psi = calib::AngleGrid{-12, 2, 1};
  config.phi = calib::AngleGrid{-12, 12, 1};
  config.noise_px = 0.1;
  const calib::CalibrationResult r = solve(config);
  const ProjectionUncertainty p(r);
  const UncertaintyGrid g = uncertainty_grid(p, r.camera, 21);
  Eigen::Index row = 0, col = 0;
  g.stdev_px.minCoeff(&row, &col);
  EXPECT_LT(g.v[static_cast<size_t>(row)], 1200) << "the minimum lies outside the observed rows";
  double observed = 0, unobserved = 0;
  int n_observed = 0, n_unobserved = 0;
  for (Eigen::Index j = 0; j < g.stdev_px.rows(); ++j)
    for (Eigen::Index i = 0; i < g.stdev_px.cols(); ++i) {
      const double v = g.v[static_cast<size_t>(j)], u = g.u[static_cast<size_t>(i)];
      if (v > 200 && v < 1100 && u > 200 && u < 1850) observed += g.stdev_px(j, i), ++n_observed;
      if (v > 1800) unobserved += g.stdev_px(j, i), ++n_unobserved;
    }
  observed /= n_observed, unobserved /= n_unobserved;
  EXPECT_GT(unobserved, 3 * observed) << "observed " << observed << " px, bottom rows " << unobserved << " px";
  // The report draws it, with a colour bar in px, and says the numbers in report.md's terms.
  const auto figures = draw_figures(r);
  const auto it = std::find_if(figures.begin(), figures.end(), [](const Figure& f) { return f.file == "projection_uncertainty.png"; });
  ASSERT_NE(it, figures.end());
  ASSERT_EQ(it->canvas.colour_bars().size(), 1u);
  EXPECT_EQ(it->canvas.colour_bars()[0].lo, 0);
  EXPECT_NE(it->canvas.colour_bars()[0].label.find("[px]"), std::string::npos);
  EXPECT_NEAR(it->canvas.unit_aspect(), 1.0, 0.01);
}

// The rotation Q (Kabsch, by SVD) that best turns the unit rays `from` onto `to`.
Eigen::Matrix3d best_rotation(const std::vector<Eigen::Vector3d>& from, const std::vector<Eigen::Vector3d>& to) {
  Eigen::Matrix3d h = Eigen::Matrix3d::Zero();
  for (size_t k = 0; k < from.size(); ++k) h += to[k] * from[k].transpose();
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(h, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  d(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() > 0 ? 1 : -1;
  return svd.matrixU() * d * svd.matrixV().transpose();
}

TEST(ProjectionUncertainty, MatchesTheMonteCarloScatterOfReSolves) {
  // A measured direction is only ever compared with others (the method's angles), so a common
  // rotation of the camera's rays is no error: each trial's camera is first turned onto the true
  // one over the observed pixels (an independent route to what the map removes by least squares).
  constexpr int kTrials = 200;  // a sigma is then known to about 5%; 25% is 5 sigma; seeded
  calib::SimulationConfig config;
  config.psi = config.phi = calib::AngleGrid{-9, 9, 3};  // 49 positions over the middle of the image
  config.noise_px = 0.1;
  const calib::CalibrationResult reference = solve(config);
  const ProjectionUncertainty p(reference);
  auto ray = [](const model::Intrinsics& intr, double u, double v) {
    Eigen::Vector3d r;
    EXPECT_TRUE(model::unproject(intr, u, v, &r));
    return r;
  };
  std::vector<Eigen::Vector3d> observed_true;  // true rays of the observed pixels
  for (const auto& o : reference.residuals) observed_true.push_back(ray(config.intrinsics, o.u, o.v));
  // Pixels: the centre, inside the data, and the corner far outside it.
  const std::vector<std::array<double, 2>> pixels = {{1023.5, 1023.5}, {1300, 800}, {60, 60}};
  std::vector<std::vector<Eigen::Vector2d>> errors(pixels.size());
  for (int trial = 0; trial < kTrials; ++trial) {
    config.seed = 5000 + static_cast<uint64_t>(trial);
    const calib::CalibrationResult r = solve(config);
    std::vector<Eigen::Vector3d> observed_estimated;
    for (const auto& o : reference.residuals) observed_estimated.push_back(ray(r.intrinsics, o.u, o.v));
    const Eigen::Matrix3d q = best_rotation(observed_true, observed_estimated);
    for (size_t k = 0; k < pixels.size(); ++k) {
      const Eigen::Vector3d in_camera = q * ray(config.intrinsics, pixels[k][0], pixels[k][1]);
      Eigen::Vector2d uv;
      ASSERT_TRUE(model::project(r.intrinsics.data(), in_camera.data(), uv.data()));
      errors[k].push_back(uv - Eigen::Vector2d(pixels[k][0], pixels[k][1]));
    }
  }
  std::vector<double> predicted;
  for (size_t k = 0; k < pixels.size(); ++k) {
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (const auto& e : errors[k]) mean += e / kTrials;
    Eigen::Matrix2d scatter = Eigen::Matrix2d::Zero();
    for (const auto& e : errors[k]) scatter += (e - mean) * (e - mean).transpose() / (kTrials - 1);
    const double mc = std::sqrt(Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(scatter).eigenvalues()(1));
    predicted.push_back(p.worst_direction_stdev(pixels[k][0], pixels[k][1]));
    std::printf("(%g, %g): predicted %.4f px, Monte-Carlo %.4f px\n", pixels[k][0], pixels[k][1], predicted.back(), mc);
    EXPECT_NEAR(predicted.back() / mc, 1.0, 0.25) << "at (" << pixels[k][0] << ", " << pixels[k][1] << "): predicted "
                                                  << predicted.back() << " px, Monte-Carlo " << mc << " px";
  }
  EXPECT_GT(predicted[2], 3 * predicted[0]) << "the unobserved corner is not less certain than the centre";
}

}  // namespace
}  // namespace goniocal::report
