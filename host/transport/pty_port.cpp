// Pseudo-terminals through plain termios: libserialport 0.1.1 cannot open them (it wants a
// /sys/class/tty entry and modem-control ioctls that ptys reject). ptys ignore the baud rate and
// silently clear parity; the settings are applied anyway so a pty behaves like the real port.
#include <fcntl.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "io/error.h"
#include "transport/fd_transport.h"
#include "transport/transport.h"

namespace goniocal::transport {
namespace {

speed_t termios_speed(int baud, const std::string& path) {
  switch (baud) {
    case 9600: return B9600;
    case 19200: return B19200;
    case 38400: return B38400;
    case 57600: return B57600;
    case 115200: return B115200;
    case 230400: return B230400;
    case 460800: return B460800;
    case 921600: return B921600;
    case 1000000: return B1000000;
    case 2000000: return B2000000;
    default: break;
  }
  throw Error(ErrorKind::usage, path + ": baud rate " + std::to_string(baud) + " is not supported");
}

}  // namespace

bool is_pty(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0 || !S_ISCHR(st.st_mode)) return false;
  // Linux UNIX98 pty slaves have majors 136..143 (Documentation/admin-guide/devices.txt).
  unsigned major_number = major(st.st_rdev);
  return major_number >= 136 && major_number <= 143;
}

std::unique_ptr<Transport> open_pty(const std::string& path, const SerialSettings& settings) {
  int fd = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    int err = errno;
    if (err == ENOENT) throw Error(ErrorKind::device, "port " + path + " does not exist");
    throw Error(ErrorKind::device, "cannot open " + path + ": " + std::strerror(err));
  }
  detail::lock_exclusively(fd, path);
  termios tio{};
  if (::tcgetattr(fd, &tio) != 0) {
    int err = errno;
    ::close(fd);
    throw Error(ErrorKind::device, path + " is not a terminal: " + std::strerror(err));
  }
  ::cfmakeraw(&tio);
  tio.c_cflag |= CLOCAL | CREAD;
  tio.c_cflag &= ~static_cast<tcflag_t>(CSIZE | CSTOPB | PARENB | PARODD | CRTSCTS);
  tio.c_cflag |= settings.data_bits == 7 ? CS7 : CS8;
  if (settings.stop_bits == 2) tio.c_cflag |= CSTOPB;
  if (settings.parity != Parity::none) tio.c_cflag |= PARENB;
  if (settings.parity == Parity::odd) tio.c_cflag |= PARODD;
  if (settings.flow == FlowControl::rts_cts) tio.c_cflag |= CRTSCTS;
  if (settings.flow == FlowControl::xon_xoff) tio.c_iflag |= IXON | IXOFF;
  tio.c_cc[VMIN] = 0;
  tio.c_cc[VTIME] = 0;
  speed_t speed = termios_speed(settings.baud, path);
  ::cfsetispeed(&tio, speed);
  ::cfsetospeed(&tio, speed);
  if (::tcsetattr(fd, TCSANOW, &tio) != 0) {
    int err = errno;
    ::close(fd);
    throw Error(ErrorKind::device, "cannot configure " + path + ": " + std::strerror(err));
  }
  ::tcflush(fd, TCIOFLUSH);
  return std::make_unique<detail::FdTransport>(fd, "pty " + path);
}

}  // namespace goniocal::transport
