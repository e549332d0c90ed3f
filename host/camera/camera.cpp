#include "camera/camera.h"

#include <ctime>

#include "camera/aravis_camera.h"
#include "camera/replay_camera.h"
#include "camera/v4l2_camera.h"

namespace goniocal::camera {

std::vector<CameraInfo> list_cameras() {
  std::vector<CameraInfo> cameras = list_aravis_cameras();
  for (auto& c : list_v4l2_cameras()) cameras.push_back(std::move(c));
  return cameras;
}

std::unique_ptr<Camera> open_camera(const std::string& spec) {
  const auto colon = spec.find(':');
  const std::string backend = colon == std::string::npos ? "" : spec.substr(0, colon);
  const std::string rest = colon == std::string::npos ? spec : spec.substr(colon + 1);
  if (backend == "v4l2") return open_v4l2_camera(rest);
  if (backend == "replay") return open_replay_camera(rest);
  if (backend == "aravis") return open_aravis_camera(rest);
  return open_aravis_camera(spec);  // Aravis ids themselves may hold a colon (MAC addresses)
}

std::int64_t host_time_ns() {
  timespec t{};
  clock_gettime(CLOCK_REALTIME, &t);
  return std::int64_t(t.tv_sec) * 1000000000LL + t.tv_nsec;
}

}  // namespace goniocal::camera
