// The run: see run.h, and session.h for how the work divides with measure.cpp.
#include "acquisition/run.h"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <set>
#include <thread>

#include "acquisition/retry.h"
#include "acquisition/run_stats.h"
#include "acquisition/session.h"
#include "acquisition/solve_run.h"
#include "io/atomic_file.h"
#include "io/error.h"
#include "io/format.h"
#include "io/progress.h"
#include "io/provenance.h"

namespace goniocal::acquisition {

using namespace std::chrono_literals;
using nlohmann::json;

namespace {

// One word for a shell: quoted when it holds anything but the characters of plain paths.
std::string shell_word(const std::string& word) {
  const bool plain = !word.empty() && word.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                                             "0123456789_-./:=@+,%") == std::string::npos;
  if (plain) return word;
  std::string quoted = "'";
  for (char c : word) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return quoted + "'";
}

// The command that continues this run where it stops, with the rig, camera and options it ran
// with (the plan comes from the run directory).
std::string resume_command(const RunOptions& o) {
  std::string command = "goniocal run --resume " + shell_word(o.directory.string()) + " --port " + shell_word(o.port) +
                        " --camera " + shell_word(o.camera);
  const RunOptions defaults;
  if (o.trigger_line != defaults.trigger_line) command += " --trigger-line " + std::to_string(o.trigger_line);
  if (o.roi_size != defaults.roi_size) command += " --roi " + std::to_string(o.roi_size);
  if (!o.on_pass.empty()) command += " --on-pass " + shell_word(o.on_pass);
  if (!o.truth.empty()) command += " --truth " + shell_word(o.truth.string());
  if (!o.progress) command += " --no-progress";
  if (!o.log_json.empty()) command += " --log-json " + shell_word(o.log_json);
  return command;
}

}  // namespace

void Session::check_directory() {
  namespace fs = std::filesystem;
  const fs::path& dir = options_.directory;
  if (options_.resume) {
    if (!fs::is_directory(dir)) throw Error(ErrorKind::bad_input, "cannot resume '" + dir.string() + "': no such run directory");
    open_journal();
  } else if (fs::exists(dir / "journal")) {
    throw Error(ErrorKind::usage, "run directory '" + dir.string() +
                                      "' already holds a journal: resume it with --resume, or choose a new directory");
  }
}

void Session::create_directory() {
  io::create_directories_durably(options_.directory);  // its entry in the parent too: a power cut keeps the run
  io::write_file_atomically(options_.directory / "plan.json", plan_to_json(plan_));
  open_journal();
}

void Session::open_journal() {
  journal_ = std::make_unique<JournalWriter>(options_.directory / "journal");
  const JournalContents& existing = journal_->existing();
  summary_.positions_kept = existing.observations.size();
  for (const Observation& o : existing.observations) {
    if (o.kind == PositionKind::zero_revisit && !zero_spot_.count(o.pass)) zero_spot_[o.pass] = {o.u, o.v};
  }
  if (!existing.observations.empty()) {
    // Carry on as the run was going: the same exposure, the same spot tracking.
    last_measured_ = existing.observations.back();
    exposure_us_ = last_measured_->exposure_us;
  }
  if (existing.torn_bytes > 0) log("journal: a record torn by the crash was cut off; that position is measured again");
  if (options_.resume) {
    // Under the journal's lock no other run writes here: what a crash left half-written is litter.
    size_t litter = 0;
    for (const char* sub : {"", "frames", "report"}) litter += io::remove_abandoned_temporaries(options_.directory / sub);
    if (litter > 0) log("removed " + std::to_string(litter) + " temporary file(s) a crash left half-written");
    journal_->append(JournalNote{"resume", "resumed with " + std::to_string(existing.observations.size()) +
                                               " positions kept", now_ns()});
  }
}

void Session::write_identity() const {
  io::write_file_atomically(options_.directory / "rig.json", rig_json_.dump(2) + "\n");
  io::write_file_atomically(options_.directory / "camera.json", camera_json_.dump(2) + "\n");
}

