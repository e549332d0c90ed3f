// The rotary-table solve recovers a simulated camera and states its own uncertainty honestly.
#include <gtest/gtest.h>

#include <cmath>

#include "calib/rotary_solver.h"
#include "calib/simulate.h"
#include "calib/validation.h"
#include "io/error.h"
#include <algorithm>

namespace goniocal::calib {
namespace {

ObservationSet as_set(const Simulation& sim) { return ObservationSet{"simulated", sim.observations}; }

TEST(PaperModel, RecoversThePublishedCameraFromTheFullGrid) {
  SimulationConfig config;
  config.seed = 7;
  const Simulation sim = simulate(config);
  ASSERT_EQ(sim.observations.size(), 625u);
  const CalibrationResult r = solve_rotary(as_set(sim), config.camera, SolveOptions{});
  for (int i = 0; i < model::kIntrinsicCount; ++i) {
    if (i == model::b1) continue;
    const auto k = static_cast<size_t>(i);
    EXPECT_LT(std::abs(r.intrinsics[k] - config.intrinsics[k]), 5 * r.std[k]) << model::kIntrinsicNames[k];
  }
  EXPECT_NEAR(r.rms_u_px, 0.06, 0.01);
  EXPECT_NEAR(r.rms_v_px, 0.06, 0.01);
  EXPECT_EQ(r.held, std::vector<std::string>{"b1"});
  EXPECT_TRUE(r.solver.converged);
  EXPECT_LT((r.R_rc - sim.truth.R_rc).norm(), 1e-3);
  EXPECT_LT((r.points[0].direction - sim.truth.points[0].direction).norm(), 1e-3);
}

}  // namespace
}  // namespace goniocal::calib

