#include "acquisition/run.h"

#include <unistd.h>

#include <chrono>
#include <cstdarg>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <iostream>
#include <deque>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <thread>

#include "acquisition/journal.h"
#include "calib/observations.h"
#include "calib/result.h"
#include "calib/rotary_solver.h"
#include "calib/simulate.h"
#include "camera/camera.h"
#include "chessboard/calibrate.h"
#include "chessboard/detect.h"
#include "imageio/image_codec.h"
#include "camera/exposure_control.h"
#include "io/atomic_file.h"
#include "io/error.h"
#include "io/progress.h"
#include "io/provenance.h"
#include "link/rig_link.h"
#include "model/camera_model.h"
#include "report/report.h"
#include "vision/spot.h"


namespace goniocal::acquisition {
namespace {

using namespace std::chrono_literals;
using nlohmann::json;

constexpr auto kMoveTimeout = 120s;    // a move across the whole range with settling
constexpr auto kHomeTimeout = 600s;
constexpr auto kFrameTimeout = 3s;     // trigger edge to complete frame on the host
constexpr auto kBoardFrameTimeout = 15s;  // a whole-sensor frame of a board view
constexpr auto kPrimeTimeout = 300ms;   // the throw-away frame after a stream start
constexpr double kExpectedCentroidNoisePx = 0.06;  // the published experiment's residual RMS

uint64_t now_ns() { return static_cast<uint64_t>(camera::host_time_ns()); }

__attribute__((format(printf, 1, 2))) std::string fmt(const char* format, ...) {
  char text[512];
  va_list args;
  va_start(args, format);
  std::vsnprintf(text, sizeof text, format, args);
  va_end(args);
  return text;
}

// The spot's expected position for table angles, from the nominal camera and the LED direction
// seen at zero, corrected by how far off the last prediction was. Accurate to a few pixels,
// which is all a camera-side ROI needs.
class SpotPredictor {
 public:
  explicit SpotPredictor(const Plan& plan)
      : nominal_(model::nominal_intrinsics(plan.image_width, plan.image_height, plan.pixel_pitch_um, plan.focal_mm)) {}

  bool ready() const { return ray_.has_value(); }
  void reset() {
    ray_.reset();
    clear_correction();
  }
  void clear_correction() { correction_ = Eigen::Vector2d::Zero(); }

  // The LED's direction from its spot at table angles (psi, phi): the ray, turned back to zero.
  void learn(double psi_deg, double phi_deg, double u, double v) {
    Eigen::Vector3d ray;
    const double d2r = M_PI / 180.0;
    if (model::unproject(nominal_, u, v, &ray)) ray_ = model::table_rotation(psi_deg * d2r, phi_deg * d2r).transpose() * ray;
    correction_ = Eigen::Vector2d::Zero();
  }

  std::optional<Eigen::Vector2d> nominal(double psi_deg, double phi_deg) const {
    if (!ray_) return std::nullopt;
    const double d2r = M_PI / 180.0;
    const Eigen::Vector3d p = model::table_rotation(psi_deg * d2r, phi_deg * d2r) * *ray_;
    double uv[2];
    if (!model::project(nominal_.data(), p.data(), uv)) return std::nullopt;
    return Eigen::Vector2d(uv[0], uv[1]);
  }

  std::optional<Eigen::Vector2d> predict(double psi_deg, double phi_deg) const {
    auto n = nominal(psi_deg, phi_deg);
    if (!n) return std::nullopt;
    return *n + correction_;
  }

  void observed(double psi_deg, double phi_deg, double u, double v) {
    if (auto n = nominal(psi_deg, phi_deg)) correction_ = Eigen::Vector2d(u, v) - *n;
  }

 private:
  model::Intrinsics nominal_;
  std::optional<Eigen::Vector3d> ray_;  // LED direction in the camera frame at zero, R_RC ~ I
  Eigen::Vector2d correction_ = Eigen::Vector2d::Zero();
};

// One reason a position must be taken again; after RunOptions::max_attempts it stops the run.
struct Retry {
  std::string cause;  // short key for run_stats.json
  std::string why;
  bool camera_suspect = false;  // the camera, not the rig, may be the cause
};

class Session {
 public:
  Session(const Plan& plan, const RunOptions& options)
      : plan_(plan), options_(options), predictor_(plan), exposure_us_(plan.exposure_us) {
    if (!plan.board.empty()) {
      try {
        board_ = chessboard::parse_board_spec(plan.board);
      } catch (const Error& e) {
        throw Error(ErrorKind::bad_input, std::string("the plan's 'board': ") + e.what());
      }
    }
  }

  ~Session() { rig_.reset(); }  // stops the reader thread before the state its handler uses

  RunSummary run();

