/* The version/build-id record and the boot-time image check. */
#include "build_info.h"

#include <stddef.h>

#include "board.h"

#ifndef GONIOCAL_FIRMWARE_VERSION
#error "GONIOCAL_FIRMWARE_VERSION must come from the build"
#endif

__attribute__((section(".build_info"), used)) const build_info_record build_info = {
    .magic = BUILD_INFO_MAGIC,
    .record_version = BUILD_INFO_RECORD_VERSION,
    .record_size = (uint16_t)sizeof(build_info_record),
    .load_address = 0x08000000u,
    .image_size = 0,  /* stamped */
    .image_crc32 = 0, /* stamped */
    .mcu_dev_id = BOARD_MCU_DEV_ID,
    .board_id = BOARD_ID,
    .build_id32 = 0, /* stamped */
    .firmware_version = GONIOCAL_FIRMWARE_VERSION,
    .build_id = "unstamped",
    .board_name = BOARD_NAME,
    .record_crc32 = 0, /* stamped */
};

static uint32_t crc32_update(uint32_t crc, uint8_t byte) {
  crc ^= byte;
  for (int bit = 0; bit < 8; ++bit) crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
  return crc;
}

bool build_info_image_intact(void) {
  const uint8_t *image = (const uint8_t *)build_info.load_address;
  const uint32_t size = build_info.image_size;
  const uint32_t record_at = (uint32_t)((const uint8_t *)&build_info - image);
  const uint32_t image_crc_at = record_at + (uint32_t)offsetof(build_info_record, image_crc32);
  const uint32_t record_crc_at = record_at + (uint32_t)offsetof(build_info_record, record_crc32);
  if (size == 0 || size > 1024u * 1024u) return false;
  uint32_t crc = 0xFFFFFFFFu;
  for (uint32_t i = 0; i < size; ++i) {
    const bool in_crc_field = (i - image_crc_at < 4u) || (i - record_crc_at < 4u);
    crc = crc32_update(crc, in_crc_field ? 0u : image[i]);
  }
  return ~crc == build_info.image_crc32;
}
