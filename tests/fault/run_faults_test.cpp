// A run through a bad night: link bytes corrupted and dropped, the camera missing triggers. The
// run completes, and every journaled spot belongs to the angles journaled with it: each
// observation is checked against the emulator's ground truth at its latched angles.
#include <gtest/gtest.h>

#include "emulated_rig.h"
#include "run_check.h"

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

  const fault::RunCheck check = fault::check_run(dir / "run", rig.truth);
  EXPECT_TRUE(check.ok()) << "a spot journaled with another position's angles, or a position lost or doubled:\n"
                          << fault::to_json(check);
  EXPECT_EQ(check.journaled, 49u + 2u);
}

}  // namespace
}  // namespace goniocal
