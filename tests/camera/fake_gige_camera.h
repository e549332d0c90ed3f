// Aravis's own fake GigE Vision camera, run in this process, for tests and benchmarks of the Aravis
// backend through the real library and the real GVCP/GVSP over UDP on this host.
// Only one camera can own ADDRESS:3956: a second one on the same address would bind the
// broadcast port only and answer discovery while the first one serves its control traffic. It
// serves on loopback only (tests never use another interface): CTest runs each test that uses it
// in a network namespace of its own (OWN_NETWORK in cmake/GoniocalTest.cmake), or, without one,
// serialises them; across processes it checks that no other fake camera answers from 127.0.0.1
// and waits for it to go.
#pragma once

#include <arv.h>

#include <chrono>
#include <functional>
#include <stdexcept>
#include <string>
#include <thread>
#include <csignal>
#include <sys/wait.h>
#include <unistd.h>
#include <vector>

#include "camera/aravis_camera.h"

namespace goniocal::testing {

// True when discovery finds no GigE camera other than `serial` answering from `address`.
inline bool no_other_camera_on(const std::string& address, const std::string& serial) {
  for (const auto& c : camera::list_aravis_cameras())
    if (c.address == address && c.serial != serial) return false;
  return true;
}

class FakeGigECamera {
 public:
  // Draws one frame into `data` (width x height Mono8 or Mono16 little-endian) at the camera's
  // current exposure time.
  using Painter = std::function<void(std::uint8_t* data, std::size_t size, int width, int height, ArvPixelFormat,
                                     double exposure_us)>;

  explicit FakeGigECamera(const std::string& serial_prefix, double gvsp_lost_ratio = 0.0)
      : serial_(serial_prefix + std::to_string(getpid() % 100000)) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
    while (!camera_) {
      const std::string address = "127.0.0.1";
      camera_ = arv_gv_fake_camera_new_full(address.c_str(), serial_.c_str(), nullptr);
      if (camera_ && arv_gv_fake_camera_is_running(camera_) && no_other_camera_on(address, serial_)) {
        address_ = address;
        break;
      }
      g_clear_object(&camera_);
      if (std::chrono::steady_clock::now() > deadline)
        throw std::runtime_error("another fake GigE camera held 127.0.0.1:3956 for 120 s");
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
  const std::string& address() const { return address_; }
  std::string device_id() const { return "Aravis-Fake-" + serial_; }
  ArvFakeCamera* fake() { return arv_gv_fake_camera_get_fake_camera(camera_); }

  void paint_with(Painter painter) {
    painter_ = std::move(painter);
    arv_fake_camera_set_fill_pattern(fake(), &FakeGigECamera::fill, this);
  }

  // The camera disappears as if unplugged: its sockets close and it never answers again.
  void vanish() { g_clear_object(&camera_); }

 private:
  static void fill(ArvBuffer* buffer, void* self, guint32 exposure_us, guint32, ArvPixelFormat format) {
    // The buffer reports no size while it is being filled; the fake camera has checked that it
    // holds the payload, width x height pixels of the current format.
    auto* data = static_cast<std::uint8_t*>(const_cast<void*>(arv_buffer_get_data(buffer, nullptr)));
    const int width = arv_buffer_get_image_width(buffer), height = arv_buffer_get_image_height(buffer);
    const std::size_t size = std::size_t(width) * std::size_t(height) * (format == ARV_PIXEL_FORMAT_MONO_16 ? 2 : 1);
    static_cast<FakeGigECamera*>(self)->painter_(data, size, width, height, format, double(exposure_us));
  }

  std::string serial_;
  std::string address_;
  ArvGvFakeCamera* camera_ = nullptr;
  Painter painter_;
};

// The stand-alone `arv-fake-gv-camera-0.8` program as a child process: killing it is a camera
// that vanishes for real. The destructor always kills and reaps it.
class FakeGigECameraProcess {
 public:
  explicit FakeGigECameraProcess(const std::string& serial_prefix)
      : serial_(serial_prefix + std::to_string(getpid() % 100000)) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
    while (std::chrono::steady_clock::now() < deadline) {
      for (const std::string address : {"127.0.0.1"}) {
        if (!no_other_camera_on(address, serial_)) continue;
        pid_ = fork();
        if (pid_ == 0) {
          execlp("arv-fake-gv-camera-0.8", "arv-fake-gv-camera-0.8", "-i", address.c_str(), "-s", serial_.c_str(),
                 static_cast<char*>(nullptr));
          _exit(127);
        }
        for (int i = 0; i < 40 && !listed(address); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(100));
        if (listed(address) && no_other_camera_on(address, serial_)) {
          address_ = address;
          return;
        }
        kill_now();
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(500));
    }
    throw std::runtime_error("arv-fake-gv-camera-0.8: another fake camera held 127.0.0.1:3956 for 120 s");
  }
  ~FakeGigECameraProcess() { kill_now(); }
  FakeGigECameraProcess(const FakeGigECameraProcess&) = delete;
  FakeGigECameraProcess& operator=(const FakeGigECameraProcess&) = delete;

  const std::string& serial() const { return serial_; }
  const std::string& address() const { return address_; }

  void kill_now() {
    if (pid_ <= 0) return;
    ::kill(pid_, SIGKILL);
    waitpid(pid_, nullptr, 0);
    pid_ = -1;
  }

 private:
  bool listed(const std::string& address) const {
    for (const auto& c : camera::list_aravis_cameras())
      if (c.serial == serial_ && c.address == address) return true;
    return false;
  }

  std::string serial_, address_;
  pid_t pid_ = -1;
};

}  // namespace goniocal::testing
