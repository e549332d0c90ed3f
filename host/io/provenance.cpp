#include "io/provenance.h"

#include <ctime>

#include "io/build_info_values.h"  // generated at build time by cmake/BuildInfo.cmake

namespace goniocal::io {
namespace {

std::vector<std::string>& recorded_command_line() {
  static std::vector<std::string> args;
  return args;
}

}  // namespace

const BuildInfo& build_info() {
  static const BuildInfo info{GONIOCAL_BUILD_VERSION,
                              GONIOCAL_BUILD_GIT_COMMIT,
                              GONIOCAL_BUILD_DATE,
                              {{"ceres", GONIOCAL_BUILD_CERES_VERSION},
                               {"opencv", GONIOCAL_BUILD_OPENCV_VERSION},
                               {"aravis", GONIOCAL_BUILD_ARAVIS_VERSION},
                               {"libserialport", GONIOCAL_BUILD_SERIALPORT_VERSION},
                               {"eigen", GONIOCAL_BUILD_EIGEN_VERSION}}};
  return info;
}

std::string version_line() {
  const BuildInfo& b = build_info();
  return b.version + " (git " + b.git_commit.substr(0, b.git_commit == "unknown" ? std::string::npos : 12) +
         (b.git_commit.ends_with("-dirty") ? "-dirty" : "") + ", built " + b.build_date + ")";
}

void record_command_line(int argc, const char* const* argv) {
  recorded_command_line().assign(argv, argv + argc);
}

const std::vector<std::string>& command_line() { return recorded_command_line(); }

std::string utc_now_iso8601() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return text;
}

}  // namespace goniocal::io
