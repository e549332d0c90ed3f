// The pty and TCP transports: poll-based reads with a timeout and complete writes on a file
// descriptor it owns, with errors that name the port.
#pragma once

#include <chrono>
#include <cstdint>
#include <span>
#include <string>

#include "transport/transport.h"

namespace goniocal::transport::detail {

class FdTransport final : public Transport {
 public:
  FdTransport(int fd, std::string description) : fd_(fd), description_(std::move(description)) {}
  ~FdTransport() override;
  FdTransport(const FdTransport&) = delete;
  FdTransport& operator=(const FdTransport&) = delete;

  void write(std::span<const uint8_t> bytes) override;
  size_t read(std::span<uint8_t> buffer, std::chrono::milliseconds timeout) override;
  std::string description() const override { return description_; }

 private:
  [[noreturn]] void vanished(const std::string& why) const;
  int fd_;
  std::string description_;
};

// Takes an exclusive, non-blocking flock on fd; throws Error(device, "<name> is in use") if
// another process holds it.
void lock_exclusively(int fd, const std::string& name);

}  // namespace goniocal::transport::detail
