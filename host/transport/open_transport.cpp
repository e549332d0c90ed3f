// Chooses the transport from the port name (see transport.h) and parses line settings.
#include "io/error.h"
#include "transport/transport.h"

namespace goniocal::transport {
namespace {

constexpr std::string_view tcp_prefix = "tcp://";
constexpr std::string_view serial_prefix = "serial:";

std::unique_ptr<Transport> open_tcp_url(const std::string& name) {
  std::string rest = name.substr(tcp_prefix.size());
  std::string host, port;
  if (!rest.empty() && rest.front() == '[') {  // tcp://[::1]:4000
    size_t close = rest.find(']');
    if (close != std::string::npos && close + 1 < rest.size() && rest[close + 1] == ':') {
      host = rest.substr(1, close - 1);
      port = rest.substr(close + 2);
    }
  } else if (size_t colon = rest.rfind(':'); colon != std::string::npos) {
    host = rest.substr(0, colon);
    port = rest.substr(colon + 1);
  }
  if (host.empty() || port.empty() || port.find_first_not_of("0123456789") != std::string::npos) {
    throw Error(ErrorKind::usage, "bad TCP port name '" + name + "': expected tcp://HOST:PORT");
  }
  return open_tcp(host, port, std::chrono::milliseconds(2000));
}

}  // namespace

void Transport::set_control_lines(std::optional<bool>, std::optional<bool>) {
  throw Error(ErrorKind::device, description() + " has no modem-control lines (DTR/RTS) to drive");
}

std::unique_ptr<Transport> open_transport(const std::string& name, const SerialSettings& settings) {
  if (name.empty()) throw Error(ErrorKind::usage, "empty port name");
  if (name.starts_with(tcp_prefix)) return open_tcp_url(name);
  if (name.starts_with(serial_prefix)) return open_serial_port(name.substr(serial_prefix.size()), settings);
  if (is_pty(name)) return open_pty(name, settings);
  return open_serial_port(name, settings);
}

Parity parse_parity(const std::string& text) {
  if (text == "none") return Parity::none;
  if (text == "odd") return Parity::odd;
  if (text == "even") return Parity::even;
  throw Error(ErrorKind::usage, "bad parity '" + text + "': expected none, odd or even");
}

FlowControl parse_flow_control(const std::string& text) {
  if (text == "none") return FlowControl::none;
  if (text == "rtscts") return FlowControl::rts_cts;
  if (text == "xonxoff") return FlowControl::xon_xoff;
  throw Error(ErrorKind::usage, "bad flow control '" + text + "': expected none, rtscts or xonxoff");
}

}  // namespace goniocal::transport
