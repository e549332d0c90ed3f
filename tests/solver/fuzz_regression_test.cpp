// Inputs the fuzz targets tests/fuzz/observations_csv_fuzz.cpp and result_json_fuzz.cpp found,
// replayed through the same functions.
#include <gtest/gtest.h>

#include <string>

#include "calib/observations.h"
#include "calib/result.h"
#include "io/error.h"

namespace goniocal::calib {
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

// Found by fuzz.result_json: a number too large for a double is nlohmann's out_of_range, not a
// parse_error, and escaped result_from_json as a foreign exception.
TEST(ResultRegression, NumberOverflowIsBadInput) {
  try {
    result_from_json("{\"model\": \"rotary\", \"intrinsics\": 0.0052359638314e958}", "night1/RESULT.json");
    FAIL() << "accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::bad_input);
    EXPECT_NE(std::string(e.what()).find("night1/RESULT.json"), std::string::npos) << e.what();
  }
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
}  // namespace goniocal::calib