 private:
  struct OwedFrame {
    uint32_t trigger_count;
    std::chrono::steady_clock::time_point deadline;
  };
  void on_triggered(uint32_t trigger_count);
  std::optional<OwedFrame> oldest_owed();
  void pop_owed();
  void attribute_broken_frames();
  void settle_owed_frames();
  void fire_trigger();
  RunSummary measure_all();
  void write_stats(const std::string& started, const std::string& ended, const std::string& reason) const;
  void log(const std::string& line) const {
    if (options_.log) options_.log(line);
    else std::fprintf(stderr, "%s\n", line.c_str());
  }
  void prepare_directory();
  void connect_rig();
  void connect_camera();
  void home_if_needed();
  void start_pass(int pass);
  Observation measure(const PlannedPosition& position);
  Observation measure_board_view(const PlannedPosition& position);
  void move_to(const PlannedPosition& position);
  // What every position records: where it was, the latched angles averaged over the triggers,
  // the first frame's identity.
  Observation record(const PlannedPosition& position, const std::vector<gp_triggered_event>& triggers,
                     const camera::Frame& first_frame) const;
  // The camera-side ROI of `size` (default RunOptions::roi_size) around `centre`, or the full
  // sensor; the stream restarts only when it changes.
  void configure_roi(const std::optional<Eigen::Vector2d>& centre, int size = 0);
  struct Shot {
    gp_triggered_event trigger{};
    camera::Frame frame;
    vision::SpotResult spot;  // in full-sensor pixels
  };
  Shot shoot(uint32_t after_count, const PlannedPosition& position);
  gp_triggered_event await_trigger(uint32_t after_count, const PlannedPosition& position);
  camera::Frame await_frame(uint32_t trigger_count, std::chrono::milliseconds timeout = kFrameTimeout);
  void recover(const std::string& cause, const std::string& what, int attempt);
  void prime_stream();
  void keep_frame(const PlannedPosition& position, const camera::Frame& frame);
  [[noreturn]] void stop_for_person(const std::string& what);

  int32_t to_counts(double deg, int axis) const {
    return link::degrees_to_counts(deg, identity_.counts_per_rev[axis]);
  }
  double to_degrees(int32_t counts, int axis) const {
    return link::counts_to_degrees(counts, identity_.counts_per_rev[axis]);
  }

