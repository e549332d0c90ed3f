// The rotary-table solve recovers a simulated camera and states its own uncertainty honestly.
#include <gtest/gtest.h>

#include <cmath>

#include "calib/rotary_solver.h"
#include "calib/simulate.h"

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
