#include "camera/v4l2_camera.h"

#include <fcntl.h>
#include <linux/videodev2.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cerrno>
#include <cstring>
#include <ctime>

#include "camera/frame_id.h"
#include "io/error.h"

namespace goniocal::camera {
namespace {

constexpr const char* no_trigger_note =
    "V4L2 devices have no hardware trigger input: frames are matched to positions by sequence and timestamp";

int xioctl(int fd, unsigned long request, void* arg) {
  int r;
  do r = ioctl(fd, request, arg);
  while (r == -1 && errno == EINTR);
  return r;
}

std::string errno_text() { return std::strerror(errno); }

// V4L2 timestamps are CLOCK_MONOTONIC; frames carry CLOCK_REALTIME like every other backend.
std::int64_t monotonic_to_realtime_ns(const timeval& t) {
  timespec mono{}, real{};
  clock_gettime(CLOCK_MONOTONIC, &mono);
  clock_gettime(CLOCK_REALTIME, &real);
  const std::int64_t offset = (real.tv_sec - mono.tv_sec) * 1000000000LL + (real.tv_nsec - mono.tv_nsec);
  return std::int64_t(t.tv_sec) * 1000000000LL + std::int64_t(t.tv_usec) * 1000 + offset;
}

class V4l2Camera final : public Camera {
 public:
  V4l2Camera(std::filesystem::path path, int fd, CameraInfo info) : path_(std::move(path)), fd_(fd), info_(std::move(info)) {}
  ~V4l2Camera() override {
    try {
      stop();
    } catch (...) {  // a device unplugged mid-stream: unmap and close anyway
    }
    close(fd_);
  }

  CameraInfo info() const override { return info_; }

  void configure(const CameraConfig& config) override {
    if (config.trigger.mode != TriggerMode::free_run)
      throw Error(ErrorKind::bad_input, path_.string() + ": " + no_trigger_note);
    v4l2_format format{};
    format.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    if (xioctl(fd_, VIDIOC_G_FMT, &format) < 0) throw device_error("VIDIOC_G_FMT");
    if (config.pixel_format) {
      const std::uint32_t code = fourcc_of(*config.pixel_format);
      if (!code) throw Error(ErrorKind::bad_input, path_.string() + ": V4L2 has no " + to_string(*config.pixel_format));
      format.fmt.pix.pixelformat = code;
    }
    if (config.roi) {  // V4L2 capture sizes are whole-frame modes; an ROI picks the mode's size
      format.fmt.pix.width = std::uint32_t(config.roi->width);
      format.fmt.pix.height = std::uint32_t(config.roi->height);
    }
    if (xioctl(fd_, VIDIOC_S_FMT, &format) < 0) throw device_error("VIDIOC_S_FMT");
    if (config.exposure_us) set_exposure(*config.exposure_us);
    if (config.gain_db) set_control(V4L2_CID_GAIN, int(std::lround(*config.gain_db)), "gain");
    buffer_count_ = std::clamp(config.buffer_count, 2, 32);
  }

  void start() override {
    if (!buffers_.empty()) return;
    v4l2_format format{};
    format.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    if (xioctl(fd_, VIDIOC_G_FMT, &format) < 0) throw device_error("VIDIOC_G_FMT");
    format_ = format.fmt.pix;
    v4l2_requestbuffers request{};
    request.count = std::uint32_t(buffer_count_);
    request.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    request.memory = V4L2_MEMORY_MMAP;
    if (xioctl(fd_, VIDIOC_REQBUFS, &request) < 0) throw device_error("VIDIOC_REQBUFS");
    ring_ = V4l2BufferRing(request.count);
    for (std::uint32_t i = 0; i < request.count; ++i) {
      v4l2_buffer buffer{};
      buffer.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
      buffer.memory = V4L2_MEMORY_MMAP;
      buffer.index = i;
      if (xioctl(fd_, VIDIOC_QUERYBUF, &buffer) < 0) throw device_error("VIDIOC_QUERYBUF");
      void* p = mmap(nullptr, buffer.length, PROT_READ | PROT_WRITE, MAP_SHARED, fd_, buffer.m.offset);
      if (p == MAP_FAILED) throw device_error("mmap");
      buffers_.push_back({static_cast<std::uint8_t*>(p), buffer.length});
      queue(i);
    }
    int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    if (xioctl(fd_, VIDIOC_STREAMON, &type) < 0) throw device_error("VIDIOC_STREAMON");
  }

