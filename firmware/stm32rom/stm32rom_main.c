/* goniocal-stm32rom: the STM32F405 ROM bootloader model on a pseudo-terminal, for flashing tests.
 *
 *   goniocal-stm32rom --flash IMAGE [--read-protected] [--drop-rx-after N] [--exit-on-go]
 *
 * Prints "pty /dev/pts/N" on stdout once the port is ready. IMAGE holds the chip's flash (1 MiB)
 * followed by its 16 option bytes; it is created erased when absent and rewritten atomically
 * after every change, so a killed emulator never leaves a torn image. GO prints "go 0xADDR";
 * a reset (GO to RAM, option-byte change) prints "reset" and re-enters the bootloader, as a
 * chip with BOOT0 held high does. */
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <termios.h>
#include <unistd.h>

#include "stm32rom.h"

static struct stm32rom rom;

struct port {
  int master;
  long drop_rx_after; /* fault injection: bytes received before the link starts dropping */
  long received;
};

static void die(const char* what, const char* detail) {
  fprintf(stderr, "goniocal-stm32rom: %s%s%s\n", what, detail ? ": " : "", detail ? detail : "");
  exit(1);
}

static void write_all(int fd, const uint8_t* bytes, size_t length) {
  while (length > 0) {
    ssize_t n = write(fd, bytes, length);
    if (n < 0) {
      if (errno == EINTR || errno == EAGAIN) continue;
      return; /* the client hung up: what it missed it will retry */
    }
    bytes += n;
    length -= (size_t)n;
  }
}

static void transmit(void* user, const uint8_t* bytes, size_t length) {
  write_all(((struct port*)user)->master, bytes, length);
}

static void load_image(const char* path) {
  if (stm32rom_load_image(&rom, path) != 0 && errno != ENOENT) die("cannot load flash image", path);
}

static void save_image(const char* path) {
  if (stm32rom_save_image(&rom, path) != 0) die("cannot write flash image", path);
}

static int open_pty(char* name, size_t name_size, int* slave) {
  int master = posix_openpt(O_RDWR | O_NOCTTY);
  if (master < 0 || grantpt(master) != 0 || unlockpt(master) != 0) die("cannot create a pty", strerror(errno));
  if (ptsname_r(master, name, name_size) != 0) die("cannot name the pty", strerror(errno));
  /* Holding the slave open keeps the master readable between clients; raw mode, so that our
   * own replies are never echoed back to us as if the client had sent them. */
  *slave = open(name, O_RDWR | O_NOCTTY);
  if (*slave < 0) die("cannot open the pty slave", name);
  struct termios tio;
  if (tcgetattr(*slave, &tio) != 0) die("cannot read pty settings", name);
  cfmakeraw(&tio);
  if (tcsetattr(*slave, TCSANOW, &tio) != 0) die("cannot set pty settings", name);
  return master;
}

int main(int argc, char** argv) {
  const char* image = NULL;
  int read_protected = 0, exit_on_go = 0;
  struct port port = {.master = -1, .drop_rx_after = -1, .received = 0};
  for (int i = 1; i < argc; ++i) {
    if (!strcmp(argv[i], "--flash") && i + 1 < argc) image = argv[++i];
    else if (!strcmp(argv[i], "--read-protected")) read_protected = 1;
    else if (!strcmp(argv[i], "--exit-on-go")) exit_on_go = 1;
    else if (!strcmp(argv[i], "--drop-rx-after") && i + 1 < argc) port.drop_rx_after = strtol(argv[++i], NULL, 10);
    else {
      fprintf(stderr, "usage: goniocal-stm32rom --flash IMAGE [--read-protected] [--drop-rx-after N] [--exit-on-go]\n");
      return 2;
    }
  }
  if (!image) die("--flash IMAGE is required", NULL);

  stm32rom_init(&rom, transmit, &port);
  load_image(image);
  if (read_protected) {
    rom.option_bytes[1] = STM32ROM_RDP_LEVEL1;
    rom.flash_dirty = true;
  }
  if (rom.flash_dirty) save_image(image);

  char name[256];
  int slave = -1;
  port.master = open_pty(name, sizeof name, &slave);
  printf("pty %s\n", name);
  fflush(stdout);

  uint8_t buffer[4096];
  for (;;) {
    ssize_t n = read(port.master, buffer, sizeof buffer);
    if (n < 0) {
      if (errno == EINTR || errno == EAGAIN || errno == EIO) continue;
      die("cannot read the pty", strerror(errno));
    }
    size_t keep = (size_t)n;
    if (port.drop_rx_after >= 0 && port.received + n > port.drop_rx_after) {
      keep = port.received >= port.drop_rx_after ? 0 : (size_t)(port.drop_rx_after - port.received);
    }
    port.received += n;
    enum stm32rom_exit how = stm32rom_receive(&rom, buffer, keep);
    if (rom.flash_dirty) save_image(image);
    if (how == STM32ROM_EXIT_GO_FLASH) {
      printf("go 0x%08x\n", (unsigned)stm32rom_exit_address(&rom));
      fflush(stdout);
      if (exit_on_go) return 0;
      stm32rom_reset(&rom);
    } else if (how == STM32ROM_EXIT_RESET) {
      printf("reset\n");
      fflush(stdout);
      stm32rom_reset(&rom);
    }
  }
}
