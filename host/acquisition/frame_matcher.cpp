// FrameMatcher: see frame_matcher.h.
#include "acquisition/frame_matcher.h"

#include <algorithm>

#include "acquisition/retry.h"

namespace goniocal::acquisition {

using namespace std::chrono_literals;

void FrameMatcher::triggered(uint32_t trigger_count) {
  std::lock_guard lock(mutex_);
  const auto deadline = std::chrono::steady_clock::now() + kFrameTimeout;
  for (uint32_t c = newest_fired_ + 1; c <= trigger_count && c != 0; ++c) owed_.push_back({c, deadline});
  newest_fired_ = std::max(newest_fired_, trigger_count);
}

void FrameMatcher::fired_before(uint32_t trigger_count) {
  std::lock_guard lock(mutex_);
  newest_fired_ = std::max(newest_fired_, trigger_count);
}

std::optional<FrameMatcher::Owed> FrameMatcher::oldest() {
  std::lock_guard lock(mutex_);
  if (owed_.empty()) return std::nullopt;
  return owed_.front();
}

void FrameMatcher::pop() {
  std::lock_guard lock(mutex_);
  if (!owed_.empty()) owed_.pop_front();
}

void FrameMatcher::attribute_broken_frames(camera::Camera& camera) {
  const uint64_t failed = camera.stats().failed_frames;
  for (; failed_frames_seen_ < failed; ++failed_frames_seen_) pop();
}

void FrameMatcher::settle(camera::Camera& camera) {
  for (;;) {
    attribute_broken_frames(camera);
    const std::optional<Owed> owed = oldest();
    if (!owed) break;
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(owed->deadline - std::chrono::steady_clock::now());
    if (left <= 0ms) {
      pop();  // never came: the camera missed that trigger
      continue;
    }
    if (camera.next_frame(std::min<std::chrono::milliseconds>(left, 50ms))) pop();
  }
  while (camera.next_frame(0ms)) {
  }  // owed by nobody: nothing to match it with
}

bool FrameMatcher::take_one(camera::Camera& camera, std::chrono::milliseconds timeout) {
  if (!camera.next_frame(timeout)) return false;
  pop();
  return true;
}

camera::Frame FrameMatcher::await(camera::Camera& camera, uint32_t trigger_count, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    const uint64_t failed_before = failed_frames_seen_;
    attribute_broken_frames(camera);
    std::optional<Owed> owed = oldest();
    if (!owed || owed->trigger_count > trigger_count) {
      // Ours is gone: it arrived broken (or was written off).
      if (failed_frames_seen_ > failed_before) throw Retry{"no_frame", "the frame of the trigger arrived incomplete", true};
      throw Retry{"no_frame", "the camera delivered no frame for the trigger", true};
    }
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left <= 0ms) {
      while ((owed = oldest()) && owed->trigger_count <= trigger_count) pop();  // written off
      throw Retry{"no_frame", "the camera delivered no frame for the trigger", true};
    }
    auto frame = camera.next_frame(std::min<std::chrono::milliseconds>(left, 100ms));
    if (!frame) continue;
    pop();
    if (owed->trigger_count == trigger_count) return std::move(*frame);
  }
}

}  // namespace goniocal::acquisition
