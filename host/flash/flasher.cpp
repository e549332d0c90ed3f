#include "flash/flasher.h"

#include <algorithm>
#include <cstdio>

#include "io/error.h"

namespace goniocal::flash {
namespace {

constexpr uint8_t cmd_extended_erase = 0x44;

}  // namespace

const char* const recovery_hint =
    "The flash is now partly written and the rig will not boot from it. Nothing is lost for good: "
    "the ROM bootloader can always be entered again (hold BOOT0 high and reset, or use the "
    "adapter's DTR/RTS lines), then run the same `goniocal flash` command once more: it finds the "
    "chip waiting in its bootloader (or say `--entry none`).";

namespace {

// Called when the first flash command was refused: false when the chip is not read-protected
// (the refusal has another cause). A protected chip without `unprotect` throws Error(rig_fault)
// saying so; with it, once confirmed, READOUT_UNPROTECT mass-erases the chip, which resets into
// its bootloader, and true is returned.
bool unprotect_if_protected(Bootloader& bootloader, const FlashOptions& options, FlashReport& report) {
  bool protected_chip = false;
  try {
    protected_chip = bootloader.read_protected(options.target.flash_base);
  } catch (const Error&) {
    return false;  // no clear answer: report the refusal itself
  }
  if (!protected_chip || report.unprotected) return false;
  if (!options.unprotect) {
    throw Error(ErrorKind::rig_fault,
                "the chip is read-protected (RDP level 1): its bootloader refuses to read, erase or write the flash, "
                "and nothing was written. `goniocal flash --unprotect` lifts the protection; the chip then "
                "mass-erases its whole flash (by design, so the old contents stay secret) and the image is written "
                "into the empty flash");
  }
  if (!options.confirm || !options.confirm()) {
    throw Error(ErrorKind::usage, "--unprotect was not confirmed: the chip is still read-protected, and nothing was written");
  }
  bootloader.readout_unprotect();  // mass erase, then a reset into the bootloader
  report.unprotected = true;
  bootloader.synchronise(20);
  report.bootloader = bootloader.identify();
  return true;
}

}  // namespace

FlashReport flash_image(Bootloader& bootloader, const FirmwareImage& image, const FlashOptions& options) {
  check_image_fits_target(image, options.target);
  FlashReport report;
  auto progress = [&](std::string_view stage, size_t done, size_t total) {
    if (options.progress) options.progress({stage, done, total});
  };

  bootloader.synchronise();
  report.bootloader = bootloader.identify();
  if (report.bootloader.product_id != options.target.product_id) {
    char s[64];
    std::snprintf(s, sizeof s, "0x%03x, not the expected 0x%03x (STM32F40x/41x)", report.bootloader.product_id,
                  options.target.product_id);
    throw Error(ErrorKind::incompatible, std::string("the connected MCU reports product id ") + s +
                                             "; nothing was erased");
  }
  if (!report.bootloader.supports(cmd_extended_erase)) {
    throw Error(ErrorKind::incompatible, "the bootloader does not offer EXTENDED_ERASE; nothing was erased");
  }

  const std::vector<uint16_t> sectors = options.target.sectors_covering(image.base, image.bytes.size());
  progress("erase", 0, sectors.size());
  for (size_t i = 0; i < sectors.size();) {
    try {
      bootloader.erase_sectors(std::span<const uint16_t>(&sectors[i], 1));
    } catch (const Error& e) {
      // The first erase refused: a read-protected chip refuses every flash command. Nothing is
      // written yet, and the way on is another one. Once unprotected (the whole flash erased),
      // the image's sectors are erased as planned.
      if (i == 0 && unprotect_if_protected(bootloader, options, report)) continue;
      throw Error(e.kind(), std::string(e.what()) + ". " + recovery_hint);
    }
    report.sectors_erased.push_back(sectors[i]);
    ++i;
    progress("erase", i, sectors.size());
  }

  const size_t total = image.bytes.size();
  auto blocks = [&](auto&& each) {
    for (size_t offset = 0; offset < total; offset += Bootloader::max_block) {
      const size_t length = std::min(Bootloader::max_block, total - offset);
      each(offset, std::span<const uint8_t>(image.bytes.data() + offset, length));
    }
  };
  try {
    blocks([&](size_t offset, std::span<const uint8_t> block) {
      if (std::any_of(block.begin(), block.end(), [](uint8_t b) { return b != 0xFF; })) {
        bootloader.write_memory(image.base + static_cast<uint32_t>(offset), block);
        report.bytes_written += block.size();
      }
      progress("write", offset + block.size(), total);
    });
    blocks([&](size_t offset, std::span<const uint8_t> block) {
      const uint32_t address = image.base + static_cast<uint32_t>(offset);
      const std::vector<uint8_t> back = bootloader.read_memory(address, block.size());
      auto [mine, theirs] = std::mismatch(block.begin(), block.end(), back.begin());
      if (mine != block.end()) {
        const uint32_t at = address + static_cast<uint32_t>(mine - block.begin());
        char s[96];
        std::snprintf(s, sizeof s, "verify failed at %s: wrote 0x%02x, read back 0x%02x", hex32(at).c_str(), *mine,
                      *theirs);
        throw Error(ErrorKind::communication, s);
      }
      report.bytes_verified += block.size();
      progress("verify", offset + block.size(), total);
    });
  } catch (const Error& e) {
    throw Error(e.kind(), std::string(e.what()) + ". " + recovery_hint);
  }
  if (options.start_after) {
    try {
      bootloader.go(image.base);
    } catch (const Error& e) {
      throw Error(e.kind(), std::string(e.what()) +
                                ". The image is written and verified, only not started: release BOOT0 and reset the rig "
                                "(or power it off and on) to run it.");
    }
  }
  return report;
}

}  // namespace goniocal::flash
