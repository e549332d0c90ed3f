// The host's end of the wire protocol (protocol/SPEC.md): a reader thread drives the C link
// endpoint over a Transport; requests wait for their responses with a timeout; events go to
// subscribers and to a queue; a vanished or silent port is reopened and the session restarted.
// It carries frames and their protocol structs only: units (degrees, seconds), waiting for
// motion and fault handling are rig::RigClient's (host/rig/rig_client.h).
//
//   auto rig = link::RigLink::open("/dev/ttyUSB0");     // connects, IDENTIFYs, checks version
//   rig->move({.axis_mask = 3, .target = {1000, 2000}}); // returns when the MCU accepted it
//   auto settled = rig->wait_event(link::is_type(GP_MSG_EVENT_SETTLED), 10s);
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <variant>
#include <vector>

#include "goniocal/protocol/link.h"
#include "goniocal/protocol/messages.h"
#include "io/error.h"
#include "transport/transport.h"

namespace goniocal::link {

struct LinkOptions {
  transport::SerialSettings serial;
  std::chrono::milliseconds connect_timeout{1500};  // open(): handshake + IDENTIFY
  std::chrono::milliseconds request_timeout{2000};  // per attempt
  std::chrono::milliseconds retransmit_timeout{GP_LINK_DEFAULT_RETRANSMIT_MS};
  uint8_t max_retransmits = GP_LINK_DEFAULT_MAX_RETRANSMITS;
  bool reconnect = true;  // reopen the port / restart the session when it is lost
  std::chrono::milliseconds reconnect_interval{200};
  int query_attempts = 3;  // IDENTIFY/GET_STATUS/CONFIG_GET/HEARTBEAT are resent after a reconnect
  // When nonzero, the reader thread sends HEARTBEAT this often while the link is up, feeding the
  // MCU's watchdog (parameter heartbeat_timeout_ms) without the caller's help.
  std::chrono::milliseconds heartbeat_interval{0};
  // Told once per connection about a compatible but different rig (an older protocol minor
  // version, another message table hash: SPEC.md 7); runs on the reader thread with the link
  // locked, so it must not call into the link. Empty: io::info ("goniocal: warning: ...").
  std::function<void(const std::string&)> on_warning;
};

struct Reply {
  uint8_t status = GP_STATUS_OK;
  uint8_t bad_field = 0;
  std::vector<uint8_t> body;  // the reply body (empty unless status is ok)
};

using EventData = std::variant<gp_homed_event, gp_settled_event, gp_triggered_event, gp_fault_event>;
struct Event {
  uint8_t type = 0;  // GP_MSG_EVENT_*
  EventData data;
};
std::function<bool(const Event&)> is_type(uint8_t type);

// Thrown when the MCU answered with a status other than ok. kind(): fault active -> rig_fault,
// unknown message / not supported -> incompatible, internal -> internal, others -> bad_input.
class CommandRefused : public Error {
 public:
  CommandRefused(uint8_t command, uint8_t status, uint8_t bad_field, const std::string& message);
  uint8_t command() const { return command_; }
  uint8_t status() const { return status_; }
  uint8_t bad_field() const { return bad_field_; }

 private:
  uint8_t command_, status_, bad_field_;
};

struct LinkHealth {
  gp_link_counters host{};  // this end's counters (gp_link_counters)
  int sessions = 0;         // successful handshakes, the first included
  int reconnects = 0;       // times the port was reopened
  bool connected = false;
};

class RigLink {
 public:
  // Opens the port (see transport::open_transport), starts the session and IDENTIFYs. Throws
  // Error(device) for a missing/busy port, Error(incompatible) for another protocol version,
  // Error(communication) when nothing valid answers within options.connect_timeout.
  static std::unique_ptr<RigLink> open(const std::string& port, const LinkOptions& options = {});
  ~RigLink();
  RigLink(const RigLink&) = delete;
  RigLink& operator=(const RigLink&) = delete;

  const std::string& port() const;
  gp_identify_reply identity() const;  // from the last IDENTIFY of the session

  // Sends one command and waits for its reply (any status). Throws Error(communication) on
  // timeout or when the link is lost with the command possibly executed.
  Reply request(uint8_t type, std::span<const uint8_t> payload = {});

  // Typed commands: throw CommandRefused unless the status is ok.
  gp_identify_reply identify();
  gp_status_reply get_status();
  int32_t config_get(uint16_t param);
  int32_t config_set(uint16_t param, int32_t value);  // returns the value now in effect
  void home(uint8_t axis_mask);
  void move(const gp_move_request& move);
  void stop();
  void trigger();
  void clear_fault();
  uint32_t heartbeat(uint32_t token);
  void enter_bootloader();

  // Events: handlers run on the reader thread (keep them short, do not call back into the
  // link). Every event is then queued for wait_event (the oldest dropped beyond 4096): an event
  // wait_event returns has been seen by every handler subscribed when it arrived.
  int subscribe(std::function<void(const Event&)> handler);
  void unsubscribe(int id);
  // Removes and returns the oldest queued event matching `match`, waiting up to `timeout`.
  std::optional<Event> wait_event(const std::function<bool(const Event&)>& match,
                                  std::chrono::milliseconds timeout);
  void clear_events();

  LinkHealth health() const;
  // What the rig's IDENTIFY said that differs from this host (empty when nothing does).
  std::vector<std::string> warnings() const;

  struct State;  // implementation (rig_link.cpp)

 private:
  explicit RigLink(std::unique_ptr<State> state);
  void remember_identity(const gp_identify_reply& id);
  std::unique_ptr<State> state_;
};

// "0.1.0" from a NUL-padded text field.
std::string text_field(const char* field, size_t size);

}  // namespace goniocal::link
