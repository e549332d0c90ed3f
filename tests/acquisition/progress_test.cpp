// io::Progress as `goniocal run --resume` and `goniocal flash` use it: the rate counts only the
// items of this job, and only after the warm-up (a first update a millisecond after the start
// once printed "11627907.0 positions/s" on a resume and "1080168776.4 bytes/s" when flashing).
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "io/progress.h"

namespace goniocal {
namespace {

// Every "<rate> <unit>/s" the progress lines printed ("-" for none yet).
std::vector<std::string> rates(std::FILE* out, const std::string& unit) {
  std::string text;
  std::rewind(out);
  for (int c; (c = std::fgetc(out)) != EOF;) text += static_cast<char>(c);
  std::vector<std::string> found;
  const std::string tail = " " + unit + "/s";
  for (size_t at = text.find(tail); at != std::string::npos; at = text.find(tail, at + 1)) {
    const size_t begin = text.rfind(' ', at - 1) + 1;
    found.push_back(text.substr(begin, at - begin));
  }
  return found;
}

// A rate is honest when it does not exceed this job's own items over the warm-up: nothing can
// be faster than that before the warm-up has passed.
void expect_honest(const std::vector<std::string>& printed, double own_items) {
  ASSERT_FALSE(printed.empty());
  const double ceiling = own_items / std::chrono::duration<double>(io::kProgressWarmUp).count();
  for (const std::string& r : printed) {
    if (r == "-") continue;
    EXPECT_LE(std::stod(r), ceiling) << "printed rate " << r;
  }
}

TEST(Progress, AResumedRunRatesOnlyThePositionsOfThisSession) {
  std::FILE* out = std::tmpfile();
  ASSERT_NE(out, nullptr);
  {
    io::Progress bar("run", 1000, "positions", out);
    bar.resume_from(900);  // kept from the journal
    bar.update(901);       // the first position of this session
    bar.finish();
  }
  expect_honest(rates(out, "positions"), 1.0);
  std::fclose(out);
}

TEST(Progress, TheFirstUpdateRightAfterTheStartShowsNoRate) {
  std::FILE* out = std::tmpfile();
  ASSERT_NE(out, nullptr);
  {
    io::Progress bar("write", 1 << 20, "bytes", out);
    bar.update(4096);  // the first block, written a moment after the start
    bar.update(8192);
  }
  expect_honest(rates(out, "bytes"), 8192.0);
  std::fclose(out);
}

}  // namespace
}  // namespace goniocal
