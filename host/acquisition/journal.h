// The run's journal: one line per measured position, append-only and fsync'd, so that a
// crash, a kill -9 or a power cut loses at most the position being written.
//
// Line format: `<JSON object> *<CRC-32 of the JSON text, 8 lower-case hex digits>\n`.
// A line without its newline, or whose CRC fails, at the very end of the file is a torn write:
// it is ignored on reading and cut off before the next append. A bad line anywhere else is
// corruption and an error naming the line, since silently dropping a measurement would lie.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "acquisition/plan.h"

namespace goniocal::acquisition {

// One numbered chessboard corner of a board view, pixels.
struct BoardCorner {
  int id = 0;
  double u = 0, v = 0;
  double sigma = 0;  // the detector's 1-sigma per coordinate (0: not estimated)
};

// One measured position: the firmware's latched encoder angles, never the commanded ones.
// An LED plan journals the spot (u, v ...); a board plan the board's corners instead.
struct Observation {
  int index = 0;  // PlannedPosition::index
  int pass = 0;
  std::string point;
  PositionKind kind = PositionKind::grid;
  double commanded_psi_deg = 0, commanded_phi_deg = 0;
  int32_t latched_psi_counts = 0, latched_phi_counts = 0;
  double psi_deg = 0, phi_deg = 0;  // the latched counts in degrees
  uint32_t trigger_count = 0;
  uint64_t mcu_ticks = 0;
  uint64_t frame_id = 0;
  uint64_t camera_timestamp_ns = 0, host_timestamp_ns = 0;
  double settle_ms = 0;
  double exposure_us = 0;
  int exposures = 1;
  double u = 0, v = 0;  // spot centre, pixels (pixel centres at integers)
  double sigma_u = 0, sigma_v = 0;  // scatter over the exposures (0 for one)
  double peak = 0, snr = 0, size = 0;
  uint32_t spot_flags = 0;
  std::vector<BoardCorner> corners;  // board plans: the corners found, by id
  std::string board_status;          // board plans: "ok", or why the view has no corners
};

// Something worth keeping that is not a measurement: a fault, a reconnect, a resume.
struct JournalNote {
  std::string kind;  // "resume", "fault", "reconnect", "camera", ...
  std::string message;
  uint64_t host_timestamp_ns = 0;
};

struct JournalContents {
  std::vector<Observation> observations;
  std::vector<JournalNote> notes;
  uint64_t valid_bytes = 0;  // length of the file up to the last good line
  uint64_t torn_bytes = 0;   // a torn last line's length, 0 when the file ends cleanly
};

// Reads a journal. Throws Error(bad_input) naming the file and line on corruption before the
// last line or on a position recorded twice.
JournalContents read_journal(const std::filesystem::path& path);

class JournalWriter {
 public:
  // Opens (creating it if absent) for appending, after cutting off a torn last line. Holds an
  // exclusive flock on the journal while it lives: a second writer of the same journal (in any
  // process) gets Error(usage) saying another run is writing it.
  explicit JournalWriter(const std::filesystem::path& path);
  ~JournalWriter();
  JournalWriter(const JournalWriter&) = delete;
  JournalWriter& operator=(const JournalWriter&) = delete;

  // Each append is one write(2) of a whole line followed by fdatasync: when it returns, the
  // record survives a power cut. Throws Error(io) naming the file.
  void append(const Observation& observation);
  void append(const JournalNote& note);

  const JournalContents& existing() const { return existing_; }  // what was there on opening

 private:
  void append_line(const std::string& json_text);

  std::filesystem::path path_;
  int fd_ = -1;
  JournalContents existing_;
};

}  // namespace goniocal::acquisition
