// Replays recorded frames (a directory of images in name order, or one image) through the Camera
// interface, for reprocessing a run offline and for tests of everything downstream of a camera.
#pragma once

#include <filesystem>
#include <memory>

#include "camera/camera.h"

namespace goniocal::camera {

// Throws Error(device) when the path does not exist or holds no image. In free-run every
// next_frame() returns the next file; in software-trigger mode only triggered frames come out.
// After the last file, next_frame() times out (returns nullopt). Unreadable files throw
// Error(bad_input) naming the file.
std::unique_ptr<Camera> open_replay_camera(const std::filesystem::path& path);

}  // namespace goniocal::camera
