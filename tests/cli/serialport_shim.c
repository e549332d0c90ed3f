/* Test-only LD_PRELOAD shim that lets libserialport 0.1.1 open a pseudo-terminal, so the code
 * path real serial ports take (libserialport open, settings, reads, writes) runs against the
 * loop-back peer. libserialport wants a /dev/ name with a /sys/class/tty entry and modem-control
 * ioctls that ptys reject; the shim fakes exactly those for one name:
 *   GONIOCAL_SHIM_PORT=/dev/ttyGONIOCAL0  the name the program opens
 *   GONIOCAL_SHIM_TARGET=/dev/pts/N       the pty it really gets
 * Every other call goes to libc unchanged. */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <errno.h>
#include <fcntl.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/stat.h>
#include <termios.h>
#include <unistd.h>

/* glibc 2.36 no longer declares these two, but libserialport 0.1.1 still calls them. */
int __lxstat(int version, const char* path, struct stat* buf);
int __open_2(const char* path, int flags);

static const char* shim_port(void) { return getenv("GONIOCAL_SHIM_PORT"); }
static const char* shim_target(void) { return getenv("GONIOCAL_SHIM_TARGET"); }

static int is_port(const char* path) {
  const char* port = shim_port();
  return port != NULL && path != NULL && strcmp(path, port) == 0;
}

/* "/sys/class/tty/<basename of the port>" */
static int is_sys_entry(const char* path) {
  const char* port = shim_port();
  if (port == NULL || path == NULL || strncmp(port, "/dev/", 5) != 0) return 0;
  char entry[256];
  snprintf(entry, sizeof entry, "/sys/class/tty/%s", port + 5);
  return strcmp(path, entry) == 0;
}

static const char* redirect(const char* path) { return is_port(path) ? shim_target() : path; }

int open(const char* path, int flags, ...) {
  static int (*real_open)(const char*, int, ...);
  if (real_open == NULL) real_open = (int (*)(const char*, int, ...))dlsym(RTLD_NEXT, "open");
  va_list args;
  va_start(args, flags);
  mode_t mode = (flags & O_CREAT) ? (mode_t)va_arg(args, int) : 0;
  va_end(args);
  return real_open(redirect(path), flags, mode);
}

int __open_2(const char* path, int flags) { return open(path, flags); }

int stat(const char* path, struct stat* buf) {
  static int (*real_stat)(const char*, struct stat*);
  if (real_stat == NULL) real_stat = (int (*)(const char*, struct stat*))dlsym(RTLD_NEXT, "stat");
  return real_stat(redirect(path), buf);
}

int __lxstat(int version, const char* path, struct stat* buf) {
  static int (*real_lxstat)(int, const char*, struct stat*);
  if (is_sys_entry(path)) {
    memset(buf, 0, sizeof *buf);
    buf->st_mode = S_IFLNK | 0777;
    return 0;
  }
  if (real_lxstat == NULL) real_lxstat = (int (*)(int, const char*, struct stat*))dlsym(RTLD_NEXT, "__lxstat");
  return real_lxstat(version, path, buf);
}

ssize_t readlink(const char* path, char* buf, size_t size) {
  static ssize_t (*real_readlink)(const char*, char*, size_t);
  if (is_sys_entry(path)) {
    /* A native (on-board) UART as far as libserialport can tell. */
    int n = snprintf(buf, size, "../../devices/platform/goniocal-shim/tty/%s", shim_port() + 5);
    return n < 0 || (size_t)n >= size ? -1 : n;
  }
  if (real_readlink == NULL) real_readlink = (ssize_t (*)(const char*, char*, size_t))dlsym(RTLD_NEXT, "readlink");
  return real_readlink(path, buf, size);
}

int ioctl(int fd, unsigned long request, ...) {
  static int (*real_ioctl)(int, unsigned long, ...);
  if (real_ioctl == NULL) real_ioctl = (int (*)(int, unsigned long, ...))dlsym(RTLD_NEXT, "ioctl");
  va_list args;
  va_start(args, request);
  void* arg = va_arg(args, void*);
  va_end(args);
  int result = real_ioctl(fd, request, arg);
  if (result == 0 || (errno != ENOTTY && errno != EINVAL) || shim_port() == NULL) return result;
  /* ptys have no modem lines: report DSR/CTS/CD up, keep DTR/RTS as set, and, with
   * GONIOCAL_SHIM_LINES_LOG=FILE, log every change as "dtr=D rts=R" so tests can check the
   * sequence a program drives (e.g. BOOT0/NRST for the STM32 bootloader). */
  static int lines = 0;
  switch (request) {
    case TIOCMGET: *(int*)arg = lines | TIOCM_DSR | TIOCM_CTS | TIOCM_CD; return 0;
    case TIOCMSET: lines = *(int*)arg & (TIOCM_DTR | TIOCM_RTS); break;
    case TIOCMBIS: lines |= *(int*)arg & (TIOCM_DTR | TIOCM_RTS); break;
    case TIOCMBIC: lines &= ~(*(int*)arg & (TIOCM_DTR | TIOCM_RTS)); break;
    default: return result;
  }
  const char* log_path = getenv("GONIOCAL_SHIM_LINES_LOG");
  if (log_path != NULL) {
    FILE* log = fopen(log_path, "a");
    if (log != NULL) {
      fprintf(log, "dtr=%d rts=%d\n", (lines & TIOCM_DTR) != 0, (lines & TIOCM_RTS) != 0);
      fclose(log);
    }
  }
  return 0;
}
