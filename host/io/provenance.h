// Where a file goniocal writes came from: the build (version, git commit, build date, the library
// versions it was compiled against), the command line of this process, and the time. RESULT.json
// and `goniocal --version` read them here (cmake/BuildInfo.cmake fills in the build's part).
#pragma once

#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace goniocal::io {

struct BuildInfo {
  std::string version;     // the project's version, e.g. "0.1.0"
  std::string git_commit;  // 40 hex digits, "-dirty" appended when the tree had uncommitted changes;
                           // "unknown" when built outside a git checkout
  std::string build_date;  // YYYY-MM-DD, UTC (SOURCE_DATE_EPOCH when set)
  // {name, version} of what it was compiled against: ceres, opencv, aravis, libserialport, eigen.
  std::vector<std::pair<std::string, std::string>> libraries;
};
const BuildInfo& build_info();

// "0.1.0 (git 0123456789ab, built 2026-12-16)": one line for people.
std::string version_line();

// The process's arguments, recorded once by main() so every result can name the command that made
// it. Empty until recorded (a library caller that never records gets an empty command line).
void record_command_line(int argc, const char* const* argv);
const std::vector<std::string>& command_line();

// Now as ISO 8601 UTC to the second: "2026-12-16T15:40:24Z".
std::string utc_now_iso8601();

}  // namespace goniocal::io
