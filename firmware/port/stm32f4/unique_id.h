/* The MCU's 96-bit factory unique id (RM0090 39.1, at 0x1FFF7A10). */
#ifndef GONIOCAL_UNIQUE_ID_H
#define GONIOCAL_UNIQUE_ID_H

#include <stdbool.h>
#include <stdint.h>

#define UNIQUE_ID_BYTES 12u

/* Copies the id; false (and zeros) when it cannot be read: the read is a probe that survives a
 * bus fault (QEMU's netduinoplus2 maps nothing there), so the same image runs in both places. */
bool unique_id_read(uint8_t out[UNIQUE_ID_BYTES]);

#endif
