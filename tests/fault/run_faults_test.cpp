// A run through a bad night: link bytes corrupted and dropped, the camera missing triggers. The
// run completes, and every journaled spot belongs to the angles journaled with it: each
// observation is checked against the emulator's ground truth at its latched angles.
#include <gtest/gtest.h>

#include <cmath>

#include "acquisition/journal.h"
#include "calib/result.h"
#include "calib/rotary_solver.h"
#include "emulated_rig.h"

namespace goniocal {
namespace {

using namespace std::chrono_literals;
using testing::run_command;
using testing::TempDir;

TEST(RunUnderFaults, CompletesAndPairsEverySpotWithItsOwnAngles) {
  TempDir dir;
  testing::EmulatedRigProcess rig(dir, {"--inject", "link-corrupt 0.001", "--inject", "link-drop 0.001",
                                        "--camera-drop", "0.05", "--seed", "11"});
  auto args = rig.run_args((dir / "run").string());
  for (const char* a : {"--psi", "-9", "9", "3", "--phi", "-9", "9", "3"}) args.push_back(a);
  auto r = run_command(args, 600s);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.err.find("retry"), std::string::npos) << "5% dropped frames must have cost retries:\n" << r.err;

  const acquisition::JournalContents journal = acquisition::read_journal(dir / "run" / "journal");
  const calib::CalibrationResult truth = calib::read_result_json(rig.truth);
  ASSERT_EQ(journal.observations.size(), 49u + 2u);
  double worst = 0;
  for (const auto& o : journal.observations) {
    calib::Observation at{truth.points.front().id, o.psi_deg, o.phi_deg, 0, 0, 0};
    double uv[2];
    ASSERT_TRUE(calib::predict_observation(truth, at, uv));
    // One grid step is ~240 px here; a centroid is good to ~0.05 px; the latched angle is the
    // true one to a few counts (a few thousandths of a pixel).
    worst = std::max(worst, std::hypot(o.u - uv[0], o.v - uv[1]));
  }
  EXPECT_LT(worst, 0.3) << "a spot journaled with another position's angles";
}

}  // namespace
}  // namespace goniocal
