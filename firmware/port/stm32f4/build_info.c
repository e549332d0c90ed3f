/* The version/build-id record and the boot-time image check. */
#include "build_info.h"

#include <stddef.h>

#include "board.h"
#include "goniocal/protocol/wire.h"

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

bool build_info_image_intact(void) {
  /* Read the record through a volatile view: its stamped fields were written after compiling,
   * so the initialiser above must not be constant-folded into this check. */
  const volatile build_info_record *record = &build_info;
  const uint8_t *image = (const uint8_t *)record->load_address;
  const uint32_t size = record->image_size;
  const uint32_t record_at = (uint32_t)((const volatile uint8_t *)record - image);
  const uint32_t image_crc_at = record_at + (uint32_t)offsetof(build_info_record, image_crc32);
  const uint32_t record_crc_at = record_at + (uint32_t)offsetof(build_info_record, record_crc32);
  if (size < record_crc_at + 4u || size > 1024u * 1024u) return false;
  /* The CRC of the image with both CRC fields read as zero (README.md). */
  static const uint8_t zero_field[4] = {0, 0, 0, 0};
  uint32_t crc = gp_crc32(image, image_crc_at);
  crc = gp_crc32_update(crc, zero_field, 4);
  crc = gp_crc32_update(crc, image + image_crc_at + 4u, record_crc_at - image_crc_at - 4u);
  crc = gp_crc32_update(crc, zero_field, 4);
  crc = gp_crc32_update(crc, image + record_crc_at + 4u, size - record_crc_at - 4u);
  return crc == record->image_crc32;
}
