// The unattended calibration run: for every planned position, move, wait for the firmware's
// settled-and-triggered event, take the frame that trigger released, centroid the LED and
// journal the firmware's latched angles with the spot. Then solve, export and report.
//
// The run directory holds everything: plan.json, rig.json (the rig and camera identity),
// journal (append-only), observations.csv, RESULT.json and the exports, and run_stats.json: one
// entry per session (completed or stopped) with the positions measured, the retries by cause
// and the link's and camera's counters (run_stats.h). --resume continues a run from its
// journal: every completed position is kept once, the interrupted one is redone. The solve at
// the end is solve_run.h's.
#pragma once

#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "acquisition/plan.h"

namespace goniocal::acquisition {

struct RunOptions {
  std::filesystem::path directory;
  bool resume = false;
  std::string port;           // rig controller: serial device, pty or tcp://
  std::string camera;         // camera spec for camera::open_camera ("aravis:ID", ...)
  int trigger_line = 0;       // camera input the rig's trigger output is wired to
  int roi_size = 256;         // camera-side ROI around the predicted spot, pixels (0: full frame)
  int max_attempts = 4;       // per position, for lost frames, missing spots and link trouble
  std::string on_pass;        // shell command run before each pass; {point} is replaced by its id
  std::filesystem::path truth;  // a RESULT.json of the ground truth (emulator) to print beside ours
  bool progress = true;
  std::string log_json;  // --log-json: the run's events as JSON Lines (event_log.h); "-" stdout, "" none
  std::function<void(const std::string&)> log;  // plain lines for the person (stderr by default)
};

struct RunSummary {
  size_t positions_planned = 0;
  size_t positions_measured = 0;  // this session
  size_t positions_kept = 0;      // from the journal of an earlier session
  size_t attempts_redone = 0;     // positions tried again (lost frame, no spot, link retry)
  std::map<std::string, size_t> retries;  // attempts_redone by cause (see run_stats.json)
  size_t camera_reopens = 0;
  // Host time of each position measured this session, ms: from the TRIGGERED event of its last
  // exposure (the rig client handing it over) to its journal line fdatasync'd; run_stats.json
  // gives count, median, p99 and max.
  std::vector<double> host_ms_per_position;
  double max_drift_px = 0;        // largest zero-position spot drift
  std::filesystem::path result;   // RESULT.json; empty when stopped on request
  // Set when SIGINT or SIGTERM stopped the run after the position in hand (stop_request.h):
  // what happened and the exact command that continues the run. `goniocal run` then exits
  // kExitStoppedOnRequest.
  std::string stopped_on_request;
};

constexpr int kExitStoppedOnRequest = 130;  // 128 + SIGINT, as a shell reports Ctrl-C

// Runs (or resumes) a calibration. Throws Error with a message that says what to do when it
// must stop: rig fault (7), lost rig (5), lost camera (4). The journal stays consistent.
RunSummary run_calibration(const Plan& plan, const RunOptions& options);

}  // namespace goniocal::acquisition
