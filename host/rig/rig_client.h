// The rig as the host's programs use it, and the only rig API above the link: identity, status,
// home, move (degrees or counts, absolute or relative, waiting for the SETTLED event), move and
// trigger (the run loop's step), trigger, configuration by name, clear-fault, stop, heartbeats
// and decoded events, over link::RigLink (protocol/SPEC.md), which only carries frames.
//
//   auto rig = rig::RigClient::open("/dev/pts/3");
//   rig->home(rig::kBothAxes);
//   rig::MoveResult m = rig->move({.target = {10.0, -5.0}});       // degrees, absolute
//   rig::Triggered t = rig->move_and_trigger(1.0, 2.0);           // the latched angles
//
// This is the one place where encoder counts become degrees (the counts per revolution of
// IDENTIFY; 0 deg is each axis' index) and MCU ticks become seconds (IDENTIFY's tick_hz).
// Errors: a FAULT event while waiting throws RigFault (ErrorKind::rig_fault, exit code 7) naming
// the latched cause; a settle timeout throws SettleTimeout (a RigFault the client already
// cleared: worth another try); a command refused because a fault is latched throws FaultActive
// (a link::CommandRefused whose message names the fault); no event in time throws RigTimeout
// (ErrorKind::communication).
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "io/error.h"
#include "link/rig_link.h"

namespace goniocal::rig {

constexpr uint8_t kPsi = 0, kPhi = 1;
constexpr uint8_t kPsiOnly = 0x1, kPhiOnly = 0x2, kBothAxes = 0x3;  // axis masks

// Names of the protocol's fault causes, including the ones the firmware appends after the
// message table's (stall 8, exposure_not_confirmed 9, watchdog_reset 10, trigger_lost 11).
std::string fault_name(uint8_t cause);
std::string axis_name(uint8_t axis);  // "psi", "phi", "none"

struct AxisStatus {
  int32_t commanded_counts = 0, encoder_counts = 0;
  std::optional<int32_t> target_counts;  // protocol 1.1 and later: where the axis was sent
  double encoder_deg = 0;
  bool homed = false, moving = false, settled = false;
};

// IDENTIFY, decoded.
struct AxisIdentity {
  uint32_t counts_per_rev = 0;
  int32_t soft_limit_min_counts = 0, soft_limit_max_counts = 0;
  double soft_limit_min_deg = 0, soft_limit_max_deg = 0;
};

struct RigIdentity {
  std::string protocol_version;  // "1.0"
  std::string firmware_version, build_id, board;
  std::string mcu_id;            // hex
  uint32_t capabilities = 0;
  uint32_t message_table_hash = 0;
  bool message_table_matches = false;  // the rig's message table is this host's
  uint32_t tick_hz = 0;
  std::vector<AxisIdentity> axes;
};

// The MCU's own link counters (GET_STATUS).
struct McuLinkCounters {
  uint32_t crc_errors = 0, framing_errors = 0, retransmits = 0, duplicates = 0, out_of_order = 0;
};

struct RigStatus {
  std::string state;  // gp_state_name: unhomed, homing, ready, moving, settling, fault
  bool faulted = false;  // state is fault
  std::string fault;  // fault_name
  uint8_t fault_cause = 0;  // GP_FAULT_*
  uint8_t fault_axis = GP_NO_AXIS;
  std::array<AxisStatus, 2> axes{};
  double uptime_s = 0;
  uint32_t trigger_count = 0;
  McuLinkCounters mcu_link;
  gp_status_reply raw{};
};

struct Settled {
  std::array<int32_t, 2> counts{};
  std::array<double, 2> deg{};
  double settle_time_s = 0;
};

struct Triggered {
  uint32_t trigger_count = 0;
  std::array<int32_t, 2> counts{};  // latched at the trigger edge
  std::array<double, 2> deg{};
  double settle_time_s = 0;         // how long the table took to settle (0 for a bare TRIGGER)
  uint64_t timestamp_ticks = 0;     // MCU clock at the trigger edge (the journal keeps it raw)
  double timestamp_s = 0;
};

struct FaultReport {
  uint8_t cause = 0;
  std::string name;
  uint8_t axis = GP_NO_AXIS;
  std::array<int32_t, 2> counts{};
  std::array<double, 2> deg{};
};

// A fault reported by the rig while a command waited; what() names the cause and position.
class RigFault : public Error {
 public:
  explicit RigFault(const FaultReport& report);
  RigFault(const FaultReport& report, const std::string& message);
  const FaultReport& report() const { return report_; }

 private:
  FaultReport report_;
};

// The table did not settle within settle_timeout_ms: the firmware latched SETTLE_TIMEOUT.
// Unlike other faults this needs no person: move_and_trigger clears it (cleared()) so the move
// can be tried again.
class SettleTimeout : public RigFault {
 public:
  SettleTimeout(const FaultReport& report, bool cleared);
  bool cleared() const { return cleared_; }

 private:
  bool cleared_;
};

// A command the rig refused because a fault is latched; what() names the fault and its axis.
class FaultActive : public link::CommandRefused {
 public:
  FaultActive(const link::CommandRefused& refused, const FaultReport& latched);
  const FaultReport& latched() const { return latched_; }