  const Plan& plan_;
  const RunOptions& options_;
  SpotPredictor predictor_;
  std::unique_ptr<link::RigLink> rig_;
  gp_identify_reply identity_{};
  std::unique_ptr<camera::Camera> camera_;
  cv::Rect roi_;
  bool full_frame_next_ = false;
  int search_tile_ = 512;
  double exposure_us_;
  uint32_t trigger_count_ = 0;
  // Frame accounting: every trigger the firmware fires (known by its trigger_count, seen on the
  // link's reader thread whatever else consumes the event) owes one frame until that frame
  // arrives, arrives broken, or kFrameTimeout has passed. No trigger is fired while a frame is
  // owed, so the frame that follows a trigger is that trigger's own, and a late frame of an
  // earlier trigger is never taken for a later position's.
  std::mutex fired_mutex_;
  uint32_t newest_fired_ = 0;       // guarded by fired_mutex_
  std::deque<OwedFrame> owed_;      // guarded by fired_mutex_
  uint64_t failed_frames_seen_ = 0; // camera StreamStats::failed_frames already attributed
  std::unique_ptr<JournalWriter> journal_;
  std::map<int, std::pair<double, double>> zero_spot_;  // pass -> first zero spot
  std::optional<Observation> last_measured_;             // from the journal, on resume
  std::optional<chessboard::BoardSpec> board_;           // a board plan's board
  RunSummary summary_;
};

void Session::prepare_directory() {
  namespace fs = std::filesystem;
  const fs::path& dir = options_.directory;
  if (options_.resume) {
    if (!fs::is_directory(dir)) throw Error(ErrorKind::bad_input, "cannot resume '" + dir.string() + "': no such run directory");
  } else {
    if (fs::exists(dir / "journal")) {
      throw Error(ErrorKind::usage, "run directory '" + dir.string() +
                                        "' already holds a journal: resume it with --resume, or choose a new directory");
    }
    io::create_directories_durably(dir);  // its entry in the parent too: a power cut keeps the run
    io::write_file_atomically(dir / "plan.json", plan_to_json(plan_));
  }
  journal_ = std::make_unique<JournalWriter>(dir / "journal");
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
    journal_->append(JournalNote{"resume", "resumed with " + std::to_string(existing.observations.size()) +
                                               " positions kept", now_ns()});
  }
}

void Session::connect_rig() {
  link::LinkOptions link_options;
  rig_ = link::RigLink::open(options_.port, link_options);
  identity_ = rig_->identity();
  json rig = {{"port", options_.port},
              {"firmware_version", link::text_field(identity_.firmware_version, sizeof identity_.firmware_version)},
              {"build_id", link::text_field(identity_.build_id, sizeof identity_.build_id)},
              {"board", link::text_field(identity_.board_name, sizeof identity_.board_name)},
              {"counts_per_rev", {identity_.counts_per_rev[0], identity_.counts_per_rev[1]}}};
  const auto path = options_.directory / "rig.json";
  if (options_.resume && std::filesystem::exists(path)) {
    // A resumed run must measure on the same rig, or its two halves do not belong together.
    std::ifstream in(path);
    json before = json::parse(in, nullptr, false);
    if (!before.is_discarded() && before.value("board", "") != rig["board"]) {
      throw Error(ErrorKind::incompatible, "this run was measured on board '" + before.value("board", "") +
                                               "', the rig on " + options_.port + " is '" +
                                               rig["board"].get<std::string>() + "'");
    }
  }
  io::write_file_atomically(path, rig.dump(2) + "\n");
  trigger_count_ = rig_->get_status().trigger_count;
  {
    std::lock_guard lock(fired_mutex_);
    newest_fired_ = std::max(newest_fired_, trigger_count_);
  }
  rig_->subscribe([this](const link::Event& e) {
    if (e.type == GP_MSG_EVENT_TRIGGERED) on_triggered(std::get<gp_triggered_event>(e.data).trigger_count);
  });
}

void Session::on_triggered(uint32_t trigger_count) {
  std::lock_guard lock(fired_mutex_);
  const auto deadline = std::chrono::steady_clock::now() + kFrameTimeout;
  for (uint32_t c = newest_fired_ + 1; c <= trigger_count && c != 0; ++c) owed_.push_back({c, deadline});
  newest_fired_ = std::max(newest_fired_, trigger_count);
}

std::optional<Session::OwedFrame> Session::oldest_owed() {
  std::lock_guard lock(fired_mutex_);
  if (owed_.empty()) return std::nullopt;
  return owed_.front();
}

void Session::pop_owed() {
  std::lock_guard lock(fired_mutex_);
  if (!owed_.empty()) owed_.pop_front();
}

// Frames the camera dropped as incomplete account for the oldest triggers.
void Session::attribute_broken_frames() {
  const uint64_t failed = camera_->stats().failed_frames;
  for (; failed_frames_seen_ < failed; ++failed_frames_seen_) pop_owed();
}

void Session::settle_owed_frames() {
  for (;;) {
    attribute_broken_frames();
    const std::optional<OwedFrame> owed = oldest_owed();
    if (!owed) break;
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(owed->deadline - std::chrono::steady_clock::now());
    if (left <= 0ms) {
      pop_owed();  // never came: the camera missed that trigger
      continue;
    }
    if (camera_->next_frame(std::min<std::chrono::milliseconds>(left, 50ms))) pop_owed();
  }
  while (camera_->next_frame(0ms)) {
  }  // owed by nobody: nothing to match it with
}

void Session::fire_trigger() {
  settle_owed_frames();
  rig_->trigger();
}

void Session::connect_camera() {
  if (camera_) summary_.camera_reopens++;
  camera_.reset();
  failed_frames_seen_ = 0;  // the new camera object counts from zero  // release the old one's control channel before taking it again
  camera_ = camera::open_camera(options_.camera);
  const camera::CameraInfo info = camera_->info();
  if (!info.hardware_trigger) log("camera: " + info.note + "; frames are matched by sequence");
  json camera = {{"spec", options_.camera}, {"backend", info.backend}, {"id", info.id},    {"vendor", info.vendor},
                 {"model", info.model},     {"serial", info.serial},   {"address", info.address}};
  io::write_file_atomically(options_.directory / "camera.json", camera.dump(2) + "\n");
  roi_ = cv::Rect();
}

void Session::configure_roi(const std::optional<Eigen::Vector2d>& centre, int size_override) {
  cv::Rect wanted(0, 0, plan_.image_width, plan_.image_height);
  const int roi_size = size_override > 0 ? size_override : options_.roi_size;
  if (centre && roi_size > 0) {
    const int size = std::min({roi_size, plan_.image_width, plan_.image_height});
    // Offsets on a 4-pixel grid: what GigE Vision cameras commonly require.
    const int x = std::clamp(static_cast<int>(std::lround((*centre)[0])) - size / 2, 0, plan_.image_width - size) & ~3;
    const int y = std::clamp(static_cast<int>(std::lround((*centre)[1])) - size / 2, 0, plan_.image_height - size) & ~3;
    wanted = cv::Rect(x, y, size, size);
  }
  if (wanted == roi_) return;
  if (roi_.area() > 0) settle_owed_frames();  // a frame owed by the old ROI must not be read with the new one
  if (roi_.area() > 0 && wanted.size() == roi_.size() && camera_->move_roi(wanted.tl())) {
    roi_ = wanted;
    return;
  }
  camera_->stop();
  camera::CameraConfig config;
  config.pixel_format = camera::PixelFormat::mono8;
  config.exposure_us = exposure_us_;
  config.roi = wanted;
  config.trigger.mode = camera::TriggerMode::hardware;
  config.trigger.line = options_.trigger_line;
  camera_->configure(config);
  camera_->start();
  roi_ = wanted;
  prime_stream();
}

// The first frame of a freshly started GigE Vision stream arrives incomplete (seen with Aravis
// 0.8's fake camera on loopback, every time): one throw-away trigger after each start keeps it
// from costing a position its attempt.
void Session::prime_stream() {
  rig_->clear_events();
  fire_trigger();
  auto event = rig_->wait_event(link::is_type(GP_MSG_EVENT_TRIGGERED), 5000ms);
  if (event) {
    // The subscriber may not have run yet: the queue is filled first.
    on_triggered(std::get<gp_triggered_event>(event->data).trigger_count);
    trigger_count_ = std::max(trigger_count_, std::get<gp_triggered_event>(event->data).trigger_count);
  }
  if (camera_->next_frame(kPrimeTimeout)) pop_owed();
}

void Session::home_if_needed() {
  gp_status_reply status = rig_->get_status();
  if (status.fault_cause == GP_FAULT_HEARTBEAT_LOST) {
    // The host that ran before us died mid-move and the rig stopped, as it should: that needs
    // no person, and the interrupted position is measured again.
    log("rig: clearing the heartbeat-lost fault the previous host session left behind");
    rig_->clear_fault();
    status = rig_->get_status();
  }
  if (status.fault_cause != GP_FAULT_NONE) {
    throw Error(ErrorKind::rig_fault, "the rig on " + options_.port + " is in a latched fault (" +
                                          gp_fault_name(status.fault_cause) +
                                          "): check the table, clear it (goniocal rig clear-fault), then start again");
  }
  if ((status.axis_flags[0] & GP_AXIS_HOMED) && (status.axis_flags[1] & GP_AXIS_HOMED)) return;
  log("rig: homing both axes to their index pulses");
  rig_->clear_events();
  rig_->home(GP_AXIS_MASK_ALL);
  std::set<int> homed;
  const auto deadline = std::chrono::steady_clock::now() + kHomeTimeout;
  while (homed.size() < 2) {
    auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    auto event = rig_->wait_event(
        [](const link::Event& e) { return e.type == GP_MSG_EVENT_HOMED || e.type == GP_MSG_EVENT_FAULT; }, left);
    if (!event) throw Error(ErrorKind::communication, "rig: homing did not finish within 10 minutes");
    if (event->type == GP_MSG_EVENT_FAULT) stop_for_person("the rig faulted while homing");
    homed.insert(std::get<gp_homed_event>(event->data).axis);
  }
}

[[noreturn]] void Session::stop_for_person(const std::string& what) {
  std::string cause;
  try {
    const gp_status_reply s = rig_->get_status();
    cause = std::string(" (") + gp_fault_name(s.fault_cause) + ", axis " +
            (s.fault_axis == 0 ? "psi" : s.fault_axis == 1 ? "phi" : "none") + ")";
    rig_->stop();
  } catch (const Error&) {
  }
  journal_->append(JournalNote{"fault", what + cause, now_ns()});
  throw Error(ErrorKind::rig_fault, what + cause + ". Motion is stopped and the journal is consistent. Check the rig, "
                                    "clear the fault (goniocal rig clear-fault), then continue with: goniocal run --resume " +
                                    options_.directory.string());
}

gp_triggered_event Session::await_trigger(uint32_t after_count, const PlannedPosition& position) {
  for (;;) {
    auto event = rig_->wait_event(
        [](const link::Event& e) { return e.type == GP_MSG_EVENT_TRIGGERED || e.type == GP_MSG_EVENT_FAULT; },
        std::chrono::duration_cast<std::chrono::milliseconds>(kMoveTimeout));
    if (!event) throw Retry{"no_trigger", "no trigger event within " + std::to_string(kMoveTimeout.count()) + " s"};
    if (event->type == GP_MSG_EVENT_FAULT) {
      const auto& fault = std::get<gp_fault_event>(event->data);
      // A table that did not settle in time is worth another try; a limit, an E-stop or a
      // driver fault needs a person.
      if (fault.cause == GP_FAULT_SETTLE_TIMEOUT) {
        rig_->clear_fault();
        throw Retry{"settle_timeout", "the table did not settle in time (fault cleared)"};
      }
      stop_for_person("the rig faulted at position " + std::to_string(position.index));
    }
    const auto& t = std::get<gp_triggered_event>(event->data);
    on_triggered(t.trigger_count);  // the subscriber may not have run yet
    if (t.trigger_count > after_count) return t;  // older ones belong to an abandoned attempt
  }
}

// The frame of trigger `trigger_count`: frames owed by older triggers are taken first (and
// thrown away); broken frames count as arrived.
camera::Frame Session::await_frame(uint32_t trigger_count, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    const uint64_t failed_before = failed_frames_seen_;
    attribute_broken_frames();
    std::optional<OwedFrame> owed = oldest_owed();
    if (!owed || owed->trigger_count > trigger_count) {
      // Ours is gone: it arrived broken (or was written off).
      if (failed_frames_seen_ > failed_before) throw Retry{"no_frame", "the frame of the trigger arrived incomplete", true};
      throw Retry{"no_frame", "the camera delivered no frame for the trigger", true};
    }
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left <= 0ms) {
      while ((owed = oldest_owed()) && owed->trigger_count <= trigger_count) pop_owed();  // written off
      throw Retry{"no_frame", "the camera delivered no frame for the trigger", true};
    }
    auto frame = camera_->next_frame(std::min<std::chrono::milliseconds>(left, 100ms));
    if (!frame) continue;
    pop_owed();
    if (owed->trigger_count == trigger_count) return std::move(*frame);
  }
}

