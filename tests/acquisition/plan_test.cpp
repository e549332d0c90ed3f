#include "acquisition/plan.h"

#include <gtest/gtest.h>

#include <cmath>

#include "io/error.h"

namespace goniocal::acquisition {
namespace {

std::string error_of(const std::string& json_text) {
  try {
    parse_plan(json_text, "test.json");
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::bad_input);
    return e.what();
  }
  ADD_FAILURE() << "accepted: " << json_text;
  return {};
}

TEST(Plan, ThePublishedGridIs625PositionsInSerpentineOrderWithZeroRevisits) {
  Plan plan;
  const auto all = positions(plan);
  int grid = 0, zeros = 0;
  for (const auto& p : all) (p.kind == PositionKind::grid ? grid : zeros)++;
  EXPECT_EQ(grid, 625);
  EXPECT_EQ(zeros, 1 + 12 + 1) << "one before, one every 50, one after the last partial block";
  EXPECT_EQ(all.front().kind, PositionKind::zero_revisit);
  EXPECT_EQ(all[1].psi_deg, -12);
  EXPECT_EQ(all[1].phi_deg, -12);
  EXPECT_EQ(all[25].phi_deg, 12) << "end of the first row";
  EXPECT_EQ(all[26].psi_deg, -11);
  EXPECT_EQ(all[26].phi_deg, 12) << "serpentine: the second row runs back";
  for (size_t i = 0; i < all.size(); ++i) EXPECT_EQ(all[i].index, static_cast<int>(i));
}

TEST(Plan, SeveralLedsArePassesOverTheSameGrid) {
  Plan plan = parse_plan(R"({"psi": {"from_deg": -1, "to_deg": 1, "step_deg": 1},
                             "phi": {"from_deg": -1, "to_deg": 1, "step_deg": 1}, "revisit_zero_every": 0,
                             "passes": [{"point": "near", "distance_m": 2.5}, {"point": "far", "distance_m": 5}]})",
                         "t");
  const auto all = positions(plan);
  ASSERT_EQ(all.size(), 18u);
  EXPECT_EQ(all[8].pass, 0);
  EXPECT_EQ(all[9].pass, 1);
  EXPECT_EQ(plan.passes[1].point_id, "far");
}

TEST(Plan, RoundTripsThroughJson) {
  Plan plan;
  plan.psi.step_deg = 0.5;
  plan.passes = {{"a", 2.5, 0.002, "switch on LED a"}, {"b", 5.0, 0.003, ""}};
  Plan back = parse_plan(plan_to_json(plan), "roundtrip");
  EXPECT_EQ(positions(back).size(), positions(plan).size());
  EXPECT_EQ(back.passes[0].prompt, "switch on LED a");
  EXPECT_EQ(back.passes[1].distance_sigma_m, 0.003);
}

TEST(Plan, EveryBadFieldIsNamed) {
  EXPECT_NE(error_of(R"({"psy": {}})").find("unknown key 'psy'"), std::string::npos);
  EXPECT_NE(error_of(R"({"psi": {"step_deg": 0}})").find("'psi.step_deg' = 0 is outside"), std::string::npos);
  EXPECT_NE(error_of(R"({"psi": {"from_deg": 5, "to_deg": -5}})").find("'psi.to_deg' is below"), std::string::npos);
  EXPECT_NE(error_of(R"({"passes": []})").find("'passes' must be a non-empty array"), std::string::npos);
  EXPECT_NE(error_of(R"({"passes": [{"point": "a"}, {"point": "a"}]})").find("repeats id 'a'"), std::string::npos);
  EXPECT_NE(error_of(R"({"passes": [{"distance_m": -1}]})").find("'passes[0].distance_m'"), std::string::npos);
  EXPECT_NE(error_of(R"({"exposures_per_position": 1.5})").find("must be an integer"), std::string::npos);
  EXPECT_NE(error_of(R"({"serpentine": "yes"})").find("true or false"), std::string::npos);
  EXPECT_NE(error_of("{not json").find("not valid JSON"), std::string::npos);
  EXPECT_NE(error_of("[1, 2]").find("must be a JSON object"), std::string::npos);
}

TEST(Plan, ABoardPlanIsViewsOnlyAndRefusesWhatBelongsToLeds) {
  const Plan plan = parse_plan(R"({"board": "plain:9x6:25", "psi": {"from_deg": -6, "to_deg": 6, "step_deg": 3}})", "board");
  EXPECT_EQ(plan.board, "plain:9x6:25");
  EXPECT_EQ(plan.revisit_zero_every, 0);
  const auto all = positions(plan);
  EXPECT_EQ(all.size(), 5u * 25u);
  for (const auto& p : all) EXPECT_EQ(p.kind, PositionKind::grid);
  EXPECT_EQ(parse_plan(plan_to_json(plan), "roundtrip").board, plan.board);
  EXPECT_NE(error_of(R"({"board": ""})").find("'board' is empty"), std::string::npos);
  EXPECT_NE(error_of(R"({"board": 7})").find("'board' must be a board spec"), std::string::npos);
  EXPECT_NE(error_of(R"({"board": "improved", "revisit_zero_every": 10})").find("'revisit_zero_every'"), std::string::npos);
  EXPECT_NE(error_of(R"({"board": "improved", "passes": [{"point": "a"}]})").find("belong to LED plans"), std::string::npos);
  EXPECT_NE(error_of(R"({"board": "improved", "exposures_per_position": 3})").find("one exposure per view"), std::string::npos);
}

}  // namespace
}  // namespace goniocal::acquisition