  void stop() override {
    if (buffers_.empty()) return;
    int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    xioctl(fd_, VIDIOC_STREAMOFF, &type);
    for (const auto& b : buffers_) munmap(b.data, b.length);
    buffers_.clear();
    v4l2_requestbuffers release{};
    release.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    release.memory = V4L2_MEMORY_MMAP;
    xioctl(fd_, VIDIOC_REQBUFS, &release);
  }

  std::optional<Frame> next_frame(std::chrono::milliseconds timeout) override {
    pollfd p{fd_, POLLIN, 0};
    const int ready = poll(&p, 1, int(timeout.count()));
    if (ready < 0 || (p.revents & (POLLERR | POLLHUP | POLLNVAL)))
      throw Error(ErrorKind::device, path_.string() + " vanished mid-stream (poll: " + errno_text() + ")");
    if (ready == 0) {
      ++stats_.timeouts;
      return std::nullopt;
    }
    v4l2_buffer buffer{};
    buffer.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    buffer.memory = V4L2_MEMORY_MMAP;
    if (xioctl(fd_, VIDIOC_DQBUF, &buffer) < 0) {
      if (errno == EAGAIN) return std::nullopt;
      throw Error(ErrorKind::device, path_.string() + " vanished mid-stream (VIDIOC_DQBUF: " + errno_text() + ")");
    }
    ring_.mark_dequeued(buffer.index);
    std::optional<Frame> frame;
    if (buffer.flags & V4L2_BUF_FLAG_ERROR) {
      ++stats_.failed_frames;
    } else {
      try {
        frame = decode_v4l2_buffer(format_.pixelformat, int(format_.width), int(format_.height), format_.bytesperline,
                                   {buffers_[buffer.index].data, buffer.bytesused});
        frame->frame_id = ids_.unwrap(buffer.sequence);
        frame->host_timestamp_ns = monotonic_to_realtime_ns(buffer.timestamp);
        ++stats_.frames;
      } catch (const Error&) {
        ++stats_.failed_frames;
        frame.reset();
      }
    }
    queue(buffer.index);
    stats_.lost_frame_ids = ids_.lost();
    return frame;
  }

  void software_trigger() override { throw Error(ErrorKind::device, path_.string() + ": " + no_trigger_note); }
  StreamStats stats() const override { return stats_; }

  void set_exposure(double exposure_us) override {
    set_control(V4L2_CID_EXPOSURE_AUTO, V4L2_EXPOSURE_MANUAL, "manual exposure");
    set_control(V4L2_CID_EXPOSURE_ABSOLUTE, int(std::lround(exposure_us / 100.0)), "exposure (100 us units)");
  }

 private:
  struct Mapped {
    std::uint8_t* data;
    std::size_t length;
  };

  Error device_error(const char* what) const {
    return Error(ErrorKind::device, path_.string() + ": " + what + ": " + errno_text());
  }

  void set_control(std::uint32_t id, int value, const char* what) {
    v4l2_control control{id, value};
    if (xioctl(fd_, VIDIOC_S_CTRL, &control) < 0)
      throw Error(ErrorKind::bad_input, path_.string() + ": cannot set " + what + ": " + errno_text());
  }

  void queue(std::uint32_t index) {
    v4l2_buffer buffer{};
    buffer.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    buffer.memory = V4L2_MEMORY_MMAP;
    buffer.index = index;
    ring_.mark_queued(index);
    if (xioctl(fd_, VIDIOC_QBUF, &buffer) < 0) throw device_error("VIDIOC_QBUF");
  }