void Session::connect_rig() {
  rig::ClientOptions client;
  client.motion_timeout = kMoveTimeout;
  client.home_timeout = kHomeTimeout;
  client.heartbeat_interval = 0ms;  // as before: the watchdog counts from the last command
  rig_ = rig::RigClient::open(options_.port, link::LinkOptions{}, client);
  const rig::RigIdentity& identity = rig_->info();
  rig_json_ = {{"port", options_.port},
               {"firmware_version", identity.firmware_version},
               {"build_id", identity.build_id},
               {"board", identity.board},
               {"counts_per_rev", {rig_->identity().counts_per_rev[0], rig_->identity().counts_per_rev[1]}}};
  const auto path = options_.directory / "rig.json";
  if (options_.resume && std::filesystem::exists(path)) {
    // A resumed run must measure on the same rig, or its two halves do not belong together.
    std::ifstream in(path);
    json before = json::parse(in, nullptr, false);
    if (!before.is_discarded() && before.value("board", "") != identity.board) {
      throw Error(ErrorKind::incompatible, "this run was measured on board '" + before.value("board", "") +
                                               "', the rig on " + options_.port + " is '" + identity.board + "'");
    }
  }
  frames_.fired_before(rig_->status().trigger_count);
  // Frame accounting's one route: every TRIGGERED, whoever waits for it, owes a frame.
  rig_->subscribe([this](const rig::RigEvent& e) {
    if (e.triggered) frames_.triggered(e.triggered->trigger_count);
  });
}

void Session::connect_camera() {
  if (camera_) summary_.camera_reopens++;
  camera_.reset();
  frames_.camera_replaced();  // the new camera object counts from zero
  camera_ = camera::open_camera(options_.camera);
  const camera::CameraInfo info = camera_->info();
  if (!info.hardware_trigger) log("camera: " + info.note + "; frames are matched by sequence");
  camera_json_ = {{"spec", options_.camera}, {"backend", info.backend}, {"id", info.id},    {"vendor", info.vendor},
                  {"model", info.model},     {"serial", info.serial},   {"address", info.address}};
  if (journal_) io::write_file_atomically(options_.directory / "camera.json", camera_json_.dump(2) + "\n");
  roi_ = cv::Rect();
}

void Session::home_if_needed() {
  rig::RigStatus status = rig_->status();
  if (status.fault_cause == GP_FAULT_HEARTBEAT_LOST) {
    // The host that ran before us died mid-move and the rig stopped, as it should: that needs
    // no person, and the interrupted position is measured again.
    log("rig: clearing the heartbeat-lost fault the previous host session left behind");
    rig_->clear_fault();
    status = rig_->status();
  }
  if (status.fault_cause != GP_FAULT_NONE) {
    throw Error(ErrorKind::rig_fault, "the rig on " + options_.port + " is in a latched fault (" + status.fault +
                                          "): check the table, clear it (goniocal rig clear-fault), then start again");
  }
  if (status.axes[0].homed && status.axes[1].homed) return;
  log("rig: homing both axes to their index pulses");
  try {
    rig_->home(rig::kBothAxes);
  } catch (const rig::RigFault&) {
    stop_for_person("the rig faulted while homing");
  } catch (const rig::FaultActive&) {
    stop_for_person("the rig refused to home");
  }
}

[[noreturn]] void Session::stop_for_person(const std::string& what) {
  std::string cause;
  try {
    const rig::RigStatus s = rig_->status();
    cause = " (" + s.fault + ", axis " + rig::axis_name(s.fault_axis) + ")";
    rig_->stop();
  } catch (const Error&) {
  }
  journal_->append(JournalNote{"fault", what + cause, now_ns()});
  event("fault", {{"what", what + cause}});
  throw Error(ErrorKind::rig_fault, what + cause + ". Motion is stopped and the journal is consistent. Check the rig, "
                                    "clear the fault (goniocal rig clear-fault), then continue with: " +
                                    resume_command(options_));
}

// Between attempts: a lost link is reopened by RigLink itself; a lost camera is reopened here,
// with back-off, since a GigE camera that rebooted comes back under the same id.
void Session::recover(const PlannedPosition& position, const std::string& cause, const std::string& what, int attempt) {
  summary_.attempts_redone++;
  summary_.retries[cause]++;
  event("retry", {{"index", position.index}, {"attempt", attempt}, {"cause", cause}, {"what", what}});
  log("retry " + std::to_string(attempt) + ": " + what);
  std::this_thread::sleep_for(std::chrono::milliseconds(100 << std::min(attempt, 5)));
}

