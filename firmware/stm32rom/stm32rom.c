/* The STM32F405 system-memory bootloader, modelled byte by byte (ST AN3155, USART variant). */
#define _POSIX_C_SOURCE 200809L
#include "stm32rom.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

/* Option byte offsets within STM32ROM_OPTION_BASE (RM0090, "Option bytes organization"). */
enum { OPT_USER = 0, OPT_RDP = 1, OPT_NWRP_LOW = 8, OPT_NWRP_HIGH = 9 };

static const uint8_t supported_commands[] = {
    STM32ROM_CMD_GET,           STM32ROM_CMD_GET_VERSION,      STM32ROM_CMD_GET_ID,
    STM32ROM_CMD_READ_MEMORY,   STM32ROM_CMD_GO,               STM32ROM_CMD_WRITE_MEMORY,
    STM32ROM_CMD_EXTENDED_ERASE, STM32ROM_CMD_WRITE_PROTECT,   STM32ROM_CMD_WRITE_UNPROTECT,
    STM32ROM_CMD_READOUT_PROTECT, STM32ROM_CMD_READOUT_UNPROTECT,
};

static const uint32_t sector_sizes_kib[STM32ROM_SECTOR_COUNT] = {16, 16, 16, 16, 64, 128,
                                                                  128, 128, 128, 128, 128, 128};

uint32_t stm32rom_sector_size(unsigned sector) {
  return sector < STM32ROM_SECTOR_COUNT ? sector_sizes_kib[sector] * 1024u : 0u;
}

uint32_t stm32rom_sector_start(unsigned sector) {
  uint32_t start = STM32ROM_FLASH_BASE;
  for (unsigned s = 0; s < sector && s < STM32ROM_SECTOR_COUNT; ++s) start += stm32rom_sector_size(s);
  return start;
}

int stm32rom_sector_of(uint32_t address) {
  if (address < STM32ROM_FLASH_BASE || address - STM32ROM_FLASH_BASE >= STM32ROM_FLASH_SIZE) return -1;
  for (unsigned s = 0; s < STM32ROM_SECTOR_COUNT; ++s) {
    uint32_t start = stm32rom_sector_start(s);
    if (address >= start && address - start < stm32rom_sector_size(s)) return (int)s;
  }
  return -1;
}

static void send(struct stm32rom* rom, const uint8_t* bytes, size_t length) {
  rom->tx(rom->tx_user, bytes, length);
}

static void send_byte(struct stm32rom* rom, uint8_t byte) { send(rom, &byte, 1); }

static void ack(struct stm32rom* rom) { send_byte(rom, STM32ROM_ACK); }

static void nack(struct stm32rom* rom) {
  rom->counters.nacks++;
  send_byte(rom, STM32ROM_NACK);
}

static void expect(struct stm32rom* rom, enum stm32rom_state state, size_t bytes) {
  rom->state = state;
  rom->received = 0;
  rom->expected = bytes;
}

static void await_command(struct stm32rom* rom) { expect(rom, STM32ROM_WAIT_COMMAND, 1); }

static void refuse(struct stm32rom* rom) {
  nack(rom);
  await_command(rom);
}

bool stm32rom_read_protected(const struct stm32rom* rom) {
  return rom->option_bytes[OPT_RDP] != STM32ROM_RDP_LEVEL0;
}

static bool sector_write_protected(const struct stm32rom* rom, unsigned sector) {
  uint16_t nwrp = (uint16_t)(rom->option_bytes[OPT_NWRP_LOW] | ((rom->option_bytes[OPT_NWRP_HIGH] & 0x0Fu) << 8));
  return (nwrp & (1u << sector)) == 0;
}

/* Where [address, address+length) lies in the model's memories, or NULL when it is not wholly
 * inside one of them. `writable` excludes the system memory. */
