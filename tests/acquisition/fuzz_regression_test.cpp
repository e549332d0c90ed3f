// Inputs the fuzz targets tests/fuzz/journal_fuzz.cpp and plan_fuzz.cpp found, replayed through
// read_journal and parse_plan: each must be refused with Error(bad_input) saying where (or, as a
// journal's last line, treated as torn).
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <string>

#include "acquisition/journal.h"
#include "acquisition/plan.h"
#include "child_process.h"
#include "goniocal/protocol/wire.h"
#include "io/error.h"

namespace goniocal::acquisition {
namespace {

using goniocal::testing::TempDir;

// A record with a correct checksum, so only its contents are wrong.
std::string line(const std::string& json) {
  char crc[16];
  std::snprintf(crc, sizeof crc, " *%08x\n", gp_crc32(reinterpret_cast<const uint8_t*>(json.data()), json.size()));
  return json + crc;
}

std::string position(const std::string& index, const std::string& latched_psi = "0") {
  return "{\"type\":\"position\",\"index\":" + index +
         ",\"pass\":0,\"point\":\"0\",\"kind\":\"grid\",\"commanded_psi_deg\":0,\"commanded_phi_deg\":0,"
         "\"latched_psi_counts\":" + latched_psi +
         ",\"latched_phi_counts\":0,\"psi_deg\":0,\"phi_deg\":0,\"trigger_count\":1,\"mcu_ticks\":0,"
         "\"frame_id\":0,\"camera_timestamp_ns\":0,\"host_timestamp_ns\":0,\"settle_ms\":0,\"exposure_us\":2000,"
         "\"exposures\":1,\"u\":1,\"v\":2,\"sigma_u\":0,\"sigma_v\":0,\"peak\":1,\"snr\":1,\"size\":1,\"spot_flags\":0}";
}

std::filesystem::path write(const TempDir& dir, const std::string& text) {
  const auto path = dir.path() / "journal.jsonl";
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

std::string error_of(const std::filesystem::path& path) {
  try {
    read_journal(path);
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::bad_input);
    return e.what();
  }
  return "";
}

// Found by fuzz.journal: a float index out of int's range was converted with get<int>
// (undefined behaviour; in practice a garbage index that could pass the duplicate check).
TEST(JournalRegression, IndexOutOfIntRangeIsCorruption) {
  TempDir dir;
  const auto path = write(dir, line(position("1e99")) + line(position("1")));
  const std::string what = error_of(path);
  EXPECT_NE(what.find("line 1"), std::string::npos) << what;
  EXPECT_NE(what.find("'index'"), std::string::npos) << what;
}

TEST(JournalRegression, FractionalIndexIsCorruption) {
  TempDir dir;
  const std::string what = error_of(write(dir, line(position("2.5")) + line(position("3"))));
  EXPECT_NE(what.find("'index'"), std::string::npos) << what;
}

// A count that does not fit 32 bits was silently wrapped: a wrong latched angle, not an error.
TEST(JournalRegression, LatchedCountsBeyond32BitsAreCorruption) {
  TempDir dir;
  const std::string what = error_of(write(dir, line(position("0", "4294967297")) + line(position("1"))));
  EXPECT_NE(what.find("'latched_psi_counts'"), std::string::npos) << what;
}

// As the last line the same record is a torn write: ignored, its bytes counted as torn.
TEST(JournalRegression, OutOfRangeLastLineIsTorn) {
  TempDir dir;
  const std::string good = line(position("0"));
  const std::string bad = line(position("-1e300"));
  const auto contents = read_journal(write(dir, good + bad));
  ASSERT_EQ(contents.observations.size(), 1u);
  EXPECT_EQ(contents.valid_bytes, good.size());
  EXPECT_EQ(contents.torn_bytes, bad.size());
}

// Found by fuzz.plan: a number too large for a double is nlohmann's out_of_range, not a
// parse_error, and escaped parse_plan as a foreign exception (the CLI's catch-all, no file named).
TEST(PlanRegression, NumberOverflowIsBadInput) {
  try {
    parse_plan("{\"exposure_us\": 1e999}", "night1/plan.json");
    FAIL() << "accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::bad_input);
    EXPECT_NE(std::string(e.what()).find("night1/plan.json"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace goniocal::acquisition
