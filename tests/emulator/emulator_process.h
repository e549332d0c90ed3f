// Starts goniocal-emulator as a child process for hardware-in-the-loop tests: the host talks to
// it over the real pty it prints; faults go in through its control socket. The child is ended
// when this object goes away.
#pragma once

#include <signal.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cstring>
#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "child_process.h"

namespace goniocal::emulator_test {

struct GroundTruthRow {
  unsigned pulse = 0;
  double from_index_counts[2] = {0, 0};
  double from_index_deg[2] = {0, 0};
};

// One command to an emulator's control socket (goniocal-emulator or goniocal-rig-emulator);
// returns its answer line ("ok ..." / "error ...").
inline std::string control_request(const std::string& socket_path, const std::string& command) {
  int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::strncpy(addr.sun_path, socket_path.c_str(), sizeof addr.sun_path - 1);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    ::close(fd);
    throw std::runtime_error("cannot connect to " + socket_path);
  }
  const std::string line = command + "\n";
  (void)::send(fd, line.data(), line.size(), MSG_NOSIGNAL);
  std::string reply;
  char c;
  while (::recv(fd, &c, 1, 0) == 1 && c != '\n') reply += c;
  ::close(fd);
  return reply;
}

class EmulatorProcess {
 public:
  explicit EmulatorProcess(std::vector<std::string> extra_args = {}) {
    const std::string dir = ::testing::TempDir() + "emu_" + std::to_string(::getpid()) + "_" +
                            std::to_string(counter_++);
    ::mkdir(dir.c_str(), 0700);
    control_ = dir + "/control.sock";
    ground_truth_ = dir + "/ground_truth.csv";
    std::vector<std::string> args = {GONIOCAL_EMULATOR, "--speed", "max", "--control", control_,
                                     "--ground-truth", ground_truth_};
    args.insert(args.end(), extra_args.begin(), extra_args.end());
    process_ = std::make_unique<testing::ChildProcess>(args);
    if (!process_->wait_for_line("ready", std::chrono::seconds(60)))
      throw std::runtime_error("the emulator did not print ready");
    for (const std::string& line : process_->lines()) {
      if (line.rfind("pty ", 0) == 0) pty_ = line.substr(4);
      if (line.rfind("tcp ", 0) == 0) tcp_ = "tcp://" + line.substr(4);
    }
    if (pty_.empty() && tcp_.empty()) throw std::runtime_error("the emulator printed no endpoint");
  }
  // SIGTERM first, so the emulator ends as it would for a person (and a sanitizer's exit checks
  // run); ChildProcess kills it if it has not ended in 5 s.
  ~EmulatorProcess() {
    process_->kill(SIGTERM);
    process_->wait(std::chrono::seconds(5));
  }
  EmulatorProcess(const EmulatorProcess&) = delete;
  EmulatorProcess& operator=(const EmulatorProcess&) = delete;

  const std::string& pty() const { return pty_; }
  const std::string& tcp() const { return tcp_; }  // "tcp://127.0.0.1:PORT" with --tcp

  // One control-socket command; returns the emulator's answer line ("ok ..." / "error ...").
  std::string control(const std::string& command) const { return control_request(control_, command); }

  std::vector<GroundTruthRow> ground_truth() const {
    std::ifstream in(ground_truth_);
    std::vector<GroundTruthRow> rows;
    std::string line;
    std::getline(in, line);  // header
    while (std::getline(in, line)) {
      std::vector<std::string> cells;
      std::stringstream ss(line);
      for (std::string cell; std::getline(ss, cell, ',');) cells.push_back(cell);
      if (cells.size() < 10) throw std::runtime_error("short ground-truth row: " + line);
      GroundTruthRow row;
      row.pulse = static_cast<unsigned>(std::stoul(cells[0]));
      row.from_index_deg[0] = std::stod(cells[4]);
      row.from_index_deg[1] = std::stod(cells[5]);
      row.from_index_counts[0] = std::stod(cells[6]);
      row.from_index_counts[1] = std::stod(cells[7]);
      rows.push_back(row);
    }
    return rows;
  }

 private:
  static inline int counter_ = 0;
  std::unique_ptr<testing::ChildProcess> process_;
  std::string pty_, tcp_, control_, ground_truth_;
};

}  // namespace goniocal::emulator_test