// Where to look when nothing predicts the spot: camera-side tiles from the centre outwards.
// Whole 4-megapixel frames would not survive a loaded GigE link; tiles of a quarter do.
std::vector<cv::Point2d> search_tiles(int width, int height, int tile) {
  std::vector<cv::Point2d> centres;
  for (int y = tile / 2; y - tile / 2 < height; y += tile) {
    for (int x = tile / 2; x - tile / 2 < width; x += tile) centres.emplace_back(x, y);
  }
  const cv::Point2d middle(width / 2.0, height / 2.0);
  std::sort(centres.begin(), centres.end(), [&](const cv::Point2d& a, const cv::Point2d& b) {
    return cv::norm(a - middle) < cv::norm(b - middle);
  });
  return centres;
}

Session::Shot Session::shoot(uint32_t after_count, const PlannedPosition& position) {
  Shot shot;
  shot.trigger = await_trigger(after_count, position);
  trigger_count_ = shot.trigger.trigger_count;
  shot.frame = await_frame(shot.trigger.trigger_count);
  vision::SpotOptions spot_options;
  spot_options.full_scale = shot.frame.full_scale();
  shot.spot = vision::find_spot(shot.frame.image, spot_options);
  shot.spot.u += roi_.x;
  shot.spot.v += roi_.y;
  return shot;
}

