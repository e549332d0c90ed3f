// Progress of a long job for a person watching: a redrawn bar with rate and ETA on a terminal,
// plain log lines (every 10% or 30 s) when the output is a file or a pipe. The rate counts only
// what this job did (not what resume_from() says was done before it) and shows once a warm-up
// has passed ("-" before): a first update a millisecond after the start says nothing about it.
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

  // `done` items were done before this job started (a resumed run's kept positions): they count
  // towards the total, never towards the rate. Call it before the first update().
  void resume_from(size_t done);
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
  size_t done_before_ = 0;  // resume_from()
  std::chrono::steady_clock::time_point last_line_;
  int last_decile_ = -1;
  size_t done_ = 0;
};

// How long a job runs before its rate is shown.
constexpr std::chrono::milliseconds kProgressWarmUp{2000};

// "1h02m", "3m05s", "12s": for ETAs and durations.
std::string format_duration(double seconds);

}  // namespace goniocal::io
