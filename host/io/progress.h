// Progress of a long job for a person watching: a redrawn bar with rate and ETA on a terminal,
// plain log lines (every 10% or 30 s) when the output is a file or a pipe.
#pragma once

#include <chrono>
#include <cstdio>
#include <string>

namespace goniocal::io {

class Progress {
 public:
  // `unit` names what is counted ("bytes", "positions"); output goes to `out` (stderr by default).
  Progress(std::string label, size_t total, std::string unit, std::FILE* out = stderr);
  ~Progress();

  void update(size_t done);
  // A new stage with its own total and unit ("erase" sectors, "write" bytes), keeping the
  // output tidy; an empty unit keeps the current one.
  void restart(std::string label, size_t total, std::string unit = "");
  void finish();

 private:
  void draw(size_t done, bool final);

  std::string label_;
  size_t total_;
  std::string unit_;
  std::FILE* out_;
  bool terminal_;
  bool finished_ = false;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_line_;
  int last_decile_ = -1;
  size_t done_ = 0;
};

// "1h02m", "3m05s", "12s": for ETAs and durations.
std::string format_duration(double seconds);

}  // namespace goniocal::io
