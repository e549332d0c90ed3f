// One interface over every camera the rig can use: GigE Vision / USB3 Vision through Aravis,
// V4L2 capture devices, and the replay of recorded frames. The acquisition opens a camera,
// configures it, starts it and pulls frames; every frame carries an unwrapped frame id and both
// the camera's and the host's timestamps, and the stream's statistics are kept for the run report.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "camera/pixel_format.h"

namespace goniocal::camera {

enum class TriggerMode {
  free_run,  // the camera runs at its own rate
  software,  // one frame per software_trigger()
  hardware,  // one frame per edge on an input line (the rig controller's trigger output)
};
enum class TriggerActivation { rising_edge, falling_edge };

struct TriggerConfig {
  TriggerMode mode = TriggerMode::free_run;
  int line = 0;  // hardware trigger input: TriggerSource=Line<line>
  TriggerActivation activation = TriggerActivation::rising_edge;
};

// What to set; unset fields keep the camera's current value.
struct CameraConfig {
  std::optional<PixelFormat> pixel_format;
  std::optional<double> exposure_us;
  std::optional<double> gain_db;
  std::optional<cv::Rect> roi;  // sensor region, pixels
  TriggerConfig trigger;
  int buffer_count = 16;        // stream buffers queued to the driver
};

struct Frame {
  cv::Mat image;                     // CV_8U or CV_16U, owned by the frame
  int bits = 8;                      // significant bits: full scale is 2^bits - 1
  std::uint64_t frame_id = 0;        // monotonic: the camera's wrapping id, unwrapped
  std::uint64_t camera_timestamp_ns = 0;  // the camera's clock (0 if it has none)
  std::int64_t host_timestamp_ns = 0;     // CLOCK_REALTIME when the host received the frame
  int full_scale() const { return (1 << bits) - 1; }
};

// Counted over the stream's life; reported with every run. Packet loss and timeouts are counted
// here and retried, not thrown.
struct StreamStats {
  std::uint64_t frames = 0;           // frames delivered to the caller
  std::uint64_t failed_frames = 0;    // incomplete frames dropped (missing packets, size mismatch)
  std::uint64_t timeouts = 0;         // next_frame() calls that saw no frame in time
  std::uint64_t underruns = 0;        // frames the driver had no free buffer for
  std::uint64_t missing_packets = 0;  // GigE Vision: packets never received
  std::uint64_t resent_packets = 0;   // GigE Vision: packets requested again and received
  std::uint64_t lost_frame_ids = 0;   // gaps in the frame id sequence
};

struct CameraInfo {
  std::string backend;   // "aravis", "v4l2", "replay"
  std::string id;        // what open_camera() accepts after "<backend>:"
  std::string vendor, model, serial, address, protocol;
  bool hardware_trigger = false;  // false: frames are matched to positions by sequence and time
  std::string note;               // e.g. why there is no hardware trigger
};

class Camera {
 public:
  virtual ~Camera() = default;
  virtual CameraInfo info() const = 0;
  // Throws Error(bad_input) for a setting the camera cannot take, naming the feature.
  virtual void configure(const CameraConfig& config) = 0;
  virtual void start() = 0;
  virtual void stop() = 0;
  // The next complete frame, or nullopt when none arrived within `timeout` (0 = poll: only a
  // frame already waiting). Throws Error(device) when the camera has vanished (no answer on its
  // control channel).
  virtual std::optional<Frame> next_frame(std::chrono::milliseconds timeout) = 0;
  // Releases one frame in TriggerMode::software. Throws Error(device) when unsupported.
  virtual void software_trigger() = 0;
  // Changes the exposure, also while streaming (exposure control). Throws Error(bad_input).
  virtual void set_exposure(double exposure_us) = 0;
  // Moves the configured region of interest to `origin` while streaming, keeping its size (and
  // so the payload): no stream restart. False when this camera cannot; then stop, configure and
  // start again.
  virtual bool move_roi(cv::Point origin) {
    (void)origin;
    return false;
  }
  virtual StreamStats stats() const = 0;
};

// Every camera the backends can see now (Aravis discovery, /dev/video*).
std::vector<CameraInfo> list_cameras();

// Opens "aravis:NAME" (NAME = device id, serial number, IP address or MAC), "v4l2:/dev/videoN",
// or "replay:PATH" (a directory of images in name order, or one image). A spec without a
// backend prefix is an Aravis NAME. Throws Error(device) naming the spec when nothing matches.
std::unique_ptr<Camera> open_camera(const std::string& spec);

std::int64_t host_time_ns();  // CLOCK_REALTIME, the host timestamp of frames

}  // namespace goniocal::camera
