// Profiles, homing and settling of the firmware core on the simulated plant.
#include <gtest/gtest.h>

#include <cmath>

#include "sim_rig.h"

namespace goniocal::firmware_test {
namespace {

TEST(Homing, MovesAreRefusedUntilHomed) {
  SimRig rig;
  EXPECT_EQ(rig.move(1000, 0, false, 0x1), RIG_ERR_NOT_HOMED);
  EXPECT_FALSE(rig.status().axis[0].homed);
}

TEST(Homing, IndexBecomesZeroToOneCount) {
  SimRig rig;
  ASSERT_TRUE(rig.home_both());
  ASSERT_EQ(rig.events.size(), 2u);
  EXPECT_EQ(rig.events[0].type, RIG_EVENT_HOMED);
  EXPECT_EQ(rig.events[0].axis_mask, 1u);
  EXPECT_EQ(rig.events[1].axis_mask, 2u);
  for (uint8_t axis = 0; axis < 2; ++axis) {
    // The encoder reads the true angle from the index, within quantisation + encoder error.
    EXPECT_NEAR(rig.status().axis[axis].encoder, rig.true_counts(axis), 1.5) << int(axis);
  }
}

TEST(Homing, RepeatableFromEitherSide) {
  SimRig rig([](sim_axis_params* p) {  // close switches keep the reversed searches short
    p->limit_neg_deg = -15.0;
    p->limit_pos_deg = 15.0;
  });
  ASSERT_TRUE(rig.home_both());
  const int32_t raw_zero = rig.core.axis[0].encoder_zero;
  // Away on the far side of the index, then home again: the same raw count is zero.
  ASSERT_EQ(rig.move(SimRig::counts_of_deg(5.0), SimRig::counts_of_deg(-3.0)), RIG_OK);
  ASSERT_TRUE(rig.run_until_idle());
  ASSERT_TRUE(rig.home_both());
  EXPECT_EQ(rig.core.axis[0].encoder_zero, raw_zero);
  ASSERT_EQ(rig.move(SimRig::counts_of_deg(-5.0), SimRig::counts_of_deg(3.0)), RIG_OK);
  ASSERT_TRUE(rig.run_until_idle());
  ASSERT_TRUE(rig.home_both());
  EXPECT_EQ(rig.core.axis[0].encoder_zero, raw_zero);
}

TEST(Homing, LimitSwitchReversesTheSearch) {
  // Start above the index with the search going up: the search runs into the + limit,
  // reverses and still finds the index.
  SimRig rig([](sim_axis_params* p) {
    p->start_deg = 20.0;
    p->limit_pos_deg = 30.0;
  });
  ASSERT_TRUE(rig.home_both());
  EXPECT_EQ(rig.status().fault, RIG_FAULT_NONE);
  EXPECT_NEAR(rig.status().axis[0].encoder, rig.true_counts(0), 1.5);
}

TEST(Homing, NoIndexBetweenTheLimitsIsAFault) {
  SimRig rig([](sim_axis_params* p) {
    p->index_deg = 150.0;  // outside the switches at +-40
    p->limit_neg_deg = -40.0;
    p->limit_pos_deg = 40.0;
  });
  ASSERT_EQ(rig_core_home(&rig.core, 0x1), RIG_OK);
  ASSERT_TRUE(rig.run_until_event(RIG_EVENT_FAULT, 120000));
  EXPECT_EQ(rig.status().fault, RIG_FAULT_HOMING);
  EXPECT_FALSE(rig.status().axis[0].homed);
}

TEST(Profile, TrapezoidReachesTargetWithinSpeedAndAcceleration) {
  SimRig rig;
  ASSERT_TRUE(rig.home_both());
  const int32_t max_speed = 40000, accel = 40000;
  rig.set(RIG_CONFIG_MAX_SPEED, 0, max_speed);
  rig.set(RIG_CONFIG_ACCEL, 0, accel);
  const int64_t start = rig.board.axis[0].motor_steps;
  const int32_t target_counts = SimRig::counts_of_deg(10.0);
  ASSERT_EQ(rig.move(target_counts, 0, false, 0x1), RIG_OK);
  // Sample the motor's step count every 20 ms of virtual time while the profile runs.
  std::vector<int64_t> samples{start};
  double peak_speed = 0, peak_accel = 0, previous_speed = 0;
  uint64_t profile_ticks = 0;
  while (rig.core.axis[0].profile.active || samples.size() < 2) {
    rig.run_ms(20.0);
    profile_ticks += 20000;
    samples.push_back(rig.board.axis[0].motor_steps);
    const double speed = double(samples.back() - samples[samples.size() - 2]) / 0.020;
    peak_speed = std::max(peak_speed, speed);
    peak_accel = std::max(peak_accel, std::abs(speed - previous_speed) / 0.020);
    previous_speed = speed;
    ASSERT_LT(profile_ticks, 10'000'000u);
  }
  const int64_t steps = rig.board.axis[0].motor_steps - start;
  EXPECT_GT(steps, 0);
  EXPECT_LE(peak_speed, max_speed * 1.01 + 50);  // +1 step per 20 ms window of quantisation
  EXPECT_GE(peak_speed, max_speed * 0.95);        // a long move cruises at max speed
  EXPECT_LE(peak_accel, accel * 1.05 + 100 / 0.020);
  // Duration of a trapezoid: d/v + v/a.
  const double expected_s = double(steps) / max_speed + double(max_speed) / accel;
  EXPECT_NEAR(static_cast<double>(profile_ticks) / 1e6, expected_s, 0.02 * expected_s + 0.04);
  ASSERT_TRUE(rig.run_until_idle());
  EXPECT_LE(std::abs(rig.status().axis[0].encoder - target_counts), 3);
}

TEST(Profile, ShortMoveIsATriangleAndEndsOnTarget) {
  SimRig rig;
  ASSERT_TRUE(rig.home_both());
  for (int32_t delta : {40, -40, 300, -1000}) {
    const int32_t before = rig.status().axis[1].target;
    ASSERT_EQ(rig.move(0, delta, true, 0x2), RIG_OK);
    ASSERT_TRUE(rig.run_until_idle());
    EXPECT_EQ(rig.status().axis[1].target, before + delta);
    EXPECT_LE(std::abs(rig.status().axis[1].encoder - (before + delta)), 3) << delta;
  }
}

TEST(Motion, CoordinatedAxesEndTogether) {
  SimRig rig;
  ASSERT_TRUE(rig.home_both());
  ASSERT_EQ(rig.move(SimRig::counts_of_deg(12.0), SimRig::counts_of_deg(-3.0)), RIG_OK);
  uint64_t end[2] = {0, 0};
  for (int i = 0; i < 100000 && (end[0] == 0 || end[1] == 0); ++i) {
    rig.run_ms(1.0);
    for (int a = 0; a < 2; ++a) {
      if (end[a] == 0 && !rig.core.axis[a].profile.active) end[a] = rig.board.now;
    }
  }
  EXPECT_NEAR(static_cast<double>(end[0]), static_cast<double>(end[1]), 20000.0);  // within 20 ms of a ~2 s move
}

TEST(Motion, SequentialMovesPsiThenPhi) {
  SimRig rig;
  ASSERT_TRUE(rig.home_both());
  rig.set(RIG_CONFIG_MOVE_MODE, 0, 1);
  ASSERT_EQ(rig.move(SimRig::counts_of_deg(2.0), SimRig::counts_of_deg(2.0)), RIG_OK);
  rig.run_ms(50);
  EXPECT_TRUE(rig.core.axis[0].profile.active);
  EXPECT_FALSE(rig.core.axis[1].profile.active);
  ASSERT_TRUE(rig.run_until_event(RIG_EVENT_SETTLED));
  EXPECT_EQ(rig.last(RIG_EVENT_SETTLED)->axis_mask, 3u);
  EXPECT_LE(std::abs(rig.status().axis[1].encoder - SimRig::counts_of_deg(2.0)), 3);
}

TEST(Settle, WaitsOutTheRingingAndCorrectsGearError) {
  // Lightly damped frame and a large gear error: the open-loop step target misses by tens of
  // counts, the settle logic must wait for the ringing and correct from the encoder.
  SimRig rig([](sim_axis_params* p) {
    p->damping_ratio = 0.01;
    p->gear_error_arcsec = 30.0;
  });
  ASSERT_TRUE(rig.home_both());
  const int32_t target = SimRig::counts_of_deg(7.3);
  ASSERT_EQ(rig.move(target, target, false), RIG_OK);
  // Right after the profile ends the frame still rings beyond the window.
  while (rig.core.axis[0].profile.active) rig.run_ms(0.2);
  double max_dev = 0;
  for (int i = 0; i < 20; ++i) {
    rig.run_ms(1.0);
    max_dev = std::max(max_dev, std::abs(rig.true_counts(0) - target));
  }
  EXPECT_GT(max_dev, 3.0);
  ASSERT_TRUE(rig.run_until_event(RIG_EVENT_SETTLED));
  const rig_event* settled = rig.last(RIG_EVENT_SETTLED);
  EXPECT_GT(settled->corrections, 0);
  EXPECT_GT(settled->settle_time_us, 0u);
  for (uint8_t axis = 0; axis < 2; ++axis) {
    EXPECT_LE(std::abs(settled->position[axis] - target), 3);
    // And the table really is there: window + one count of quantisation + the residual
    // ringing that SETTLE_VELOCITY allows, all below one arcsecond (6.5 counts).
    EXPECT_NEAR(rig.true_counts(axis), target, 5.5);
  }
  EXPECT_EQ(rig.status().fault, RIG_FAULT_NONE);
}

TEST(Settle, WithoutCorrectionsAGearErrorIsNotSettled) {
  SimRig rig([](sim_axis_params* p) { p->gear_error_arcsec = 30.0; });
  ASSERT_TRUE(rig.home_both());
  rig.set(RIG_CONFIG_CORRECTION_TRIES, 0, 0);
  ASSERT_EQ(rig.move(SimRig::counts_of_deg(0.5) + 200, 0, false, 0x1), RIG_OK);
  ASSERT_TRUE(rig.run_until_event(RIG_EVENT_FAULT));
  EXPECT_EQ(rig.status().fault, RIG_FAULT_NOT_SETTLED);
}

TEST(Motion, SoftLimitsRefuseTargets) {
  SimRig rig;
  ASSERT_TRUE(rig.home_both());
  EXPECT_EQ(rig.move(2097152 + 1, 0, false, 0x1), RIG_ERR_OUT_OF_RANGE);
  EXPECT_EQ(rig.move(0, -2097152 - 1, false, 0x2), RIG_ERR_OUT_OF_RANGE);
  EXPECT_EQ(rig.move(0, 0, false, 0x0), RIG_ERR_BAD_ARGUMENT);
  EXPECT_EQ(rig.move(0, 0, false, 0x4), RIG_ERR_BAD_ARGUMENT);
  ASSERT_EQ(rig.move(1000, 0, true, 0x1), RIG_OK);
  EXPECT_EQ(rig.move(1000, 0, true, 0x1), RIG_ERR_BUSY);
}

}  // namespace
}  // namespace goniocal::firmware_test
