// The far end of a serial line as the AN3155 fuzz target and its regression tests see it: every
// write is answered by the next recorded reply (a 16-bit little-endian length, then that many
// bytes, or what is left), and reads take what has arrived, returning 0 (a timeout) when nothing
// has; nothing waits. Each frame the client writes is checked for the check byte AN3155 gives it.
#pragma once

#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

#include "flash/firmware_image.h"
#include "fuzz_support.h"
#include "stamped_image.h"
#include "transport/transport.h"

namespace goniocal::fuzz {

class ReplyLine final : public transport::Transport {
 public:
  ReplyLine(const uint8_t* data, size_t size) : data_(data), size_(size) {}

  void write(std::span<const uint8_t> bytes) override {
    check_frame(bytes);
    if (bytes.size() == 2 && bytes[0] == 0x44) erase_sent = true;
    if (bytes.size() == 2 && bytes[0] == 0x21) go_sent = true;
    if (next_ + 2 > size_) return;  // the device is silent from now on
    size_t n = data_[next_] | size_t(data_[next_ + 1]) << 8;
    next_ += 2;
    n = std::min(n, size_ - next_);
    arrived_.insert(arrived_.end(), data_ + next_, data_ + next_ + n);
    next_ += n;
  }

  size_t read(std::span<uint8_t> buffer, std::chrono::milliseconds) override {
    const size_t n = std::min(buffer.size(), arrived_.size() - taken_);
    std::copy_n(arrived_.begin() + static_cast<std::ptrdiff_t>(taken_), n, buffer.begin());
    taken_ += n;
    return n;
  }

  std::string description() const override { return "fuzz reply line"; }

  bool erase_sent = false, go_sent = false;

 private:
  // A lone 0x7F (synchronisation), a pair with its complement (a command, READ's length), or
  // bytes ending in their XOR (an address, a data block, an erase list, mass erase's FF FF 00).
  static void check_frame(std::span<const uint8_t> bytes) {
    if (bytes.empty()) fuzz::fail("an empty write");
    if (bytes.size() == 1) {
      if (bytes[0] != 0x7F) fuzz::fail("a single byte other than the synchronisation 0x7F");
      return;
    }
    if (bytes.size() == 2) {
      if ((bytes[0] ^ bytes[1]) != 0xFF) fuzz::fail("a command without its complement");
      return;
    }
    uint8_t x = 0;
    for (size_t i = 0; i + 1 < bytes.size(); ++i) x ^= bytes[i];
    if (x != bytes.back()) fuzz::fail("a frame of " + std::to_string(bytes.size()) + " bytes without its XOR checksum");
  }

  const uint8_t* data_;
  size_t size_;
  size_t next_ = 0;
  std::vector<uint8_t> arrived_;
  size_t taken_ = 0;
};

// A valid image of four 256-byte blocks, the last in the erased state (so it is not written): a
// vector table into SRAM and the image, and the version record.
inline const flash::FirmwareImage& tiny_image() {
  static const flash::FirmwareImage image = [] {
    flash::FirmwareImage i;
    i.base = 0x08000000u;
    i.bytes.assign(8, 0);
    flash::put32(i.bytes, 0, 0x20001000u);
    flash::put32(i.bytes, 4, 0x08000101u);
    return flash::with_record(flash::with_payload(i, 0x200, 7), 0x413, 0x400);  // 0x280..: 0xFF
  }();
  return image;
}

}  // namespace goniocal::fuzz
