// Inputs the fuzz targets (tests/fuzz/*_fuzz.*) found, and the hand-made inputs that showed
// what their invariants caught, replayed through the same functions: each must now be refused
// as bad input naming the file, row, key or field (or, as a journal's last line, treated as
// torn), or, for the flasher, end with a message that says what state the flash is in.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

#include "acquisition/journal.h"
#include "acquisition/plan.h"
#include "calib/observations.h"
#include "calib/result.h"
#include "child_process.h"
#include "emulation/emulated_rig.h"
#include "plant_config.h"
#include "flash/flasher.h"
#include "goniocal/protocol/wire.h"
#include "io/error.h"
#include "reply_line.h"

namespace goniocal {
namespace {

using goniocal::testing::TempDir;

// What `call` throws as goniocal::Error (checked to be bad input), "" when it does not throw.
template <typename F>
std::string bad_input_of(F&& call) {
  try {
    call();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::bad_input) << e.what();
    return e.what();
  }
  return "";
}

std::filesystem::path write_file(const TempDir& dir, const std::string& name, const std::string& text) {
  const auto path = dir.path() / name;
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

}  // namespace

namespace acquisition {
namespace {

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

std::string error_of(const std::filesystem::path& path) {
  return bad_input_of([&] { read_journal(path); });
}

// Found by fuzz.journal: a float index out of int's range was converted with get<int>
// (undefined behaviour; in practice a garbage index that could pass the duplicate check).
TEST(JournalRegression, IndexOutOfIntRangeIsCorruption) {
  TempDir dir;
  const auto path = write_file(dir, "journal.jsonl", line(position("1e99")) + line(position("1")));
  const std::string what = error_of(path);
  EXPECT_NE(what.find("line 1"), std::string::npos) << what;
  EXPECT_NE(what.find("'index'"), std::string::npos) << what;
}

TEST(JournalRegression, FractionalIndexIsCorruption) {
  TempDir dir;
  const std::string what = error_of(write_file(dir, "journal.jsonl", line(position("2.5")) + line(position("3"))));
  EXPECT_NE(what.find("'index'"), std::string::npos) << what;
}

// A count that does not fit 32 bits was silently wrapped: a wrong latched angle, not an error.
TEST(JournalRegression, LatchedCountsBeyond32BitsAreCorruption) {
  TempDir dir;
  const std::string what = error_of(write_file(dir, "journal.jsonl", line(position("0", "4294967297")) + line(position("1"))));
  EXPECT_NE(what.find("'latched_psi_counts'"), std::string::npos) << what;
}

// As the last line the same record is a torn write: ignored, its bytes counted as torn.
TEST(JournalRegression, OutOfRangeLastLineIsTorn) {
  TempDir dir;
  const std::string good = line(position("0"));
  const std::string bad = line(position("-1e300"));
  const auto contents = read_journal(write_file(dir, "journal.jsonl", good + bad));
  ASSERT_EQ(contents.observations.size(), 1u);
  EXPECT_EQ(contents.valid_bytes, good.size());
  EXPECT_EQ(contents.torn_bytes, bad.size());
}

// Found by fuzz.plan: a number too large for a double is nlohmann's out_of_range, not a
// parse_error, and escaped parse_plan as a foreign exception (the CLI's catch-all, no file named).
TEST(PlanRegression, NumberOverflowIsBadInput) {
  const std::string what = bad_input_of([&] { parse_plan("{\"exposure_us\": 1e999}", "night1/plan.json"); });
  EXPECT_NE(what.find("night1/plan.json"), std::string::npos) << what;
}

}  // namespace
}  // namespace acquisition

namespace calib {
namespace {

// Found by fuzz.observations_csv: the reader accepts any finite u, but the writer printed each
// row into a 256-byte buffer, so u = 1e300 cut the row off and merged it with the next.
TEST(ObservationsRegression, HugeFiniteSpotSurvivesTheWriter) {
  const auto set = parse_observations_csv("point,psi_deg,phi_deg,u,v\nA,1,2,1e300,5\nA,1,3,4,-1e300\n", "in.csv");
  const auto back = parse_observations_csv(observations_to_csv(set.observations), "out.csv");
  ASSERT_EQ(back.observations.size(), 2u);
  EXPECT_DOUBLE_EQ(back.observations[0].u, 1e300);
  EXPECT_DOUBLE_EQ(back.observations[1].v, -1e300);
  EXPECT_EQ(back.observations[1].point, "A");
}

// Found by fuzz.observations_csv: with the point column not first, an id "#L1" was accepted, and
// observations_to_csv (point first) turned its row into a comment: the row was lost on reading.
TEST(ObservationsRegression, PointIdStartingWithHashIsRefused) {
  const std::string what = bad_input_of([&] { parse_observations_csv("u,v,psi_deg,phi_deg,point\n1,2,0,0,A\n3,4,1,1,#L1\n", "in.csv"); });
  EXPECT_NE(what.find("in.csv:3"), std::string::npos) << what;
}

// Found by fuzz.result_json under ASan: a correlation matrix with a short row was read past the
// end of the row (const operator[] of nlohmann does not check bounds).
TEST(ResultRegression, ShortCorrelationRowIsBadInputNotAnOverflow) {
  CalibrationResult r;
  r.model = "rotary";
  r.correlation_names = {"ax", "ay"};
  r.correlation = Eigen::MatrixXd::Identity(2, 2);
  nlohmann::json j = nlohmann::json::parse(result_to_json(r));
  ASSERT_NO_THROW(result_from_json(j.dump(), "whole.json"));  // the file is fine but for the row
  j["correlation"]["matrix"][1] = nlohmann::json::array({0.0});
  const std::string what = bad_input_of([&] { result_from_json(j.dump(), "RESULT.json"); });
  EXPECT_NE(what.find("RESULT.json"), std::string::npos) << what;
}

// Found by fuzz.result_json: a number too large for a double is nlohmann's out_of_range, not a
// parse_error, and escaped result_from_json as a foreign exception.
TEST(ResultRegression, NumberOverflowIsBadInput) {
  const std::string what = bad_input_of([&] { result_from_json("{\"model\": \"rotary\", \"intrinsics\": 0.0052359638314e958}", "night1/RESULT.json"); });
  EXPECT_NE(what.find("night1/RESULT.json"), std::string::npos) << what;
}

// Found by fuzz.result_json: get<int>() of 1e99 (and get<size_t>() of -5.5) is a float-to-integer
// conversion out of range, undefined behaviour that UBSan stops at.
TEST(ResultRegression, IntegerFieldsOutOfRangeAreBadInput) {
  for (const char* camera : {"{\"width\": 1e99, \"height\": 10}", "{\"width\": 10, \"height\": -5.5}",
                             "{\"width\": 4294967296, \"height\": 10}"}) {
    try {
      result_from_json(std::string("{\"model\": \"rotary\", \"camera\": ") + camera + "}", "RESULT.json");
      FAIL() << "accepted " << camera;
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::bad_input);
      EXPECT_NE(std::string(e.what()).find("camera."), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace calib

namespace emulation {
namespace {

// Found by fuzz.scene's invariants (hand-made inputs): a 'lit' that names no point was accepted,
// and the rig then showed no LED at all; the run failed later with "no spot", far from the cause.
TEST(SceneRegression, LitMustNameOneOfThePoints) {
  TempDir dir;
  const auto path = write_file(dir, "scene.json", R"({"points": [{"id": "near"}, {"id": "far"}], "lit": "middle"})");
  const std::string what = bad_input_of([&] { load_scene(path.string()); });
  EXPECT_NE(what.find(path.string()), std::string::npos) << what;
  EXPECT_NE(what.find("'lit'"), std::string::npos) << what;
  // The default points are there when 'points' is not.
  EXPECT_NE(bad_input_of([&] { load_scene(write_file(dir, "l2.json", R"({"lit": "L2"})").string()); }), "");
  EXPECT_EQ(load_scene(write_file(dir, "l1.json", R"({"lit": "L1"})").string()).lit_point, "L1");
}

// An empty id means "the first point" to the rig's `led` command, and two points with one id
// cannot be told apart: both were accepted.
TEST(SceneRegression, PointIdsAreNonEmptyAndDistinct) {
  TempDir dir;
  std::string what = bad_input_of([&] { load_scene(write_file(dir, "a.json", R"({"points": [{"id": ""}]})").string()); });
  EXPECT_NE(what.find("'points[0].id' is empty"), std::string::npos) << what;
  what = bad_input_of([&] {
    load_scene(write_file(dir, "b.json", R"({"points": [{"id": "A"}, {"id": "B"}, {"id": "A"}]})").string());
  });
  EXPECT_NE(what.find("'points[2].id' repeats the id 'A'"), std::string::npos) << what;
}

}  // namespace
}  // namespace emulation

namespace sim {
namespace {

// Found by a hand-made input while checking what fuzz.plant_config reaches (its runs came after
// the fix): a "camera" that is not an object was iterated as one, and nlohmann's
// invalid_iterator escaped (no file, no key named).
TEST(PlantConfigRegression, CameraThatIsNotAnObjectNamesFileAndKey) {
  TempDir dir;
  for (const char* text : {R"({"camera": 5})", R"({"camera": [1]})"}) {
    const auto path = write_file(dir, "plant.json", text);
    EmulatorOptions options;
    try {
      load_plant_config(path.string(), options);
      FAIL() << "accepted " << text;
    } catch (const std::runtime_error& e) {
      EXPECT_EQ(std::string(e.what()), path.string() + ": camera: expected an object");
    }
  }
}

}  // namespace
}  // namespace sim

namespace flash {
namespace {

// Found by fuzz.firmware_image's invariants (hand-made input): data records at 0xFFFFFFF0 after
// an extended address of 0xFFFF loaded as an image whose end() wrapped round to 0x10.
TEST(FirmwareImageRegression, DataPastFourGiBIsRefused) {
  TempDir dir;
  const std::string zeros(64, '0');
  const auto path = write_file(dir, "wrap.hex", ":02000004FFFFFC\n:20FFF000" + zeros + "F1\n:00000001FF\n");
  const std::string what = bad_input_of([&] { load_firmware_image(path); });
  EXPECT_NE(what.find(path.string()), std::string::npos) << what;
  EXPECT_NE(what.find("0xfffffff0 runs past the end of the 32-bit address space"), std::string::npos) << what;
}

// Found by fuzz.an3155 in its first 20 s: a GO unanswered after a flash that wrote and verified
// every byte said only "no answer to GO", as if the flash had failed. The recorded dialogue is
// the seed tests/fuzz/corpus/an3155/flash_no_go (byte 0 is the target's mode byte).
TEST(FlashRegression, UnansweredGoAfterVerifySaysTheImageIsWritten) {
  std::ifstream in(std::string(GONIOCAL_SOURCE_DIR) + "/tests/fuzz/corpus/an3155/flash_no_go", std::ios::binary);
  const std::vector<uint8_t> dialogue((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_GT(dialogue.size(), 1000u);
  for (bool go : {false, true}) {
    fuzz::ReplyLine line(dialogue.data() + 1, dialogue.size() - 1);
    Bootloader bootloader(line);
    FlashOptions options;
    options.start_after = go;
    if (!go) {
      EXPECT_EQ(flash_image(bootloader, fuzz::tiny_image(), options).bytes_verified, fuzz::tiny_image().bytes.size());
      continue;
    }
    try {
      flash_image(bootloader, fuzz::tiny_image(), options);
      FAIL() << "GO without an answer succeeded";
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::communication);
      EXPECT_NE(std::string(e.what()).find("no answer to GO"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("written and verified, only not started"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace flash
}  // namespace goniocal