Observation Session::measure(const PlannedPosition& position) {
  std::optional<Eigen::Vector2d> predicted;
  if (!full_frame_next_) predicted = predictor_.predict(position.psi_deg, position.phi_deg);
  full_frame_next_ = false;
  const std::vector<cv::Point2d> tiles =
      predicted ? std::vector<cv::Point2d>{} : search_tiles(plan_.image_width, plan_.image_height, search_tile_);
  configure_roi(predicted ? predicted : Eigen::Vector2d(tiles.front().x, tiles.front().y), predicted ? 0 : search_tile_);
  move_to(position);
  Shot shot = shoot(trigger_count_, position);

  if (!predicted) {  // search the tiles until the spot shows, then centre on it
    for (size_t i = 1; !shot.spot.has_centre(); ++i) {
      if (i == tiles.size()) throw Retry{"spot_not_found", "no spot anywhere on the sensor (is the LED on and in view?)"};
      configure_roi(Eigen::Vector2d(tiles[i].x, tiles[i].y), search_tile_);
      fire_trigger();
      shot = shoot(trigger_count_, position);
    }
    configure_roi(Eigen::Vector2d(shot.spot.u, shot.spot.v));
    fire_trigger();
    shot = shoot(trigger_count_, position);
  }

  std::vector<vision::SpotResult> spots;
  std::vector<gp_triggered_event> triggers;
  camera::Frame first_frame;
  for (int k = 0; k < plan_.exposures_per_position; ++k) {
    if (k > 0) {
      fire_trigger();
      shot = shoot(trigger_count_, position);
    }
    const vision::SpotResult& spot = shot.spot;
    if (!spot.usable()) {
      std::string why;
      for (const auto& n : vision::spot_flag_names(spot.flags)) why += (why.empty() ? "" : ",") + n;
      if (spot.flags & (vision::spot_truncated | vision::spot_none)) {
        full_frame_next_ = true;  // the prediction was off: search the sensor once
        predictor_.clear_correction();
      }
      if (spot.flags & vision::spot_saturated) exposure_us_ *= 0.5;
      throw Retry{"spot_unusable", "spot not usable (" + why + ")"};
    }
    const camera::ExposureStep step = camera::next_exposure(exposure_us_, spot, shot.frame.full_scale());
    if (!step.settled && !step.at_limit) {
      exposure_us_ = step.exposure_us;
      camera_->set_exposure(exposure_us_);
    }
    if (k == 0) {
      if (plan_.keep_frames) keep_frame(position, shot.frame);
      first_frame = std::move(shot.frame);
    }
    spots.push_back(spot);
    triggers.push_back(shot.trigger);
  }

  Observation o = record(position, triggers, first_frame);
  double su = 0, sv = 0, sp = 0, sf = 0;
  for (const auto& s : spots) {
    su += s.u;
    sv += s.v;
  }
  const double n = static_cast<double>(spots.size());
  o.u = su / n;
  o.v = sv / n;
  for (const auto& s : spots) {
    sp += (s.u - o.u) * (s.u - o.u);
    sf += (s.v - o.v) * (s.v - o.v);
  }
  o.sigma_u = spots.size() > 1 ? std::sqrt(sp / (n - 1)) : 0;
  o.sigma_v = spots.size() > 1 ? std::sqrt(sf / (n - 1)) : 0;
  o.peak = spots.front().peak;
  o.snr = spots.front().snr;
  o.size = spots.front().size;
  o.spot_flags = spots.front().flags;
  return o;
}

// The move that ends in a trigger once the encoders say the table has settled.
void Session::move_to(const PlannedPosition& position) {
  settle_owed_frames();  // a late frame of an abandoned attempt must not be taken for this one
  rig_->clear_events();
  gp_move_request move{};
  move.axis_mask = GP_AXIS_MASK_ALL;
  move.mode = GP_MOVE_ABSOLUTE;
  move.flags = GP_MOVE_TRIGGER_WHEN_SETTLED;
  move.target[0] = to_counts(position.psi_deg, 0);
  move.target[1] = to_counts(position.phi_deg, 1);
  rig_->move(move);
}

Observation Session::record(const PlannedPosition& position, const std::vector<gp_triggered_event>& triggers,
                            const camera::Frame& first_frame) const {
  Observation o;
  o.index = position.index;
  o.pass = position.pass;
  o.point = board_ ? "board" : plan_.passes[static_cast<size_t>(position.pass)].point_id;
  o.kind = position.kind;
  o.commanded_psi_deg = position.psi_deg;
  o.commanded_phi_deg = position.phi_deg;
  int64_t cpsi = 0, cphi = 0;
  for (const gp_triggered_event& t : triggers) {
    cpsi += t.encoder[0];
    cphi += t.encoder[1];
  }
  const double n = static_cast<double>(triggers.size());
  o.latched_psi_counts = static_cast<int32_t>(std::llround(static_cast<double>(cpsi) / n));
  o.latched_phi_counts = static_cast<int32_t>(std::llround(static_cast<double>(cphi) / n));
  o.psi_deg = static_cast<double>(cpsi) / n * 360.0 / identity_.counts_per_rev[0];
  o.phi_deg = static_cast<double>(cphi) / n * 360.0 / identity_.counts_per_rev[1];
  o.exposures = static_cast<int>(triggers.size());
  o.trigger_count = triggers.front().trigger_count;
  o.mcu_ticks = triggers.front().timestamp_ticks;
  o.settle_ms = 1000.0 * triggers.front().settle_time_ticks / std::max<uint32_t>(1, identity_.tick_hz);
  o.frame_id = first_frame.frame_id;
  o.camera_timestamp_ns = first_frame.camera_timestamp_ns;
  o.host_timestamp_ns = static_cast<uint64_t>(first_frame.host_timestamp_ns);
  o.exposure_us = exposure_us_;
  return o;
}

// A board plan's position: the whole sensor, one trigger, the board's corners. A view without
// the board (it left the field, or the detector refused it) is journaled with the reason: it is
// a fact about that position, not a fault to retry.
Observation Session::measure_board_view(const PlannedPosition& position) {
  configure_roi(std::nullopt);
  move_to(position);
  const gp_triggered_event trigger = await_trigger(trigger_count_, position);
  trigger_count_ = trigger.trigger_count;
  const camera::Frame frame = await_frame(trigger.trigger_count, kBoardFrameTimeout);
  if (plan_.keep_frames) keep_frame(position, frame);
  const chessboard::Detection detection = chessboard::detect_board(frame.image, *board_);
  Observation o = record(position, {trigger}, frame);
  o.board_status = detection.ok ? "ok" : detection.reason;
  if (detection.ok) {
    for (const chessboard::DetectedCorner& c : detection.corners) {
      o.corners.push_back({c.id, c.position.x + roi_.x, c.position.y + roi_.y, c.sigma});
    }
  } else {
    log("position " + std::to_string(position.index) + ": no board view (" + detection.reason + ")");
  }
  return o;
}

