// Inputs the fuzz targets tests/fuzz/observations_csv_fuzz.cpp and result_json_fuzz.cpp found,
// replayed through the same functions.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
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

// Found by fuzz.observations_csv: with the point column not first, an id "#L1" was accepted, and
// observations_to_csv (point first) turned its row into a comment: the row was lost on reading.
TEST(ObservationsRegression, PointIdStartingWithHashIsRefused) {
  try {
    parse_observations_csv("u,v,psi_deg,phi_deg,point\n1,2,0,0,A\n3,4,1,1,#L1\n", "in.csv");
    FAIL() << "accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::bad_input);
    EXPECT_NE(std::string(e.what()).find("in.csv:3"), std::string::npos) << e.what();
  }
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
  try {
    result_from_json(j.dump(), "RESULT.json");
    FAIL() << "accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::bad_input);
    EXPECT_NE(std::string(e.what()).find("RESULT.json"), std::string::npos) << e.what();
  }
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
