// An LD_PRELOAD shim that records, for files under one directory, every operation that decides
// what a power cut would leave on disk: creating, writing, truncating, syncing, renaming,
// unlinking files and directories. tests/support/power_loss.h replays the record into the states
// a power cut at any moment would leave.
//
//   GONIOCAL_POWER_LOSS_DIR=DIR GONIOCAL_POWER_LOSS_LOG=FILE LD_PRELOAD=libgoniocal_power_loss_trace.so cmd
//
// It never changes what a call does or returns (errno included): each wrapper calls the real
// function and only then, when the call succeeded on something under DIR, appends one record to
// FILE with a single write(2) (O_APPEND, so processes started by the traced one add to it too).
// Without both variables it does nothing but forward.
//
// Record format (one text line, paths relative to DIR with bytes <= ' ', '%' and >= 0x7f
// written %XX; a write's data follows its line, then '\n'):
//   root INO                          the directory's inode (first process only)
//   base INO file|dir PATH LEN\n DATA  what DIR held when tracing began (first process only)
//   open INO FLAGS PATH               FLAGS: c created, t truncated, d directory, - none
//   write INO OFFSET LEN\n DATA
//   trunc INO LEN
//   fsync INO / fdatasync INO / sync
//   rename FROM TO / unlink PATH / rmdir PATH / mkdir INO PATH
//   close INO
//   unsupported WHAT PATH             an operation the replayer cannot model (stdio writes)
#define _GNU_SOURCE
#include <dirent.h>
#include <dlfcn.h>
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <sys/types.h>
#include <sys/uio.h>
#include <unistd.h>

#define MAX_FDS 65536

static char g_root[PATH_MAX];  // canonical, no trailing '/'
static size_t g_root_len;
static int g_log = -1;
static dev_t g_dev;
static pthread_mutex_t g_mutex = PTHREAD_RECURSIVE_MUTEX_INITIALIZER_NP;
static ino_t g_fd_ino[MAX_FDS];  // 0: not traced

