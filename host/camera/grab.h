// One frame from a camera, for `goniocal camera grab` and the first frame of the live view.
#pragma once

#include <chrono>
#include <string>

#include "camera/camera.h"

namespace goniocal::camera {

// Opens `spec` (open_camera), applies `config` in free-run (its trigger is ignored), starts the
// stream and returns its first complete frame; the camera is stopped and closed again (the Aravis
// backend restores what it changed). Throws Error(device) naming the spec when no frame arrives
// within `timeout`, and what open_camera/configure throw.
Frame grab_one(const std::string& spec, CameraConfig config, std::chrono::milliseconds timeout);

// The same on a camera already open and configured, not streaming: start, first frame, stop.
Frame grab_one(Camera& camera, const std::string& name, std::chrono::milliseconds timeout);

}  // namespace goniocal::camera
