// Frame accounting: which camera frame belongs to which trigger.
//
// Every trigger the firmware fires (known by its trigger_count, seen on the rig's event thread
// whatever else consumes the event) owes one frame until that frame arrives, arrives broken, or
// kFrameTimeout has passed. No trigger is fired while a frame is owed (settle() before each), so
// the frame that follows a trigger is that trigger's own, and a late frame of an earlier trigger
// is never taken for a later position's.
#pragma once

#include <chrono>
#include <cstdint>
#include <deque>
#include <mutex>
#include <optional>

#include "camera/camera.h"

namespace goniocal::acquisition {

constexpr std::chrono::milliseconds kFrameTimeout{3000};  // trigger edge to complete frame on the host

class FrameMatcher {
 public:
  // Triggers up to and including `trigger_count` were fired; any thread (the rig's event
  // handler). Counts at or below the newest already known add nothing.
  void triggered(uint32_t trigger_count);
  // Triggers up to `trigger_count` were fired before this run was there to see them: they owe
  // nothing.
  void fired_before(uint32_t trigger_count);
  // A new camera object counts its broken frames from zero.
  void camera_replaced() { failed_frames_seen_ = 0; }

  // Waits until no frame is owed (each arrived, arrived broken or timed out), then drops the
  // frames owed by nobody.
  void settle(camera::Camera& camera);
  // Reads one frame within `timeout`; it pays the oldest debt. False if none came.
  bool take_one(camera::Camera& camera, std::chrono::milliseconds timeout);
  // The frame of trigger `trigger_count`: frames owed by older triggers are taken first (and
  // thrown away); broken frames count as arrived. Throws Retry (camera suspect) when it is gone.
  camera::Frame await(camera::Camera& camera, uint32_t trigger_count, std::chrono::milliseconds timeout);

 private:
  struct Owed {
    uint32_t trigger_count;
    std::chrono::steady_clock::time_point deadline;
  };
  std::optional<Owed> oldest();
  void pop();
  // Frames the camera dropped as incomplete account for the oldest triggers.
  void attribute_broken_frames(camera::Camera& camera);

  std::mutex mutex_;
  uint32_t newest_fired_ = 0;        // guarded by mutex_
  std::deque<Owed> owed_;            // guarded by mutex_
  uint64_t failed_frames_seen_ = 0;  // camera StreamStats::failed_frames already attributed
};

}  // namespace goniocal::acquisition
