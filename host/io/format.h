// printf into a std::string, for messages and log lines that format numbers.
#pragma once

#include <string>

namespace goniocal::io {

// At most 511 characters (longer text is cut): one log line.
__attribute__((format(printf, 1, 2))) std::string format(const char* format, ...);

}  // namespace goniocal::io