// frames/<index>.png: the ROI as the camera delivered it, named by its sensor offset so that
// offline reprocessing (goniocal spot) can put the centre back on the sensor.
void Session::keep_frame(const PlannedPosition& position, const camera::Frame& frame) {
  const std::string png = imageio::encode_png(frame.image);
  const auto dir = options_.directory / "frames";
  io::create_directories_durably(dir);
  char name[96];
  std::snprintf(name, sizeof name, "%05d_x%d_y%d.png", position.index, roi_.x, roi_.y);
  io::write_file_atomically(dir / name, png);
}

// Between attempts: a lost link is reopened by RigLink itself; a lost camera is reopened here,
// with back-off, since a GigE camera that rebooted comes back under the same id.
void Session::recover(const std::string& cause, const std::string& what, int attempt) {
  summary_.attempts_redone++;
  summary_.retries[cause]++;
  log("retry " + std::to_string(attempt) + ": " + what);
  std::this_thread::sleep_for(std::chrono::milliseconds(100 << std::min(attempt, 5)));
}

void Session::start_pass(int pass) {
  const Pass& p = plan_.passes[static_cast<size_t>(pass)];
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
  try {
    RunSummary summary = measure_all();
    write_stats(started, "completed", "");
    return summary;
  } catch (const Error& e) {
    if (journal_) write_stats(started, "stopped", e.what());  // no journal: nothing happened
    throw;
  }
}

