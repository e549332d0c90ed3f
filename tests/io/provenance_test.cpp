// What a build says about itself: the version, the commit of the tree it was built from, the date,
// and the libraries it was compiled against.
#include <gtest/gtest.h>

#include <cstdio>
#include <regex>
#include <string>

#include "io/provenance.h"

namespace goniocal::io {
namespace {

std::string git_head() {
  FILE* pipe = ::popen("git -C '" GONIOCAL_SOURCE_DIR "' rev-parse HEAD 2>/dev/null", "r");
  if (pipe == nullptr) return "";
  char text[64] = {};
  const size_t n = std::fread(text, 1, 40, pipe);
  ::pclose(pipe);
  return std::string(text, n);
}

TEST(BuildInfo, NamesTheCommitTheDateAndTheLibraries) {
  const BuildInfo& b = build_info();
  EXPECT_TRUE(std::regex_match(b.version, std::regex("\\d+\\.\\d+\\.\\d+"))) << b.version;
  // Built from this checkout: the commit is its HEAD (the test is built by the same build).
  const std::string head = git_head();
  if (head.size() == 40) {
    EXPECT_EQ(b.git_commit.substr(0, 40), head);
  }
  EXPECT_TRUE(std::regex_match(b.git_commit, std::regex("[0-9a-f]{40}(-dirty)?|unknown"))) << b.git_commit;
  EXPECT_TRUE(std::regex_match(b.build_date, std::regex("20\\d\\d-[01]\\d-[0-3]\\d"))) << b.build_date;
  std::vector<std::string> names;
  for (const auto& [name, version] : b.libraries) {
    names.push_back(name);
    EXPECT_TRUE(std::regex_match(version, std::regex("\\d+\\.\\d+(\\.\\d+)*"))) << name << " " << version;
  }
  EXPECT_EQ(names, (std::vector<std::string>{"ceres", "opencv", "aravis", "libserialport", "eigen"}));
  EXPECT_NE(version_line().find(b.build_date), std::string::npos) << version_line();
}

TEST(CommandLine, IsWhatWasRecorded) {
  const char* argv[] = {"goniocal", "solve", "a b.csv"};
  record_command_line(3, argv);
  EXPECT_EQ(command_line(), (std::vector<std::string>{"goniocal", "solve", "a b.csv"}));
  EXPECT_TRUE(std::regex_match(utc_now_iso8601(), std::regex("\\d{4}-\\d\\d-\\d\\dT\\d\\d:\\d\\d:\\d\\dZ")));
}

}  // namespace
}  // namespace goniocal::io