static uint8_t* memory_at(struct stm32rom* rom, uint32_t address, size_t length, bool writable) {
  static uint8_t system_memory_filler[STM32ROM_SYSTEM_SIZE];
  struct region {
    uint32_t base;
    uint32_t size;
    uint8_t* bytes;
  } regions[] = {
      {STM32ROM_FLASH_BASE, STM32ROM_FLASH_SIZE, rom->flash},
      {STM32ROM_SRAM_BASE, STM32ROM_SRAM_SIZE, rom->sram},
      {STM32ROM_OPTION_BASE, STM32ROM_OPTION_SIZE, rom->option_bytes},
      {STM32ROM_SYSTEM_BASE, STM32ROM_SYSTEM_SIZE, writable ? NULL : system_memory_filler},
  };
  for (size_t i = 0; i < sizeof regions / sizeof regions[0]; ++i) {
    const struct region* r = &regions[i];
    if (r->bytes && address >= r->base && address - r->base <= r->size &&
        length <= r->size - (address - r->base)) {
      return r->bytes + (address - r->base);
    }
  }
  return NULL;
}

static void erase_sector(struct stm32rom* rom, unsigned sector) {
  memset(rom->flash + (stm32rom_sector_start(sector) - STM32ROM_FLASH_BASE), 0xFF, stm32rom_sector_size(sector));
  rom->counters.sectors_erased++;
  rom->flash_dirty = true;
}

static void mass_erase(struct stm32rom* rom) {
  for (unsigned s = 0; s < STM32ROM_SECTOR_COUNT; ++s) erase_sector(rom, s);
}

static void leave(struct stm32rom* rom, enum stm32rom_exit how, uint32_t address) {
  rom->exit = how;
  rom->exit_address = address;
}

static bool complements(uint8_t a, uint8_t b) { return (a ^ b) == 0xFF; }

static uint8_t xor_of(const uint8_t* bytes, size_t length) {
  uint8_t x = 0;
  for (size_t i = 0; i < length; ++i) x ^= bytes[i];
  return x;
}

static uint32_t big_endian32(const uint8_t* b) {
  return ((uint32_t)b[0] << 24) | ((uint32_t)b[1] << 16) | ((uint32_t)b[2] << 8) | b[3];
}

/* Flash programming can only clear bits; asking to set one is a programming error, as on the
 * chip (PGSERR), which the bootloader reports as NACK. */
static bool program(struct stm32rom* rom, uint32_t address, const uint8_t* data, size_t length) {
  uint8_t* target = memory_at(rom, address, length, true);
  if (!target) return false;
  if (target >= rom->flash && target < rom->flash + STM32ROM_FLASH_SIZE) {
    for (size_t i = 0; i < length; ++i) {
      int sector = stm32rom_sector_of(address + (uint32_t)i);
      if (sector < 0 || sector_write_protected(rom, (unsigned)sector)) return false;
      if ((uint8_t)(target[i] & data[i]) != data[i]) return false;
    }
    rom->flash_dirty = true;
  } else if (target >= rom->option_bytes && target < rom->option_bytes + STM32ROM_OPTION_SIZE) {
    rom->flash_dirty = true;
  }
  memcpy(target, data, length);
  rom->counters.bytes_written += (uint32_t)length;
  return true;
}

