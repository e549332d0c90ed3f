// The injected link faults (see link_faults.h).
#include "link_faults.h"

namespace goniocal::sim {

void LinkFaults::disconnect_for(double ms, double now_s) {
  disconnected_until_ = now_s + ms / 1000.0;
  if (ms > 0) injected_["disconnects"]++;
}

void LinkFaults::disconnect_every(double period_s, double ms, double now_s) {
  period_s_ = period_s;
  period_ms_ = ms;
  next_period_ = now_s + period_s;
}

void LinkFaults::poll(double now_s) {
  if (period_s_ > 0 && now_s >= next_period_) {
    disconnect_for(period_ms_, now_s);
    next_period_ += period_s_;
  }
}

bool LinkFaults::mangle(uint8_t& byte) {
  if (chance(drop)) {
    injected_["bytes_dropped"]++;
    return false;
  }
  if (chance(corrupt)) {
    byte = static_cast<uint8_t>(byte ^ (1u << (rng_() % 8)));
    injected_["bytes_corrupted"]++;
  }
  return true;
}

}  // namespace goniocal::sim