void Session::start_pass(int pass) {
  const Pass& p = plan_.passes[static_cast<size_t>(pass)];
  event("pass", {{"pass", pass}, {"point", p.point_id}, {"distance_m", p.distance_m}});
  predictor_.reset();
  if (auto z = zero_spot_.find(pass); z != zero_spot_.end()) predictor_.learn(0, 0, z->second.first, z->second.second);
  if (last_measured_ && last_measured_->pass == pass) {
    const Observation& o = *last_measured_;
    if (!predictor_.ready()) predictor_.learn(o.commanded_psi_deg, o.commanded_phi_deg, o.u, o.v);
    predictor_.observed(o.commanded_psi_deg, o.commanded_phi_deg, o.u, o.v);
  }
  if (!p.prompt.empty() && options_.on_pass.empty()) {
    // A person switches the LED: wait for them. Without a terminal nobody could answer, which
    // run() refuses before the first move.
    std::fprintf(stderr, "pass %d (point %s): %s\nPress Enter when ready... ", pass, p.point_id.c_str(), p.prompt.c_str());
    std::fflush(stderr);
    std::string answer;
    std::getline(std::cin, answer);
    journal_->append(JournalNote{"prompt", "pass " + std::to_string(pass) + ": " + p.prompt + " (confirmed)", now_ns()});
  }
  if (!options_.on_pass.empty()) {
    std::string command = options_.on_pass;
    for (size_t at; (at = command.find("{point}")) != std::string::npos;) command.replace(at, 7, p.point_id);
    const int status = std::system(command.c_str());
    if (status != 0) {
      throw Error(ErrorKind::device, "the --on-pass command for point '" + p.point_id + "' failed (status " +
                                         std::to_string(status) + "): " + command);
    }
  }
}

RunSummary Session::run() {
  const std::string started = io::utc_now_iso8601();
  event("start", {{"directory", options_.directory.string()}, {"resumed", options_.resume}, {"port", options_.port},
                  {"camera", options_.camera}});
  // The last event: how the session ended, with the exit code `goniocal run` gives.
  const auto end = [this](const std::string& ended, int exit_code, const std::string& reason) {
    event("end", end_event(summary_, ended, exit_code, reason));
  };
  try {
    RunSummary summary = measure_all();
    if (summary.stopped_on_request.empty()) {
      write_stats(started, "completed", "");
      end("completed", 0, "");
    } else {
      write_stats(started, "interrupted", summary.stopped_on_request);
      end("interrupted", kExitStoppedOnRequest, summary.stopped_on_request);
    }
    return summary;
  } catch (const Error& e) {
    if (journal_) write_stats(started, "stopped", e.what());  // no journal: nothing happened
    end("stopped", e.exit_code(), e.what());
    throw;
  }
}

// run_stats.json: this session's entry.
void Session::write_stats(const std::string& started, const std::string& ended, const std::string& reason) const {
  SessionStats stats;
  stats.started_utc = started;
  stats.ended = ended;
  stats.reason = reason;
  stats.resumed = options_.resume;
  stats.summary = summary_;
  if (rig_) stats.link = rig_->health();
  if (camera_) stats.camera = camera_->stats();
  try {
    append_session_stats(options_.directory, stats);
  } catch (const Error& e) {
    log(std::string("run_stats.json not written: ") + e.what());  // never hide the real outcome
  }
}