 private:
  FaultReport latched_;
};

// No event within the wait's timeout (the rig is silent or the link is gone).
class RigTimeout : public Error {
 public:
  explicit RigTimeout(const std::string& message) : Error(ErrorKind::communication, message) {}
};

struct MoveRequest {
  // Targets per axis (psi, phi); an empty optional leaves that axis where it is.
  std::array<std::optional<double>, 2> target{};
  bool in_counts = false;  // targets are encoder counts instead of degrees
  bool relative = false;
  bool trigger_when_settled = false;
};

struct MoveResult {
  std::optional<Settled> settled;      // unless the move did not wait
  std::optional<Triggered> triggered;  // with trigger_when_settled
};

// Anything the rig can send, decoded with the rig's units.
struct RigEvent {
  std::string type;  // homed, settled, triggered, fault
  uint8_t axis = GP_NO_AXIS;  // homed, fault
  std::optional<Settled> settled;
  std::optional<Triggered> triggered;
  std::optional<FaultReport> fault;
};

struct ClientOptions {
  std::chrono::milliseconds motion_timeout{180000};  // move / trigger, real time
  std::chrono::milliseconds home_timeout{600000};    // home: a real table may search a whole turn
  // HEARTBEAT sent this often while waiting for motion (0: none; the link's own
  // LinkOptions::heartbeat_interval feeds the watchdog without waiting for replies).
  std::chrono::milliseconds heartbeat_interval{200};
};

class RigClient {
 public:
  explicit RigClient(std::unique_ptr<link::RigLink> link, ClientOptions options = {});
  static std::unique_ptr<RigClient> open(const std::string& port, const link::LinkOptions& link = {},
                                         ClientOptions options = {});

  const gp_identify_reply& identity() const { return identity_; }  // as IDENTIFY sent it
  const RigIdentity& info() const { return info_; }                 // decoded
  const std::string& port() const;
  link::RigLink& link() { return *link_; }
  link::LinkHealth health() const;

  // The conversions (a mean of several latched counts keeps its fraction). NaN for an axis
  // whose counts per revolution the rig reports as 0.
  double counts_to_deg(uint8_t axis, double counts) const;
  // Throws Error(bad_input) for an angle beyond the counts' range.
  int32_t deg_to_counts(uint8_t axis, double deg) const;
  double ticks_to_s(uint64_t ticks) const;

  RigStatus status();
  // Homes the axes in the mask and waits for each HOMED event.
  void home(uint8_t axis_mask = kBothAxes);
  // Starts a move; with wait (the default) returns once it settled (and triggered).
  MoveResult move(const MoveRequest& request, bool wait = true);
  // Moves both axes to (psi, phi) degrees, absolute, fires the trigger once the encoders say
  // the table settled, and returns the angles latched at that trigger (a TRIGGERED newer than
  // any this client returned before: a late one of an abandoned attempt is skipped). A settle
  // timeout is cleared and thrown as SettleTimeout: retryable.
  Triggered move_and_trigger(double psi_deg, double phi_deg);
  // Fires the trigger now and waits for TRIGGERED (timeout 0: ClientOptions::motion_timeout).
  Triggered trigger(std::chrono::milliseconds timeout = std::chrono::milliseconds(0));
  void stop();
  void clear_fault();
  uint32_t heartbeat(uint32_t token);
  // Asks the firmware to jump to the ROM bootloader (goniocal flash); the link is closed after.
  void enter_bootloader();

  // Configuration by name: a protocol parameter (e.g. "settle_window_counts",
  // "max_velocity_cps") or a firmware field (e.g. "MAX_SPEED", "TRIGGER_DELAY"; case does not
  // matter); per-axis names need `axis`. Throws Error(usage) for an unknown name.
  int32_t config_get(const std::string& name, std::optional<uint8_t> axis = std::nullopt);
  int32_t config_set(const std::string& name, int32_t value, std::optional<uint8_t> axis = std::nullopt);
  struct ConfigName {
    std::string name, unit, summary;
    bool per_axis = false;
  };
  static std::vector<ConfigName> config_names();

  // Every event from now on, decoded; handlers run on the link's reader thread, before the
  // event reaches the waits (a handler has seen a TRIGGERED before move_and_trigger returns it).
  int subscribe(std::function<void(const RigEvent&)> handler);
  void unsubscribe(int id);
  // Waits for the next event of any kind (removing it from the queue).
  std::optional<RigEvent> next_event(std::chrono::milliseconds timeout);

  RigEvent decode(const link::Event& event) const;

 private:
  // Waits for an event matching `type` while sending heartbeats; throws RigFault on FAULT
  // (SettleTimeout, after clearing it, for a settle timeout) and RigTimeout after `timeout`.
  link::Event wait_for(uint8_t type, std::chrono::milliseconds timeout,
                       const std::function<bool(const link::Event&)>& also = nullptr);
  Triggered wait_triggered(std::chrono::milliseconds timeout);
  // Runs one command; a refusal because a fault is latched becomes FaultActive.
  template <typename Command>
  auto guarded(Command&& command) -> decltype(command());
  FaultReport latched_fault();
  uint16_t param_id(const std::string& name, std::optional<uint8_t> axis) const;

  std::unique_ptr<link::RigLink> link_;
  ClientOptions options_;
  gp_identify_reply identity_{};
  RigIdentity info_;
  uint32_t last_trigger_count_ = 0;  // the newest TRIGGERED this client returned or saw in status
};

}  // namespace goniocal::rig
