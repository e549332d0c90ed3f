#include "camera/replay_camera.h"

#include <algorithm>
#include <mutex>
#include <thread>

#include "io/error.h"
#include "vision/image_file.h"

namespace goniocal::camera {
namespace {

bool is_image(const std::filesystem::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return ext == ".png" || ext == ".tif" || ext == ".tiff" || ext == ".pgm";
}

class ReplayCamera final : public Camera {
 public:
  ReplayCamera(std::filesystem::path source, std::vector<std::filesystem::path> files)
      : source_(std::move(source)), files_(std::move(files)) {}

  CameraInfo info() const override {
    CameraInfo info;
    info.backend = "replay";
    info.id = source_.string();
    info.model = std::to_string(files_.size()) + " recorded frames";
    info.note = "replay of recorded frames: no trigger input, frame ids are file positions";
    return info;
  }

  void configure(const CameraConfig& config) override {
    if (config.trigger.mode == TriggerMode::hardware)
      throw Error(ErrorKind::bad_input, "replay camera " + source_.string() + " has no hardware trigger");
    if (config.pixel_format || config.exposure_us || config.gain_db)
      throw Error(ErrorKind::bad_input, "replay camera " + source_.string() +
                                            ": recorded frames cannot change pixel format, exposure or gain");
    roi_ = config.roi;
    trigger_ = config.trigger.mode;
  }

  void start() override { running_ = true; }
  void stop() override { running_ = false; }

  std::optional<Frame> next_frame(std::chrono::milliseconds timeout) override {
    if (!running_) throw Error(ErrorKind::internal, "replay camera: next_frame() before start()");
    std::size_t index = 0;
    {
      std::lock_guard lock(mutex_);
      const bool released = trigger_ == TriggerMode::free_run ? next_ < files_.size() : pending_triggers_ > 0;
      if (!released || next_ >= files_.size()) {
        if (timeout.count() > 0) ++stats_.timeouts;  // a poll of an empty stream is no timeout
        std::this_thread::sleep_for(std::min(timeout, std::chrono::milliseconds(5)));
        return std::nullopt;
      }
      if (trigger_ != TriggerMode::free_run) --pending_triggers_;
      index = next_++;
    }
    Frame frame;
    frame.image = vision::read_mono_image(files_[index]);
    if (roi_) {
      if ((*roi_ & cv::Rect(0, 0, frame.image.cols, frame.image.rows)) != *roi_)
        throw Error(ErrorKind::bad_input, files_[index].string() + ": ROI lies outside the recorded frame");
      frame.image = frame.image(*roi_).clone();
    }
    frame.bits = frame.image.depth() == CV_8U ? 8 : 16;
    frame.frame_id = index;
    frame.host_timestamp_ns = host_time_ns();
    std::lock_guard lock(mutex_);
    ++stats_.frames;
    return frame;
  }

  void software_trigger() override {
    std::lock_guard lock(mutex_);
    ++pending_triggers_;
  }

  void set_exposure(double) override {
    throw Error(ErrorKind::bad_input, "replay camera " + source_.string() + ": recorded frames cannot change exposure");
  }

  StreamStats stats() const override {
    std::lock_guard lock(mutex_);
    return stats_;
  }

 private:
  std::filesystem::path source_;
  std::vector<std::filesystem::path> files_;
  std::optional<cv::Rect> roi_;
  TriggerMode trigger_ = TriggerMode::free_run;
  bool running_ = false;
  std::size_t next_ = 0;
  int pending_triggers_ = 0;
  mutable std::mutex mutex_;
  StreamStats stats_;
};

}  // namespace

std::unique_ptr<Camera> open_replay_camera(const std::filesystem::path& path) {
  std::error_code ec;
  std::vector<std::filesystem::path> files;
  if (std::filesystem::is_directory(path, ec)) {
    for (const auto& entry : std::filesystem::directory_iterator(path, ec))
      if (entry.is_regular_file() && is_image(entry.path())) files.push_back(entry.path());
    std::sort(files.begin(), files.end());
  } else if (std::filesystem::is_regular_file(path, ec)) {
    files.push_back(path);
  } else {
    throw Error(ErrorKind::device, "replay camera: " + path.string() + " does not exist");
  }
  if (files.empty()) throw Error(ErrorKind::device, "replay camera: " + path.string() + " holds no PNG, TIFF or PGM image");
  return std::make_unique<ReplayCamera>(path, std::move(files));
}

}  // namespace goniocal::camera
