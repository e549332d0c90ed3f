// Hardware-in-the-loop: the host's RigClient against the emulator (the real firmware core on a
// simulated table) over a real pty, with faults injected through the emulator's control socket.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <nlohmann/json.hpp>
#include <thread>

#include "hil_helpers.h"

namespace goniocal::emulator_test {
namespace {

using std::chrono::milliseconds;

// After a fault the motors stop: no axis reports motion and the plant's motors take no steps.
void expect_motion_stopped(rig::RigClient& rig, const EmulatorProcess& emulator) {
  const auto deadline = std::chrono::steady_clock::now() + milliseconds(5000);
  while (std::chrono::steady_clock::now() < deadline) {
    rig::RigStatus s = rig.status();
    if (!s.axes[0].moving && !s.axes[1].moving) break;
    std::this_thread::sleep_for(milliseconds(20));
  }
  const auto before = plant(emulator)["motor_steps"];
  std::this_thread::sleep_for(milliseconds(200));
  EXPECT_EQ(plant(emulator)["motor_steps"], before);
  rig::RigStatus s = rig.status();
  EXPECT_EQ(s.state, "fault");
  EXPECT_FALSE(s.axes[0].moving);
  EXPECT_FALSE(s.axes[1].moving);
}

TEST(Hil, MovesAreRefusedBeforeHoming) {
  EmulatorProcess emulator;
  auto rig = connect(emulator);
  rig::MoveRequest move;
  move.target = {1.0, std::nullopt};
  try {
    rig->move(move);
    FAIL() << "move before homing was accepted";
  } catch (const link::CommandRefused& e) {
    EXPECT_EQ(e.status(), GP_STATUS_NOT_HOMED);
  }
}

TEST(Hil, GridOfMovesLatchesTheTrueAnglesWithinTheEncoderResolution) {
  EmulatorProcess emulator;
  auto rig = connect(emulator);
  rig->home();
  std::vector<rig::Triggered> triggers;
  for (double psi : {-20.0, 0.0, 15.5}) {
    for (double phi : {-10.0, 5.0, 30.25}) {
      rig::MoveRequest move;
      move.target = {psi, phi};
      move.trigger_when_settled = true;
      rig::MoveResult result = rig->move(move);
      ASSERT_TRUE(result.settled && result.triggered);
      // Settled inside the default window (3 counts) around the target.
      EXPECT_LE(std::abs(result.settled->counts[0] - rig->deg_to_counts(0, psi)), 3);
      EXPECT_LE(std::abs(result.settled->counts[1] - rig->deg_to_counts(1, phi)), 3);
      triggers.push_back(*result.triggered);
    }
  }
  const std::vector<GroundTruthRow> truth = emulator.ground_truth();
  ASSERT_EQ(truth.size(), triggers.size());
  for (size_t i = 0; i < truth.size(); ++i) {
    EXPECT_EQ(triggers[i].trigger_count, i + 1);
    EXPECT_EQ(truth[i].pulse, i + 1);
    for (int axis = 0; axis < 2; ++axis) {
      // Quantisation (one count) plus the simulated encoder's periodic error (0.2 counts).
      EXPECT_NEAR(triggers[i].counts[axis], truth[i].from_index_counts[axis], 1.25)
          << "trigger " << i + 1 << " axis " << axis;
    }
  }
}

struct Injection {
  const char* on;
  const char* off;
  const char* cause;
  uint8_t axis;
};

class HilFault : public ::testing::TestWithParam<Injection> {};

TEST_P(HilFault, ReachesTheHostAsItsEventAndMotionStops) {
  const Injection& injection = GetParam();
  EmulatorProcess emulator;
  auto rig = connect(emulator);
  rig->home();
  rig::MoveRequest move;
  move.target = {40.0, -40.0};
  rig->move(move, /*wait=*/false);
  std::this_thread::sleep_for(milliseconds(20));
  ASSERT_EQ(emulator.control(injection.on), "ok");
  auto fault = wait_fault(*rig);
  ASSERT_TRUE(fault) << "no FAULT event after '" << injection.on << "'";
  EXPECT_EQ(fault->name, injection.cause);
  EXPECT_EQ(fault->axis, injection.axis);
  expect_motion_stopped(*rig, emulator);
  ASSERT_EQ(emulator.control(injection.off), "ok");
  rig->clear_fault();
  EXPECT_NE(rig->status().state, "fault");
}

INSTANTIATE_TEST_SUITE_P(
    Injected, HilFault,
    ::testing::Values(Injection{"estop on", "estop off", "emergency stop", GP_NO_AXIS},
                      Injection{"driver-fault psi on", "driver-fault psi off", "motor driver", 0},
                      Injection{"stall phi on", "stall phi off", "stall", 1},
                      Injection{"encoder-dropout psi on", "encoder-dropout psi off", "stall", 0}),
    [](const ::testing::TestParamInfo<Injection>& param_info) {
      std::string name = param_info.param.on;
      for (char& c : name) c = std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
      return name;
    });

TEST(Hil, ALimitSwitchInTheWayStopsTheMove) {
  // A plant whose + switch of psi sits inside the soft limits (a misconfigured rig).
  const std::string plant_path = ::testing::TempDir() + "limit_plant.json";
  std::ofstream(plant_path) << R"({"axes": {"psi": {"limit_pos_deg": 12.0}}})";
  EmulatorProcess emulator({"--plant", plant_path});
  auto rig = connect(emulator);
  rig->home();
  rig::MoveRequest move;
  move.target = {30.0, std::nullopt};
  try {
    rig->move(move);
    FAIL() << "the move through the switch settled";
  } catch (const rig::RigFault& e) {
    EXPECT_EQ(e.report().name, "limit switch");
    EXPECT_EQ(e.report().axis, 0);
    EXPECT_NEAR(e.report().deg[0], 12.0 - 1.2345, 0.05);  // switch angle, from the index
  }
  expect_motion_stopped(*rig, emulator);
  rig->clear_fault();  // allowed on the switch; moving back off it works
  move.target = {5.0, std::nullopt};
  EXPECT_TRUE(rig->move(move).settled);
}

TEST(Hil, ExposureNeverConfirmedFailsTheTrigger) {
  EmulatorProcess emulator;
  auto rig = connect(emulator);
  ASSERT_EQ(emulator.control("exposure never"), "ok");
  try {
    rig->trigger();
    FAIL() << "trigger without exposure was reported as done";
  } catch (const rig::RigFault& e) {
    EXPECT_EQ(e.report().name, "exposure not confirmed");
    EXPECT_EQ(e.kind(), ErrorKind::rig_fault);
  }
  EXPECT_EQ(rig->status().fault, "exposure not confirmed");
}

TEST(Hil, HostSilenceWhileMovingIsHeartbeatLost) {
  // Heartbeats are real time on the host and virtual time in the firmware: pace the virtual
  // clock (4x) so a 1 s (virtual) timeout is 250 ms of real silence.
  EmulatorProcess emulator({"--speed", "4"});
  link::LinkOptions link_options;
  link_options.connect_timeout = milliseconds(5000);
  rig::ClientOptions client_options;
  client_options.heartbeat_interval = milliseconds(40);
  auto rig = rig::RigClient::open(emulator.pty(), link_options, client_options);
  rig->home();
  EXPECT_EQ(rig->config_set("heartbeat_timeout_ms", 1000), 1000);
  rig::MoveRequest move;
  move.target = {20.0, 20.0};
  rig->move(move, /*wait=*/false);  // and then say nothing
  auto fault = wait_fault(*rig);
  ASSERT_TRUE(fault);
  EXPECT_EQ(fault->name, "heartbeat lost");
  expect_motion_stopped(*rig, emulator);
  rig->clear_fault();
  EXPECT_TRUE(rig->status().axes[0].homed);  // stop and hold: the position is still known
  // While the client waits it sends heartbeats itself: the same move now completes.
  rig::MoveResult done = rig->move(move);
  EXPECT_TRUE(done.settled);
}

TEST(Hil, WatchdogResetIsReportedAfterTheReboot) {
  EmulatorProcess emulator;
  auto rig = connect(emulator);
  rig->home();
  ASSERT_EQ(emulator.control("reset watchdog"), "ok");
  // The host notices the reboot with its next request: the link reconnects, then the firmware
  // delivers the FAULT it latched at boot.
  EXPECT_EQ(rig->status().fault, "watchdog reset");
  auto fault = wait_fault(*rig);
  ASSERT_TRUE(fault);
  EXPECT_EQ(fault->name, "watchdog reset");
  rig::RigStatus s = rig->status();
  EXPECT_EQ(s.fault, "watchdog reset");
  EXPECT_FALSE(s.axes[0].homed);
  rig->clear_fault();
  rig->home();
  EXPECT_TRUE(rig->status().axes[1].homed);
}

TEST(Hil, LossyLinkExecutesEveryCommandExactlyOnce) {
  EmulatorProcess emulator({"--seed", "7"});
  auto rig = connect(emulator);
  rig->home();
  const rig::RigStatus start = rig->status();
  ASSERT_EQ(emulator.control("link-drop 0.003"), "ok");
  ASSERT_EQ(emulator.control("link-corrupt 0.003"), "ok");
  for (int i = 1; i <= 8; ++i) {
    rig::MoveRequest move;
    move.target = {0.5, -0.25};
    move.relative = true;
    move.trigger_when_settled = true;
    rig::MoveResult result = rig->move(move);
    ASSERT_TRUE(result.triggered);
    EXPECT_EQ(result.triggered->trigger_count, static_cast<uint32_t>(i));
  }
  ASSERT_EQ(emulator.control("link-drop 0"), "ok");
  ASSERT_EQ(emulator.control("link-corrupt 0"), "ok");
  rig::RigStatus s = rig->status();
  EXPECT_EQ(s.trigger_count, 8u);  // no trigger executed twice
  // No relative move executed twice (homing leaves the target where the encoder stopped).
  EXPECT_NEAR(s.axes[0].encoder_deg - start.axes[0].encoder_deg, 4.0, 0.001);
  EXPECT_NEAR(s.axes[1].encoder_deg - start.axes[1].encoder_deg, -2.0, 0.001);
  EXPECT_GT(s.raw.crc_errors + s.raw.framing_errors + rig->link().health().host.crc_errors +
                rig->link().health().host.framing_errors,
            0u);
}

TEST(Hil, ACableDisconnectIsRiddenOut) {
  EmulatorProcess emulator;
  auto rig = connect(emulator);
  rig->home();
  ASSERT_EQ(emulator.control("disconnect 600"), "ok");
  // Sent into the dead cable: the link retransmits (and reconnects) until it comes back.
  rig::MoveRequest move;
  move.target = {3.0, 4.0};
  rig::MoveResult result = rig->move(move);
  ASSERT_TRUE(result.settled);
  EXPECT_LE(std::abs(result.settled->counts[1] - rig->deg_to_counts(1, 4.0)), 3);
  EXPECT_EQ(rig->status().state, "ready");
}

TEST(Hil, TheSamePortServesTcp) {
  EmulatorProcess emulator({"--no-pty", "--tcp", "0"});
  ASSERT_EQ(emulator.tcp().rfind("tcp://127.0.0.1:", 0), 0u);
  link::LinkOptions options;
  options.connect_timeout = milliseconds(5000);
  auto rig = rig::RigClient::open(emulator.tcp(), options);
  EXPECT_EQ(link::text_field(rig->identity().board_name, sizeof rig->identity().board_name), "goniocal-sim");
  EXPECT_EQ(rig->identity().counts_per_rev[0], 8388608u);
  EXPECT_NE(rig->identity().capabilities & GP_CAP_EMULATED, 0u);
  rig->home(rig::kPhiOnly);
  EXPECT_TRUE(rig->status().axes[1].homed);
  EXPECT_FALSE(rig->status().axes[0].homed);
}

}  // namespace
}  // namespace goniocal::emulator_test
