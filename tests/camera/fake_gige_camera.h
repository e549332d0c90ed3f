// Aravis's own fake GigE Vision camera, run in this process on loopback, for tests and benchmarks
// of the Aravis backend through the real library and the real GVCP/GVSP over UDP.
// Only one camera can own 127.0.0.1:3956: a second one would bind the broadcast port only and
// answer discovery while the first one serves its control traffic. The constructor therefore
// waits until it is the only fake camera on loopback (other test processes finish), and CTest
// serialises the tests that use it with RESOURCE_LOCK aravis_gige_loopback.
#pragma once

#include <arv.h>

#include <chrono>
#include <functional>
#include <stdexcept>
#include <string>
#include <thread>
#include <unistd.h>

#include "camera/aravis_camera.h"

namespace goniocal::testing {

class FakeGigECamera {
 public:
  // Draws one frame into `data` (width x height Mono8 or Mono16 little-endian).
  using Painter = std::function<void(std::uint8_t* data, std::size_t size, int width, int height, ArvPixelFormat)>;

  explicit FakeGigECamera(const std::string& serial_prefix, double gvsp_lost_ratio = 0.0)
      : serial_(serial_prefix + std::to_string(getpid() % 100000)) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(90);
    for (;;) {
      camera_ = arv_gv_fake_camera_new_full("127.0.0.1", serial_.c_str(), nullptr);
      if (camera_ && arv_gv_fake_camera_is_running(camera_) && alone_on_loopback()) break;
      g_clear_object(&camera_);
      if (std::chrono::steady_clock::now() > deadline)
        throw std::runtime_error("another fake GigE camera kept 127.0.0.1:3956 for 90 s");
      std::this_thread::sleep_for(std::chrono::milliseconds(500));
    }
    if (gvsp_lost_ratio > 0.0) g_object_set(camera_, "gvsp-lost-ratio", gvsp_lost_ratio, nullptr);
    // The default 25 Hz trigger limit adds ~40 ms per software trigger.
    arv_fake_camera_set_trigger_frequency(fake(), 1000.0);
  }
  ~FakeGigECamera() { vanish(); }
  FakeGigECamera(const FakeGigECamera&) = delete;
  FakeGigECamera& operator=(const FakeGigECamera&) = delete;

  const std::string& serial() const { return serial_; }
  std::string device_id() const { return "Aravis-Fake-" + serial_; }
  ArvFakeCamera* fake() { return arv_gv_fake_camera_get_fake_camera(camera_); }

  void paint_with(Painter painter) {
    painter_ = std::move(painter);
    arv_fake_camera_set_fill_pattern(fake(), &FakeGigECamera::fill, this);
  }

  // The camera disappears as if unplugged: its sockets close and it never answers again.
  void vanish() { g_clear_object(&camera_); }

 private:
  bool alone_on_loopback() {
    for (const auto& c : camera::list_aravis_cameras())
      if (c.address == "127.0.0.1" && c.serial != serial_) return false;
    return true;
  }

  static void fill(ArvBuffer* buffer, void* self, guint32, guint32, ArvPixelFormat format) {
    // The buffer reports no size while it is being filled; the fake camera has checked that it
    // holds the payload, width x height pixels of the current format.
    auto* data = static_cast<std::uint8_t*>(const_cast<void*>(arv_buffer_get_data(buffer, nullptr)));
    const int width = arv_buffer_get_image_width(buffer), height = arv_buffer_get_image_height(buffer);
    const std::size_t size = std::size_t(width) * std::size_t(height) * (format == ARV_PIXEL_FORMAT_MONO_16 ? 2 : 1);
    static_cast<FakeGigECamera*>(self)->painter_(data, size, width, height, format);
  }

  std::string serial_;
  ArvGvFakeCamera* camera_ = nullptr;
  Painter painter_;
};

}  // namespace goniocal::testing
