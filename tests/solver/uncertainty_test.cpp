// The reported standard deviations are honest: across seeded Monte-Carlo trials the actual
// scatter of every estimated intrinsic matches its reported sigma within 20%.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "calib/rotary_solver.h"
#include "calib/simulate.h"

namespace goniocal::calib {
namespace {

TEST(Uncertainty, ReportedSigmasMatchTheMonteCarloScatter) {
  constexpr int kTrials = 240;  // the scatter is then known to about 5%, so 20% is 4 sigma; seeded
  SimulationConfig config;
  config.psi = config.phi = AngleGrid{-12, 12, 4};  // 49 positions keep many trials fast
  config.noise_px = 0.1;
  const int params[] = {model::ax, model::ay, model::u0, model::v0, model::k1, model::k2,
                        model::k3, model::p1, model::p2, model::b2};
  std::vector<std::vector<double>> errors(model::kIntrinsicCount), sigmas(model::kIntrinsicCount);
  for (int trial = 0; trial < kTrials; ++trial) {
    config.seed = 1000 + static_cast<uint64_t>(trial);
    const Simulation sim = simulate(config);
    SolveOptions options;
    options.allow_b1 = false;
    const CalibrationResult r = solve_rotary(ObservationSet{"mc", sim.observations}, config.camera, options);
    for (int p : params) {
      const auto k = static_cast<size_t>(p);
      errors[k].push_back(r.intrinsics[k] - config.intrinsics[k]);
      sigmas[k].push_back(r.std[k]);
    }
  }
  for (int p : params) {
    const auto k = static_cast<size_t>(p);
    double sum2 = 0;
    for (double e : errors[k]) sum2 += e * e;
    const double scatter = std::sqrt(sum2 / kTrials);
    std::vector<double> s = sigmas[k];
    std::nth_element(s.begin(), s.begin() + kTrials / 2, s.end());
    const double reported = s[kTrials / 2];
    EXPECT_NEAR(scatter / reported, 1.0, 0.2) << model::kIntrinsicNames[k] << ": scatter " << scatter << ", reported " << reported;
  }
}

}  // namespace
}  // namespace goniocal::calib
