#include "camera/grab.h"

#include <memory>

#include "io/error.h"

namespace goniocal::camera {

Frame grab_one(Camera& camera, const std::string& name, std::chrono::milliseconds timeout) {
  camera.start();
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  std::optional<Frame> frame;
  try {
    // next_frame() may return early (a replay camera polls in short steps): wait out the whole timeout.
    while (!frame) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) break;
      frame = camera.next_frame(left);
    }
  } catch (...) {
    camera.stop();
    throw;
  }
  camera.stop();
  if (!frame)
    throw Error(ErrorKind::device, name + ": no frame within " + std::to_string(timeout.count()) + " ms (" +
                                       std::to_string(camera.stats().failed_frames) + " incomplete frames dropped)");
  return std::move(*frame);
}

Frame grab_one(const std::string& spec, CameraConfig config, std::chrono::milliseconds timeout) {
  const std::unique_ptr<Camera> camera = open_camera(spec);
  config.trigger = TriggerConfig{};
  config.buffer_count = 4;
  camera->configure(config);
  return grab_one(*camera, spec, timeout);
}

}  // namespace goniocal::camera