static void start_command(struct stm32rom* rom) {
  rom->counters.commands++;
  const bool locked = stm32rom_read_protected(rom);
  switch (rom->command) {
    case STM32ROM_CMD_GET: {
      uint8_t reply[3 + sizeof supported_commands + 1]; /* ACK, N, version, commands, ACK */
      reply[0] = STM32ROM_ACK;
      reply[1] = (uint8_t)sizeof supported_commands; /* bytes that follow, minus one */
      reply[2] = STM32ROM_BOOTLOADER_VERSION;
      memcpy(reply + 3, supported_commands, sizeof supported_commands);
      reply[sizeof reply - 1] = STM32ROM_ACK;
      send(rom, reply, sizeof reply);
      await_command(rom);
      return;
    }
    case STM32ROM_CMD_GET_VERSION: {
      const uint8_t reply[] = {STM32ROM_ACK, STM32ROM_BOOTLOADER_VERSION, 0x00, 0x00, STM32ROM_ACK};
      send(rom, reply, sizeof reply);
      await_command(rom);
      return;
    }
    case STM32ROM_CMD_GET_ID: {
      const uint8_t reply[] = {STM32ROM_ACK, 0x01, (uint8_t)(STM32ROM_PRODUCT_ID >> 8),
                               (uint8_t)(STM32ROM_PRODUCT_ID & 0xFF), STM32ROM_ACK};
      send(rom, reply, sizeof reply);
      await_command(rom);
      return;
    }
    case STM32ROM_CMD_READ_MEMORY:
    case STM32ROM_CMD_GO:
    case STM32ROM_CMD_WRITE_MEMORY:
      if (locked) break;
      ack(rom);
      expect(rom, STM32ROM_WAIT_ADDRESS, 5);
      return;
    case STM32ROM_CMD_EXTENDED_ERASE:
      if (locked) break;
      ack(rom);
      expect(rom, STM32ROM_WAIT_ERASE, 2);
      return;
    case STM32ROM_CMD_WRITE_PROTECT:
      if (locked) break;
      ack(rom);
      expect(rom, STM32ROM_WAIT_SECTORS, 1);
      return;
    case STM32ROM_CMD_WRITE_UNPROTECT:
      if (locked) break;
      ack(rom);
      rom->option_bytes[OPT_NWRP_LOW] = 0xFF;
      rom->option_bytes[OPT_NWRP_HIGH] = 0xFF;
      rom->flash_dirty = true;
      ack(rom);
      leave(rom, STM32ROM_EXIT_RESET, 0);
      return;
    case STM32ROM_CMD_READOUT_PROTECT:
      if (locked) break;
      ack(rom);
      rom->option_bytes[OPT_RDP] = STM32ROM_RDP_LEVEL1;
      rom->flash_dirty = true;
      ack(rom);
      leave(rom, STM32ROM_EXIT_RESET, 0);
      return;
    case STM32ROM_CMD_READOUT_UNPROTECT:
      /* Level 1 -> 0 always mass-erases the flash: that is what keeps the contents secret. */
      ack(rom);
      mass_erase(rom);
      rom->option_bytes[OPT_RDP] = STM32ROM_RDP_LEVEL0;
      ack(rom);
      leave(rom, STM32ROM_EXIT_RESET, 0);
      return;
    default:
      break;
  }
  refuse(rom);
}

static void address_received(struct stm32rom* rom) {
  const uint8_t* b = rom->buffer;
  if (xor_of(b, 4) != b[4]) {
    refuse(rom);
    return;
  }
  rom->address = big_endian32(b);
  switch (rom->command) {
    case STM32ROM_CMD_READ_MEMORY:
      if (!memory_at(rom, rom->address, 1, false)) break;
      ack(rom);
      expect(rom, STM32ROM_WAIT_READ_COUNT, 2);
      return;
    case STM32ROM_CMD_WRITE_MEMORY:
      if (!memory_at(rom, rom->address, 1, true)) break;
      ack(rom);
      /* N-1 first; the rest of the length is known once it arrives. */
      expect(rom, STM32ROM_WAIT_WRITE_DATA, 1);
      return;
    case STM32ROM_CMD_GO:
      if (stm32rom_sector_of(rom->address) >= 0) {
        ack(rom);
        leave(rom, STM32ROM_EXIT_GO_FLASH, rom->address);
        return;
      }
      if (memory_at(rom, rom->address, 1, true) && rom->address >= STM32ROM_SRAM_BASE &&
          rom->address < STM32ROM_SRAM_BASE + STM32ROM_SRAM_SIZE) {
        ack(rom);
        leave(rom, STM32ROM_EXIT_RESET, rom->address);
        return;
      }
      break;
    default:
      break;
  }
  refuse(rom);
}

static void read_count_received(struct stm32rom* rom) {
  const uint8_t n = rom->buffer[0];
  if (!complements(n, rom->buffer[1])) {
    refuse(rom);
    return;
  }
  const size_t length = (size_t)n + 1;
  const uint8_t* source = memory_at(rom, rom->address, length, false);
  if (!source) {
    refuse(rom);
    return;
  }
  ack(rom);
  send(rom, source, length);
  rom->counters.bytes_read += (uint32_t)length;
  await_command(rom);
}

static void write_data_received(struct stm32rom* rom) {
  if (rom->received == 1) {
    rom->expected = 1 + (size_t)rom->buffer[0] + 1 + 1; /* N-1, N bytes, checksum */
    return;
  }
  const size_t length = (size_t)rom->buffer[0] + 1;
  if (xor_of(rom->buffer, length + 1) != rom->buffer[length + 1]) {
    refuse(rom);
    return;
  }
  const bool options = rom->address >= STM32ROM_OPTION_BASE &&
                       rom->address < STM32ROM_OPTION_BASE + STM32ROM_OPTION_SIZE;
  if (!program(rom, rom->address, rom->buffer + 1, length)) {
    refuse(rom);
    return;
  }
  ack(rom);
  /* A change of the option bytes takes effect through a system reset, as on the chip. */
  if (options) leave(rom, STM32ROM_EXIT_RESET, 0);
  else await_command(rom);
}

