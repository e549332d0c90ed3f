// The run loop's state: one Session runs (or resumes) one calibration. run.cpp holds the run
// (directory and journal, rig and camera, passes, retries, stop, statistics); measure.cpp the
// measuring of one position (move and trigger, ROI, frame, spot, exposure, record). Internal to
// host/acquisition: the module's interface is run.h.
#pragma once

#include <Eigen/Core>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core/types.hpp>

#include "acquisition/event_log.h"
#include "acquisition/frame_matcher.h"
#include "acquisition/journal.h"
#include "acquisition/plan.h"
#include "acquisition/run.h"
#include "acquisition/spot_search.h"
#include "acquisition/stop_request.h"
#include "camera/camera.h"
#include "chessboard/detect.h"
#include "rig/rig_client.h"
#include "vision/spot.h"

namespace goniocal::acquisition {

constexpr std::chrono::seconds kMoveTimeout{120};  // a move across the whole range with settling
constexpr std::chrono::seconds kHomeTimeout{600};
constexpr std::chrono::seconds kBoardFrameTimeout{15};  // a whole-sensor frame of a board view
constexpr std::chrono::milliseconds kPrimeTimeout{300};  // the throw-away frame after a stream start
constexpr std::chrono::milliseconds kPrimeTriggerTimeout{5000};  // ... and its trigger

inline uint64_t now_ns() { return static_cast<uint64_t>(camera::host_time_ns()); }

// One session of a run: from checking the directory to the solve, or to the stop that says
// how to continue.
class Session {
 public:
  Session(const Plan& plan, const RunOptions& options)
      : plan_(plan), options_(options), predictor_(plan), exposure_us_(plan.exposure_us) {
    if (!options.log_json.empty()) events_ = std::make_unique<EventLog>(options.log_json);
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
  RunSummary measure_all();
  void write_stats(const std::string& started, const std::string& ended, const std::string& reason) const;
  void log(const std::string& line) const {
    if (options_.log) options_.log(line);
    else std::fprintf(stderr, "%s\n", line.c_str());
  }
  // The one place the run's events leave (--log-json): start, pass, position, retry, fault, end.
  void event(const std::string& name, const nlohmann::json& fields) const {
    if (!events_) return;
    if (const std::string trouble = events_->emit(name, fields); !trouble.empty()) log(trouble);
  }
  // A new run refuses a directory that holds a journal; a resumed one reads it (creating nothing).
  void check_directory();
  void create_directory();  // a new run's directory, plan.json and journal
  void open_journal();
  void connect_rig();
  void connect_camera();
  void write_identity() const;  // rig.json and camera.json, once the directory exists
  void home_if_needed();
  void start_pass(int pass);
  Observation measure(const PlannedPosition& position);
  Observation measure_board_view(const PlannedPosition& position);
  // The rig's part of a shot: the trigger that the move to `position` ends with, or one fired
  // where the table stands. A fault that needs a person stops the run; a settle timeout or a
  // rig that does not answer in time is a Retry.
  rig::Triggered move_to(const PlannedPosition& position);
  rig::Triggered fire_trigger(const PlannedPosition& position);
  template <typename RigStep>
  rig::Triggered rig_step(const PlannedPosition& position, RigStep&& step);
  // What every position records: where it was, the latched angles averaged over the triggers,
  // the first frame's identity.
  Observation record(const PlannedPosition& position, const std::vector<rig::Triggered>& triggers,
                     const camera::Frame& first_frame) const;
  // The camera-side ROI of `size` (default RunOptions::roi_size) around `centre`, or the full
  // sensor; the stream restarts only when it changes.
  void configure_roi(const std::optional<Eigen::Vector2d>& centre, int size = 0);
  struct Shot {
    rig::Triggered trigger;
    camera::Frame frame;
    vision::SpotResult spot;  // in full-sensor pixels
  };
  // The frame of `trigger` and its spot.
  Shot shoot(const rig::Triggered& trigger);
  camera::Frame await_frame(uint32_t trigger_count, std::chrono::milliseconds timeout = kFrameTimeout) {
    return frames_.await(*camera_, trigger_count, timeout);
  }
  void recover(const PlannedPosition& position, const std::string& cause, const std::string& what, int attempt);
  void prime_stream();
  void keep_frame(const PlannedPosition& position, const camera::Frame& frame);
  [[noreturn]] void stop_for_person(const std::string& what);

  const Plan& plan_;
  const RunOptions& options_;
  std::unique_ptr<EventLog> events_;  // --log-json, or none
  SpotPredictor predictor_;
  StopRequest stop_;  // before rig_ and camera_: handlers live while their threads do
  std::unique_ptr<rig::RigClient> rig_;
  nlohmann::json rig_json_, camera_json_;  // rig.json, camera.json
  std::unique_ptr<camera::Camera> camera_;
  cv::Rect roi_;
  bool full_frame_next_ = false;
  int search_tile_ = 512;
  double exposure_us_;
  FrameMatcher frames_;
  std::unique_ptr<JournalWriter> journal_;
  std::map<int, std::pair<double, double>> zero_spot_;  // pass -> first zero spot
  std::optional<Observation> last_measured_;             // from the journal, on resume
  std::optional<chessboard::BoardSpec> board_;           // a board plan's board
  RunSummary summary_;
  uint64_t last_triggered_ns_ = 0;  // when rig_step last handed over a TRIGGERED event
};

}  // namespace goniocal::acquisition
