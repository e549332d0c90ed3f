// Test support for the web tests: a page as Debian's headless Chromium renders it.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "child_process.h"

namespace goniocal::testing {

constexpr const char* kChromium = "/usr/bin/chromium";

// The DOM of `url` after `budget_ms` of the page's (virtual) time: its scripts have run and
// polled. A fresh profile each time.
inline CommandResult headless_dom(const std::string& url, int budget_ms = 3000) {
  TempDir profile;
  return run_command({kChromium, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
                      "--user-data-dir=" + profile.path().string(), "--virtual-time-budget=" + std::to_string(budget_ms),
                      "--dump-dom", url},
                     std::chrono::seconds(60));
}

}  // namespace goniocal::testing
