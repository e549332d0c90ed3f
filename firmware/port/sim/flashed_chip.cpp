#include "flashed_chip.h"

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <vector>

#define _Static_assert static_assert  // build_info.h is C11; its layout check is C++ too
extern "C" {
#include "build_info.h"
#include "goniocal/protocol/wire.h"
#include "stm32rom.h"
}
#undef _Static_assert

namespace goniocal::sim {

FlashedChip::FlashedChip(const std::string& path, Transmit transmit)
    : path_(path), rom_(std::make_unique<stm32rom>()), transmit_(std::move(transmit)) {
  stm32rom_init(
      rom_.get(),
      [](void* self, const uint8_t* bytes, size_t length) { static_cast<FlashedChip*>(self)->transmit_(bytes, length); },
      this);
  if (stm32rom_load_image(rom_.get(), path.c_str()) == 0) {
    flashed_ = true;
  } else if (errno != ENOENT) {
    throw std::runtime_error("cannot load the flash image " + path + ": " + std::strerror(errno));
  }
}

FlashedChip::~FlashedChip() = default;

std::optional<FlashedChip::Firmware> FlashedChip::firmware() const {
  if (!flashed_) return Firmware{};  // the built-in firmware keeps its own identity
  const uint8_t* flash = rom_->flash;
  build_info_record record;
  std::memcpy(&record, flash + BUILD_INFO_OFFSET, sizeof record);
  fallback_ = record.magic == BUILD_INFO_MAGIC;
  auto refuse = [&](const std::string& why) -> std::optional<Firmware> {
    problem_ = why;
    return std::nullopt;
  };
  if (record.magic != BUILD_INFO_MAGIC) return refuse("no goniocal version record at 0x08000200");
  if (record.record_version != BUILD_INFO_RECORD_VERSION || record.record_size != sizeof record) {
    return refuse("a version record of an unknown layout");
  }
  if (gp_crc32(flash + BUILD_INFO_OFFSET, offsetof(build_info_record, record_crc32)) != record.record_crc32) {
    return refuse("a corrupted version record");
  }
  if (record.image_size < BUILD_INFO_OFFSET + sizeof record || record.image_size > STM32ROM_FLASH_SIZE) {
    return refuse("an image size outside the flash");
  }
  if (record.mcu_dev_id != STM32ROM_PRODUCT_ID) {
    fallback_ = false;  // another MCU's code does not run at all
    return refuse("an image built for another MCU");
  }
  std::vector<uint8_t> image(flash, flash + record.image_size);
  std::memset(image.data() + BUILD_INFO_OFFSET + offsetof(build_info_record, image_crc32), 0, 4);
  std::memset(image.data() + BUILD_INFO_OFFSET + offsetof(build_info_record, record_crc32), 0, 4);
  if (gp_crc32(image.data(), image.size()) != record.image_crc32) return refuse("an image whose CRC does not match its record");
  auto text = [](const char* field, size_t size) { return std::string(field, strnlen(field, size)); };
  fallback_ = false;
  return Firmware{text(record.firmware_version, sizeof record.firmware_version),
                  text(record.build_id, sizeof record.build_id), text(record.board_name, sizeof record.board_name)};
}

std::optional<FlashedChip::Firmware> FlashedChip::boot() {
  std::optional<Firmware> fw = firmware();
  booted_board_ = fw ? fw->board : std::string();
  if (!fw && fallback_) {
    // firmware/port/stm32f4/main.c: a corrupted image never drives the motors, it waits in the
    // ROM bootloader to be reflashed.
    problem_ += " (its startup check jumped back to the ROM bootloader)";
    enter_bootloader();
  }
  return fw;
}

void FlashedChip::enter_bootloader() {
  stm32rom_reset(rom_.get());
  in_bootloader_ = true;
}

bool FlashedChip::receive(const uint8_t* bytes, size_t length) {
  const stm32rom_exit how = stm32rom_receive(rom_.get(), bytes, length);
  if (rom_->flash_dirty) {
    flashed_ = true;
    if (stm32rom_save_image(rom_.get(), path_.c_str()) != 0) {
      throw std::runtime_error("cannot write the flash image " + path_ + ": " + std::strerror(errno));
    }
  }
  if (how == STM32ROM_EXIT_GO_FLASH) {
    in_bootloader_ = false;
    return true;
  }
  if (how == STM32ROM_EXIT_RESET) stm32rom_reset(rom_.get());  // BOOT0 still high: back into the ROM
  return false;
}

}  // namespace goniocal::sim
