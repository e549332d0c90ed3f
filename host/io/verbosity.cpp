#include "io/verbosity.h"

#include <atomic>
#include <cstdio>

namespace goniocal::io {
namespace {

std::atomic<Verbosity> level{Verbosity::normal};

void say(const char* format, va_list args) {
  std::fputs("goniocal: ", stderr);
  std::vfprintf(stderr, format, args);
  std::fputc('\n', stderr);
}

}  // namespace

void set_verbosity(Verbosity v) { level = v; }
Verbosity verbosity() { return level; }

void info(const char* format, ...) {
  if (quiet()) return;
  va_list args;
  va_start(args, format);
  say(format, args);
  va_end(args);
}

void detail(const char* format, ...) {
  if (!verbose()) return;
  va_list args;
  va_start(args, format);
  say(format, args);
  va_end(args);
}

}  // namespace goniocal::io