// run_stats.json: what each session of this run went through, appended session by session.
void Session::write_stats(const std::string& started, const std::string& ended, const std::string& reason) const {
  const auto path = options_.directory / "run_stats.json";
  json all = {{"sessions", json::array()}};
  if (std::ifstream in(path); in) {
    json before = json::parse(in, nullptr, false);
    if (before.is_object() && before.contains("sessions") && before["sessions"].is_array()) all = before;
  }
  json session = {{"started_utc", started},
                  {"ended_utc", io::utc_now_iso8601()},
                  {"ended", ended},
                  {"reason", reason},
                  {"resumed", options_.resume},
                  {"positions_planned", summary_.positions_planned},
                  {"positions_kept", summary_.positions_kept},
                  {"positions_measured", summary_.positions_measured},
                  {"attempts_redone", summary_.attempts_redone},
                  {"retries", summary_.retries},
                  {"camera_reopens", summary_.camera_reopens}};
  if (rig_) {
    const link::LinkHealth h = rig_->health();
    session["link"] = {{"frames_received", h.host.frames_received}, {"frames_sent", h.host.frames_sent},
                       {"crc_errors", h.host.crc_errors},           {"framing_errors", h.host.framing_errors},
                       {"retransmits", h.host.retransmits},         {"duplicates", h.host.duplicates},
                       {"out_of_order", h.host.out_of_order},       {"resets", h.host.resets},
                       {"sessions", h.sessions},                    {"reconnects", h.reconnects}};
  }
  if (camera_) {
    const camera::StreamStats c = camera_->stats();
    session["camera"] = {{"frames", c.frames},           {"failed_frames", c.failed_frames},
                         {"timeouts", c.timeouts},       {"underruns", c.underruns},
                         {"missing_packets", c.missing_packets}, {"resent_packets", c.resent_packets},
                         {"lost_frame_ids", c.lost_frame_ids}};
  }
  all["sessions"].push_back(session);
  try {
    io::write_file_atomically(path, all.dump(2) + "\n");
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
  prepare_directory();
  const std::vector<PlannedPosition> all = positions(plan_);
  summary_.positions_planned = all.size();
  std::set<int> done;
  for (const Observation& o : journal_->existing().observations) done.insert(o.index);
  connect_rig();
  connect_camera();
  home_if_needed();

  std::unique_ptr<io::Progress> bar;
  if (options_.progress) bar = std::make_unique<io::Progress>("run", all.size(), "positions");
  int current_pass = -1;
  for (const PlannedPosition& position : all) {
    if (done.count(position.index)) {
      if (bar) bar->update(done.size());
      continue;
    }
    if (position.pass != current_pass) {
      current_pass = position.pass;
      start_pass(current_pass);
    }
    for (int attempt = 1;; ++attempt) {
      try {
        Observation o = board_ ? measure_board_view(position) : measure(position);
        journal_->append(o);
        done.insert(position.index);
        summary_.positions_measured++;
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
                                             "); the journal is consistent; fix the cause and run goniocal run --resume " +
                                             options_.directory.string());
        }
        recover(r.cause, r.why, attempt);
        if (r.camera_suspect && attempt >= 2) {
          // A camera that stays silent may stream to a dead host: a GigE camera keeps the stream
          // destination (and control) of a host that was killed until its heartbeat times out.
          try {
            connect_camera();
          } catch (const Error& again) {
            log(std::string("camera reopen failed: ") + again.what());
          }
        }
      } catch (const link::CommandRefused& e) {
        // A MOVE or TRIGGER refused because a fault latched between two commands (an E-stop
        // pressed while the table was at rest) is that fault: it needs a person, as one reported
        // by its event does.
        if (e.kind() != ErrorKind::rig_fault) throw;
        stop_for_person("the rig refused a command at position " + std::to_string(position.index));
      } catch (const Error& e) {
        if (e.kind() != ErrorKind::communication && e.kind() != ErrorKind::device) throw;
        if (attempt >= options_.max_attempts) {
          journal_->append(JournalNote{"gave-up", e.what(), now_ns()});
          throw Error(e.kind(), std::string(e.what()) + "; the journal is consistent: run goniocal run --resume " +
                                    options_.directory.string() + " once the rig and camera answer again");
        }
        recover(e.kind() == ErrorKind::communication ? "link" : "camera", e.what(), attempt);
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
  log(fmt("camera: %llu frames, %llu failed, %llu timeouts, %llu missing packets, %llu resent",
          static_cast<unsigned long long>(stats.frames), static_cast<unsigned long long>(stats.failed_frames),
          static_cast<unsigned long long>(stats.timeouts), static_cast<unsigned long long>(stats.missing_packets),
          static_cast<unsigned long long>(stats.resent_packets)));
  summary_.result = solve_run_directory(options_.directory, plan_, options_.log);
  summary_.max_drift_px = max_zero_drift_px(read_journal(options_.directory / "journal"));
  return summary_;
}

}  // namespace

namespace {

// What every run leaves for the person and for other tools: RESULT.json, the OpenCV and mrcal
// exports and the report.
std::filesystem::path write_run_result(const std::filesystem::path& directory, const calib::CalibrationResult& result) {
  const auto path = directory / "RESULT.json";
  calib::write_result_json(path, result);
  const calib::OpenCvFit fit = calib::fit_opencv_model(result);
  calib::export_opencv_yaml(result, fit, directory / "camera.yaml");
  calib::export_mrcal_cameramodel(result, fit, directory / "camera.cameramodel");
  report::write_report(result, directory / "report");
  return path;
}

// A board plan's end: Zhang's calibration on the journaled corners of every view that saw the
// board, written like any other result.
std::filesystem::path solve_board_views(const std::filesystem::path& directory, const Plan& plan,
                                        const JournalContents& journal,
                                        const std::function<void(const std::string&)>& log) {
  const chessboard::BoardSpec board = chessboard::parse_board_spec(plan.board);
  std::vector<chessboard::CalibrationView> views;
  std::vector<std::string> skipped;
  for (const Observation& o : journal.observations) {
    if (o.board_status != "ok") {
      skipped.push_back("position " + std::to_string(o.index) + ": " + o.board_status);
      continue;
    }
    chessboard::CalibrationView view;
    view.name = fmt("position-%05d", o.index);
    view.image_size = cv::Size(plan.image_width, plan.image_height);
    for (const BoardCorner& c : o.corners) view.corners.push_back({c.id, cv::Point2d(c.u, c.v), c.sigma});
    views.push_back(std::move(view));
  }
  log(fmt("board: %zu views with the board of %zu positions", views.size(), journal.observations.size()));
  chessboard::ZhangOptions options;
  options.pixel_pitch_um = plan.pixel_pitch_um;
  options.focal_mm = plan.focal_mm;
  chessboard::ZhangCalibration zhang;
  try {
    zhang = chessboard::calibrate_zhang(views, board, options);
  } catch (const Error& e) {
    throw Error(e.kind(), std::string(e.what()) + " (from the journal " + (directory / "journal").string() + ": " +
                              std::to_string(views.size()) + " views with the board, " +
                              std::to_string(skipped.size()) + " without)");
  }
  calib::CalibrationResult& result = zhang.result;
  for (const std::string& s : skipped) result.warnings.push_back("view skipped: " + s);
  for (const chessboard::ViewFit& v : zhang.views) {
    if (v.outlier) log(fmt("board: %s is an outlier view (RMS %.3f px), left out", v.name.c_str(), v.rms_px));
  }
  return write_run_result(directory, result);
}

}  // namespace

double max_zero_drift_px(const JournalContents& journal) {
  std::map<int, std::pair<double, double>> first;
  double drift = 0;
  for (const Observation& o : journal.observations) {  // in journal order, which is measuring order
    if (o.kind != PositionKind::zero_revisit) continue;
    auto [it, inserted] = first.try_emplace(o.pass, o.u, o.v);
    drift = std::max(drift, std::hypot(o.u - it->second.first, o.v - it->second.second));
  }
  return drift;
}

RunSummary run_calibration(const Plan& plan, const RunOptions& options) {
  Session session(plan, options);
  return session.run();
}

std::filesystem::path solve_run_directory(const std::filesystem::path& directory, const Plan& plan,
                                          const std::function<void(const std::string&)>& log_line) {
  auto log = [&](const std::string& s) {
    if (log_line) log_line(s);
    else std::fprintf(stderr, "%s\n", s.c_str());
  };
  const JournalContents journal = read_journal(directory / "journal");
  if (!plan.board.empty()) return solve_board_views(directory, plan, journal, log);
  calib::ObservationSet set;
  set.source = (directory / "journal").string();
  // Zero revisits measure drift: the interpolated drift at each position, per pass.
  std::map<int, std::vector<std::pair<int, Eigen::Vector2d>>> zeros;
  for (const Observation& o : journal.observations) {
    if (o.kind == PositionKind::zero_revisit) zeros[o.pass].push_back({o.index, {o.u, o.v}});
  }
  for (auto& [pass, list] : zeros) std::sort(list.begin(), list.end(), [](auto& a, auto& b) { return a.first < b.first; });
  const double max_drift = max_zero_drift_px(journal);
  auto drift_at = [&](int pass, int index) -> Eigen::Vector2d {
    const auto it = zeros.find(pass);
    if (it == zeros.end() || it->second.empty()) return Eigen::Vector2d::Zero();
    const auto& list = it->second;
    const Eigen::Vector2d origin = list.front().second;
    for (size_t k = 1; k < list.size(); ++k) {
      if (list[k].first >= index) {
        const double t = static_cast<double>(index - list[k - 1].first) / (list[k].first - list[k - 1].first);
        return (1 - t) * (list[k - 1].second - origin) + t * (list[k].second - origin);
      }
    }
    return list.back().second - origin;
  };
  for (const Observation& o : journal.observations) {
    if (o.kind != PositionKind::grid) continue;
    calib::Observation c;
    c.point = o.point;
    c.psi_deg = o.psi_deg;
    c.phi_deg = o.phi_deg;
    c.u = o.u;
    c.v = o.v;
    if (plan.correct_drift) {
      const Eigen::Vector2d d = drift_at(o.pass, o.index);
      c.u -= d[0];
      c.v -= d[1];
    }
    set.observations.push_back(c);
  }
  log(fmt("drift: largest zero-position spot drift %.3f px (%s)", max_drift,
          plan.correct_drift ? "corrected" : "not corrected"));
  io::write_file_atomically(directory / "observations.csv", calib::observations_to_csv(set.observations));

  calib::CameraSpec camera{plan.image_width, plan.image_height, plan.pixel_pitch_um, plan.focal_mm};
  calib::SolveOptions paper;
  calib::CalibrationResult result = calib::solve_rotary(set, camera, paper);
  calib::write_result_json(directory / "RESULT-paper.json", result);
  std::set<double> distances;
  for (const Pass& p : plan.passes) distances.insert(p.distance_m);
  if (distances.size() >= 2) {
    calib::SolveOptions full;
    full.model = calib::ModelKind::full;
    for (const Pass& p : plan.passes) {
      full.distances.push_back(calib::parse_distance_prior(p.point_id + "=" + std::to_string(p.distance_m) + "+-" +
                                                           std::to_string(std::max(p.distance_sigma_m, 1e-6))));
    }
    result = calib::solve_rotary(set, camera, full);
  }
  return write_run_result(directory, result);
}

std::string describe_plan(const Plan& plan) {
  const std::vector<PlannedPosition> all = positions(plan);
  size_t grid = 0;
  for (const auto& p : all) grid += p.kind == PositionKind::grid;
  std::ostringstream out;
  if (!plan.board.empty()) {
    out << "plan: " << all.size() << " views of the board " << plan.board << "\n";
  } else {
    out << "plan: " << all.size() << " positions (" << grid << " grid, " << all.size() - grid
        << " zero revisits) in " << plan.passes.size() << " pass(es)\n";
  }
  out << "  psi " << plan.psi.from_deg << ".." << plan.psi.to_deg << " step " << plan.psi.step_deg << " deg, phi "
      << plan.phi.from_deg << ".." << plan.phi.to_deg << " step " << plan.phi.step_deg << " deg"
      << (plan.serpentine ? ", serpentine" : "") << ", " << plan.exposures_per_position << " exposure(s) each\n";
  for (size_t i = 0; plan.board.empty() && i < plan.passes.size(); ++i) {
    out << "  pass " << i << ": point " << plan.passes[i].point_id << " at " << plan.passes[i].distance_m << " m"
        << (plan.passes[i].prompt.empty() ? "" : " (prompt: " + plan.passes[i].prompt + ")") << "\n";
  }
  // A real table steps ~1 deg in about 1 s and settles to an arcsecond in about 2 s.
  double seconds = 0;
  for (size_t i = 1; i < all.size(); ++i) {
    const double step = std::max(std::abs(all[i].psi_deg - all[i - 1].psi_deg), std::abs(all[i].phi_deg - all[i - 1].phi_deg));
    seconds += 2.0 + step * 1.0 + 0.05 * plan.exposures_per_position;
  }
  out << "  estimated duration on a real table: " << io::format_duration(seconds) << "\n";
  if (!plan.board.empty()) return out.str();  // the board's views are predicted by nothing simpler than running them

  // The calibration this plan can give: the same grid and LEDs simulated with the nominal camera
  // at the published experiment's centroid noise, solved as the run will be.
  try {
    calib::SimulationConfig sim;
    sim.camera = {plan.image_width, plan.image_height, plan.pixel_pitch_um, plan.focal_mm};
    sim.intrinsics = model::nominal_intrinsics(plan.image_width, plan.image_height, plan.pixel_pitch_um, plan.focal_mm);
    sim.psi = {plan.psi.from_deg, plan.psi.to_deg, plan.psi.step_deg};
    sim.phi = {plan.phi.from_deg, plan.phi.to_deg, plan.phi.step_deg};
    sim.noise_px = kExpectedCentroidNoisePx / std::sqrt(static_cast<double>(plan.exposures_per_position));
    std::vector<double> distances;
    for (const Pass& p : plan.passes) distances.push_back(p.distance_m);
    sim.points = calib::points_at_distances(distances);
    const calib::Simulation simulated = calib::simulate(sim);
    calib::ObservationSet set{"plan", simulated.observations};
    calib::SolveOptions solve;
    const calib::CalibrationResult r = calib::solve_rotary(set, sim.camera, solve);
    out << fmt("  expected uncertainty at %.3f px centroid noise: ax %.3f px, ay %.3f px, u0 %.3f px, v0 %.3f px, "
               "k1 %.2g; angular error %.2f arcsec\n",
               sim.noise_px, r.std[model::ax], r.std[model::ay], r.std[model::u0], r.std[model::v0], r.std[model::k1],
               r.predicted_angular_error_arcsec);
  } catch (const Error& e) {
    out << "  expected uncertainty: this plan cannot determine the camera model: " << e.what() << "\n";
  }
  return out.str();
}

}  // namespace goniocal::acquisition