static void erase_received(struct stm32rom* rom) {
  const uint8_t* b = rom->buffer;
  const uint16_t first = (uint16_t)((b[0] << 8) | b[1]);
  if (rom->received == 2) {
    if (first >= 0xFFF0u) rom->expected = 3; /* special erase + checksum */
    else rom->expected = 2 + 2 * ((size_t)first + 1) + 1;
    return;
  }
  if (xor_of(b, rom->expected - 1) != b[rom->expected - 1]) {
    refuse(rom);
    return;
  }
  if (first >= 0xFFF0u) {
    if (first != 0xFFFFu && first != 0xFFFEu) { /* the F405 has one bank: no bank 2 erase */
      refuse(rom);
      return;
    }
    for (unsigned s = 0; s < STM32ROM_SECTOR_COUNT; ++s) {
      if (sector_write_protected(rom, s)) {
        refuse(rom);
        return;
      }
    }
    mass_erase(rom);
    ack(rom);
    await_command(rom);
    return;
  }
  const size_t count = (size_t)first + 1;
  for (size_t i = 0; i < count; ++i) { /* validate everything before erasing anything */
    const unsigned sector = (unsigned)((b[2 + 2 * i] << 8) | b[3 + 2 * i]);
    if (sector >= STM32ROM_SECTOR_COUNT || sector_write_protected(rom, sector)) {
      refuse(rom);
      return;
    }
  }
  for (size_t i = 0; i < count; ++i) erase_sector(rom, (unsigned)((b[2 + 2 * i] << 8) | b[3 + 2 * i]));
  ack(rom);
  await_command(rom);
}

static void sectors_received(struct stm32rom* rom) {
  if (rom->received == 1) {
    rom->expected = 1 + (size_t)rom->buffer[0] + 1 + 1;
    return;
  }
  const size_t count = (size_t)rom->buffer[0] + 1;
  if (xor_of(rom->buffer, count + 1) != rom->buffer[count + 1]) {
    refuse(rom);
    return;
  }
  uint16_t nwrp = (uint16_t)(rom->option_bytes[OPT_NWRP_LOW] | (rom->option_bytes[OPT_NWRP_HIGH] << 8));
  for (size_t i = 0; i < count; ++i) {
    const uint8_t sector = rom->buffer[1 + i];
    if (sector >= STM32ROM_SECTOR_COUNT) {
      refuse(rom);
      return;
    }
    nwrp = (uint16_t)(nwrp & ~(1u << sector));
  }
  rom->option_bytes[OPT_NWRP_LOW] = (uint8_t)(nwrp & 0xFF);
  rom->option_bytes[OPT_NWRP_HIGH] = (uint8_t)(nwrp >> 8);
  rom->flash_dirty = true;
  ack(rom);
  leave(rom, STM32ROM_EXIT_RESET, 0);
}

static void byte_received(struct stm32rom* rom, uint8_t byte) {
  switch (rom->state) {
    case STM32ROM_WAIT_SYNC:
      if (byte == STM32ROM_SYNC) {
        ack(rom);
        await_command(rom);
      }
      return;
    case STM32ROM_WAIT_COMMAND:
      rom->command = byte;
      expect(rom, STM32ROM_WAIT_COMMAND_COMPLEMENT, 1);
      return;
    case STM32ROM_WAIT_COMMAND_COMPLEMENT:
      if (!complements(rom->command, byte)) refuse(rom);
      else start_command(rom);
      return;
    default:
      break;
  }
  if (rom->received < sizeof rom->buffer) rom->buffer[rom->received] = byte;
  rom->received++;
  if (rom->received < rom->expected) return;
  switch (rom->state) {
    case STM32ROM_WAIT_ADDRESS: address_received(rom); break;
    case STM32ROM_WAIT_READ_COUNT: read_count_received(rom); break;
    case STM32ROM_WAIT_WRITE_DATA: write_data_received(rom); break;
    case STM32ROM_WAIT_ERASE: erase_received(rom); break;
    case STM32ROM_WAIT_SECTORS: sectors_received(rom); break;
    default: break;
  }
}

