#include "camera/spot_pipeline.h"

#include <algorithm>
#include <limits>

namespace goniocal::camera {

SpotPipeline::SpotPipeline(Camera& camera, PipelineOptions options)
    : camera_(camera), options_(std::move(options)), tracker_(options_.spot) {
  grabber_ = std::thread([this] { grab_loop(); });
  for (int i = 0; i < std::max(1, options_.workers); ++i) workers_.emplace_back([this] { work_loop(); });
}

SpotPipeline::~SpotPipeline() { stop(); }

void SpotPipeline::stop() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  job_ready_.notify_all();
  result_ready_.notify_all();
  if (grabber_.joinable()) grabber_.join();
  for (auto& w : workers_)
    if (w.joinable()) w.join();
}

void SpotPipeline::grab_loop() {
  for (;;) {
    {
      std::lock_guard lock(mutex_);
      if (stopping_) break;
    }
    std::optional<Frame> frame;
    try {
      frame = camera_.next_frame(options_.grab_timeout);
    } catch (...) {
      std::lock_guard lock(mutex_);
      grab_error_ = std::current_exception();
      break;
    }
    if (!frame) continue;
    std::lock_guard lock(mutex_);
    ++stats_.grabbed;
    if (jobs_.size() >= options_.queue_capacity) {
      ++stats_.dropped;  // the workers are behind: dropping keeps the camera's buffers flowing
      continue;
    }
    jobs_.push_back({next_sequence_++, std::move(*frame)});
    job_ready_.notify_one();
  }
  std::lock_guard lock(mutex_);
  grab_done_ = true;
  job_ready_.notify_all();
  result_ready_.notify_all();
}

void SpotPipeline::work_loop() {
  for (;;) {
    Job job;
    vision::SpotOptions spot;
    bool bad_frame = false;
    {
      std::unique_lock lock(mutex_);
      job_ready_.wait(lock, [this] { return stopping_ || !jobs_.empty() || grab_done_; });
      if (jobs_.empty()) return;
      job = std::move(jobs_.front());
      jobs_.pop_front();
      spot = options_.track_roi ? tracker_.next_options() : options_.spot;
      const std::pair<cv::Size, int> shape{job.frame.image.size(), job.frame.image.depth()};
      if (!stream_shape_) stream_shape_ = std::pair{options_.expected_size.value_or(shape.first), shape.second};
      bad_frame = shape != *stream_shape_;
    }
    if (!spot.full_scale) spot.full_scale = job.frame.full_scale();
    SpotMeasurement m;
    m.frame_id = job.frame.frame_id;
    m.camera_timestamp_ns = job.frame.camera_timestamp_ns;
    m.host_timestamp_ns = job.frame.host_timestamp_ns;
    if (bad_frame) {
      m.spot.u = m.spot.v = std::numeric_limits<double>::quiet_NaN();
      m.spot.flags = vision::spot_bad_frame;
    } else {
      m.spot = vision::find_spot(job.frame.image, spot);
    }
    std::lock_guard lock(mutex_);
    stats_.bad_frames += bad_frame;
    if (!bad_frame) tracker_.update(m.spot);
    results_.emplace(job.sequence, std::move(m));
    ++stats_.measured;
    result_ready_.notify_all();
  }
}

std::optional<SpotMeasurement> SpotPipeline::next(std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  const auto ready = [this] {
    // Every queued frame gets a result, so once the grabber is done and all are out, none follow.
    return stopping_ || (!results_.empty() && results_.begin()->first == next_out_) ||
           (grab_done_ && next_out_ == next_sequence_);
  };
  result_ready_.wait_for(lock, timeout, ready);
  if (!results_.empty() && results_.begin()->first == next_out_) {
    SpotMeasurement m = std::move(results_.begin()->second);
    results_.erase(results_.begin());
    ++next_out_;
    return m;
  }
  if (grab_error_ && next_out_ == next_sequence_) std::rethrow_exception(grab_error_);
  return std::nullopt;
}

void SpotPipeline::expect_motion(double du, double dv) {
  std::lock_guard lock(mutex_);
  tracker_.expect_motion(du, dv);
}

PipelineStats SpotPipeline::stats() const {
  PipelineStats s;
  {
    std::lock_guard lock(mutex_);
    s = stats_;
  }
  s.camera = camera_.stats();
  return s;
}

}  // namespace goniocal::camera