RunSummary Session::measure_all() {
  if (options_.on_pass.empty() && !::isatty(STDIN_FILENO)) {
    for (size_t i = 0; i < plan_.passes.size(); ++i) {
      if (!plan_.passes[i].prompt.empty()) {
        throw Error(ErrorKind::usage, "pass " + std::to_string(i) + " asks a person to '" + plan_.passes[i].prompt +
                                          "' but nobody is at a terminal: run it on one, or give --on-pass CMD "
                                          "to switch the LEDs");
      }
    }
  }
  check_directory();
  // The rig and the camera answer before anything is created: a wrong --port or --camera
  // leaves no run directory behind, and the corrected command starts the run afresh.
  connect_rig();
  connect_camera();
  if (!options_.resume) create_directory();
  write_identity();
  const std::vector<PlannedPosition> all = positions(plan_);
  summary_.positions_planned = all.size();
  std::set<int> done;
  for (const Observation& o : journal_->existing().observations) done.insert(o.index);
  home_if_needed();

  std::unique_ptr<io::Progress> bar;
  if (options_.progress) {
    bar = std::make_unique<io::Progress>("run", all.size(), "positions");
    bar->resume_from(done.size());  // the kept positions are no part of this session's rate
  }
  int current_pass = -1;
  for (const PlannedPosition& position : all) {
    if (done.count(position.index)) {
      if (bar) bar->update(done.size());
      continue;
    }
    if (stop_.requested()) {
      if (bar) bar->finish();
      const std::string why = std::string("stopped on request (") + stop_.signal_name() + ") after " +
                              std::to_string(summary_.positions_measured) + " positions this session, " +
                              std::to_string(done.size()) + " of " + std::to_string(all.size()) + " done";
      journal_->append(JournalNote{"interrupted", why, now_ns()});
      camera_->stop();
      summary_.stopped_on_request = why + "; the journal is consistent. Continue with: " + resume_command(options_);
      return summary_;  // no solve: the run is not complete
    }
    if (position.pass != current_pass) {
      current_pass = position.pass;
      start_pass(current_pass);
    }
    for (int attempt = 1;; ++attempt) {
      try {
        Observation o = board_ ? measure_board_view(position) : measure(position);
        journal_->append(o);  // fdatasync'd
        summary_.host_ms_per_position.push_back(static_cast<double>(now_ns() - last_triggered_ns_) * 1e-6);
        done.insert(position.index);
        summary_.positions_measured++;
        event("position", position_event(o, done.size(), all.size()));
        if (board_) break;
        if (position.kind == PositionKind::zero_revisit) zero_spot_.try_emplace(position.pass, o.u, o.v);
        if (!predictor_.ready()) predictor_.learn(position.psi_deg, position.phi_deg, o.u, o.v);
        predictor_.observed(position.psi_deg, position.phi_deg, o.u, o.v);
        break;
      } catch (const Retry& r) {
        if (attempt >= options_.max_attempts && r.cause == "settle_timeout") {
          // A table that never settles where it is sent (an axis stalled or blocked while holding,
          // where the firmware sees no stall because nothing is commanded to move) needs a person.
          stop_for_person("the table did not settle at position " + std::to_string(position.index) + " in " +
                          std::to_string(attempt) + " attempts (a stalled or blocked axis?)");
        }
        if (attempt >= options_.max_attempts) {
          journal_->append(JournalNote{"gave-up", "position " + std::to_string(position.index) + ": " + r.why, now_ns()});
          throw Error(ErrorKind::device, "position " + std::to_string(position.index) + " failed " +
                                             std::to_string(attempt) + " times (" + r.why +
                                             "); the journal is consistent; fix the cause and continue with: " +
                                             resume_command(options_));
        }
        recover(position, r.cause, r.why, attempt);
        if (r.camera_suspect && attempt >= 2) {
          // A camera that stays silent may stream to a dead host: a GigE camera keeps the stream
          // destination (and control) of a host that was killed until its heartbeat times out.
          try {
            connect_camera();
          } catch (const Error& again) {
            log(std::string("camera reopen failed: ") + again.what());
          }
        }
      } catch (const Error& e) {
        if (e.kind() != ErrorKind::communication && e.kind() != ErrorKind::device) throw;
        if (attempt >= options_.max_attempts) {
          journal_->append(JournalNote{"gave-up", e.what(), now_ns()});
          throw Error(e.kind(), std::string(e.what()) + "; the journal is consistent: once the rig and camera answer again, continue with: " +
                                    resume_command(options_));
        }
        recover(position, e.kind() == ErrorKind::communication ? "link" : "camera", e.what(), attempt);
        if (e.kind() == ErrorKind::device) {
          try {
            connect_camera();
          } catch (const Error& again) {
            log(std::string("camera still away: ") + again.what());
          }
        }
      }
    }
    if (bar) bar->update(done.size());
  }
  if (bar) bar->finish();
  camera_->stop();
  const camera::StreamStats stats = camera_->stats();
  log(io::format("camera: %llu frames, %llu failed, %llu timeouts, %llu missing packets, %llu resent",
                 static_cast<unsigned long long>(stats.frames), static_cast<unsigned long long>(stats.failed_frames),
                 static_cast<unsigned long long>(stats.timeouts),
                 static_cast<unsigned long long>(stats.missing_packets),
                 static_cast<unsigned long long>(stats.resent_packets)));
  summary_.result = solve_run_directory(options_.directory, plan_, options_.log);
  summary_.max_drift_px = max_zero_drift_px(read_journal(options_.directory / "journal"));
  return summary_;
}

RunSummary run_calibration(const Plan& plan, const RunOptions& options) {
  Session session(plan, options);
  return session.run();
}

}  // namespace goniocal::acquisition
