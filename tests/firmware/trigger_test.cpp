// Trigger pulse, latching at the edge and exposure confirmation.
#include <gtest/gtest.h>

#include <cmath>

#include "sim_rig.h"

namespace goniocal::firmware_test {
namespace {

TEST(Trigger, FiresOnSettleWithConfiguredDelayAndWidthAndLatchesBothAxes) {
  SimRig rig;
  ASSERT_TRUE(rig.home_both());
  rig.set(RIG_CONFIG_TRIGGER_DELAY, 0, 250);
  rig.set(RIG_CONFIG_TRIGGER_WIDTH, 0, 700);
  const int32_t psi = SimRig::counts_of_deg(3.0), phi = SimRig::counts_of_deg(-1.5);
  ASSERT_EQ(rig.move(psi, phi, false, 0x3, /*trigger=*/true), RIG_OK);
  ASSERT_TRUE(rig.run_until_event(RIG_EVENT_TRIGGERED));
  const rig_event* settled = rig.last(RIG_EVENT_SETTLED);
  const rig_event* triggered = rig.last(RIG_EVENT_TRIGGERED);
  ASSERT_NE(settled, nullptr);
  EXPECT_EQ(triggered->trigger_count, 1u);
  EXPECT_EQ(triggered->settle_time_us, settled->settle_time_us);
  ASSERT_EQ(rig.pulses.size(), 1u);
  const sim_trigger_info& pulse = rig.pulses[0];
  EXPECT_EQ(pulse.tick - rig.board.last_trigger_fire, 250u);
  EXPECT_EQ(pulse.width_ticks, 700u);
  EXPECT_EQ(triggered->timestamp, pulse.tick);  // boot was at tick 0
  for (uint8_t axis = 0; axis < 2; ++axis) {
    // The latched count is the raw count at the edge, relative to the index...
    EXPECT_EQ(triggered->position[axis],
              pulse.raw_count[axis] - rig.core.axis[axis].encoder_zero);
    // ...and matches the true angle at the edge within the encoder resolution.
    EXPECT_NEAR(triggered->position[axis],
                sim_board_true_counts(&rig.board, axis, pulse.true_deg[axis]), 1.3);
  }
  EXPECT_LE(std::abs(triggered->position[0] - psi), 3);
}

TEST(Trigger, OnCommandCountsUpAndIsRefusedWhileMoving) {
  SimRig rig;
  ASSERT_TRUE(rig.home_both());
  for (uint32_t n = 1; n <= 3; ++n) {
    ASSERT_EQ(rig_core_trigger(&rig.core), RIG_OK);
    EXPECT_EQ(rig_core_trigger(&rig.core), RIG_ERR_BUSY);  // one pulse at a time
    ASSERT_TRUE(rig.run_until_event(RIG_EVENT_TRIGGERED, 1000));
    EXPECT_EQ(rig.last(RIG_EVENT_TRIGGERED)->trigger_count, n);
  }
  ASSERT_EQ(rig.move(SimRig::counts_of_deg(1.0), 0, false, 0x1), RIG_OK);
  EXPECT_EQ(rig_core_trigger(&rig.core), RIG_ERR_BUSY);
  EXPECT_EQ(rig.status().trigger_count, 3u);
}

TEST(Trigger, ExposureNeverConfirmedIsAFault) {
  SimRig rig;
  ASSERT_TRUE(rig.home_both());
  rig.board.exposure_never = true;
  ASSERT_EQ(rig_core_trigger(&rig.core), RIG_OK);
  ASSERT_TRUE(rig.run_until_event(RIG_EVENT_FAULT, 2000));
  EXPECT_EQ(rig.status().fault, RIG_FAULT_EXPOSURE);
  EXPECT_EQ(rig.last(RIG_EVENT_TRIGGERED), nullptr);
  // The timeout is the configured one: no fault before EXPOSURE_TIMEOUT after the edge.
  const rig_event* fault = rig.last(RIG_EVENT_FAULT);
  EXPECT_GE(fault->timestamp - rig.pulses[0].tick, 200000u);
  EXPECT_LT(fault->timestamp - rig.pulses[0].tick, 202000u);
}

TEST(Trigger, ConfirmationCanBeSwitchedOff) {
  SimRig rig;
  ASSERT_TRUE(rig.home_both());
  rig.board.exposure_never = true;
  rig.set(RIG_CONFIG_EXPOSURE_TIMEOUT, 0, 0);
  ASSERT_EQ(rig_core_trigger(&rig.core), RIG_OK);
  ASSERT_TRUE(rig.run_until_event(RIG_EVENT_TRIGGERED, 1000));
  EXPECT_EQ(rig.status().fault, RIG_FAULT_NONE);
}

}  // namespace
}  // namespace goniocal::firmware_test
