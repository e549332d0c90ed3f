// How much a command says on stderr besides its errors: -q (nothing but errors and the
// result), the default, or -v (also what it reads, writes and decides). Set once by the CLI.
#pragma once

#include <cstdarg>

namespace goniocal::io {

enum class Verbosity { quiet = -1, normal = 0, verbose = 1 };

void set_verbosity(Verbosity level);
Verbosity verbosity();
inline bool quiet() { return verbosity() == Verbosity::quiet; }
inline bool verbose() { return verbosity() == Verbosity::verbose; }

// "goniocal: MESSAGE" on stderr: info() unless -q, detail() with -v only.
void info(const char* format, ...) __attribute__((format(printf, 1, 2)));
void detail(const char* format, ...) __attribute__((format(printf, 1, 2)));

}  // namespace goniocal::io
