// Test support: a real child process (emulator, fake camera, QEMU, the CLI) whose output lines
// can be awaited, and which is always killed when the test ends, pass or fail.
#pragma once

#include <chrono>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace goniocal::testing {

class ChildProcess {
 public:
  // Starts `argv[0]` with `argv`; stdout is captured line by line, stderr goes to the test log.
  explicit ChildProcess(std::vector<std::string> argv);
  ~ChildProcess();
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  // The next stdout line that starts with `prefix` (the prefix removed), or nullopt on timeout
  // or end of output. Lines that do not match are kept in `lines()`.
  std::optional<std::string> wait_for_line(const std::string& prefix, std::chrono::milliseconds timeout);
  const std::vector<std::string>& lines() const { return lines_; }

  // Waits for the child to exit; returns its exit status, or -signal, or nullopt on timeout.
  std::optional<int> wait(std::chrono::milliseconds timeout);
  void kill(int signal = 9);
  int pid() const { return pid_; }

 private:
  std::optional<std::string> next_line(std::chrono::steady_clock::time_point deadline);

  int pid_ = -1;
  int stdout_fd_ = -1;
  std::string pending_;
  std::vector<std::string> lines_;
  std::optional<int> status_;
};

// Runs a command to completion, capturing stdout and stderr; for CLI tests.
struct CommandResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};
CommandResult run_command(const std::vector<std::string>& argv, std::chrono::milliseconds timeout = std::chrono::seconds(60));

// A fresh directory under the system temp dir, removed with everything in it at the end.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

}  // namespace goniocal::testing
