// What protocol/SPEC.md 6.1-6.5 says each command does, checked against the firmware through the
// wire (a host endpoint, real frames): one test per decision of issue 21.
#include <gtest/gtest.h>

#include <cstdlib>

#include "wire_rig.h"

namespace goniocal::firmware_test {
namespace {

constexpr int32_t kCountsPerDeg = 8388608 / 360;

int32_t settled_encoder(const WireEvent& e, int axis) {
  return WireRig::decode<gp_settled_event>(gp_settled_event_layout, e.payload).encoder[axis];
}

TEST(Wire, StopCancelsTheMoveNoSettledFollowsAndTheTargetIsWhereItStopped) {
  WireRig rig;
  ASSERT_TRUE(rig.home_both());
  ASSERT_EQ(rig.move(0x3, 20 * kCountsPerDeg, 20 * kCountsPerDeg).status, GP_STATUS_OK);
  rig.run_ms(200);
  ASSERT_EQ(rig.status().state, GP_STATE_MOVING);
  ASSERT_EQ(rig.request(GP_MSG_STOP).status, GP_STATUS_OK);
  ASSERT_TRUE(rig.run_until_idle());
  rig.run_ms(500);
  EXPECT_FALSE(rig.wait_event(GP_MSG_EVENT_SETTLED, 0)) << "SPEC 6.5: no SETTLED after STOP";
  const gp_status_reply s = rig.status();
  EXPECT_EQ(s.state, GP_STATE_READY);
  for (int axis = 0; axis < 2; ++axis) {
    EXPECT_EQ(s.axis_flags[axis] & GP_AXIS_SETTLED, 0) << axis;
    EXPECT_EQ(s.axis_flags[axis] & GP_AXIS_HOMED, GP_AXIS_HOMED) << axis;
    EXPECT_GT(s.commanded[axis], 0);
    EXPECT_LT(s.commanded[axis], 20 * kCountsPerDeg);
  }
  // The target is where the axes stopped (GET_STATUS since 1.1), and a relative move starts
  // from there, not from the abandoned target.
  EXPECT_EQ(s.target[0], s.commanded[0]);
  EXPECT_EQ(s.target[1], s.commanded[1]);
  const int32_t stopped = s.commanded[0];
  ASSERT_EQ(rig.move(0x1, 1000, 0, true).status, GP_STATUS_OK);
  const auto settled = rig.wait_event(GP_MSG_EVENT_SETTLED);
  ASSERT_TRUE(settled);
  EXPECT_LE(std::abs(settled_encoder(*settled, 0) - (stopped + 1000)), 3);
}

TEST(Wire, RelativeMovesAddToTheTargetNotToTheCommandedPosition) {
  WireRig rig;
  ASSERT_TRUE(rig.home_both());
  ASSERT_EQ(rig.move(0x1, 100000, 0).status, GP_STATUS_OK);
  ASSERT_TRUE(rig.wait_event(GP_MSG_EVENT_SETTLED));
  for (int i = 0; i < 3; ++i) {
    ASSERT_EQ(rig.move(0x1, 5001, 0, true).status, GP_STATUS_OK);
    ASSERT_TRUE(rig.wait_event(GP_MSG_EVENT_SETTLED));
  }
  const gp_status_reply s = rig.status();
  EXPECT_EQ(s.target[0], 115003);
  EXPECT_LE(std::abs(s.encoder[0] - 115003), 3) << "within the settle window (3) of 100000 + 3 x 5001";
}

TEST(Wire, BusyWhileAMoveIsInProgressForTriggerHomeAndConfigSetButNotForQueries) {
  WireRig rig;
  ASSERT_TRUE(rig.home_both());
  ASSERT_EQ(rig.move(0x3, 10 * kCountsPerDeg, 0).status, GP_STATUS_OK);
  rig.run_ms(50);
  EXPECT_EQ(rig.request(GP_MSG_TRIGGER).status, GP_STATUS_BUSY);
  EXPECT_EQ(rig.home(0x1).status, GP_STATUS_BUSY);
  EXPECT_EQ(rig.move(0x1, 0, 0).status, GP_STATUS_BUSY);
  // Every CONFIG_SET, not only the motion parameters (SPEC 6.4); CONFIG_GET is always allowed.
  EXPECT_EQ(rig.config_set(GP_PARAM_TRIGGER_PULSE_US, 500).status, GP_STATUS_BUSY);
  EXPECT_EQ(rig.config_get(GP_PARAM_TRIGGER_PULSE_US).status, GP_STATUS_OK);
  ASSERT_TRUE(rig.wait_event(GP_MSG_EVENT_SETTLED));
  EXPECT_EQ(rig.config_set(GP_PARAM_TRIGGER_PULSE_US, 500).status, GP_STATUS_OK);
}

TEST(Wire, BusyWhileATriggerIsPending) {
  WireRig rig;
  ASSERT_TRUE(rig.home_both());
  // A long exposure confirmation window and a slow pulse keep the trigger pending a while.
  ASSERT_EQ(rig.config_set(GP_PARAM_NATIVE_ID(GP_CONFIG_TRIGGER_DELAY, 0), 200000).status, GP_STATUS_OK);
  ASSERT_EQ(rig.request(GP_MSG_TRIGGER).status, GP_STATUS_OK);
  EXPECT_EQ(rig.status().state, GP_STATE_TRIGGERING) << "since 1.1; 1.0 said ready";
  EXPECT_EQ(rig.request(GP_MSG_TRIGGER).status, GP_STATUS_BUSY);
  EXPECT_EQ(rig.home(0x1).status, GP_STATUS_BUSY);
  EXPECT_EQ(rig.move(0x1, 1000, 0).status, GP_STATUS_BUSY);
  const auto triggered = rig.wait_event(GP_MSG_EVENT_TRIGGERED);
  ASSERT_TRUE(triggered);
  const auto t = WireRig::decode<gp_triggered_event>(gp_triggered_event_layout, triggered->payload);
  EXPECT_EQ(t.trigger_count, 1u);
  EXPECT_EQ(rig.status().state, GP_STATE_READY);
  EXPECT_EQ(rig.move(0x1, 1000, 0).status, GP_STATUS_OK);
}

TEST(Wire, IdentifyReportsTheLinkWindowAndStatusTheCountersSpecSection5Lists) {
  WireRig rig;
  const WireReply r = rig.request(GP_MSG_IDENTIFY);
  const auto id = WireRig::decode<gp_identify_reply>(gp_identify_reply_layout, r.body);
  EXPECT_EQ(id.protocol_minor, GP_PROTOCOL_VERSION_MINOR);
  EXPECT_EQ(id.link_window, RIG_LINK_WINDOW);
  EXPECT_EQ(id.message_table_hash, gp_message_table_hash());
  rig.fw.rx_overruns = 7;  // what rig_isr_serial_rx counts when its ring is full
  rig.fw.link.counters.held = 5;
  rig.fw.link.counters.version_errors = 3;
  const gp_status_reply s = rig.status();
  EXPECT_EQ(s.rx_overruns, 7u);
  EXPECT_EQ(s.held, 5u);
  EXPECT_EQ(s.version_errors, 3u);
}

TEST(Wire, ConfigSetOfBothAxesIsAllOrNothing) {
  WireRig rig;
  // phi's following error below the window psi would accept: the pair must be refused whole.
  ASSERT_EQ(rig.config_set(GP_PARAM_FOLLOWING_ERROR_COUNTS + 1, 100).status, GP_STATUS_OK);
  const WireReply r = rig.config_set(GP_PARAM_SETTLE_WINDOW_COUNTS, 500);
  EXPECT_EQ(r.status, GP_STATUS_BAD_VALUE);
  EXPECT_EQ(r.bad_field, 2);
  EXPECT_EQ(rig.config_value(GP_PARAM_NATIVE_ID(GP_CONFIG_SETTLE_WINDOW, 0)), 3) << "psi unchanged";
  EXPECT_EQ(rig.config_value(GP_PARAM_NATIVE_ID(GP_CONFIG_SETTLE_WINDOW, 1)), 3) << "phi unchanged";
  ASSERT_EQ(rig.config_set(GP_PARAM_SETTLE_WINDOW_COUNTS, 50).status, GP_STATUS_OK);
  EXPECT_EQ(rig.config_value(GP_PARAM_NATIVE_ID(GP_CONFIG_SETTLE_WINDOW, 1)), 50);
}

TEST(Wire, EveryParameterOfTheTableAnswersWithItsDefaultAndUnknownIdsAreField1) {
  WireRig rig;
  for (size_t i = 0; i < gp_config_field_count; ++i) {
    const gp_config_field& f = gp_config_fields[i];
    for (uint8_t axis = 0; axis < (f.per_axis ? 2 : 1); ++axis) {
      EXPECT_EQ(rig.config_value(GP_PARAM_NATIVE_ID(f.id, axis)), f.default_value) << f.name;
    }
    const WireReply above = rig.config_set(GP_PARAM_NATIVE_ID(f.id, 0), f.max == INT32_MAX ? f.max : f.max + 1);
    if (f.max < INT32_MAX) {
      EXPECT_EQ(above.bad_field, 2) << f.name;
    }
  }
  for (uint16_t id : {uint16_t{0x0000}, uint16_t{0x0006}, uint16_t{0x0102}, GP_PARAM_NATIVE_ID(12, 0),
                      GP_PARAM_NATIVE_ID(GP_CONFIG_SETTLE_DWELL, 1), GP_PARAM_NATIVE_ID(GP_CONFIG_ACCEL, 2)}) {
    const WireReply r = rig.config_get(id);
    EXPECT_EQ(r.status, GP_STATUS_BAD_VALUE) << id;
    EXPECT_EQ(r.bad_field, 1) << id;
  }
  // The named velocity is MAX_SPEED converted: steps/s x counts_per_rev / steps_per_rev.
  const int64_t steps = rig.config_value(GP_PARAM_NATIVE_ID(GP_CONFIG_MAX_SPEED, 0));
  EXPECT_EQ(rig.config_value(GP_PARAM_MAX_VELOCITY_CPS), (steps * 8388608 + 2304000 / 2) / 2304000);
}

TEST(Wire, NonCommandTypesAreAcknowledgedButNeverAnswered) {
  WireRig rig;
  for (uint8_t type : {uint8_t{0x91}, uint8_t{0x40}, uint8_t{0x43}, uint8_t{0x7E}, uint8_t{0xFF}}) {
    ASSERT_TRUE(rig.send(type, {1, 2, 3}));
  }
  rig.run_ms(100);
  EXPECT_EQ(rig.host_in_flight(), 0) << "every frame was acknowledged";
  EXPECT_TRUE(rig.replies.empty());
  EXPECT_TRUE(rig.unexpected_types.empty());
  const WireReply r = rig.request(0x3F);
  EXPECT_EQ(r.type, 0xBF);
  EXPECT_EQ(r.status, GP_STATUS_UNKNOWN_MESSAGE);
  EXPECT_EQ(rig.request(GP_MSG_GET_STATUS).status, GP_STATUS_OK);
}

TEST(Wire, HomedReportsWhereTheIndexWasBeforeTheNewZero) {
  WireRig rig;
  const int32_t raw_at_boot = rig.board.axis[0].count;
  ASSERT_EQ(rig.home(0x1).status, GP_STATUS_OK);
  const auto homed = rig.wait_event(GP_MSG_EVENT_HOMED);
  ASSERT_TRUE(homed);
  const auto h = WireRig::decode<gp_homed_event>(gp_homed_event_layout, homed->payload);
  EXPECT_EQ(h.axis, 0);
  // Counts were 0 at power-up; the index is the count the plant carries it at (0.05 deg away).
  EXPECT_EQ(h.index_position, rig.board.axis[0].index_count - raw_at_boot);
  EXPECT_NEAR(h.index_position, 0.05 * 8388608 / 360, 100);
  ASSERT_TRUE(rig.run_until_idle());
  EXPECT_LE(std::abs(rig.status().encoder[0]), 3) << "the index is zero now";
  // Homing again (from behind the index, in the search direction) finds the same index at
  // (nearly) zero: the zero did not move.
  ASSERT_EQ(rig.move(0x1, -kCountsPerDeg / 2, 0).status, GP_STATUS_OK);
  ASSERT_TRUE(rig.wait_event(GP_MSG_EVENT_SETTLED));
  ASSERT_EQ(rig.home(0x1).status, GP_STATUS_OK);
  const auto again = rig.wait_event(GP_MSG_EVENT_HOMED);
  ASSERT_TRUE(again);
  EXPECT_LE(std::abs(WireRig::decode<gp_homed_event>(gp_homed_event_layout, again->payload).index_position), 2);
}

TEST(Wire, ClearFaultKeepsTheAxesHomedAfterAHeartbeatLossButNotAfterAnEmergencyStop) {
  WireRig rig;
  ASSERT_TRUE(rig.home_both());
  ASSERT_EQ(rig.config_set(GP_PARAM_HEARTBEAT_TIMEOUT_MS, 49).bad_field, 2) << "0 or at least 50 (SPEC 6.4)";
  ASSERT_EQ(rig.config_set(GP_PARAM_HEARTBEAT_TIMEOUT_MS, 100).status, GP_STATUS_OK);
  ASSERT_EQ(rig.move(0x3, 10 * kCountsPerDeg, 10 * kCountsPerDeg).status, GP_STATUS_OK);
  const auto fault = rig.wait_event(GP_MSG_EVENT_FAULT);  // the host says nothing while it moves
  ASSERT_TRUE(fault);
  EXPECT_EQ(WireRig::decode<gp_fault_event>(gp_fault_event_layout, fault->payload).cause, GP_FAULT_HEARTBEAT_LOST);
  ASSERT_TRUE(rig.run_until_idle());
  ASSERT_EQ(rig.request(GP_MSG_CLEAR_FAULT).status, GP_STATUS_OK);
  gp_status_reply s = rig.status();
  EXPECT_EQ(s.state, GP_STATE_READY);
  EXPECT_EQ(s.axis_flags[0] & GP_AXIS_HOMED, GP_AXIS_HOMED);

  ASSERT_EQ(rig.config_set(GP_PARAM_HEARTBEAT_TIMEOUT_MS, 0).status, GP_STATUS_OK);
  sim_board_set_estop(&rig.board, true);
  ASSERT_TRUE(rig.wait_event(GP_MSG_EVENT_FAULT));
  EXPECT_EQ(rig.request(GP_MSG_CLEAR_FAULT).status, GP_STATUS_FAULT_ACTIVE) << "the E-stop is still pressed";
  EXPECT_EQ(rig.request(GP_MSG_STOP).status, GP_STATUS_OK) << "STOP is always allowed";
  sim_board_set_estop(&rig.board, false);
  ASSERT_EQ(rig.request(GP_MSG_CLEAR_FAULT).status, GP_STATUS_OK);
  s = rig.status();
  EXPECT_EQ(s.state, GP_STATE_UNHOMED);
  EXPECT_EQ(rig.move(0x1, 0, 0).status, GP_STATUS_NOT_HOMED);
}

TEST(Wire, MoveChecksItsFieldsInTheSpecifiedOrder) {
  WireRig rig;
  gp_move_request m{};
  m.axis_mask = 0;  // also wrong, but mode and flags are checked first
  m.mode = 2;
  EXPECT_EQ(rig.request(GP_MSG_MOVE, WireRig::encode(gp_move_request_layout, m)).bad_field, 2);
  m.mode = 0;
  m.flags = 0x02;
  EXPECT_EQ(rig.request(GP_MSG_MOVE, WireRig::encode(gp_move_request_layout, m)).bad_field, 3);
  m.flags = 0;
  EXPECT_EQ(rig.request(GP_MSG_MOVE, WireRig::encode(gp_move_request_layout, m)).bad_field, 1);
  EXPECT_EQ(rig.move(0x1, 0, 0).status, GP_STATUS_NOT_HOMED);
  ASSERT_TRUE(rig.home_both());
  // Soft limits are inclusive.
  const int32_t max = rig.config_value(GP_PARAM_SOFT_LIMIT_MAX);
  EXPECT_EQ(rig.move(0x1, max + 1, 0).status, GP_STATUS_OUT_OF_LIMITS);
  EXPECT_EQ(rig.move(0x1, max + 1, 0).bad_field, 4);
  EXPECT_EQ(rig.move(0x1, max, 0).status, GP_STATUS_OK);
}

bool g_bootloader_entered = false;

TEST(Wire, EnterBootloaderChecksMagicThenSupportThenBusyAndWaitsForTheAck) {
  WireRig rig;
  auto request = [&](uint32_t magic) {
    return rig.request(GP_MSG_ENTER_BOOTLOADER,
                       WireRig::encode(gp_enter_bootloader_request_layout, gp_enter_bootloader_request{magic}));
  };
  EXPECT_EQ(request(0x1234).bad_field, 1);
  EXPECT_EQ(request(GP_BOOTLOADER_MAGIC).status, GP_STATUS_NOT_SUPPORTED) << "the sim board has no bootloader";
  rig.board.port.enter_bootloader = [](void*) { g_bootloader_entered = true; };
  ASSERT_TRUE(rig.home_both());
  ASSERT_EQ(rig.move(0x1, 10 * kCountsPerDeg, 0).status, GP_STATUS_OK);
  EXPECT_EQ(request(GP_BOOTLOADER_MAGIC).status, GP_STATUS_BUSY);
  ASSERT_TRUE(rig.wait_event(GP_MSG_EVENT_SETTLED));
  EXPECT_EQ(request(GP_BOOTLOADER_MAGIC).status, GP_STATUS_OK);
  EXPECT_TRUE(rig.fw.bootloader_pending);
  EXPECT_EQ(rig.fw.bootloader_at - rig.fw.core.now <= GP_BOOTLOADER_ACK_WAIT_MS * rig.fw.core.ticks_per_ms, true);
}

}  // namespace
}  // namespace goniocal::firmware_test
