// Every fault path of the latched alarm: cause, event, motion stops, explicit clear.
#include <gtest/gtest.h>

#include "sim_rig.h"

namespace goniocal::firmware_test {
namespace {

// Runs until the FAULT event and checks that both motors stopped taking steps.
void expect_fault_and_stop(SimRig& rig, rig_fault cause, uint8_t axis_mask) {
  ASSERT_TRUE(rig.run_until_event(RIG_EVENT_FAULT, 30000)) << rig_fault_name(cause);
  const rig_event* event = rig.last(RIG_EVENT_FAULT);
  EXPECT_EQ(event->fault, cause) << rig_fault_name(static_cast<rig_fault>(event->fault));
  EXPECT_EQ(event->axis_mask, axis_mask);
  EXPECT_EQ(rig.status().state, RIG_STATE_FAULT);
  rig.run_ms(500);  // braking, if the cause asks for it
  const int64_t steps[2] = {rig.board.axis[0].motor_steps, rig.board.axis[1].motor_steps};
  rig.run_ms(500);
  EXPECT_EQ(rig.board.axis[0].motor_steps, steps[0]);
  EXPECT_EQ(rig.board.axis[1].motor_steps, steps[1]);
  EXPECT_EQ(rig.move(0, 0, false, 0x3), RIG_ERR_FAULTED);
  EXPECT_EQ(rig_core_home(&rig.core, 0x3), RIG_ERR_FAULTED);
  EXPECT_EQ(rig_core_trigger(&rig.core), RIG_ERR_FAULTED);
}

const int32_t kFar = SimRig::counts_of_deg(20.0);

TEST(Fault, LimitSwitchInTheDirectionOfTravel) {
  SimRig rig([](sim_axis_params* p) { p->limit_pos_deg = 10.0; });
  ASSERT_TRUE(rig.home_both());
  ASSERT_EQ(rig.move(kFar, 0, false, 0x1), RIG_OK);
  expect_fault_and_stop(rig, RIG_FAULT_LIMIT, 0x1);
  EXPECT_NEAR(rig.board.axis[0].angle_deg, 10.0, 0.05);  // stopped at the switch
  // Clearing works while the switch is still pressed; moving away is allowed, deeper is not.
  ASSERT_EQ(rig_core_clear_fault(&rig.core), RIG_OK);
  EXPECT_TRUE(rig.status().axis[0].homed);
  ASSERT_EQ(rig.move(SimRig::counts_of_deg(5.0), 0, false, 0x1), RIG_OK);
  ASSERT_TRUE(rig.run_until_event(RIG_EVENT_SETTLED));
  EXPECT_EQ(rig.status().fault, RIG_FAULT_NONE);
}

TEST(Fault, EmergencyStopDisablesDriversAndBlocksClear) {
  SimRig rig([](sim_axis_params* p) {  // close switches keep the second homing short
    p->limit_neg_deg = -15.0;
    p->limit_pos_deg = 15.0;
  });
  ASSERT_TRUE(rig.home_both());
  ASSERT_EQ(rig.move(kFar, kFar), RIG_OK);
  rig.run_ms(300);
  sim_board_set_estop(&rig.board, true);
  expect_fault_and_stop(rig, RIG_FAULT_ESTOP, 0);
  EXPECT_FALSE(rig.board.axis[0].enabled);
  EXPECT_FALSE(rig.board.axis[1].enabled);
  EXPECT_EQ(rig_core_clear_fault(&rig.core), RIG_ERR_CONDITION_ACTIVE);
  sim_board_set_estop(&rig.board, false);
  ASSERT_EQ(rig_core_clear_fault(&rig.core), RIG_OK);
  EXPECT_TRUE(rig.board.axis[0].enabled);
  EXPECT_FALSE(rig.status().axis[0].homed);  // power was off: home again
  EXPECT_EQ(rig.move(0, 0), RIG_ERR_NOT_HOMED);
  ASSERT_TRUE(rig.home_both());
}

TEST(Fault, DriverFault) {
  SimRig rig;
  ASSERT_TRUE(rig.home_both());
  ASSERT_EQ(rig.move(kFar, kFar), RIG_OK);
  rig.run_ms(300);
  sim_board_set_driver_fault(&rig.board, 1, true);
  expect_fault_and_stop(rig, RIG_FAULT_DRIVER, 0x2);
  EXPECT_EQ(rig_core_clear_fault(&rig.core), RIG_ERR_CONDITION_ACTIVE);
  sim_board_set_driver_fault(&rig.board, 1, false);
  EXPECT_EQ(rig_core_clear_fault(&rig.core), RIG_OK);
}

TEST(Fault, StalledMotor) {
  SimRig rig;
  ASSERT_TRUE(rig.home_both());
  ASSERT_EQ(rig.move(kFar, 0, false, 0x1), RIG_OK);
  rig.run_ms(300);
  rig.board.axis[0].stalled = true;
  expect_fault_and_stop(rig, RIG_FAULT_STALL, 0x1);
}

TEST(Fault, EncoderDropoutLooksLikeAStall) {
  SimRig rig;
  ASSERT_TRUE(rig.home_both());
  ASSERT_EQ(rig.move(kFar, kFar), RIG_OK);  // both axes move: the second one drops out
  rig.run_ms(300);
  rig.board.axis[1].encoder_dropout = true;
  expect_fault_and_stop(rig, RIG_FAULT_STALL, 0x2);
}

TEST(Fault, FollowingError) {
  // A soft frame lags the motor while accelerating; a tight window catches it.
  SimRig rig([](sim_axis_params* p) { p->natural_hz = 6.0; });
  ASSERT_TRUE(rig.home_both());
  rig.set(RIG_CONFIG_FOLLOWING_ERROR, 0, 100);
  ASSERT_EQ(rig.move(kFar, 0, false, 0x1), RIG_OK);
  expect_fault_and_stop(rig, RIG_FAULT_FOLLOWING_ERROR, 0x1);
}

TEST(Fault, HeartbeatLostWhileMovingStopsAndHolds) {
  SimRig rig;
  ASSERT_TRUE(rig.home_both());
  rig.set(RIG_CONFIG_HEARTBEAT_TIMEOUT, 0, 500);
  ASSERT_EQ(rig.move(kFar, kFar), RIG_OK);
  for (int i = 0; i < 5; ++i) {  // the host speaks every 200 ms: no fault
    rig.run_ms(200);
    rig_core_host_alive(&rig.core);
  }
  EXPECT_EQ(rig.status().fault, RIG_FAULT_NONE);
  expect_fault_and_stop(rig, RIG_FAULT_HEARTBEAT, 0);
  EXPECT_TRUE(rig.board.axis[0].enabled);  // stop and HOLD
  ASSERT_EQ(rig_core_clear_fault(&rig.core), RIG_OK);
  EXPECT_TRUE(rig.status().axis[0].homed);
  // Idle, the host may stay silent as long as it likes.
  rig.run_ms(2000);
  EXPECT_EQ(rig.status().fault, RIG_FAULT_NONE);
}

TEST(Fault, WatchdogResetIsLatchedAtBoot) {
  SimRig rig(nullptr, RIG_RESET_WATCHDOG);
  rig.run_ms(1);
  ASSERT_FALSE(rig.events.empty());
  EXPECT_EQ(rig.events[0].type, RIG_EVENT_FAULT);
  EXPECT_EQ(rig.status().fault, RIG_FAULT_WATCHDOG_RESET);
  EXPECT_EQ(rig_core_home(&rig.core, 0x3), RIG_ERR_FAULTED);
  ASSERT_EQ(rig_core_clear_fault(&rig.core), RIG_OK);
  EXPECT_TRUE(rig.home_both());
}

TEST(Fault, FirstCauseWinsAndEachFaultIsOneEvent) {
  SimRig rig;
  ASSERT_TRUE(rig.home_both());
  ASSERT_EQ(rig.move(kFar, 0, false, 0x1), RIG_OK);
  rig.run_ms(300);
  sim_board_set_estop(&rig.board, true);
  rig.run_ms(10);
  sim_board_set_driver_fault(&rig.board, 0, true);
  rig.run_ms(100);
  size_t faults = 0;
  for (const rig_event& e : rig.events) faults += e.type == RIG_EVENT_FAULT;
  EXPECT_EQ(faults, 1u);
  EXPECT_EQ(rig.status().fault, RIG_FAULT_ESTOP);
  // The event carries where the axes were: on the way, short of where the table coasted to.
  EXPECT_GT(rig.last(RIG_EVENT_FAULT)->position[0], SimRig::counts_of_deg(0.5));
  EXPECT_LE(rig.last(RIG_EVENT_FAULT)->position[0], rig.status().axis[0].encoder);
}

}  // namespace
}  // namespace goniocal::firmware_test
