// Real serial ports (USB adapters, on-board UARTs) through libserialport: opening by name,
// line settings, listing with USB details.
#include <libserialport.h>
#include <poll.h>
#include <sys/file.h>
#include <sys/stat.h>

#include <cerrno>
#include <cstring>

#include "io/error.h"
#include "transport/fd_transport.h"
#include "transport/transport.h"

namespace goniocal::transport {
namespace {

std::string last_error() {
  char* message = sp_last_error_message();
  std::string text = message != nullptr ? message : "unknown error";
  sp_free_error_message(message);
  return text;
}

void check(sp_return result, const std::string& path, const char* what);

class SerialPortTransport final : public Transport {
 public:
  SerialPortTransport(sp_port* port, std::string path) : port_(port), path_(std::move(path)) {}
  ~SerialPortTransport() override {
    sp_close(port_);
    sp_free_port(port_);
  }
  SerialPortTransport(const SerialPortTransport&) = delete;
  SerialPortTransport& operator=(const SerialPortTransport&) = delete;

  void write(std::span<const uint8_t> bytes) override {
    sp_return n = sp_blocking_write(port_, bytes.data(), bytes.size(), 1000);
    if (n < 0) throw Error(ErrorKind::device, description() + " vanished: " + last_error());
    if (static_cast<size_t>(n) != bytes.size()) {
      throw Error(ErrorKind::communication, description() + ": write blocked for 1 s");
    }
  }

  size_t read(std::span<uint8_t> buffer, std::chrono::milliseconds timeout) override {
    int fd = -1;
    sp_get_port_handle(port_, &fd);
    pollfd p{fd, POLLIN, 0};
    int ready = ::poll(&p, 1, static_cast<int>(timeout.count()));
    if (ready < 0 && errno != EINTR) {
      throw Error(ErrorKind::device, description() + " vanished: " + std::strerror(errno));
    }
    if (ready <= 0) return 0;
    sp_return n = sp_nonblocking_read(port_, buffer.data(), buffer.size());
    if (n < 0) throw Error(ErrorKind::device, description() + " vanished: " + last_error());
    if (n == 0 && (p.revents & (POLLHUP | POLLERR)) != 0) {
      throw Error(ErrorKind::device, description() + " vanished: hang-up");
    }
    return static_cast<size_t>(n);
  }

  std::string description() const override { return "serial " + path_; }

  void set_control_lines(std::optional<bool> dtr, std::optional<bool> rts) override {
    if (dtr) check(sp_set_dtr(port_, *dtr ? SP_DTR_ON : SP_DTR_OFF), path_, "DTR");
    if (rts) check(sp_set_rts(port_, *rts ? SP_RTS_ON : SP_RTS_OFF), path_, "RTS");
  }

 private:
  sp_port* port_;
  std::string path_;
};

void check(sp_return result, const std::string& path, const char* what) {
  if (result == SP_OK) return;
  throw Error(ErrorKind::device, "cannot set " + std::string(what) + " on " + path + ": " + last_error());
}

sp_parity to_sp(Parity parity) {
  switch (parity) {
    case Parity::none: return SP_PARITY_NONE;
    case Parity::odd: return SP_PARITY_ODD;
    case Parity::even: return SP_PARITY_EVEN;
  }
  return SP_PARITY_NONE;
}

sp_flowcontrol to_sp(FlowControl flow) {
  switch (flow) {
    case FlowControl::none: return SP_FLOWCONTROL_NONE;
    case FlowControl::rts_cts: return SP_FLOWCONTROL_RTSCTS;
    case FlowControl::xon_xoff: return SP_FLOWCONTROL_XONXOFF;
  }
  return SP_FLOWCONTROL_NONE;
}

}  // namespace

std::unique_ptr<Transport> open_serial_port(const std::string& path, const SerialSettings& settings) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) throw Error(ErrorKind::device, "port " + path + " does not exist");
  // libserialport 0.1.1 looks ports up in /sys/class/tty and wants modem-control ioctls, so
  // it refuses ptys at one of these two steps.
  const std::string hint = is_pty(path) ? " (a pseudo-terminal: open it without the serial: prefix)" : "";
  sp_port* port = nullptr;
  if (sp_get_port_by_name(path.c_str(), &port) != SP_OK) {
    throw Error(ErrorKind::device, "libserialport does not know port " + path + ": " + last_error() + hint);
  }
  if (sp_open(port, SP_MODE_READ_WRITE) != SP_OK) {
    std::string why = last_error();
    sp_free_port(port);
    throw Error(ErrorKind::device, "libserialport cannot open " + path + ": " + why + hint);
  }
  auto transport = std::make_unique<SerialPortTransport>(port, path);
  int fd = -1;
  sp_get_port_handle(port, &fd);
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    throw Error(ErrorKind::device, path + " is in use by another program");
  }
  check(sp_set_baudrate(port, settings.baud), path, "baud rate");
  check(sp_set_bits(port, settings.data_bits), path, "data bits");
  check(sp_set_parity(port, to_sp(settings.parity)), path, "parity");
  check(sp_set_stopbits(port, settings.stop_bits), path, "stop bits");
  check(sp_set_flowcontrol(port, to_sp(settings.flow)), path, "flow control");
  sp_flush(port, SP_BUF_BOTH);
  return transport;
}

std::vector<PortInfo> list_serial_ports() {
  sp_port** ports = nullptr;
  if (sp_list_ports(&ports) != SP_OK) {
    throw Error(ErrorKind::device, "cannot list serial ports: " + last_error());
  }
  std::vector<PortInfo> result;
  for (size_t i = 0; ports[i] != nullptr; ++i) {
    sp_port* p = ports[i];
    PortInfo info;
    auto text = [](const char* s) { return s != nullptr ? std::string(s) : std::string(); };
    info.name = text(sp_get_port_name(p));
    info.description = text(sp_get_port_description(p));
    switch (sp_get_port_transport(p)) {
      case SP_TRANSPORT_USB: {
        info.kind = "usb";
        int vid = 0, pid = 0;
        if (sp_get_port_usb_vid_pid(p, &vid, &pid) == SP_OK) {
          info.usb_vid = vid;
          info.usb_pid = pid;
        }
        info.manufacturer = text(sp_get_port_usb_manufacturer(p));
        info.product = text(sp_get_port_usb_product(p));
        info.serial_number = text(sp_get_port_usb_serial(p));
        break;
      }
      case SP_TRANSPORT_BLUETOOTH: info.kind = "bluetooth"; break;
      default: info.kind = "native"; break;
    }
    result.push_back(std::move(info));
  }
  sp_free_port_list(ports);
  return result;
}

}  // namespace goniocal::transport
