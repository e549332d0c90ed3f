// Linux capture devices (UVC webcams, frame grabbers) through V4L2 with mmap streaming.
// They have no hardware trigger input: frames are matched to table positions by sequence number
// and timestamp, and info().note says so.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <vector>

#include "camera/camera.h"

namespace goniocal::camera {

std::vector<CameraInfo> list_v4l2_cameras();  // every /dev/video* that opens as a capture device

// Throws Error(device) naming the path when it does not exist or is not a capture device.
std::unique_ptr<Camera> open_v4l2_camera(const std::filesystem::path& device);

// The conversion of one dequeued buffer (GREY, Y10, Y12, Y16, YUYV), separated from the device
// so that recorded buffers can test it. Throws Error(bad_input) for other fourccs or short buffers.
Frame decode_v4l2_buffer(std::uint32_t fourcc, int width, int height, std::uint32_t bytes_per_line,
                         std::span<const std::uint8_t> data);

// Ownership of the mmap ring: each buffer is either queued to the driver or held by the host.
// The device code asks the ring before every QBUF/DQBUF so a buffer is never queued twice or
// read while the driver owns it.
class V4l2BufferRing {
 public:
  explicit V4l2BufferRing(std::size_t count) : queued_(count, false) {}
  std::size_t size() const { return queued_.size(); }
  // Throws Error(internal) on a double queue or a dequeue of a buffer the driver does not hold.
  void mark_queued(std::size_t index);
  void mark_dequeued(std::size_t index);
  std::size_t queued_count() const;

 private:
  std::vector<bool> queued_;
};

}  // namespace goniocal::camera
