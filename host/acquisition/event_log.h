// `goniocal run --log-json FILE`: the run's events for other tools, one JSON object per line
// (JSON Lines), flushed as each happens. Every object has "event" (start, pass, position,
// retry, fault, end), "utc" and "t_s" (seconds since the session started); the other keys are
// the event's own (docs/run-events.md). The file is appended to, so a resumed run continues
// the same log; "-" writes to stdout.
#pragma once

#include <chrono>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>

#include "acquisition/journal.h"
#include "acquisition/run.h"

namespace goniocal::acquisition {

class EventLog {
 public:
  EventLog() = default;  // no log: emit() does nothing
  // Opens `target` ("-": stdout) for appending. Throws Error(io) naming it when it cannot.
  explicit EventLog(const std::string& target);
  ~EventLog();
  EventLog(const EventLog&) = delete;
  EventLog& operator=(const EventLog&) = delete;

  // Writes {"event": name, "utc": ..., "t_s": ..., ...fields} as one line. A log that can no
  // longer be written is reported once (the returned text, else empty) and then left alone:
  // a full disk must not stop a night's measurement.
  std::string emit(const std::string& name, const nlohmann::json& fields = nlohmann::json::object());

 private:
  std::string target_;
  std::FILE* file_ = nullptr;
  bool owned_ = false;
  bool failed_ = false;
  std::chrono::steady_clock::time_point started_ = std::chrono::steady_clock::now();
};

// The fields of a "position" event: a journaled observation, and how far the run is.
nlohmann::json position_event(const Observation& o, size_t done, size_t planned);
// The fields of the "end" event: how the session ended (completed, interrupted, stopped), the
// exit code `goniocal run` gives, the counts, why it stopped and the RESULT.json.
nlohmann::json end_event(const RunSummary& summary, const std::string& ended, int exit_code, const std::string& reason);

}  // namespace goniocal::acquisition
