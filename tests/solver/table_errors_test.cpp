// Issue 15: the table's errors, separated by reversal (a second mount of the camera rolled by 90
// degrees about its optical axis), refused where the mounts cannot separate them (0 or 180).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "calib/rotary_solver.h"
#include "calib/simulate.h"
#include "io/error.h"

namespace goniocal::calib {
namespace {

constexpr double kArcsec = M_PI / 180.0 / 3600.0;

SimulationConfig table_with_errors(std::vector<double> rolls, double nonorthogonality_arcsec, double scale_ppm = 0) {
  SimulationConfig config;
  config.psi = config.phi = AngleGrid{-12, 12, 2};
  config.mount_roll_deg = std::move(rolls);
  config.table.nonorthogonality_rad = nonorthogonality_arcsec * kArcsec;
  config.table.psi.scale = scale_ppm * 1e-6;
  config.seed = 21;
  return config;
}

bool has_warning(const CalibrationResult& r, const std::string& fragment) {
  return std::any_of(r.warnings.begin(), r.warnings.end(), [&](const std::string& w) { return w.find(fragment) != std::string::npos; });
}

CalibrationResult solve(const Simulation& sim, const SimulationConfig& config, SolveOptions options = {}) {
  return solve_rotary(ObservationSet{"sim", sim.observations}, config.camera, options);
}

TEST(TableErrors, TwoMountsNinetyDegreesApartSeparateNonorthogonalityFromB2) {
  const SimulationConfig config = table_with_errors({0, 90}, 10);
  const Simulation sim = simulate(config);
  const CalibrationResult r = solve(sim, config);
  EXPECT_EQ(r.n_mounts, 2);
  ASSERT_EQ(r.mounts.size(), 2u);
  ASSERT_TRUE(r.table.nonorthogonality_estimated);
  const double delta = r.table.errors.nonorthogonality_rad / kArcsec;
  EXPECT_LT(std::abs(delta - 10), 3 * r.table.nonorthogonality_std_arcsec) << delta << " +- " << r.table.nonorthogonality_std_arcsec;
  EXPECT_LT(r.table.nonorthogonality_std_arcsec, 3.0);
  EXPECT_LT(std::abs(r.intrinsics[model::b2] - config.intrinsics[model::b2]), 3 * r.std[model::b2]);
  EXPECT_FALSE(has_warning(r, "non-orthogonality not estimated"));
  // Each mount's R_RC found from the data: the second is the first rolled by 90 degrees.
  for (size_t m = 0; m < 2; ++m) EXPECT_LT((r.mounts[m].R_rc - sim.truth.mounts[m].R_rc).norm(), 1e-3) << m;
  EXPECT_LT((r.R_rc - r.mounts[0].R_rc).norm(), 1e-15);
}

TEST(TableErrors, OneMountHoldsNonorthogonalityAndSaysB2IncludesIt) {
  const SimulationConfig config = table_with_errors({0}, 10);
  const Simulation sim = simulate(config);
  const CalibrationResult r = solve(sim, config);
  EXPECT_EQ(r.n_mounts, 1);
  EXPECT_FALSE(r.table.nonorthogonality_estimated);
  EXPECT_FALSE(r.table.encoder_scale_estimated);
  EXPECT_TRUE(has_warning(r, "b2 then includes the table's non-orthogonality"));
  EXPECT_TRUE(has_warning(r, "rolled by 90 degrees"));
  // The fit is as good as ever (the error is invisible in the residuals) while b2 moved by about
  // -4.8e-5 for 10 arcsec.
  EXPECT_LT(r.rms_u_px, 0.075);
  EXPECT_NEAR(r.intrinsics[model::b2] - config.intrinsics[model::b2], -4.8e-5, 1.5e-5);
  SolveOptions explicit_choice;
  explicit_choice.table_errors = parse_table_errors("nonorthogonality");
  try {
    solve(sim, config, explicit_choice);
    FAIL() << "non-orthogonality estimated from one mount";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::solve_failed);
    EXPECT_NE(std::string(e.what()).find("cannot separate the table's non-orthogonality"), std::string::npos) << e.what();
  }
}

// The degeneracy test, not the mount count: two mounts at 0 and 0 or at 0 and 180 degrees do
// not separate the non-orthogonality (the skew it causes keeps its sign under a half turn).
TEST(TableErrors, MountsAtZeroOrOneHundredEightyDegreesAreRefused) {
  for (const std::vector<double>& rolls : {std::vector<double>{0, 0}, std::vector<double>{0, 180}}) {
    const SimulationConfig config = table_with_errors(rolls, 10);
    const Simulation sim = simulate(config);
    const CalibrationResult automatic = solve(sim, config);
    EXPECT_EQ(automatic.n_mounts, 2);
    EXPECT_FALSE(automatic.table.nonorthogonality_estimated) << rolls[1];
    EXPECT_TRUE(has_warning(automatic, "non-orthogonality not estimated")) << rolls[1];
    for (const char* which : {"nonorthogonality", "encoder-scale"}) {
      SolveOptions options;
      options.table_errors = parse_table_errors(which);
      try {
        solve(sim, config, options);
        ADD_FAILURE() << which << " estimated from mounts at 0 and " << rolls[1];
      } catch (const Error& e) {
        EXPECT_EQ(e.kind(), ErrorKind::solve_failed);
        EXPECT_NE(std::string(e.what()).find("90 degrees"), std::string::npos) << e.what();
      }
    }
  }
}

TEST(TableErrors, TheEncoderScaleDifferenceIsEstimatedFromTwoMounts) {
  const SimulationConfig config = table_with_errors({0, 90}, 0, 30);
  const Simulation sim = simulate(config);
  const CalibrationResult r = solve(sim, config);
  ASSERT_TRUE(r.table.encoder_scale_estimated);
  const double ppm = r.table.errors.psi.scale * 1e6;
  EXPECT_LT(std::abs(ppm - 30), 3 * r.table.encoder_scale_psi_std_ppm) << ppm << " +- " << r.table.encoder_scale_psi_std_ppm;
  EXPECT_LT(r.table.encoder_scale_psi_std_ppm, 15.0);
  for (int p : {model::ax, model::ay})
    EXPECT_LT(std::abs(r.intrinsics[static_cast<size_t>(p)] - config.intrinsics[static_cast<size_t>(p)]), 3 * r.std[static_cast<size_t>(p)]);
}

TEST(TableErrors, WorksWithTheFullModelAndRobust) {
  SimulationConfig config = table_with_errors({0, 90}, 10);
  config.points = points_at_distances({2.5, 5.0});
  config.t_rc_mm = {0.5, -0.3, 4};
  config.outliers = 6;
  const Simulation sim = simulate(config);
  SolveOptions options;
  options.model = ModelKind::full;
  options.robust = true;
  for (const auto& p : config.points) options.distances.push_back({p.id, p.distance_m, 0.002});
  const CalibrationResult r = solve(sim, config, options);
  ASSERT_TRUE(r.table.nonorthogonality_estimated);
  EXPECT_GE(r.n_rejected, 4u);
  EXPECT_LT(std::abs(r.table.errors.nonorthogonality_rad / kArcsec - 10), 3 * r.table.nonorthogonality_std_arcsec);
  ASSERT_EQ(r.mounts.size(), 2u);
  for (size_t m = 0; m < 2; ++m) {
    ASSERT_TRUE(r.mounts[m].t_rc_mm.has_value());
    EXPECT_LT((*r.mounts[m].t_rc_mm - *sim.truth.mounts[m].t_rc_mm).norm(), 3.0) << m;
  }
}

TEST(TableErrors, ResultJsonKeepsMountsAndTable) {
  const SimulationConfig config = table_with_errors({0, 90}, 10);
  const Simulation sim = simulate(config);
  const CalibrationResult r = solve(sim, config);
  const CalibrationResult back = result_from_json(result_to_json(r), "memory");
  EXPECT_EQ(result_to_json(back), result_to_json(r));
  EXPECT_EQ(back.n_mounts, 2);
  EXPECT_TRUE(back.table.nonorthogonality_estimated);
  EXPECT_NE(result_to_json(r).find("\"table_std\""), std::string::npos);
  // The truth states every table error and every mount, and predicts what was simulated.
  const CalibrationResult truth = result_from_json(result_to_json(sim.truth), "truth");
  EXPECT_EQ(result_to_json(truth), result_to_json(sim.truth));
  for (const auto& o : sim.observations) {
    double uv[2];
    ASSERT_TRUE(predict_observation(truth, o, uv));
    EXPECT_LT(std::hypot(uv[0] - o.u, uv[1] - o.v), 0.5);
  }
  EXPECT_THROW(parse_table_errors("nonorthogonality,skew"), Error);
  EXPECT_TRUE(parse_table_errors("auto").automatic);
  const TableErrorChoice both = parse_table_errors("nonorthogonality,encoder-scale");
  EXPECT_TRUE(!both.automatic && both.nonorthogonality && both.encoder_scale);
}

}  // namespace
}  // namespace goniocal::calib
