// libFuzzer target: the firmware image reader of `goniocal flash` (host/flash/firmware_image.cpp)
// and the checks made before anything is erased.
//
// Input: byte 0 chooses the format (% 3: .bin, .hex, .elf, which is how load_firmware_image
// chooses), the rest is the file. Any file either loads or is refused with Error(bad_input)
// naming it. What loads is one run of bytes inside the 32-bit address space; written out as
// Intel HEX (and as .bin at its base) it loads back the same. check_image_fits_target and
// read_firmware_record either pass or refuse with Error(incompatible); what passes is an image
// at the flash base that fits the flash, whose record agrees with it, and whose sectors to
// erase cover it exactly.
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <string>

#include "flash/firmware_image.h"
#include "fuzz_support.h"

using namespace goniocal;

namespace {

// Intel HEX of the image: 32 data bytes a record, an extended linear address record wherever the
// upper 16 bits change.
std::string to_hex(const flash::FirmwareImage& image) {
  // By hand, not snprintf per byte: an image may span 64 MiB, and this runs on every input.
  static constexpr char digits[] = "0123456789ABCDEF";
  std::string out;
  out.reserve(image.bytes.size() / 32 * 77 + 64);
  auto byte = [&](uint8_t b) {
    out += digits[b >> 4];
    out += digits[b & 0xF];
  };
  auto record = [&](uint8_t type, uint16_t offset, const uint8_t* bytes, size_t n) {
    uint8_t sum = static_cast<uint8_t>(n + (offset >> 8) + (offset & 0xFF) + type);
    out += ':';
    byte(static_cast<uint8_t>(n));
    byte(static_cast<uint8_t>(offset >> 8));
    byte(static_cast<uint8_t>(offset));
    byte(type);
    for (size_t i = 0; i < n; ++i) {
      byte(bytes[i]);
      sum = static_cast<uint8_t>(sum + bytes[i]);
    }
    byte(static_cast<uint8_t>(-sum));
    out += '\n';
  };
  int64_t upper = -1;
  for (size_t at = 0; at < image.bytes.size();) {
    const uint32_t address = image.base + static_cast<uint32_t>(at);
    if (address >> 16 != upper) {
      upper = address >> 16;
      const uint8_t hi[2] = {static_cast<uint8_t>(upper >> 8), static_cast<uint8_t>(upper)};
      record(0x04, 0, hi, 2);
    }
    // A record never crosses a 64 KiB boundary: its offset is 16 bits.
    const size_t n = std::min<size_t>({32, image.bytes.size() - at, 0x10000 - (address & 0xFFFF)});
    record(0x00, static_cast<uint16_t>(address), image.bytes.data() + at, n);
    at += n;
  }
  record(0x01, 0, nullptr, 0);
  return out;
}

flash::FirmwareImage load(const std::string& name, const uint8_t* data, size_t size, uint32_t bin_base = 0x08000000u) {
  const auto path = fuzz::write_scratch(name, data, size);
  try {
    return flash::load_firmware_image(path, bin_base);
  } catch (const Error& e) {
    if (std::string_view(e.what()).find(path.string()) == std::string_view::npos)
      fuzz::fail(std::string("a refusal that does not name the file: ") + e.what());
    throw;
  }
}

void same(const flash::FirmwareImage& a, const flash::FirmwareImage& b, const char* how) {
  if (a.base != b.base || a.bytes != b.bytes)
    fuzz::fail(std::string("the image written as ") + how + " loads back different: base " + flash::hex32(a.base) +
               " -> " + flash::hex32(b.base) + ", " + std::to_string(a.bytes.size()) + " -> " +
               std::to_string(b.bytes.size()) + " bytes");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  static const char* const names[3] = {"image.bin", "image.hex", "image.elf"};
  flash::FirmwareImage image;
  if (!fuzz::accepts([&] { image = load(names[data[0] % 3], data + 1, size - 1); })) return 0;
  if (image.bytes.empty()) fuzz::fail("an image without bytes");
  if (uint64_t(image.base) + image.bytes.size() > (uint64_t(1) << 32))
    fuzz::fail("an image running past the 32-bit address space: " + flash::hex32(image.base) + " + " +
               std::to_string(image.bytes.size()) + " bytes");

  const flash::TargetMemory target;
  // Written out and read back only what could be flashed: a bigger image (up to 8 MiB) is refused
  // by the checks below anyway, and round-tripping megabytes of it made one input take seconds.
  if (image.bytes.size() > target.flash_size) {
    (void)fuzz::accepts([&] { (void)flash::check_image_fits_target(image, target); }, ErrorKind::incompatible);
    return 0;
  }
  const std::string hex = to_hex(image);
  flash::FirmwareImage back;
  std::string why;
  if (!fuzz::accepts([&] { back = load("again.hex", reinterpret_cast<const uint8_t*>(hex.data()), hex.size()); },
                     ErrorKind::bad_input, &why))
    fuzz::fail("the image written as Intel HEX is refused: " + why);
  same(image, back, "Intel HEX");
  if (!fuzz::accepts([&] { back = load("again.bin", image.bytes.data(), image.bytes.size(), image.base); },
                     ErrorKind::bad_input, &why))
    fuzz::fail("the image written as .bin is refused: " + why);
  same(image, back, ".bin");

  flash::FirmwareRecord record;
  if (!fuzz::accepts([&] { record = flash::check_image_fits_target(image, target); }, ErrorKind::incompatible)) {
    (void)fuzz::accepts([&] { (void)flash::read_firmware_record(image); }, ErrorKind::incompatible);
    return 0;
  }
  if (image.base != target.flash_base || image.bytes.size() > target.flash_size) fuzz::fail("accepted an image that does not fit");
  if (record.image_size != image.bytes.size() || record.load_address != target.flash_base ||
      record.mcu_dev_id != target.product_id)
    fuzz::fail("accepted an image its own record disagrees with");
  const auto sectors = target.sectors_covering(image.base, image.bytes.size());
  uint64_t start = target.flash_base, covered_end = target.flash_base;
  for (size_t s = 0, k = 0; s < target.sector_sizes.size(); ++s) {
    const uint64_t end = start + target.sector_sizes[s];
    const bool needed = start < image.end() && image.base < end;
    const bool erased = k < sectors.size() && sectors[k] == s;
    if (needed != erased) fuzz::fail("sector " + std::to_string(s) + (needed ? " is needed but not erased" : " is erased for nothing"));
    if (erased) {
      ++k;
      covered_end = end;
    }
    start = end;
  }
  if (covered_end < image.end()) fuzz::fail("the erased sectors do not cover the image");
  return 0;
}
