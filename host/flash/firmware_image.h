// A firmware image for the rig controller, loaded from .bin, .hex or .elf, and the checks that
// must pass before a single flash sector is erased.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace goniocal::flash {

// STM32F405's memories, as the checks need them.
struct TargetMemory {
  uint32_t flash_base = 0x08000000u;
  uint32_t flash_size = 1024u * 1024u;
  uint32_t sram_base = 0x20000000u;
  uint32_t sram_size = 128u * 1024u;
  uint32_t ccm_base = 0x10000000u;
  uint32_t ccm_size = 64u * 1024u;
  uint16_t product_id = 0x0413u;  // AN2606 product id of the STM32F40x/41x
};

// The image as one contiguous run of bytes starting at `base`; gaps between the file's
// segments are filled with 0xFF, the erased state, so writing them changes nothing.
struct FirmwareImage {
  std::filesystem::path source;
  uint32_t base = 0;
  std::vector<uint8_t> bytes;

  uint32_t end() const { return base + static_cast<uint32_t>(bytes.size()); }
};

// Reads a .bin (placed at `bin_base`), Intel .hex or ELF32 ARM .elf, chosen by extension.
// Throws Error(bad_input) naming the file and the line, record or header at fault.
FirmwareImage load_firmware_image(const std::filesystem::path& path, uint32_t bin_base = 0x08000000u);

// Throws Error(incompatible) when the image cannot run on the target: it does not start at the
// flash base, does not fit the flash, or its vector table is not one (initial stack pointer
// outside SRAM/CCM or misaligned, reset handler not a Thumb address inside the image).
void check_image_fits_target(const FirmwareImage& image, const TargetMemory& target);

}  // namespace goniocal::flash
