#include "flash/flasher.h"

#include <algorithm>
#include <cstdio>

#include "io/error.h"

namespace goniocal::flash {
namespace {

constexpr uint8_t cmd_extended_erase = 0x44;

const char* recovery_hint =
    "The flash is now partly written and the rig will not boot from it. Nothing is lost for good: "
    "the ROM bootloader can always be entered again (hold BOOT0 high and reset, or use the "
    "adapter's DTR/RTS lines), then run `goniocal flash` once more.";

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
  for (size_t i = 0; i < sectors.size(); ++i) {
    try {
      bootloader.erase_sectors(std::span<const uint16_t>(&sectors[i], 1));
    } catch (const Error& e) {
      throw Error(e.kind(), std::string(e.what()) + ". " + recovery_hint);
    }
    report.sectors_erased.push_back(sectors[i]);
    progress("erase", i + 1, sectors.size());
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
