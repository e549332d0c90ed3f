/* Entry into ST's system-memory bootloader (AN2606) so a flasher can reprogram the board over
 * USART1 without BOOT0 jumpers. */
#ifndef GONIOCAL_BOOTLOADER_H
#define GONIOCAL_BOOTLOADER_H

/* Records the request in RAM that survives reset and resets; the next boot jumps to the ROM
 * bootloader from a clean peripheral state. Does not return. */
void bootloader_request_and_reset(void) __attribute__((noreturn));

/* Called first thing by the reset handler: jumps to 0x1FFF0000 if a request is pending. */
void bootloader_enter_if_requested(void);

#endif
