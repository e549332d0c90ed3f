// Byte streams to the rig: real serial ports (libserialport), pseudo-terminals (termios) and TCP
// (`tcp://host:port`, as ser2net or QEMU expose a port). One interface for all three.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace goniocal::transport {

enum class Parity { none, odd, even };
enum class FlowControl { none, rts_cts, xon_xoff };

struct SerialSettings {
  int baud = 115200;
  int data_bits = 8;
  Parity parity = Parity::none;
  int stop_bits = 1;
  FlowControl flow = FlowControl::none;
};

// Parses "none|odd|even" and "none|rtscts|xonxoff"; throws Error(usage) naming the bad value.
Parity parse_parity(const std::string& text);
FlowControl parse_flow_control(const std::string& text);

class Transport {
 public:
  virtual ~Transport() = default;
  // Writes every byte; throws Error(device) when the port vanished.
  virtual void write(std::span<const uint8_t> bytes) = 0;
  // Waits up to `timeout` for input and returns how many bytes were read (0 on timeout).
  // Throws Error(device) when the port vanished (unplugged, peer closed).
  virtual size_t read(std::span<uint8_t> buffer, std::chrono::milliseconds timeout) = 0;
  // "serial /dev/ttyUSB0", "pty /dev/pts/3", "tcp 127.0.0.1:4000": for messages.
  virtual std::string description() const = 0;
  // Drives the modem-control outputs (USB-serial adapters wire them to BOOT0 and NRST); an
  // absent value leaves that line alone. Throws Error(device) where there are none (pty, TCP).
  virtual void set_control_lines(std::optional<bool> dtr, std::optional<bool> rts);
};

// Opens `name`:
//   tcp://HOST:PORT        TCP connection
//   serial:PATH            force libserialport (the path real ports take)
//   PATH                   a pseudo-terminal (or a symlink to one) through termios, any other
//                          device through libserialport
// Every serial device is locked (flock) for exclusive use; a port held by another program gives
// Error(device, "... is in use"). A missing port gives Error(device, "... does not exist").
std::unique_ptr<Transport> open_transport(const std::string& name, const SerialSettings& settings = {});

// The libserialport and pty implementations, for callers and tests that need one explicitly.
std::unique_ptr<Transport> open_serial_port(const std::string& path, const SerialSettings& settings);
std::unique_ptr<Transport> open_pty(const std::string& path, const SerialSettings& settings);
std::unique_ptr<Transport> open_tcp(const std::string& host, const std::string& port,
                                    std::chrono::milliseconds connect_timeout);

// True when `path` (after following symlinks) is a pseudo-terminal slave.
bool is_pty(const std::string& path);

struct PortInfo {
  std::string name;         // /dev/ttyUSB0
  std::string description;  // libserialport's description ("CP2102 USB to UART Bridge")
  std::string kind;         // "usb", "native", "bluetooth"
  std::optional<int> usb_vid, usb_pid;
  std::string manufacturer, product, serial_number;  // USB only; may be empty
};

// Every serial port libserialport finds (pseudo-terminals are never listed).
std::vector<PortInfo> list_serial_ports();

// A rig controller as the goniocal package's udev rule names it (packaging/udev/): the link
// /dev/goniocal-rig-SERIAL (or /dev/goniocal-rig for a bridge without a serial number) and the
// device it points at.
struct RigPort {
  std::string link;    // /dev/goniocal-rig-FT5XYZ
  std::string device;  // /dev/ttyUSB0 (the link followed)
};

// The rigs present: one per device, under its -SERIAL link when it has one; sorted by link.
// Links to nothing (a rig unplugged before udev removed them) are left out.
std::vector<RigPort> rig_ports(const std::filesystem::path& dev_dir = "/dev");

// `--port auto`: the one rig present (its link), else Error(device) when there is none and
// Error(usage) when there are several, each message listing what was found. Any other port is
// returned as it is.
std::string resolve_port(const std::string& port, const std::filesystem::path& dev_dir = "/dev");

}  // namespace goniocal::transport
