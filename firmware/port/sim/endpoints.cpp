// The emulated peers' endpoints (see endpoints.h): pty, TCP listener, control socket.
#include "endpoints.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <utility>

namespace goniocal::sim {
namespace {

void set_nonblocking(int fd) { fcntl(fd, F_SETFL, fcntl(fd, F_GETFL) | O_NONBLOCK); }

void check(bool ok, const std::string& what) {
  if (!ok) throw std::runtime_error(what + ": " + std::strerror(errno));
}

}  // namespace

RawPty open_raw_pty() {
  RawPty pty;
  pty.master = posix_openpt(O_RDWR | O_NOCTTY);
  check(pty.master >= 0, "posix_openpt");
  check(grantpt(pty.master) == 0 && unlockpt(pty.master) == 0, "grantpt/unlockpt");
  pty.path = ptsname(pty.master);
  pty.slave = ::open(pty.path.c_str(), O_RDWR | O_NOCTTY);
  check(pty.slave >= 0, "open " + pty.path);
  termios tio{};
  tcgetattr(pty.slave, &tio);
  cfmakeraw(&tio);
  tcsetattr(pty.slave, TCSANOW, &tio);
  set_nonblocking(pty.master);
  return pty;
}

void close_pty(RawPty& pty) {
  for (int fd : {pty.slave, pty.master}) {
    if (fd >= 0) ::close(fd);
  }
  pty = RawPty{};
}

int listen_tcp_loopback(int port, int& bound_port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  check(fd >= 0, "socket");
  int one = 1;
  setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = htons(static_cast<uint16_t>(port));
  if (::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 || ::listen(fd, 1) != 0) {
    const int error = errno;
    ::close(fd);
    errno = error;
    check(false, "bind 127.0.0.1:" + std::to_string(port));
  }
  socklen_t len = sizeof addr;
  getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len);
  bound_port = ntohs(addr.sin_port);
  set_nonblocking(fd);
  return fd;
}

ControlServer::ControlServer(std::string path) : path_(std::move(path)) {
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  if (path_.size() >= sizeof addr.sun_path) throw std::runtime_error("control path too long: " + path_);
  std::strncpy(addr.sun_path, path_.c_str(), sizeof addr.sun_path - 1);
  listen_fd_ = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  check(listen_fd_ >= 0, "socket");
  ::unlink(path_.c_str());
  if (::bind(listen_fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 || ::listen(listen_fd_, 4) != 0) {
    const int error = errno;
    ::close(listen_fd_);
    errno = error;
    check(false, "bind " + path_);
  }
  set_nonblocking(listen_fd_);
}

ControlServer::~ControlServer() {
  for (int fd : clients_) ::close(fd);
  ::close(listen_fd_);
  ::unlink(path_.c_str());
}

void ControlServer::service(const std::function<std::string(const std::string&)>& answer) {
  for (int fd; (fd = ::accept4(listen_fd_, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC)) >= 0;) {
    clients_.push_back(fd);
  }
  for (size_t i = 0; i < clients_.size();) {
    const int fd = clients_[i];
    char buf[256];
    const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
    if (n == 0 || (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK)) {
      ::close(fd);
      pending_.erase(fd);
      clients_.erase(clients_.begin() + static_cast<long>(i));
      continue;
    }
    if (n > 0) {
      std::string& pending = pending_[fd];
      pending.append(buf, static_cast<size_t>(n));
      for (size_t eol; (eol = pending.find('\n')) != std::string::npos;) {
        std::string line = pending.substr(0, eol);
        pending.erase(0, eol + 1);
        if (!line.empty() && line.back() == '\r') line.pop_back();
        const std::string reply = answer(line) + "\n";
        (void)::send(fd, reply.data(), reply.size(), MSG_NOSIGNAL);
      }
    }
    ++i;
  }
}

void ControlServer::add_poll_fds(std::vector<pollfd>& fds) const {
  fds.push_back({listen_fd_, POLLIN, 0});
  for (int fd : clients_) fds.push_back({fd, POLLIN, 0});
}

}  // namespace goniocal::sim
