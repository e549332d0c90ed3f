// GigE Vision and USB3 Vision cameras through Aravis 0.8 (GenICam features by name).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "camera/camera.h"

namespace goniocal::camera {

std::vector<CameraInfo> list_aravis_cameras();

// NAME matches a discovered device's id, serial number, address or physical (MAC) id.
// Throws Error(device) listing what was found when nothing matches or the device will not open.
std::unique_ptr<Camera> open_aravis_camera(const std::string& name);

}  // namespace goniocal::camera