  std::filesystem::path path_;
  int fd_;
  CameraInfo info_;
  int buffer_count_ = 8;
  v4l2_pix_format format_{};
  std::vector<Mapped> buffers_;
  V4l2BufferRing ring_{0};
  StreamStats stats_;
  FrameIdUnwrapper ids_{32, false};
};

// Opens `path` and checks it is a streaming capture device; returns -1 with `why` otherwise.
int open_capture_device(const std::filesystem::path& path, CameraInfo& info, std::string& why) {
  const int fd = open(path.c_str(), O_RDWR | O_NONBLOCK);
  if (fd < 0) {
    why = errno_text();
    return -1;
  }
  v4l2_capability cap{};
  if (xioctl(fd, VIDIOC_QUERYCAP, &cap) < 0 || !(cap.device_caps & V4L2_CAP_VIDEO_CAPTURE) ||
      !(cap.device_caps & V4L2_CAP_STREAMING)) {
    why = "not a V4L2 streaming capture device";
    close(fd);
    return -1;
  }
  info.backend = "v4l2";
  info.id = path.string();
  info.model = reinterpret_cast<const char*>(cap.card);
  info.vendor = reinterpret_cast<const char*>(cap.driver);
  info.address = reinterpret_cast<const char*>(cap.bus_info);
  info.protocol = "V4L2";
  info.hardware_trigger = false;
  info.note = no_trigger_note;
  return fd;
}

}  // namespace

void V4l2BufferRing::mark_queued(std::size_t index) {
  if (index >= queued_.size()) throw Error(ErrorKind::internal, "V4L2 buffer index " + std::to_string(index) + " out of the ring");
  if (queued_[index]) throw Error(ErrorKind::internal, "V4L2 buffer " + std::to_string(index) + " queued twice");
  queued_[index] = true;
}

void V4l2BufferRing::mark_dequeued(std::size_t index) {
  if (index >= queued_.size()) throw Error(ErrorKind::internal, "V4L2 buffer index " + std::to_string(index) + " out of the ring");
  if (!queued_[index]) throw Error(ErrorKind::internal, "V4L2 buffer " + std::to_string(index) + " dequeued but not queued");
  queued_[index] = false;
}

std::size_t V4l2BufferRing::queued_count() const { return std::size_t(std::count(queued_.begin(), queued_.end(), true)); }

Frame decode_v4l2_buffer(std::uint32_t fourcc, int width, int height, std::uint32_t bytes_per_line,
                         std::span<const std::uint8_t> data) {
  const auto format = pixel_format_from_fourcc(fourcc);
  if (!format) {
    char name[5] = {char(fourcc & 0xff), char(fourcc >> 8 & 0xff), char(fourcc >> 16 & 0xff), char(fourcc >> 24 & 0xff), 0};
    throw Error(ErrorKind::bad_input, std::string("V4L2 pixel format '") + name + "' is not monochrome (GREY, Y10, Y12, Y16, YUYV)");
  }
  Frame frame;
  frame.image = unpack_pixels(*format, data, width, height, bytes_per_line);
  frame.bits = significant_bits(*format);
  return frame;
}

std::vector<CameraInfo> list_v4l2_cameras() {
  std::vector<CameraInfo> cameras;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator("/dev", ec)) {
    if (entry.path().filename().string().rfind("video", 0) != 0) continue;
    CameraInfo info;
    std::string why;
    const int fd = open_capture_device(entry.path(), info, why);
    if (fd < 0) continue;
    close(fd);
    cameras.push_back(info);
  }
  std::sort(cameras.begin(), cameras.end(), [](const CameraInfo& a, const CameraInfo& b) { return a.id < b.id; });
  return cameras;
}

std::unique_ptr<Camera> open_v4l2_camera(const std::filesystem::path& device) {
  std::error_code ec;
  if (!std::filesystem::exists(device, ec))
    throw Error(ErrorKind::device, "V4L2 device " + device.string() + " does not exist" +
                                       (list_v4l2_cameras().empty() ? " (this machine has no V4L2 capture device)" : ""));
  CameraInfo info;
  std::string why;
  const int fd = open_capture_device(device, info, why);
  if (fd < 0) throw Error(ErrorKind::device, "V4L2 device " + device.string() + ": " + why);
  return std::make_unique<V4l2Camera>(device, fd, info);
}

}  // namespace goniocal::camera
