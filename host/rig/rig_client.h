// The rig as the host's programs use it: home, move (degrees or counts, absolute or relative,
// waiting for the SETTLED event), trigger (waiting for TRIGGERED), configuration by name,
// clear-fault, status and events, over link::RigLink (protocol/SPEC.md).
//
//   auto rig = rig::RigClient::open("/dev/pts/3");
//   rig->home(rig::kBothAxes);
//   rig::Settled s = rig->move({.target = {10.0, -5.0}});          // degrees, absolute
//   rig::Triggered t = rig->trigger();
//
// Degrees <-> counts use the counts per revolution of IDENTIFY; 0 deg is each axis' index.
// A FAULT event while waiting throws RigFault (ErrorKind::rig_fault, exit code 7).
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
  double encoder_deg = 0;
  bool homed = false, moving = false, settled = false;
};

struct RigStatus {
  std::string state;  // gp_state_name: unhomed, homing, ready, moving, settling, fault
  std::string fault;  // fault_name
  uint8_t fault_axis = GP_NO_AXIS;
  std::array<AxisStatus, 2> axes{};
  double uptime_s = 0;
  uint32_t trigger_count = 0;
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
  double settle_time_s = 0;
  uint64_t timestamp_ticks = 0;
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
  const FaultReport& report() const { return report_; }

 private:
  FaultReport report_;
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
  std::chrono::milliseconds motion_timeout{180000};  // home / move / trigger, real time
  std::chrono::milliseconds heartbeat_interval{200}; // sent while waiting for motion
};

class RigClient {
 public:
  explicit RigClient(std::unique_ptr<link::RigLink> link, ClientOptions options = {});
  static std::unique_ptr<RigClient> open(const std::string& port, const link::LinkOptions& link = {},
                                         ClientOptions options = {});

  const gp_identify_reply& identity() const { return identity_; }
  link::RigLink& link() { return *link_; }

  double counts_to_deg(uint8_t axis, int64_t counts) const;
  int32_t deg_to_counts(uint8_t axis, double deg) const;

  RigStatus status();
  // Homes the axes in the mask and waits for each HOMED event.
  void home(uint8_t axis_mask = kBothAxes);
  // Starts a move; with wait (the default) returns once it settled (and triggered).
  MoveResult move(const MoveRequest& request, bool wait = true);
  // Fires the trigger now and waits for TRIGGERED.
  Triggered trigger();
  void stop();
  void clear_fault();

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

  // Every event from now on, decoded; handlers run on the link's reader thread.
  int subscribe(std::function<void(const RigEvent&)> handler);
  void unsubscribe(int id);
  // Waits for the next event of any kind (removing it from the queue).
  std::optional<RigEvent> next_event(std::chrono::milliseconds timeout);

  RigEvent decode(const link::Event& event) const;

 private:
  // Waits for an event matching `type` while sending heartbeats; throws RigFault on FAULT.
  link::Event wait_for(uint8_t type, const std::function<bool(const link::Event&)>& also = nullptr);
  uint16_t param_id(const std::string& name, std::optional<uint8_t> axis) const;

  std::unique_ptr<link::RigLink> link_;
  ClientOptions options_;
  gp_identify_reply identity_{};
};

}  // namespace goniocal::rig
