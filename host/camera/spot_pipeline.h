// The real-time path from camera to spot positions: one grab thread that only moves frames
// (never waits on maths: when the workers fall behind, frames are dropped and counted), worker
// threads that centroid, and results handed out in frame order. The first frame is searched
// whole; later ones in an ROI around the last position, moved by the expected table motion.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <exception>
#include <map>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "camera/camera.h"
#include "vision/spot.h"

namespace goniocal::camera {

struct SpotMeasurement {
  std::uint64_t frame_id = 0;
  std::uint64_t camera_timestamp_ns = 0;
  std::int64_t host_timestamp_ns = 0;
  vision::SpotResult spot;
};

struct PipelineOptions {
  int workers = 1;
  std::size_t queue_capacity = 8;  // frames waiting for a worker; beyond it frames are dropped
  vision::SpotOptions spot;        // full_scale 0 = each frame's own full scale
  bool track_roi = true;
  // Frames of another size or bit depth than this (default: the first frame's) are not measured:
  // their result carries spot_bad_frame, so the sequence of results stays complete.
  std::optional<cv::Size> expected_size;
  std::chrono::milliseconds grab_timeout{100};
};

struct PipelineStats {
  std::uint64_t grabbed = 0;   // frames the grab thread received
  std::uint64_t dropped = 0;   // frames dropped because every worker was busy
  std::uint64_t measured = 0;  // spot results produced
  std::uint64_t bad_frames = 0;  // frames of the wrong size or depth (flagged, not measured)
  StreamStats camera;
};

class SpotPipeline {
 public:
  // The camera must be configured and started; the pipeline does not own it.
  SpotPipeline(Camera& camera, PipelineOptions options);
  ~SpotPipeline();
  SpotPipeline(const SpotPipeline&) = delete;
  SpotPipeline& operator=(const SpotPipeline&) = delete;

  // The next result in frame order, or nullopt after `timeout`. Rethrows the grab thread's
  // error (e.g. Error(device) for a camera that vanished) once the results before it are out.
  std::optional<SpotMeasurement> next(std::chrono::milliseconds timeout);

  // The table is about to move the spot by (du, dv) pixels: shift the ROI prediction.
  void expect_motion(double du, double dv);
  void stop();
  PipelineStats stats() const;

 private:
  struct Job {
    std::uint64_t sequence;
    Frame frame;
  };
  void grab_loop();
  void work_loop();

  Camera& camera_;
  PipelineOptions options_;
  mutable std::mutex mutex_;
  std::condition_variable job_ready_, result_ready_;
  std::deque<Job> jobs_;
  std::map<std::uint64_t, SpotMeasurement> results_;  // by sequence, waiting for their turn
  std::uint64_t next_sequence_ = 0, next_out_ = 0;
  vision::SpotTracker tracker_;  // guarded by mutex_
  std::optional<std::pair<cv::Size, int>> stream_shape_;  // size and depth every frame must have
  std::exception_ptr grab_error_;
  bool stopping_ = false, grab_done_ = false;
  PipelineStats stats_;
  std::thread grabber_;
  std::vector<std::thread> workers_;
};

}  // namespace goniocal::camera