// ---- the real functions, found lazily (a constructor may run after another library's calls) ----
#define REAL(ret, name, ...)                                         \
  static ret (*real_##name)(__VA_ARGS__);                            \
  static ret (*get_##name(void))(__VA_ARGS__) {                      \
    if (!real_##name) real_##name = dlsym(RTLD_NEXT, #name);         \
    return real_##name;                                              \
  }
REAL(int, open, const char*, int, ...)
REAL(int, openat, int, const char*, int, ...)
REAL(int, mkstemp, char*)
REAL(int, mkstemp64, char*)
REAL(int, mkostemp, char*, int)
REAL(int, mkstemps, char*, int)
REAL(int, mkostemps, char*, int, int)
REAL(ssize_t, write, int, const void*, size_t)
REAL(ssize_t, pwrite, int, const void*, size_t, off_t)
REAL(ssize_t, pwrite64, int, const void*, size_t, off_t)
REAL(ssize_t, writev, int, const struct iovec*, int)
REAL(ssize_t, pwritev, int, const struct iovec*, int, off_t)
REAL(int, ftruncate, int, off_t)
REAL(int, ftruncate64, int, off_t)
REAL(int, truncate, const char*, off_t)
REAL(int, fsync, int)
REAL(int, fdatasync, int)
REAL(int, syncfs, int)
REAL(void, sync, void)
REAL(int, rename, const char*, const char*)
REAL(int, renameat, int, const char*, int, const char*)
REAL(int, renameat2, int, const char*, int, const char*, unsigned)
REAL(int, unlink, const char*)
REAL(int, unlinkat, int, const char*, int)
REAL(int, remove, const char*)
REAL(int, mkdir, const char*, mode_t)
REAL(int, mkdirat, int, const char*, mode_t)
REAL(int, rmdir, const char*)
REAL(int, close, int)
REAL(int, dup, int)
REAL(int, dup2, int, int)
REAL(int, dup3, int, int, int)
REAL(FILE*, fopen, const char*, const char*)
REAL(FILE*, fopen64, const char*, const char*)

static int active(void) { return g_log >= 0; }

// ---- the log ----
struct buf {
  char* data;
  size_t len, cap;
};

static void put(struct buf* b, const void* p, size_t n) {
  if (b->len + n > b->cap) {
    size_t cap = b->cap ? b->cap : 256;
    while (cap < b->len + n) cap *= 2;
    char* d = realloc(b->data, cap);
    if (!d) abort();  // the trace would be wrong: better no trace
    b->data = d;
    b->cap = cap;
  }
  memcpy(b->data + b->len, p, n);
  b->len += n;
}

static void putf(struct buf* b, const char* fmt, ...) {
  char tmp[256];
  va_list ap;
  va_start(ap, fmt);
  int n = vsnprintf(tmp, sizeof tmp, fmt, ap);
  va_end(ap);
  put(b, tmp, (size_t)n);
}

static void put_path(struct buf* b, const char* rel) {
  put(b, " ", 1);
  if (!*rel) put(b, ".", 1);
  for (const unsigned char* p = (const unsigned char*)rel; *p; ++p) {
    if (*p <= ' ' || *p == '%' || *p >= 0x7f) {
      putf(b, "%%%02X", *p);
    } else {
      put(b, p, 1);
    }
  }
}

static void emit(struct buf* b) {
  size_t off = 0;
  while (off < b->len) {
    ssize_t n = syscall(SYS_write, g_log, b->data + off, b->len - off);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) abort();  // a partial trace would replay wrong: stop loudly
    off += (size_t)n;
  }
  free(b->data);
}

// ---- paths ----
// The path relative to the root when `abs` (canonical) lies under it, else NULL.
static const char* relative(const char* abs) {
  if (strncmp(abs, g_root, g_root_len) != 0) return NULL;
  if (abs[g_root_len] == '\0') return abs + g_root_len;
  if (abs[g_root_len] != '/') return NULL;
  return abs + g_root_len + 1;
}

static int fd_path(int fd, char* out) {
  char link[64];
  snprintf(link, sizeof link, "/proc/self/fd/%d", fd);
  ssize_t n = readlink(link, out, PATH_MAX - 1);
  if (n < 0) return -1;
  out[n] = '\0';
  return 0;
}

// The canonical absolute path of (dirfd, path) whose last component may not exist: its parent
// resolved (symlinks included), the last component appended.
static int canonical(int dirfd, const char* path, char* out) {
  char joined[PATH_MAX * 2];
  if (path[0] == '/') {
    snprintf(joined, sizeof joined, "%s", path);
  } else {
    char base[PATH_MAX];
    if (dirfd == AT_FDCWD) {
      if (!getcwd(base, sizeof base)) return -1;
    } else if (fd_path(dirfd, base) != 0) {
      return -1;
    }
    snprintf(joined, sizeof joined, "%s/%s", base, path);
  }
  size_t len = strlen(joined);
  while (len > 1 && joined[len - 1] == '/') joined[--len] = '\0';
  char* slash = strrchr(joined, '/');
  const char* leaf = slash + 1;
  char parent[PATH_MAX];
  if (slash == joined) {
    snprintf(parent, sizeof parent, "/");
  } else {
    *slash = '\0';
    if (!realpath(joined, parent)) return -1;
  }
  if (strcmp(leaf, ".") == 0 || strcmp(leaf, "..") == 0 || *leaf == '\0') {
    char full[PATH_MAX * 2];
    snprintf(full, sizeof full, "%s/%s", parent, leaf);
    return realpath(full, out) ? 0 : -1;
  }
  size_t plen = strcmp(parent, "/") == 0 ? 0 : strlen(parent), llen = strlen(leaf);
  if (plen + llen + 2 > PATH_MAX) return -1;
  memcpy(out, parent, plen);
  out[plen] = '/';
  memcpy(out + plen + 1, leaf, llen + 1);
  return 0;
}

static void unsupported(const char* what, const char* rel) {
  struct buf b = {0};
  putf(&b, "unsupported %s", what);
  put_path(&b, rel);
  put(&b, "\n", 1);
  emit(&b);
}

// ---- the initial contents ----
static void dump_base(const char* abs, const char* rel) {
  DIR* d = opendir(abs);
  if (!d) return;
  struct dirent* e;
  while ((e = readdir(d)) != NULL) {
    if (strcmp(e->d_name, ".") == 0 || strcmp(e->d_name, "..") == 0) continue;
    char child_abs[PATH_MAX * 2], child_rel[PATH_MAX * 2];
    snprintf(child_abs, sizeof child_abs, "%s/%s", abs, e->d_name);
    snprintf(child_rel, sizeof child_rel, "%s%s%s", rel, *rel ? "/" : "", e->d_name);
    struct stat st;
    if (lstat(child_abs, &st) != 0) continue;
    struct buf b = {0};
    if (S_ISDIR(st.st_mode)) {
      putf(&b, "base %llu dir", (unsigned long long)st.st_ino);
      put_path(&b, child_rel);
      putf(&b, " 0\n\n");
      emit(&b);
      dump_base(child_abs, child_rel);
    } else if (S_ISREG(st.st_mode)) {
      int fd = (int)syscall(SYS_openat, AT_FDCWD, child_abs, O_RDONLY | O_CLOEXEC);
      if (fd < 0) continue;
      putf(&b, "base %llu file", (unsigned long long)st.st_ino);
      put_path(&b, child_rel);
      putf(&b, " %lld\n", (long long)st.st_size);
      char chunk[65536];
      ssize_t n;
      long long total = 0;
      while ((n = syscall(SYS_read, fd, chunk, sizeof chunk)) > 0 && total < st.st_size) {
        if (total + n > st.st_size) n = (ssize_t)(st.st_size - total);
        put(&b, chunk, (size_t)n);
        total += n;
      }
      syscall(SYS_close, fd);
      if (total != st.st_size) abort();
      put(&b, "\n", 1);
      emit(&b);
    } else {
      emit(&b);
      unsupported("special-file", child_rel);
    }
  }
  closedir(d);
}

__attribute__((constructor)) static void start(void) {
  const char* dir = getenv("GONIOCAL_POWER_LOSS_DIR");
  const char* log = getenv("GONIOCAL_POWER_LOSS_LOG");
  if (!dir || !log || !*dir || !*log) return;
  if (!realpath(dir, g_root)) return;
  g_root_len = strlen(g_root);
  struct stat st;
  if (stat(g_root, &st) != 0) return;
  g_dev = st.st_dev;
  int fd = (int)syscall(SYS_openat, AT_FDCWD, log, O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd < 0) return;
  // Above the fds a program expects to get (0, 1, 2, ...), so dup2 onto them is not disturbed.
  int high = (int)syscall(SYS_fcntl, fd, F_DUPFD_CLOEXEC, 1000);
  if (high >= 0) {
    syscall(SYS_close, fd);
    fd = high;
  }
  struct stat log_st;
  if (fstat(fd, &log_st) != 0) return;
  g_log = fd;
  if (log_st.st_size == 0) {
    struct buf b = {0};
    putf(&b, "root %llu\n", (unsigned long long)st.st_ino);
    emit(&b);
    dump_base(g_root, "");
  }
}

// ---- recording ----
static void record_open(int fd, int flags, int created) {
  if (fd < 0 || fd >= MAX_FDS) return;
  char abs[PATH_MAX];
  if (fd_path(fd, abs) != 0) return;
  const char* rel = relative(abs);
  if (!rel) return;
  struct stat st;
  if (fstat(fd, &st) != 0) return;
  pthread_mutex_lock(&g_mutex);
  if (st.st_dev != g_dev) {
    unsupported("other-filesystem", rel);
  } else {
    g_fd_ino[fd] = st.st_ino;
    struct buf b = {0};
    putf(&b, "open %llu ", (unsigned long long)st.st_ino);
    int any = 0;
    if (created) put(&b, "c", 1), any = 1;
    if ((flags & O_TRUNC) && (flags & O_ACCMODE) != O_RDONLY && S_ISREG(st.st_mode)) put(&b, "t", 1), any = 1;
    if (S_ISDIR(st.st_mode)) put(&b, "d", 1), any = 1;
    if (!any) put(&b, "-", 1);
    put_path(&b, rel);
    put(&b, "\n", 1);
    emit(&b);
  }
  pthread_mutex_unlock(&g_mutex);
}

// Whether (dirfd, path) exists now, for telling O_CREAT's creations from opens.
static int exists_at(int dirfd, const char* path) {
  struct stat st;
  return fstatat(dirfd, path, &st, 0) == 0;
}

static int traced_open(int dirfd, const char* path, int flags, mode_t mode, int at) {
  int existed = 1;
  if (active() && (flags & O_CREAT)) existed = exists_at(dirfd, path);
  int fd = at ? get_openat()(dirfd, path, flags, mode) : get_open()(path, flags, mode);
  if (fd >= 0 && active()) {
    int saved = errno;
    record_open(fd, flags, (flags & O_CREAT) && !existed);
    errno = saved;
  }
  return fd;
}

static mode_t mode_arg(int flags, va_list ap) {
  return (flags & (O_CREAT | __O_TMPFILE)) ? (mode_t)va_arg(ap, int) : 0;
}

int open(const char* path, int flags, ...) {
  va_list ap;
  va_start(ap, flags);
  mode_t mode = mode_arg(flags, ap);
  va_end(ap);
  return traced_open(AT_FDCWD, path, flags, mode, 0);
}
int open64(const char* path, int flags, ...) {
  va_list ap;
  va_start(ap, flags);
  mode_t mode = mode_arg(flags, ap);
  va_end(ap);
  return traced_open(AT_FDCWD, path, flags | O_LARGEFILE, mode, 0);
}
int openat(int dirfd, const char* path, int flags, ...) {
  va_list ap;
  va_start(ap, flags);
  mode_t mode = mode_arg(flags, ap);
  va_end(ap);
  return traced_open(dirfd, path, flags, mode, 1);
}
int openat64(int dirfd, const char* path, int flags, ...) {
  va_list ap;
  va_start(ap, flags);
  mode_t mode = mode_arg(flags, ap);
  va_end(ap);
  return traced_open(dirfd, path, flags | O_LARGEFILE, mode, 1);
}
// glibc's fortified open (-D_FORTIFY_SOURCE) calls these; their prototypes are glibc-internal.
int __open_2(const char* path, int flags);
int __open64_2(const char* path, int flags);
int __openat_2(int dirfd, const char* path, int flags);
int __openat64_2(int dirfd, const char* path, int flags);
int __open_2(const char* path, int flags) { return traced_open(AT_FDCWD, path, flags, 0, 0); }
int __open64_2(const char* path, int flags) { return traced_open(AT_FDCWD, path, flags | O_LARGEFILE, 0, 0); }
int __openat_2(int dirfd, const char* path, int flags) { return traced_open(dirfd, path, flags, 0, 1); }
int __openat64_2(int dirfd, const char* path, int flags) { return traced_open(dirfd, path, flags | O_LARGEFILE, 0, 1); }
int creat(const char* path, mode_t mode) { return traced_open(AT_FDCWD, path, O_CREAT | O_WRONLY | O_TRUNC, mode, 0); }
int creat64(const char* path, mode_t mode) {
  return traced_open(AT_FDCWD, path, O_CREAT | O_WRONLY | O_TRUNC | O_LARGEFILE, mode, 0);
}

// mkstemp and friends open through glibc's internal open, which no wrapper above sees.
static int after_mkstemp(int fd, int flags) {
  if (fd >= 0 && active()) {
    int saved = errno;
    record_open(fd, flags | O_CREAT | O_EXCL, 1);
    errno = saved;
  }
  return fd;
}
int mkstemp(char* t) { return after_mkstemp(get_mkstemp()(t), O_RDWR); }
int mkstemp64(char* t) { return after_mkstemp(get_mkstemp64()(t), O_RDWR); }
int mkostemp(char* t, int flags) { return after_mkstemp(get_mkostemp()(t, flags), O_RDWR | flags); }
int mkstemps(char* t, int suffix) { return after_mkstemp(get_mkstemps()(t, suffix), O_RDWR); }
int mkostemps(char* t, int suffix, int flags) { return after_mkstemp(get_mkostemps()(t, suffix, flags), O_RDWR | flags); }

// The inode a traced descriptor stands for, or 0. A descriptor closed where this library cannot
// see it (closedir(3) and fclose(3) close inside libc) and then reused for a socket or a pipe
// must not be taken for the file it once was: the mapping is checked against fstat each time.
static ino_t traced_fd(int fd) {
  if (fd < 0 || fd >= MAX_FDS || !active()) return 0;
  ino_t ino = g_fd_ino[fd];
  if (!ino) return 0;
  int saved = errno;
  struct stat st;
  if (fstat(fd, &st) != 0 || st.st_ino != ino || st.st_dev != g_dev) {
    g_fd_ino[fd] = 0;
    ino = 0;
  }
  errno = saved;
  return ino;
}

static void record_write(ino_t ino, off_t offset, const struct iovec* iov, int iovcnt, size_t n) {
  struct buf b = {0};
  putf(&b, "write %llu %lld %zu\n", (unsigned long long)ino, (long long)offset, n);
  size_t left = n;
  for (int i = 0; i < iovcnt && left > 0; ++i) {
    size_t take = iov[i].iov_len < left ? iov[i].iov_len : left;
    put(&b, iov[i].iov_base, take);
    left -= take;
  }
  put(&b, "\n", 1);
  emit(&b);
}

// write(2) at the file position: the offset is where the position stands after it, less n
// (right for O_APPEND too).
static void after_write(int fd, ino_t ino, const struct iovec* iov, int iovcnt, ssize_t n, off_t at) {
  if (n <= 0) return;
  int saved = errno;
  pthread_mutex_lock(&g_mutex);
  off_t offset = at >= 0 ? at : lseek(fd, 0, SEEK_CUR) - n;
  record_write(ino, offset, iov, iovcnt, (size_t)n);
  pthread_mutex_unlock(&g_mutex);
  errno = saved;
}

ssize_t write(int fd, const void* data, size_t len) {
  ssize_t n = get_write()(fd, data, len);
  ino_t ino = traced_fd(fd);
  if (ino) {
    struct iovec v = {(void*)data, len};
    after_write(fd, ino, &v, 1, n, -1);
  }
  return n;
}
ssize_t pwrite(int fd, const void* data, size_t len, off_t offset) {
  ssize_t n = get_pwrite()(fd, data, len, offset);
  ino_t ino = traced_fd(fd);
  if (ino) {
    struct iovec v = {(void*)data, len};
    after_write(fd, ino, &v, 1, n, offset);
  }
  return n;
}
ssize_t pwrite64(int fd, const void* data, size_t len, off_t offset) {
  ssize_t n = get_pwrite64()(fd, data, len, offset);
  ino_t ino = traced_fd(fd);
  if (ino) {
    struct iovec v = {(void*)data, len};
    after_write(fd, ino, &v, 1, n, offset);
  }
  return n;
}
ssize_t writev(int fd, const struct iovec* iov, int iovcnt) {
  ssize_t n = get_writev()(fd, iov, iovcnt);
  ino_t ino = traced_fd(fd);
  if (ino) after_write(fd, ino, iov, iovcnt, n, -1);
  return n;
}
ssize_t pwritev(int fd, const struct iovec* iov, int iovcnt, off_t offset) {
  ssize_t n = get_pwritev()(fd, iov, iovcnt, offset);
  ino_t ino = traced_fd(fd);
  if (ino) after_write(fd, ino, iov, iovcnt, n, offset);
  return n;
}

static void simple(const char* op, ino_t ino, long long arg, int with_arg) {
  int saved = errno;
  struct buf b = {0};
  if (with_arg) {
    putf(&b, "%s %llu %lld\n", op, (unsigned long long)ino, arg);
  } else {
    putf(&b, "%s %llu\n", op, (unsigned long long)ino);
  }
  pthread_mutex_lock(&g_mutex);
  emit(&b);
  pthread_mutex_unlock(&g_mutex);
  errno = saved;
}

int ftruncate(int fd, off_t len) {
  int r = get_ftruncate()(fd, len);
  ino_t ino = traced_fd(fd);
  if (r == 0 && ino) simple("trunc", ino, (long long)len, 1);
  return r;
}
int ftruncate64(int fd, off_t len) {
  int r = get_ftruncate64()(fd, len);
  ino_t ino = traced_fd(fd);
  if (r == 0 && ino) simple("trunc", ino, (long long)len, 1);
  return r;
}
int truncate(const char* path, off_t len) {
  int r = get_truncate()(path, len);
  if (r == 0 && active()) {
    int saved = errno;
    char abs[PATH_MAX];
    struct stat st;
    if (realpath(path, abs) && relative(abs) && stat(abs, &st) == 0) simple("trunc", st.st_ino, (long long)len, 1);
    errno = saved;
  }
  return r;
}
int fsync(int fd) {
  int r = get_fsync()(fd);
  ino_t ino = traced_fd(fd);
  if (r == 0 && ino) simple("fsync", ino, 0, 0);
  return r;
}
int fdatasync(int fd) {
  int r = get_fdatasync()(fd);
  ino_t ino = traced_fd(fd);
  if (r == 0 && ino) simple("fdatasync", ino, 0, 0);
  return r;
}
static void record_sync(void) {
  int saved = errno;
  struct buf b = {0};
  putf(&b, "sync\n");
  pthread_mutex_lock(&g_mutex);
  emit(&b);
  pthread_mutex_unlock(&g_mutex);
  errno = saved;
}
int syncfs(int fd) {
  int r = get_syncfs()(fd);
  if (r == 0 && active()) record_sync();
  return r;
}
void sync(void) {
  get_sync()();
  if (active()) record_sync();
}

// Namespace operations: the path is resolved before the call (its parent must exist, and for
// an unlink or a rename's source the leaf still does).
static void record_paths(const char* op, const char* a, const char* b_path, ino_t ino) {
  struct buf b = {0};
  if (ino) {
    putf(&b, "%s %llu", op, (unsigned long long)ino);
  } else {
    putf(&b, "%s", op);
  }
  put_path(&b, a);
  if (b_path) put_path(&b, b_path);
  put(&b, "\n", 1);
  pthread_mutex_lock(&g_mutex);
  emit(&b);
  pthread_mutex_unlock(&g_mutex);
}

static int traced_rename(int olddirfd, const char* from, int newdirfd, const char* to, int at, unsigned flags) {
  char from_abs[PATH_MAX], to_abs[PATH_MAX];
  int resolved = active() && canonical(olddirfd, from, from_abs) == 0 && canonical(newdirfd, to, to_abs) == 0;
  int r;
  if (at == 2) {
    r = get_renameat2()(olddirfd, from, newdirfd, to, flags);
  } else if (at == 1) {
    r = get_renameat()(olddirfd, from, newdirfd, to);
  } else {
    r = get_rename()(from, to);
  }
  if (r == 0 && resolved) {
    int saved = errno;
    const char* a = relative(from_abs);
    const char* b = relative(to_abs);
    if (a && b && !(flags & RENAME_EXCHANGE)) {
      record_paths("rename", a, b, 0);
    } else if (a || b) {
      unsupported("rename-across-the-traced-directory", a ? a : b);
    }
    errno = saved;
  }
  return r;
}
int rename(const char* from, const char* to) { return traced_rename(AT_FDCWD, from, AT_FDCWD, to, 0, 0); }
int renameat(int od, const char* from, int nd, const char* to) { return traced_rename(od, from, nd, to, 1, 0); }
int renameat2(int od, const char* from, int nd, const char* to, unsigned flags) {
  return traced_rename(od, from, nd, to, 2, flags);
}

static int traced_unlink(int dirfd, const char* path, int dir, int which) {
  char abs[PATH_MAX];
  int resolved = active() && canonical(dirfd, path, abs) == 0;
  int is_dir = dir;
  if (which == 2 && resolved) {  // remove(3): a file or an empty directory
    struct stat st;
    is_dir = lstat(abs, &st) == 0 && S_ISDIR(st.st_mode);
  }
  int r;
  if (which == 2) {
    r = get_remove()(path);
  } else if (which == 1) {
    r = get_unlinkat()(dirfd, path, dir ? AT_REMOVEDIR : 0);
  } else {
    r = dir ? get_rmdir()(path) : get_unlink()(path);
  }
  if (r == 0 && resolved) {
    int saved = errno;
    const char* rel = relative(abs);
    if (rel) record_paths(is_dir ? "rmdir" : "unlink", rel, NULL, 0);
    errno = saved;
  }
  return r;
}
int unlink(const char* path) { return traced_unlink(AT_FDCWD, path, 0, 0); }
int rmdir(const char* path) { return traced_unlink(AT_FDCWD, path, 1, 0); }
int unlinkat(int dirfd, const char* path, int flags) { return traced_unlink(dirfd, path, (flags & AT_REMOVEDIR) != 0, 1); }
int remove(const char* path) { return traced_unlink(AT_FDCWD, path, 0, 2); }

static int traced_mkdir(int dirfd, const char* path, mode_t mode, int at) {
  int r = at ? get_mkdirat()(dirfd, path, mode) : get_mkdir()(path, mode);
  if (r == 0 && active()) {
    int saved = errno;
    char abs[PATH_MAX];
    struct stat st;
    if (canonical(dirfd, path, abs) == 0 && relative(abs) && stat(abs, &st) == 0) {
      record_paths("mkdir", relative(abs), NULL, st.st_ino);
    }
    errno = saved;
  }
  return r;
}
int mkdir(const char* path, mode_t mode) { return traced_mkdir(AT_FDCWD, path, mode, 0); }
int mkdirat(int dirfd, const char* path, mode_t mode) { return traced_mkdir(dirfd, path, mode, 1); }

int close(int fd) {
  ino_t ino = traced_fd(fd);
  if (ino) g_fd_ino[fd] = 0;
  int r = get_close()(fd);
  if (ino) simple("close", ino, 0, 0);
  return r;
}

static int after_dup(int from, int to) {
  if (to >= 0 && to < MAX_FDS && active()) {
    g_fd_ino[to] = traced_fd(from);
  }
  return to;
}
int dup(int fd) { return after_dup(fd, get_dup()(fd)); }
int dup2(int fd, int to) { return after_dup(fd, get_dup2()(fd, to)); }
int dup3(int fd, int to, int flags) { return after_dup(fd, get_dup3()(fd, to, flags)); }

// Writes through stdio go through glibc's internal write, which no wrapper sees: say so, so the
// replayer refuses the trace instead of replaying it wrong.
static FILE* traced_fopen(FILE* f, const char* path, const char* mode) {
  if (f && active() && strpbrk(mode, "wa+")) {
    int saved = errno;
    char abs[PATH_MAX];
    if (canonical(AT_FDCWD, path, abs) == 0 && relative(abs)) unsupported("fopen-for-writing", relative(abs));
    errno = saved;
  }
  return f;
}
FILE* fopen(const char* path, const char* mode) { return traced_fopen(get_fopen()(path, mode), path, mode); }
FILE* fopen64(const char* path, const char* mode) { return traced_fopen(get_fopen64()(path, mode), path, mode); }
