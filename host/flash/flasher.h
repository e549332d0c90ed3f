// Flashing a firmware image through the ROM bootloader: identify the chip, erase only the
// sectors the image needs, write in 256-byte blocks, read everything back, start it.
#pragma once

#include <functional>
#include <string_view>

#include "flash/an3155.h"
#include "flash/firmware_image.h"

namespace goniocal::flash {

struct FlashProgress {
  std::string_view stage;  // "erase", "write", "verify"
  size_t done = 0;
  size_t total = 0;
};

struct FlashOptions {
  TargetMemory target;
  bool start_after = true;  // GO to the image's start once verified
  std::function<void(const FlashProgress&)> progress;
  // A read-protected chip (RDP level 1) refuses to erase, write or read its flash. With
  // `unprotect`, READOUT_UNPROTECT lifts the protection, which mass-erases the whole flash,
  // once `confirm` (asked only when the chip is protected) returns true.
  bool unprotect = false;
  std::function<bool()> confirm;
};

struct FlashReport {
  BootloaderInfo bootloader;
  std::vector<uint16_t> sectors_erased;
  size_t bytes_written = 0;  // blocks of erased-state bytes (all 0xFF) need no writing
  size_t bytes_verified = 0;
  bool unprotected = false;  // the chip was read-protected and READOUT_UNPROTECT mass-erased it
};

// How to try again after a flash that failed part way, exactly as a person can follow it.
extern const char* const recovery_hint;

// Throws Error(incompatible) when the image or the chip is wrong, before anything is erased;
// Error(rig_fault) for a read-protected chip without `unprotect` (nothing is changed);
// Error(communication) on a failed step, with a message that says what state the flash is in
// and how to recover.
FlashReport flash_image(Bootloader& bootloader, const FirmwareImage& image, const FlashOptions& options);

}  // namespace goniocal::flash
