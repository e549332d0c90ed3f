// A firmware image for the rig controller, loaded from .bin, .hex or .elf, and the checks that
// must pass before a single flash sector is erased.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace goniocal::flash {

// "0x08000000": how addresses appear in every flashing message.
std::string hex32(uint32_t value);

// STM32F405's memories, as the checks need them.
struct TargetMemory {
  uint32_t flash_base = 0x08000000u;
  uint32_t flash_size = 1024u * 1024u;
  uint32_t sram_base = 0x20000000u;
  uint32_t sram_size = 128u * 1024u;
  uint32_t ccm_base = 0x10000000u;
  uint32_t ccm_size = 64u * 1024u;
  uint16_t product_id = 0x0413u;  // AN2606 product id of the STM32F40x/41x
  // RM0090: sectors 0-3 of 16 KiB, 4 of 64 KiB, 5-11 of 128 KiB.
  std::vector<uint32_t> sector_sizes = {16384, 16384, 16384, 16384, 65536, 131072, 131072,
                                        131072, 131072, 131072, 131072, 131072};

  // The sectors an image of `size` bytes at the flash base occupies: only these are erased.
  std::vector<uint16_t> sectors_covering(uint32_t address, size_t size) const;
};

// The image as one contiguous run of bytes starting at `base`; gaps between the file's
// segments are filled with 0xFF, the erased state, so writing them changes nothing.
struct FirmwareImage {
  std::filesystem::path source;
  uint32_t base = 0;
  std::vector<uint8_t> bytes;

  uint32_t end() const { return base + static_cast<uint32_t>(bytes.size()); }
};

// The most an image may span from its first byte to its last (8 MiB).
inline constexpr uint64_t kMaxImageSpan = 8u * 1024u * 1024u;

// Reads a .bin (placed at `bin_base`), Intel .hex or ELF32 ARM .elf, chosen by extension.
// Throws Error(bad_input) naming the file and the line, record or header at fault, and for an
// image spanning more than kMaxImageSpan.
FirmwareImage load_firmware_image(const std::filesystem::path& path, uint32_t bin_base = 0x08000000u);

// The firmware's version/build-id record: 128 bytes at image offset 0x200, stamped after linking
// (layout: firmware/port/stm32f4/build_info.h, normative in firmware/port/stm32f4/README.md).
struct FirmwareRecord {
  static constexpr uint32_t offset = 0x200, size = 128, magic = 0x4C414347u;  // "GCAL"
  uint16_t record_version = 0;
  uint32_t load_address = 0;
  uint32_t image_size = 0;
  uint32_t image_crc32 = 0;
  uint16_t mcu_dev_id = 0;
  uint16_t board_id = 0;
  std::string firmware_version;
  std::string build_id;
  std::string board_name;
};

// Reads and checks the record: magic, layout version, its own CRC, and the image's size and
// CRC against the bytes present. Throws Error(incompatible) saying which check failed.
FirmwareRecord read_firmware_record(const FirmwareImage& image);

// Throws Error(incompatible) when the image cannot run on the target: it does not start at the
// flash base, does not fit the flash, or its vector table is not one (initial stack pointer
// outside SRAM/CCM or misaligned, reset handler not a Thumb address inside the image), or its
// version record is missing, corrupt, or names another MCU.
// Also requires a valid FirmwareRecord built for the target's MCU; returns it.
FirmwareRecord check_image_fits_target(const FirmwareImage& image, const TargetMemory& target);

}  // namespace goniocal::flash