void stm32rom_reset(struct stm32rom* rom) {
  rom->state = STM32ROM_WAIT_SYNC;
  rom->received = 0;
  rom->expected = 0;
  rom->exit = STM32ROM_RUNNING;
  rom->exit_address = 0;
}

void stm32rom_init(struct stm32rom* rom, stm32rom_tx_fn tx, void* tx_user) {
  memset(rom->flash, 0xFF, sizeof rom->flash);
  memset(rom->sram, 0, sizeof rom->sram);
  memset(rom->option_bytes, 0xFF, sizeof rom->option_bytes);
  rom->option_bytes[OPT_USER] = 0xEF;
  rom->option_bytes[OPT_RDP] = STM32ROM_RDP_LEVEL0;
  rom->flash_dirty = false;
  rom->tx = tx;
  rom->tx_user = tx_user;
  memset(&rom->counters, 0, sizeof rom->counters);
  stm32rom_reset(rom);
}

enum stm32rom_exit stm32rom_receive(struct stm32rom* rom, const uint8_t* bytes, size_t length) {
  for (size_t i = 0; i < length && rom->exit == STM32ROM_RUNNING; ++i) byte_received(rom, bytes[i]);
  return rom->exit;
}

uint32_t stm32rom_exit_address(const struct stm32rom* rom) { return rom->exit_address; }

int stm32rom_load_image(struct stm32rom* rom, const char* path) {
  FILE* f = fopen(path, "rb");
  if (!f) return -1;
  size_t got = fread(rom->flash, 1, sizeof rom->flash, f);
  got += fread(rom->option_bytes, 1, sizeof rom->option_bytes, f);
  const int extra = fgetc(f);
  fclose(f);
  if (got != sizeof rom->flash + sizeof rom->option_bytes || extra != EOF) {
    errno = EINVAL;
    return -1;
  }
  rom->flash_dirty = false;
  return 0;
}

static int write_all_to(int fd, const uint8_t* bytes, size_t length) {
  while (length > 0) {
    const ssize_t n = write(fd, bytes, length);
    if (n < 0) {
      if (errno == EINTR) continue;
      return -1;
    }
    bytes += n;
    length -= (size_t)n;
  }
  return 0;
}

/* fsyncs the directory holding `path`: a rename is durable only once its directory is. */
static int sync_directory_of(const char* path) {
  char dir[4096];
  const char* slash = strrchr(path, '/');
  if (!slash) {
    snprintf(dir, sizeof dir, ".");
  } else if (slash == path) {
    snprintf(dir, sizeof dir, "/");
  } else if ((size_t)(slash - path) < sizeof dir) {
    memcpy(dir, path, (size_t)(slash - path));
    dir[slash - path] = '\0';
  } else {
    errno = ENAMETOOLONG;
    return -1;
  }
  const int fd = open(dir, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return -1;
  const int ok = fsync(fd) == 0 || errno == EINVAL;
  const int err = errno;
  close(fd);
  errno = err;
  return ok ? 0 : -1;
}

int stm32rom_save_image(struct stm32rom* rom, const char* path) {
  char temp[4096];
  if (snprintf(temp, sizeof temp, "%s.tmp", path) >= (int)sizeof temp) {
    errno = ENAMETOOLONG;
    return -1;
  }
  const int fd = open(temp, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return -1;
  int ok = write_all_to(fd, rom->flash, sizeof rom->flash) == 0 &&
           write_all_to(fd, rom->option_bytes, sizeof rom->option_bytes) == 0 && fsync(fd) == 0;
  int err = errno;
  if (close(fd) != 0 && ok) {
    ok = 0;
    err = errno;
  }
  if (ok && rename(temp, path) != 0) {
    ok = 0;
    err = errno;
  }
  if (!ok) {
    unlink(temp);
    errno = err;
    return -1;
  }
  /* The new image is complete on disk; its name is once the directory is synced (without it a
   * power cut could bring back the old image, or none). */
  if (sync_directory_of(path) != 0) return -1;
  rom->flash_dirty = false;
  return 0;
}
