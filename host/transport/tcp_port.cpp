// TCP byte streams (`tcp://host:port`): ser2net-style remote serial ports and the emulator/QEMU
// socket chardevs.
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "io/error.h"
#include "transport/fd_transport.h"
#include "transport/transport.h"

namespace goniocal::transport {
namespace {

// Connects one resolved address within the timeout; returns the socket or -1 with errno set.
int connect_with_timeout(const addrinfo* a, std::chrono::milliseconds timeout) {
  int fd = ::socket(a->ai_family, a->ai_socktype | SOCK_NONBLOCK | SOCK_CLOEXEC, a->ai_protocol);
  if (fd < 0) return -1;
  if (::connect(fd, a->ai_addr, a->ai_addrlen) != 0 && errno != EINPROGRESS) {
    int err = errno;
    ::close(fd);
    errno = err;
    return -1;
  }
  pollfd p{fd, POLLOUT, 0};
  int ready = ::poll(&p, 1, static_cast<int>(timeout.count()));
  int err = ready == 0 ? ETIMEDOUT : 0;
  socklen_t len = sizeof err;
  if (ready > 0) ::getsockopt(fd, SOL_SOCKET, SO_ERROR, &err, &len);
  if (ready < 0) err = errno;
  if (err != 0) {
    ::close(fd);
    errno = err;
    return -1;
  }
  int one = 1;
  ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  return fd;
}

}  // namespace

std::unique_ptr<Transport> open_tcp(const std::string& host, const std::string& port,
                                    std::chrono::milliseconds connect_timeout) {
  const std::string where = host + ":" + port;
  addrinfo hints{};
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* found = nullptr;
  int rc = ::getaddrinfo(host.c_str(), port.c_str(), &hints, &found);
  if (rc != 0) throw Error(ErrorKind::device, "cannot resolve tcp://" + where + ": " + ::gai_strerror(rc));
  int fd = -1;
  int err = 0;
  for (addrinfo* a = found; a != nullptr && fd < 0; a = a->ai_next) {
    fd = connect_with_timeout(a, connect_timeout);
    if (fd < 0) err = errno;
  }
  ::freeaddrinfo(found);
  if (fd < 0) {
    if (err == ECONNREFUSED) throw Error(ErrorKind::device, "nothing listens at tcp://" + where);
    throw Error(ErrorKind::device, "cannot connect to tcp://" + where + ": " + std::strerror(err));
  }
  return std::make_unique<detail::FdTransport>(fd, "tcp " + where);
}

}  // namespace goniocal::transport
