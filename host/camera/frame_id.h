// Cameras number frames with a wrapping counter (GigE Vision 1.x: 16 bits, 0 reserved; V4L2: a
// 32-bit sequence). The unwrapper turns it into a monotonic 64-bit id and counts lost frames.
#pragma once

#include <cstdint>
#include <optional>

namespace goniocal::camera {

class FrameIdUnwrapper {
 public:
  // `bits` of counter; `zero_reserved`: the counter skips 0 when it wraps (GigE Vision block ids).
  FrameIdUnwrapper(int bits, bool zero_reserved) : modulus_(std::uint64_t(1) << bits), zero_reserved_(zero_reserved) {}

  // The unwrapped id of `raw`: the last id plus the forward distance on the counter's circle.
  std::uint64_t unwrap(std::uint64_t raw) {
    raw %= modulus_;
    if (!last_raw_) {
      last_raw_ = raw;
      unwrapped_ = raw;
      return unwrapped_;
    }
    std::uint64_t step = (raw + modulus_ - *last_raw_) % modulus_;
    if (raw < *last_raw_ && zero_reserved_ && step > 0) --step;  // 65535 -> 1 is one step
    if (step == 0) step = 1;  // a repeated id still advances: ids stay unique and monotonic
    lost_ += step - 1;
    last_raw_ = raw;
    unwrapped_ += step;
    return unwrapped_;
  }

  std::uint64_t lost() const { return lost_; }

 private:
  std::uint64_t modulus_;
  bool zero_reserved_;
  std::optional<std::uint64_t> last_raw_;
  std::uint64_t unwrapped_ = 0;
  std::uint64_t lost_ = 0;
};

}  // namespace goniocal::camera
