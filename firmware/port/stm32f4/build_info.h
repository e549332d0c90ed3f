/* The version/build-id record: 128 bytes at a fixed flash address (image base + 0x200, right after
 * the vector table) that a flasher reads from the .bin and the identify exchange reports. Layout
 * (little-endian) is normative in README.md; tools/stamp_image.py fills the fields marked
 * "stamped" after linking, so the build id and CRC never force a recompile. */
#ifndef GONIOCAL_BUILD_INFO_H
#define GONIOCAL_BUILD_INFO_H

#include <stdbool.h>
#include <stdint.h>

#define BUILD_INFO_MAGIC 0x4C414347u /* "GCAL" in memory order */
#define BUILD_INFO_RECORD_VERSION 1u
#define BUILD_INFO_OFFSET 0x200u
#define BUILD_INFO_VERSION_LEN 32u
#define BUILD_INFO_BUILD_ID_LEN 48u
#define BUILD_INFO_BOARD_NAME_LEN 16u

typedef struct {
  uint32_t magic;               /* 0x00 BUILD_INFO_MAGIC */
  uint16_t record_version;      /* 0x04 BUILD_INFO_RECORD_VERSION */
  uint16_t record_size;         /* 0x06 sizeof(build_info_record) = 128 */
  uint32_t load_address;        /* 0x08 where the image starts: 0x08000000 */
  uint32_t image_size;          /* 0x0C stamped: bytes of the .bin */
  uint32_t image_crc32;         /* 0x10 stamped: CRC-32/IEEE of the .bin, see README.md */
  uint16_t mcu_dev_id;          /* 0x14 DBGMCU_IDCODE.DEV_ID the image is built for (0x413) */
  uint16_t board_id;            /* 0x16 */
  uint32_t build_id32;          /* 0x18 stamped: first 8 hex digits of the git commit, 0 if none */
  char firmware_version[BUILD_INFO_VERSION_LEN]; /* 0x1C NUL-padded, e.g. "0.1.0" */
  char build_id[BUILD_INFO_BUILD_ID_LEN];        /* 0x3C stamped: git describe, NUL-padded */
  char board_name[BUILD_INFO_BOARD_NAME_LEN];    /* 0x6C NUL-padded */
  uint32_t record_crc32;        /* 0x7C stamped: CRC-32/IEEE of bytes 0x00..0x7B */
} build_info_record;

_Static_assert(sizeof(build_info_record) == 128, "build_info_record layout is fixed");

extern const build_info_record build_info;

/* True when the image in flash still matches its stamped size and CRC (a boot self-check). */
bool build_info_image_intact(void);

#endif
