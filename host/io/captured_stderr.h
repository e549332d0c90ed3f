// Libraries that print their own complaints on stderr ("libpng error: Read Error") while goniocal
// reports every failure as one line of its own: run the call with stderr captured, and put what
// it said into goniocal's message.
#pragma once

#include <functional>
#include <string>

namespace goniocal::io {

// Runs `call` with file descriptor 2 redirected; returns what was written there, as one line
// ("libpng error: Read Error; libpng warning: ..."), "" when nothing. Rethrows what `call` throws.
std::string capture_stderr(const std::function<void()>& call);

}  // namespace goniocal::io
