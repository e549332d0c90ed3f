#include "transport/fd_transport.h"

#include <fcntl.h>
#include <poll.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "io/error.h"

namespace goniocal::transport::detail {

FdTransport::~FdTransport() {
  if (fd_ >= 0) ::close(fd_);
}

void FdTransport::vanished(const std::string& why) const {
  throw Error(ErrorKind::device, description_ + " vanished: " + why);
}

void FdTransport::write(std::span<const uint8_t> bytes) {
  size_t done = 0;
  while (done < bytes.size()) {
    ssize_t n = ::write(fd_, bytes.data() + done, bytes.size() - done);
    if (n > 0) {
      done += static_cast<size_t>(n);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
      pollfd p{fd_, POLLOUT, 0};
      if (::poll(&p, 1, 1000) == 0) {
        throw Error(ErrorKind::communication, description_ + ": write blocked for 1 s");
      }
      continue;
    }
    vanished(n == 0 ? "write returned 0" : std::strerror(errno));
  }
}

size_t FdTransport::read(std::span<uint8_t> buffer, std::chrono::milliseconds timeout) {
  pollfd p{fd_, POLLIN, 0};
  int ready = ::poll(&p, 1, static_cast<int>(timeout.count()));
  if (ready < 0) {
    if (errno == EINTR) return 0;
    vanished(std::strerror(errno));
  }
  if (ready == 0) return 0;
  ssize_t n = ::read(fd_, buffer.data(), buffer.size());
  if (n > 0) return static_cast<size_t>(n);
  if (n < 0 && (errno == EAGAIN || errno == EINTR)) return 0;
  // A pty slave reads EIO (or 0 with POLLHUP) once its master is closed; TCP reads 0 at close.
  vanished(n == 0 ? "end of stream" : std::strerror(errno));
}

void lock_exclusively(int fd, const std::string& name) {
  if (::flock(fd, LOCK_EX | LOCK_NB) == 0) return;
  int err = errno;
  ::close(fd);
  if (err == EWOULDBLOCK) throw Error(ErrorKind::device, name + " is in use by another program");
  throw Error(ErrorKind::device, "cannot lock " + name + ": " + std::strerror(err));
}

}  // namespace goniocal::transport::detail
