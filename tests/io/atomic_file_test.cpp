// io/atomic_file: what a crash leaves between mkstemp and rename is found and removed, and only that.
#include "io/atomic_file.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <set>

namespace goniocal::io {
namespace {

namespace fs = std::filesystem;

fs::path make_dir() {
  const fs::path dir = fs::temp_directory_path() / ("goniocal-io-" + std::to_string(::getpid()) + "-" +
                                                    ::testing::UnitTest::GetInstance()->current_test_info()->name());
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::set<std::string> names_in(const fs::path& dir) {
  std::set<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.insert(e.path().filename().string());
  return names;
}

TEST(AtomicFile, AbandonedTemporariesAreRemovedAndNothingElse) {
  const fs::path dir = make_dir();
  // Litter has write_file_atomically's name for a temporary: ".NAME.tmp" and mkstemp's six characters.
  write_file_atomically(dir / "plan.json", "{}\n");
  const std::set<std::string> litter = {".plan.json.tmpAb3dE9", ".RESULT.json.tmp000000", ".journal.tmpzzzzzz"};
  const std::set<std::string> kept = {"plan.json",        ".hidden",          ".x.tmp",         "x.tmpABCDEF",
                                      ".plan.json.tmpAB", ".plan.json.tmpAb-dE9", ".plan.json.tmpAbcdefg"};
  for (const auto& n : litter) std::ofstream(dir / n) << "half";
  for (const auto& n : kept) {
    if (n != "plan.json") std::ofstream(dir / n) << "mine";
  }
  fs::create_directories(dir / ".sub.tmpABCDEF");  // a directory of that name is not ours either
  std::ofstream(dir / ".sub.tmpABCDEF" / ".deep.tmpABCDEF") << "below";
  EXPECT_EQ(remove_abandoned_temporaries(dir), litter.size());
  std::set<std::string> expected = kept;
  expected.insert(".sub.tmpABCDEF");
  EXPECT_EQ(names_in(dir), expected);
  EXPECT_TRUE(fs::exists(dir / ".sub.tmpABCDEF" / ".deep.tmpABCDEF")) << "not below dir";
  EXPECT_EQ(remove_abandoned_temporaries(dir), 0u);
  EXPECT_EQ(remove_abandoned_temporaries(dir / "missing"), 0u);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace goniocal::io
