// Shared by the pty and TCP transports: poll-based reads with a timeout and complete writes on a
// file descriptor, with errors that name the port.
#pragma once

#include <chrono>
#include <cstdint>
#include <span>
#include <string>

namespace goniocal::transport::detail {

class FdStream {
 public:
  FdStream(int fd, std::string description) : fd_(fd), description_(std::move(description)) {}
  ~FdStream();
  FdStream(const FdStream&) = delete;
  FdStream& operator=(const FdStream&) = delete;

  void write_all(std::span<const uint8_t> bytes);
  size_t read_some(std::span<uint8_t> buffer, std::chrono::milliseconds timeout);
  int fd() const { return fd_; }
  const std::string& description() const { return description_; }

 private:
  [[noreturn]] void vanished(const std::string& why) const;
  int fd_;
  std::string description_;
};

// Takes an exclusive, non-blocking flock on fd; throws Error(device, "<name> is in use") if
// another process holds it.
void lock_exclusively(int fd, const std::string& name);

}  // namespace goniocal::transport::detail
