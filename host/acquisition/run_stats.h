// run_stats.json: what each session of a run went through (positions measured and kept, retries
// by cause, the host's time per position, the link's and the camera's counters, how it ended),
// appended session by session.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include "acquisition/run.h"
#include "camera/camera.h"
#include "link/rig_link.h"

namespace goniocal::acquisition {

struct SessionStats {
  std::string started_utc;
  std::string ended;   // "completed", "stopped", "interrupted"
  std::string reason;  // why it stopped; empty when completed
  bool resumed = false;
  RunSummary summary;
  std::optional<link::LinkHealth> link;      // when the rig was reached
  std::optional<camera::StreamStats> camera;  // when the camera was opened
};

// Appends `session` (ended now) to DIRECTORY/run_stats.json, written atomically. Throws
// Error(io) when it cannot be written.
void append_session_stats(const std::filesystem::path& directory, const SessionStats& session);


}  // namespace goniocal::acquisition
