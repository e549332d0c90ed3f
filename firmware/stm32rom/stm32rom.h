/* A model of the STM32F405 system-memory bootloader (ST AN3155, USART variant) for the emulator.
 *
 * The emulator's bootloader mode feeds every byte received on its serial port to
 * stm32rom_receive(); replies leave through the tx callback. The model holds the chip's flash
 * (STM32F405 sector layout and erase semantics), its SRAM and the option bytes, so that any
 * AN3155 client (ours, or Debian's stm32flash) sees what it would see on a real chip.
 *
 * Plain C11, no heap: the caller owns the struct (it is about 1.2 MiB: make it static). */
#ifndef GONIOCAL_STM32ROM_H
#define GONIOCAL_STM32ROM_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#define STM32ROM_FLASH_BASE 0x08000000u
#define STM32ROM_FLASH_SIZE (1024u * 1024u)
#define STM32ROM_SRAM_BASE 0x20000000u
#define STM32ROM_SRAM_SIZE (128u * 1024u) /* SRAM1 112 KiB + SRAM2 16 KiB, contiguous */
#define STM32ROM_OPTION_BASE 0x1FFFC000u
#define STM32ROM_OPTION_SIZE 16u
#define STM32ROM_SYSTEM_BASE 0x1FFF0000u
#define STM32ROM_SYSTEM_SIZE (30u * 1024u)
#define STM32ROM_SECTOR_COUNT 12u
#define STM32ROM_PRODUCT_ID 0x0413u /* STM32F405/407/415/417 */
#define STM32ROM_BOOTLOADER_VERSION 0x31u

#define STM32ROM_ACK 0x79u
#define STM32ROM_NACK 0x1Fu
#define STM32ROM_SYNC 0x7Fu

/* RDP byte values (option byte 0x1FFFC001). */
#define STM32ROM_RDP_LEVEL0 0xAAu
#define STM32ROM_RDP_LEVEL1 0x00u /* any value but 0xAA and 0xCC */

enum stm32rom_command {
  STM32ROM_CMD_GET = 0x00,
  STM32ROM_CMD_GET_VERSION = 0x01,
  STM32ROM_CMD_GET_ID = 0x02,
  STM32ROM_CMD_READ_MEMORY = 0x11,
  STM32ROM_CMD_GO = 0x21,
  STM32ROM_CMD_WRITE_MEMORY = 0x31,
  STM32ROM_CMD_EXTENDED_ERASE = 0x44,
  STM32ROM_CMD_WRITE_PROTECT = 0x63,
  STM32ROM_CMD_WRITE_UNPROTECT = 0x73,
  STM32ROM_CMD_READOUT_PROTECT = 0x82,
  STM32ROM_CMD_READOUT_UNPROTECT = 0x92,
};

/* What the chip does next, as the emulator must carry it out. */
enum stm32rom_exit {
  STM32ROM_RUNNING = 0,         /* still in the bootloader */
  STM32ROM_EXIT_GO_FLASH,       /* GO into flash: boot the image found there */
  STM32ROM_EXIT_RESET,          /* GO into RAM (a reset stub) or a system reset after an option change */
};

/* The receive state machine: one state per byte the protocol waits for. */
enum stm32rom_state {
  STM32ROM_WAIT_SYNC,
  STM32ROM_WAIT_COMMAND,
  STM32ROM_WAIT_COMMAND_COMPLEMENT,
  STM32ROM_WAIT_ADDRESS,   /* 4 address bytes MSB first + XOR checksum */
  STM32ROM_WAIT_READ_COUNT, /* N-1 and its complement */
  STM32ROM_WAIT_WRITE_DATA, /* N-1, N bytes, checksum */
  STM32ROM_WAIT_ERASE,     /* 2-byte count or special code, pages, checksum */
  STM32ROM_WAIT_SECTORS,   /* write-protect: N-1, sectors, checksum */
};

typedef void (*stm32rom_tx_fn)(void* user, const uint8_t* bytes, size_t length);

struct stm32rom_counters {
  uint32_t commands;
  uint32_t nacks;
  uint32_t bytes_written;
  uint32_t sectors_erased;
  uint32_t bytes_read;
};

struct stm32rom {
  uint8_t flash[STM32ROM_FLASH_SIZE];
  uint8_t sram[STM32ROM_SRAM_SIZE];
  uint8_t option_bytes[STM32ROM_OPTION_SIZE];
  bool flash_dirty; /* flash or option bytes changed since the caller last persisted them */

  stm32rom_tx_fn tx;
  void* tx_user;

  enum stm32rom_state state;
  uint8_t command;
  uint8_t buffer[2 + 2 * 0x10000u + 1]; /* largest payload: an extended erase of every page */
  size_t received;
  size_t expected;
  uint32_t address;
  enum stm32rom_exit exit;
  uint32_t exit_address;
  struct stm32rom_counters counters;
};

/* A chip fresh from the factory: flash erased (0xFF), RDP level 0, no write protection. */
void stm32rom_init(struct stm32rom* rom, stm32rom_tx_fn tx, void* tx_user);

/* Back into the bootloader as after a reset with BOOT0 high: waits for 0x7F again.
 * Memory contents are kept. */
void stm32rom_reset(struct stm32rom* rom);

/* Feeds received bytes. Returns what the chip does next; once it is not STM32ROM_RUNNING,
 * stm32rom_exit_address() says where GO jumped and further bytes are ignored until a reset. */
enum stm32rom_exit stm32rom_receive(struct stm32rom* rom, const uint8_t* bytes, size_t length);
uint32_t stm32rom_exit_address(const struct stm32rom* rom);

bool stm32rom_read_protected(const struct stm32rom* rom);

/* The chip's non-volatile state as a file: the 1 MiB flash followed by the 16 option bytes.
 * load: returns 0, or -1 with errno set (ENOENT: no file, the chip stays erased; EINVAL: a file
 * of the wrong size). save: writes a temporary file, fsyncs and renames it over `path`, then
 * fsyncs the directory, so neither a killed emulator nor a power cut leaves a torn image, and
 * the new one is kept once save returns; returns 0 or -1 with errno set. */
int stm32rom_load_image(struct stm32rom* rom, const char* path);
int stm32rom_save_image(struct stm32rom* rom, const char* path);

/* The flash sector that holds `address`, or -1 outside flash; and each sector's bounds. */
int stm32rom_sector_of(uint32_t address);
uint32_t stm32rom_sector_start(unsigned sector);
uint32_t stm32rom_sector_size(unsigned sector);

#endif