namespace goniocal::calib {
namespace {

constexpr double kTz = 5.0;  // mm: the axial offset that reproduces the method's Table 2 drift

SimulationConfig three_distances() {
  SimulationConfig config;
  config.points = points_at_distances({2.5, 3.75, 5.0});
  config.t_rc_mm = {0.8, -0.5, kTz};
  config.seed = 11;
  return config;
}

SolveOptions full_options(const SimulationConfig& config, double sigma_m) {
  SolveOptions options;
  options.model = ModelKind::full;
  for (const auto& p : config.points) options.distances.push_back({p.id, p.distance_m, sigma_m});
  return options;
}

bool has_warning(const CalibrationResult& r, const std::string& fragment) {
  for (const auto& w : r.warnings)
    if (w.find(fragment) != std::string::npos) return true;
  return false;
}

TEST(PaperModel, SaysThatB1IsDegenerateWithAxAndHoldsIt) {
  SimulationConfig config;
  config.seed = 3;
  const Simulation sim = simulate(config);
  const CalibrationResult r = solve_rotary(ObservationSet{"sim", sim.observations}, config.camera, SolveOptions{});
  EXPECT_TRUE(has_warning(r, "b1 held at 0")) << (r.warnings.empty() ? "" : r.warnings[0]);
  EXPECT_EQ(r.intrinsics[model::b1], 0);
  EXPECT_TRUE(std::isnan(r.std[model::b1]));
  // The correlation matrix then lists only the free parameters.
  EXPECT_EQ(std::count(r.correlation_names.begin(), r.correlation_names.end(), "b1"), 0);
  EXPECT_EQ(r.correlation.rows(), 10);
  EXPECT_NEAR(r.correlation(0, 0), 1, 1e-12);
}

TEST(PaperModel, DriftsWithDistanceWhenTheCameraCentreIsOffTheAxes) {
  const SimulationConfig config = three_distances();
  const Simulation sim = simulate(config);
  const auto fits = per_point_paper_fits(ObservationSet{"sim", sim.observations}, config.camera, full_options(config, 0.005));
  ASSERT_EQ(fits.size(), 3u);
  // With the rotation centre t_z in front of the camera centre the camera sees the point from
  // farther away, so angles look smaller and the fitted a ~ a (1 - t_z / d): -a t_z (1/d1 - 1/d2)
  // between 2.5 m and 5 m. The method's Table 2 shows 4.8 px.
  const double expected = -config.intrinsics[model::ax] * kTz / 1000 * (1 / 2.5 - 1 / 5.0);
  const double drift = fits[0].intrinsics[model::ax] - fits[2].intrinsics[model::ax];
  EXPECT_NEAR(drift, expected, 0.15 * std::abs(expected));
  EXPECT_GT(std::abs(drift), 10 * fits[0].std[model::ax]);
}

TEST(FullModel, RecoversTheCameraCentreOffsetAndRemovesTheDrift) {
  const SimulationConfig config = three_distances();
  const Simulation sim = simulate(config);
  const CalibrationResult r = solve_rotary(ObservationSet{"sim", sim.observations}, config.camera, full_options(config, 0.005));
  ASSERT_TRUE(r.t_rc_mm.has_value());
  ASSERT_TRUE(r.t_rc_std_mm.has_value());
  for (int k = 0; k < 3; ++k) EXPECT_LT(std::abs((*r.t_rc_mm)[k] - config.t_rc_mm[k]), 4 * (*r.t_rc_std_mm)[k]) << k;
  EXPECT_LT(r.t_rc_std_mm->z(), 1.0);
  for (int p : {model::ax, model::ay, model::u0, model::v0, model::k1}) {
    const auto k = static_cast<size_t>(p);
    EXPECT_LT(std::abs(r.intrinsics[k] - config.intrinsics[k]), 4 * r.std[k]) << model::kIntrinsicNames[k];
  }
  ASSERT_EQ(r.points.size(), 3u);
  for (size_t k = 0; k < 3; ++k) {
    ASSERT_TRUE(r.points[k].distance_m.has_value());
    EXPECT_NEAR(*r.points[k].distance_m, config.points[k].distance_m, 0.02);
  }
}

TEST(FullModel, RefusesTheCameraCentreFromOneDistance) {
  SimulationConfig config;
  config.points = points_at_distances({3.75, 3.8});
  const Simulation sim = simulate(config);
  try {
    solve_rotary(ObservationSet{"sim", sim.observations}, config.camera, full_options(config, 0.01));
    FAIL() << "t_RC estimated from one distance";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::solve_failed);
    EXPECT_NE(std::string(e.what()).find("cannot estimate t_RC"), std::string::npos) << e.what();
  }
  SolveOptions missing = full_options(config, 0.01);
  missing.distances.pop_back();
  EXPECT_THROW(solve_rotary(ObservationSet{"sim", sim.observations}, config.camera, missing), Error);
}

TEST(Robust, RejectsInjectedOutliersAndReportsThem) {
  SimulationConfig config;
  config.outliers = 12;
  config.seed = 5;
  const Simulation sim = simulate(config);
  SolveOptions options;
  options.robust = true;
  const CalibrationResult robust = solve_rotary(ObservationSet{"sim", sim.observations}, config.camera, options);
  const CalibrationResult plain = solve_rotary(ObservationSet{"sim", sim.observations}, config.camera, SolveOptions{});
  EXPECT_GE(robust.n_rejected, 10u);
  EXPECT_LE(robust.n_rejected, 16u);
  EXPECT_TRUE(has_warning(robust, "observations rejected"));
  EXPECT_LT(robust.rms_u_px, 0.075);
  EXPECT_GT(plain.rms_u_px, 2 * robust.rms_u_px);
  size_t flagged = 0;
  for (const auto& o : robust.residuals) flagged += o.rejected ? 1 : 0;
  EXPECT_EQ(flagged, robust.n_rejected);
  EXPECT_LT(std::abs(robust.intrinsics[model::ax] - config.intrinsics[model::ax]), 4 * robust.std[model::ax]);
}

TEST(CrossValidation, SplitsLikeTheMethodAndPredictsHeldOutPositionsAtTheNoise) {
  SimulationConfig config;
  config.seed = 9;
  const Simulation sim = simulate(config);
  const CrossValidation cv = cross_validate(ObservationSet{"sim", sim.observations}, config.camera, SolveOptions{});
  ASSERT_EQ(cv.groups.size(), 4u);
  EXPECT_EQ(cv.groups[0].n_observations, 169u);
  EXPECT_EQ(cv.groups[1].n_observations, 156u);
  EXPECT_EQ(cv.groups[2].n_observations, 156u);
  EXPECT_EQ(cv.groups[3].n_observations, 144u);
  for (const auto& g : cv.groups) {
    EXPECT_NEAR(g.heldout_rms_px, 0.06, 0.012) << g.name;
    EXPECT_NEAR(g.heldout_rms_arcsec, g.heldout_rms_px / config.intrinsics[model::ax] * 206264.8, 0.2);
  }
  // Extrapolating the distortion polynomial to the outer ring costs more than interpolating.
  EXPECT_EQ(cv.outer_ring_n, 625u - 17u * 17u);
  EXPECT_GT(cv.outer_ring_rms_px, 0.055);
  EXPECT_LT(cv.outer_ring_rms_px, 1.0);
  EXPECT_GT(cv.std_dev[model::ax], 0);
  EXPECT_LT(cv.std_dev[model::ax], 1.0);
}

TEST(Compare, ProjectionsAgreeWithTheTruthAndSeeADistortionChange) {
  SimulationConfig config;
  const Simulation sim = simulate(config);
  const CalibrationResult r = solve_rotary(ObservationSet{"sim", sim.observations}, config.camera, SolveOptions{});
  const ProjectionComparison same = compare_by_projection(r, sim.truth);
  EXPECT_LT(same.rms_px, 0.05);
  CalibrationResult bent = sim.truth;
  bent.intrinsics[model::k1] += 0.01;
  const ProjectionComparison differ = compare_by_projection(sim.truth, bent);
  EXPECT_GT(differ.rms_px, 0.3);
  // A principal-point shift is mostly a rotation of the ray bundle, which compare removes.
  CalibrationResult shifted = sim.truth;
  shifted.intrinsics[model::u0] += 2;
  const ProjectionComparison rotated = compare_by_projection(sim.truth, shifted);
  EXPECT_LT(rotated.rms_px, 0.2);
  EXPECT_NEAR(rotated.rotation_arcsec, 2 / config.intrinsics[model::ax] * 206264.8, 10);
}

TEST(Result, JsonRoundTripsEveryField) {
  SimulationConfig config = three_distances();
  config.psi = config.phi = AngleGrid{-12, 12, 2};
  const Simulation sim = simulate(config);
  CalibrationResult r = solve_rotary(ObservationSet{"sim", sim.observations}, config.camera, full_options(config, 0.005));
  const CalibrationResult back = result_from_json(result_to_json(r), "memory");
  EXPECT_EQ(result_to_json(back), result_to_json(r));
  EXPECT_THROW(result_from_json("{\"model\": \"paper\"}", "memory"), Error);
  EXPECT_THROW(result_from_json("{not json", "memory"), Error);
}

}  // namespace
}  // namespace goniocal::calib
