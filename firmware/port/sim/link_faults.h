// Damage on the serial line between the host and an emulated MCU: bytes lost or with one bit
// flipped, whole frames sent twice, the cable pulled for a while (once, or periodically). The one
// injector of every emulated peer (goniocal-emulator, goniocal-rig-emulator, the tests' loop-back
// peer); it counts what it did, by kind, for the emulator's `status`.
#pragma once

#include <cstdint>
#include <map>
#include <random>
#include <string>
#include <vector>

namespace goniocal::sim {

class LinkFaults {
 public:
  explicit LinkFaults(uint64_t seed) : rng_(seed) {}

  // Per-byte (drop, corrupt) and per-frame (duplicate) probabilities, both directions; 0 = off.
  double drop = 0, corrupt = 0, duplicate = 0;

  // The cable is out for `ms` from `now_s` ("0" plugs it back in). Clocks are the caller's, in
  // seconds (the emulator's wall clock).
  void disconnect_for(double ms, double now_s);
  // Pulls the cable for `ms` every `period_s` from `now_s` on; period 0 = off.
  void disconnect_every(double period_s, double ms, double now_s);
  // Runs the periodic disconnect; call as time passes.
  void poll(double now_s);
  bool link_down(double now_s) const { return now_s < disconnected_until_; }

  // Applies drop and corrupt to one byte; false = the byte is lost.
  bool mangle(uint8_t& byte);

  // One direction of the line: the frame under way (bytes after the last 0x00), for duplicate.
  struct Direction {
    std::vector<uint8_t> frame;
  };
  // Carries `byte` through drop and corrupt, then hands it to `deliver`; at the end of a frame (its
  // closing 0x00), with probability `duplicate`, delivers the whole frame once more ("00 COBS 00").
  template <typename Deliver>
  void carry(Direction& direction, uint8_t byte, Deliver&& deliver) {
    if (!mangle(byte)) return;
    deliver(byte);
    if (byte != 0) {
      direction.frame.push_back(byte);
      return;
    }
    if (!direction.frame.empty() && chance(duplicate)) {
      injected_["frames_duplicated"]++;
      deliver(0);
      for (uint8_t b : direction.frame) deliver(b);
      deliver(0);
    }
    direction.frame.clear();
  }

  // What was injected so far, by kind: bytes_dropped, bytes_corrupted, frames_duplicated,
  // disconnects.
  const std::map<std::string, uint64_t>& injected() const { return injected_; }

 private:
  bool chance(double p) { return p > 0 && std::uniform_real_distribution<double>(0, 1)(rng_) < p; }

  std::mt19937_64 rng_;
  std::map<std::string, uint64_t> injected_;
  double disconnected_until_ = 0;
  double period_s_ = 0, period_ms_ = 0, next_period_ = 0;
};

}  // namespace goniocal::sim
