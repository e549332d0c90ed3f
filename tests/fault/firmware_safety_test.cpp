// Firmware safety through the real protocol: the host's RigClient against the emulator (the
// firmware core on the simulated table) over a pty. What tests/firmware checks on the core alone
// and tests/emulator/hil_test.cpp checks for the fault events themselves is not repeated here:
// this is the timing of the heartbeat stop in virtual time, alarms that outlive their cause until
// a person clears them, soft limits refused with the axis named, and impossible speeds refused
// field by field with the field named and nothing changed.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <nlohmann/json.hpp>
#include <thread>

#include "hil_helpers.h"

namespace goniocal::emulator_test {
namespace {

using std::chrono::milliseconds;

constexpr double kControlPeriodS = 100e-6;  // the emulator polls the firmware every 100 us

// Both motors at a standstill: no step for 200 ms of real time.
void wait_standstill(const EmulatorProcess& emulator) {
  for (int i = 0; i < 100; ++i) {
    const auto before = plant(emulator)["motor_steps"];
    std::this_thread::sleep_for(milliseconds(200));
    if (plant(emulator)["motor_steps"] == before) return;
  }
  ADD_FAILURE() << "the motors never stopped";
}

TEST(FirmwareSafety, HeartbeatLossStopsMotionWithinTheTimeoutInVirtualTime) {
  EmulatorProcess emulator({"--speed", "4"});
  auto rig = connect(emulator);
  rig->home();
  constexpr int kTimeoutMs = 300;
  ASSERT_EQ(rig->config_set("heartbeat_timeout_ms", kTimeoutMs), kTimeoutMs);
  const double v = rig->config_get("max_velocity_cps", 0), a = rig->config_get("acceleration_cps2", 0);
  // The cable is pulled right after a long move starts: from then on the firmware hears nothing.
  rig::MoveRequest move;
  move.target = {60.0, std::nullopt};
  rig->move(move, /*wait=*/false);
  ASSERT_EQ(emulator.control("disconnect 600000"), "ok");
  const double pulled_at = plant(emulator)["virtual_s"];
  wait_standstill(emulator);
  const nlohmann::json s = plant(emulator);
  // The firmware's heartbeat counts from the last command it received (link acknowledgements
  // do not feed it).
  const double last_heard = s["last_host_command_virtual_s"], raised = s["fault_event_virtual_s"],
               last_step = s["last_step_virtual_s"];
  ASSERT_LE(last_heard, pulled_at);
  ASSERT_GT(raised, last_heard) << "no FAULT event left the MCU";
  // The alarm is raised by the watchdog (not before: the move was still under way) within the
  // timeout plus one control period, counted from when the main loop took the last command off
  // the UART (itself up to one control period after its last byte arrived); then the motors brake to a standstill from at most top
  // speed, and take no step after that.
  const double timeout_s = kTimeoutMs / 1000.0, braking_s = v / a;
  EXPECT_GT(raised - last_heard, timeout_s - kControlPeriodS) << "the alarm came before the timeout";
  EXPECT_LE(raised - last_heard, timeout_s + 2 * kControlPeriodS)
      << "silence from " << last_heard << " s, alarm at " << raised << " s (virtual)";
  EXPECT_GT(last_step, raised) << "the table had stopped before the alarm: the test did not test the watchdog";
  EXPECT_LE(last_step - raised, braking_s + kControlPeriodS) << "still stepping " << last_step - raised << " s after the alarm";
  std::printf("heartbeat stop (virtual time): silence from %.6f s, alarm at %.6f s (%.3f ms for a %d ms timeout), "
              "last motor step at %.6f s (%.1f ms of braking, at most %.1f ms from top speed)\n",
              last_heard, raised, 1000 * (raised - last_heard), kTimeoutMs, last_step, 1000 * (last_step - raised),
              1000 * braking_s);
  // The cable back: a host that connects hears the latched alarm.
  ASSERT_EQ(emulator.control("disconnect 0"), "ok");
  rig.reset();
  EXPECT_EQ(connect(emulator)->status().fault, "heartbeat lost");
}

// An alarm latches: it survives the end of its cause and refuses motion until cleared.
void expect_latched(rig::RigClient& rig, const std::string& fault) {
  std::this_thread::sleep_for(milliseconds(300));
  rig::RigStatus s = rig.status();
  EXPECT_EQ(s.state, "fault");
  EXPECT_EQ(s.fault, fault);
  rig::MoveRequest move;
  move.target = {1.0, 1.0};
  try {
    rig.move(move);
    ADD_FAILURE() << "a move was accepted while '" << fault << "' was latched";
  } catch (const link::CommandRefused& e) {
    EXPECT_EQ(e.status(), GP_STATUS_FAULT_ACTIVE) << e.what();
    // The refusal says which fault is latched, not only "fault active".
    EXPECT_NE(std::string(e.what()).find("(" + fault + ", axis "), std::string::npos) << e.what();
  }
  rig.clear_fault();
  EXPECT_NE(rig.status().state, "fault");
}

TEST(FirmwareSafety, EmergencyStopLatchesUntilCleared) {
  EmulatorProcess emulator;
  auto rig = connect(emulator);
  rig->home();
  ASSERT_EQ(emulator.control("estop on"), "ok");
  auto fault = wait_fault(*rig);
  ASSERT_TRUE(fault);
  EXPECT_EQ(fault->name, "emergency stop");
  EXPECT_THROW(rig->clear_fault(), Error);  // refused while the button is pressed
  ASSERT_EQ(emulator.control("estop off"), "ok");
  expect_latched(*rig, "emergency stop");
}

TEST(FirmwareSafety, LimitSwitchLatchesUntilCleared) {
  const std::string plant_path = ::testing::TempDir() + "safety_limit_plant.json";
  std::ofstream(plant_path) << R"({"axes": {"phi": {"limit_neg_deg": -10.0}}})";
  EmulatorProcess emulator({"--plant", plant_path});
  auto rig = connect(emulator);
  rig->home();
  rig::MoveRequest move;
  move.target = {std::nullopt, -30.0};
  try {
    rig->move(move);
    FAIL() << "the move through the switch settled";
  } catch (const rig::RigFault& e) {
    EXPECT_EQ(e.report().name, "limit switch");
    EXPECT_EQ(e.report().axis, 1);
  }
  expect_latched(*rig, "limit switch");
}

TEST(FirmwareSafety, MovesPastTheSoftLimitsAreRefusedNamingTheAxis) {
  EmulatorProcess emulator;
  auto rig = connect(emulator);
  rig->home();
  const rig::RigStatus start = rig->status();
  for (uint8_t axis = 0; axis < 2; ++axis) {
    const int32_t limit = rig->config_get("soft_limit_max", axis);
    rig::MoveRequest move;
    move.in_counts = true;
    move.target[axis] = static_cast<double>(limit) + 1;
    try {
      rig->move(move);
      ADD_FAILURE() << "a target past the soft limit of " << rig::axis_name(axis) << " was accepted";
    } catch (const link::CommandRefused& e) {
      EXPECT_EQ(e.status(), GP_STATUS_OUT_OF_LIMITS);
      EXPECT_EQ(e.kind(), ErrorKind::bad_input);
      EXPECT_NE(std::string(e.what()).find(axis == 0 ? "psi" : "phi"), std::string::npos) << e.what();
    }
  }
  const rig::RigStatus after = rig->status();  // refused, so nothing moved
  for (int axis = 0; axis < 2; ++axis) {
    EXPECT_EQ(after.axes[axis].commanded_counts, start.axes[axis].commanded_counts);
    EXPECT_FALSE(after.axes[axis].moving);
  }
  EXPECT_EQ(after.state, "ready");
}

struct BadSpeed {
  const char* name;
  uint8_t axis;
  int32_t value;
};

TEST(FirmwareSafety, ImpossibleSpeedsAreRefusedFieldByFieldAndChangeNothing) {
  EmulatorProcess emulator;
  auto rig = connect(emulator);
  const BadSpeed bad[] = {
      {"max_velocity_cps", 0, 0},              // below the range
      {"max_velocity_cps", 1, -5},
      {"acceleration_cps2", 0, 0},
      {"acceleration_cps2", 1, -1000},
      {"MAX_SPEED", 0, 60000},                 // faster than the step tick can step
      {"HOME_SPEED", 1, 48001},                // homing faster than the top speed
  };
  for (const BadSpeed& b : bad) {
    const int32_t before = rig->config_get(b.name, b.axis);
    try {
      rig->config_set(b.name, b.value, b.axis);
      ADD_FAILURE() << b.name << " = " << b.value << " was accepted";
    } catch (const link::CommandRefused& e) {
      EXPECT_EQ(e.kind(), ErrorKind::bad_input) << e.what();
      std::string what = e.what();
      for (char& c : what) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      std::string name = b.name;
      for (char& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      EXPECT_NE(what.find(name), std::string::npos) << "the refusal does not name the field: " << e.what();
    }
    EXPECT_EQ(rig->config_get(b.name, b.axis), before) << b.name << " changed although refused";
  }
  // The same rig still takes a sane speed.
  const int32_t v = rig->config_get("max_velocity_cps", 0);
  EXPECT_NEAR(rig->config_set("max_velocity_cps", v - 1000, 0), v - 1000, 0.01 * v);  // in the rig's steps
}

}  // namespace
}  // namespace goniocal::emulator_test
