// Runs goniocal_loopback_peer as a child process on a real pty pair and tells where it is.
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

extern char** environ;

namespace goniocal::testing {

class PeerProcess {
 public:
  explicit PeerProcess(std::vector<std::string> args) {
    int out[2];
    if (::pipe(out) != 0) throw std::runtime_error("pipe");
    std::vector<std::string> argv_storage = {GONIOCAL_LOOPBACK_PEER};
    argv_storage.insert(argv_storage.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& a : argv_storage) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, out[1], 1);
    posix_spawn_file_actions_addclose(&actions, out[0]);
    if (posix_spawn(&pid_, argv[0], &actions, nullptr, argv.data(), environ) != 0) {
      throw std::runtime_error("cannot start " + argv_storage[0]);
    }
    posix_spawn_file_actions_destroy(&actions);
    ::close(out[1]);
    stdout_ = ::fdopen(out[0], "r");
    pty_ = next_pty();
  }
  ~PeerProcess() {
    ::kill(pid_, SIGTERM);
    int status = 0;
    ::waitpid(pid_, &status, 0);
    if (stdout_ != nullptr) std::fclose(stdout_);
  }
  PeerProcess(const PeerProcess&) = delete;
  PeerProcess& operator=(const PeerProcess&) = delete;

  const std::string& pty() const { return pty_; }
  // Blocks until the peer announces its next pty ("PTY <path>").
  std::string next_pty() {
    char line[256];
    while (std::fgets(line, sizeof line, stdout_) != nullptr) {
      std::string s(line);
      if (s.rfind("PTY ", 0) == 0) return s.substr(4, s.find_last_not_of("\r\n") - 3);
    }
    throw std::runtime_error("the loop-back peer exited without announcing a pty");
  }

 private:
  pid_t pid_ = -1;
  FILE* stdout_ = nullptr;
  std::string pty_;
};

// A path in the temp directory unique to this process, for the peer's --link symlink.
inline std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          ("goniocal-test-" + std::to_string(::getpid()) + "-" + name))
      .string();
}

}  // namespace goniocal::testing
