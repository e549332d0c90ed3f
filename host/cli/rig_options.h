// Port options shared by every `goniocal rig ...` command (--port, --baud, --parity, --flow,
// --timeout-ms) and the one way to open the rig from them. Other areas adding rig subcommands
// (app.get_subcommand("rig")) use these so every command takes the same options.
#pragma once

#include <memory>
#include <string>

namespace CLI {
class App;
}
namespace goniocal::link {
class RigLink;
}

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
std::unique_ptr<link::RigLink> open_rig(const RigPortOptions& options);

}  // namespace goniocal::cli
