// Test images with the version record the firmware build stamps (layout in
// firmware/port/stm32f4/build_info.h), made the way tools/stamp_image.py makes them.
#pragma once

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "flash/firmware_image.h"

extern "C" {
#include "goniocal/protocol/wire.h"
}

namespace goniocal::flash {

inline void put32(std::vector<uint8_t>& b, size_t at, uint32_t v) {
  for (int i = 0; i < 4; ++i) b[at + i] = static_cast<uint8_t>(v >> (8 * i));
}

// Gives an image the version record the firmware build stamps (layout in build_info.h), the
// way tools/stamp_image.py does: size, image CRC with both CRC fields read as zero, record CRC.
inline FirmwareImage with_record(FirmwareImage image, uint16_t mcu = 0x413, size_t size = 0) {
  const size_t at = FirmwareRecord::offset;
  image.bytes.resize(std::max<size_t>({image.bytes.size(), at + FirmwareRecord::size + 64, size}), 0xFF);
  std::fill_n(image.bytes.begin() + at, FirmwareRecord::size, 0);
  put32(image.bytes, at, FirmwareRecord::magic);
  image.bytes[at + 4] = 1;
  image.bytes[at + 6] = FirmwareRecord::size;
  put32(image.bytes, at + 0x08, 0x08000000u);
  put32(image.bytes, at + 0x0C, static_cast<uint32_t>(image.bytes.size()));
  image.bytes[at + 0x14] = static_cast<uint8_t>(mcu);
  image.bytes[at + 0x15] = static_cast<uint8_t>(mcu >> 8);
  std::memcpy(image.bytes.data() + at + 0x1C, "9.8.7", 5);
  std::memcpy(image.bytes.data() + at + 0x3C, "test-build", 10);
  std::memcpy(image.bytes.data() + at + 0x6C, "goniocal-f405", 13);
  put32(image.bytes, at + 0x10, gp_crc32(image.bytes.data(), image.bytes.size()));
  put32(image.bytes, at + 0x7C, gp_crc32(image.bytes.data() + at, 0x7C));
  return image;
}

// Grows an image to `size` bytes of pseudo-random data after its vector table and record, so
// that it spans several flash sectors and every block must really be written.
inline FirmwareImage with_payload(FirmwareImage image, size_t size, uint32_t seed) {
  const size_t keep = image.bytes.size();
  image.bytes.resize(size);
  for (size_t i = keep; i < size; ++i) {
    seed = seed * 1664525u + 1013904223u;
    image.bytes[i] = static_cast<uint8_t>(seed >> 24);
  }
  return image;
}

inline void save_bin(const FirmwareImage& image, const std::filesystem::path& path) {
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(image.bytes.data()),
                                              static_cast<std::streamsize>(image.bytes.size()));
}

}  // namespace goniocal::flash
