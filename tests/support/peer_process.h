// Runs goniocal_loopback_peer as a child process on a real pty pair and tells where it is.
#pragma once

#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "child_process.h"

namespace goniocal::testing {

class PeerProcess {
 public:
  explicit PeerProcess(std::vector<std::string> args) {
    args.insert(args.begin(), GONIOCAL_LOOPBACK_PEER);
    process_ = std::make_unique<ChildProcess>(args);
    pty_ = next_pty();
  }
  ~PeerProcess() {
    process_->kill(SIGTERM);
    process_->wait(std::chrono::seconds(5));
  }
  PeerProcess(const PeerProcess&) = delete;
  PeerProcess& operator=(const PeerProcess&) = delete;

  const std::string& pty() const { return pty_; }
  // Waits for the peer to announce its next pty ("PTY <path>").
  std::string next_pty() {
    if (auto path = process_->wait_for_line("PTY ", std::chrono::seconds(30))) return *path;
    throw std::runtime_error("the loop-back peer announced no pty within 30 s");
  }

 private:
  std::unique_ptr<ChildProcess> process_;
  std::string pty_;
};

// A path in the temp directory unique to this process, for the peer's --link symlink.
inline std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          ("goniocal-test-" + std::to_string(::getpid()) + "-" + name))
      .string();
}

}  // namespace goniocal::testing
