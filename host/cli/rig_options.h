// Port options shared by every `goniocal rig ...` command (--port, --baud, --parity, --flow,
// --timeout-ms), the one way to open the rig from them (a rig::RigClient) and the rig's JSON. Other areas adding rig subcommands
// (app.get_subcommand("rig")) use these so every command takes the same options.
#pragma once

#include <memory>
#include <nlohmann/json_fwd.hpp>
#include <string>

namespace CLI {
class App;
}
namespace goniocal::rig {
class RigClient;
struct RigIdentity;
struct RigStatus;
}  // namespace goniocal::rig

namespace goniocal::cli {

struct RigPortOptions {
  std::string port;  // a serial device, a pty path or tcp://host:port
  int baud = 115200;
  std::string parity = "none";
  std::string flow = "none";
  int timeout_ms = 2000;
};

void add_rig_port_options(CLI::App& command, RigPortOptions& options);
// Opens, handshakes and IDENTIFYs; throws goniocal::Error (exit codes 4, 5, 6 per README).
std::unique_ptr<rig::RigClient> open_rig(const RigPortOptions& options);

// The one JSON shape of the rig's status (`rig status --json`, the `status` of `rig info --json`
// and of `rig home`/`clear-fault`): {state, fault, fault_axis, axes: [{axis, encoder_counts,
// encoder_deg, commanded_counts, homed, moving, settled}], uptime_s, trigger_count, mcu_link}.
nlohmann::json rig_status_json(const rig::RigStatus& status);
// IDENTIFY: {protocol_version, firmware_version, build_id, board, mcu_id, capabilities,
// message_table_hash, message_table_matches, tick_hz, axes: [{axis, counts_per_rev, soft limits}]}.
nlohmann::json rig_identity_json(const rig::RigIdentity& identity);

}  // namespace goniocal::cli
