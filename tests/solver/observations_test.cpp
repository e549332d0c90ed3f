// Bad observation files are refused with the file, line and field named.
#include <gtest/gtest.h>

#include "calib/observations.h"
#include "io/error.h"

namespace goniocal::calib {
namespace {

// Expects parse (or the camera/model checks) to throw `kind` with `fragment` in the message.
void expect_refused(const std::string& text, ErrorKind kind, const std::string& fragment) {
  try {
    const ObservationSet set = parse_observations_csv(text, "obs.csv");
    check_observations_fit_camera(set, CameraSpec{2048, 2048, 5.5, 25});
    check_observations_determine_model(set, 16);
    FAIL() << "accepted: " << text;
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), kind) << e.what();
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

std::string grid_csv(int n) {
  std::string text = "point,psi_deg,phi_deg,u,v\n";
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      text += "L1," + std::to_string(i) + "," + std::to_string(j) + "," + std::to_string(100 + 50 * j) + "," +
              std::to_string(100 + 50 * i) + "\n";
  return text;
}

TEST(Observations, ParsesExtraColumnsCommentsAndCrlf) {
  const auto set = parse_observations_csv("# run 3\r\nseq,point,u,v,psi_deg,phi_deg,exposure\r\n"
                                          "1,L1,10.5,20.25,-1.5,2,100\r\n\r\n2,L2,11,21,0,0,100\r\n",
                                          "obs.csv");
  ASSERT_EQ(set.observations.size(), 2u);
  EXPECT_EQ(set.observations[0].point, "L1");
  EXPECT_DOUBLE_EQ(set.observations[0].u, 10.5);
  EXPECT_DOUBLE_EQ(set.observations[0].v, 20.25);
  EXPECT_DOUBLE_EQ(set.observations[0].psi_deg, -1.5);
  EXPECT_DOUBLE_EQ(set.observations[0].phi_deg, 2);
  EXPECT_EQ(set.observations[1].line, 5u);
}

TEST(Observations, RefusesEachKindOfBadInput) {
  expect_refused("", ErrorKind::bad_input, "empty file");
  expect_refused("point,psi_deg,u,v\nL1,0,1,1\n", ErrorKind::bad_input, "header lacks column 'phi_deg'");
  expect_refused("point,psi_deg,phi_deg,u,v\n", ErrorKind::bad_input, "no observations");
  expect_refused("point,psi_deg,phi_deg,u,v\nL1,0,0,1\n", ErrorKind::bad_input, "obs.csv:2: has 4 fields");
  expect_refused("point,psi_deg,phi_deg,u,v\nL1,0,0,nan,1\n", ErrorKind::bad_input, "obs.csv:2: field 'u' is not finite");
  expect_refused("point,psi_deg,phi_deg,u,v\nL1,0,0,1,inf\n", ErrorKind::bad_input, "field 'v' is not finite");
  expect_refused("point,psi_deg,phi_deg,u,v\nL1,0,abc,1,1\n", ErrorKind::bad_input, "field 'phi_deg' is not a number");
  expect_refused("point,psi_deg,phi_deg,u,v\nL1,0,1e400,1,1\n", ErrorKind::bad_input, "field 'phi_deg'");
  expect_refused("point,psi_deg,phi_deg,u,v\nL1,120,0,1,1\n", ErrorKind::bad_input, "'psi_deg' is outside");
  expect_refused("point,psi_deg,phi_deg,u,v\n,0,0,1,1\n", ErrorKind::bad_input, "field 'point' is empty");
  expect_refused("point,psi_deg,phi_deg,u,v\nL1,1,2,3,4\nL1,5,6,7,8\nL1,1,2,5,5\n", ErrorKind::bad_input,
                 "obs.csv:4: duplicates line 2");
  expect_refused("point,psi_deg,phi_deg,u,v\nL1,1,2,3000,4\n", ErrorKind::bad_input, "outside the 2048x2048 image");
  expect_refused("point,psi_deg,phi_deg,u,v\nL1,1,2,3,-0.6\n", ErrorKind::bad_input, "obs.csv:2: spot");
  expect_refused("point,psi_deg,phi_deg,u,v\nL1,1,2,3,4\nL1,2,2,30,40\n", ErrorKind::solve_failed,
                 "4 equations for 16 parameters");
  std::string line = "point,psi_deg,phi_deg,u,v\n";
  for (int i = 0; i < 20; ++i) line += "L1," + std::to_string(i) + ",0," + std::to_string(100 + 10 * i) + ",500\n";
  expect_refused(line, ErrorKind::solve_failed, "all spots lie on a line");
}

TEST(Observations, AcceptsAGoodGrid) {
  const auto set = parse_observations_csv(grid_csv(5), "obs.csv");
  EXPECT_NO_THROW(check_observations_fit_camera(set, CameraSpec{2048, 2048, 5.5, 25}));
  EXPECT_NO_THROW(check_observations_determine_model(set, 16));
}

TEST(Observations, CsvRoundTrips) {
  const auto set = parse_observations_csv(grid_csv(3), "obs.csv");
  const auto again = parse_observations_csv(observations_to_csv(set.observations), "again.csv");
  ASSERT_EQ(again.observations.size(), set.observations.size());
  for (size_t i = 0; i < set.observations.size(); ++i) {
    EXPECT_EQ(again.observations[i].point, set.observations[i].point);
    EXPECT_DOUBLE_EQ(again.observations[i].u, set.observations[i].u);
  }
}

TEST(Observations, TheOptionalMountColumnDefaultsToZeroAndRoundTrips) {
  EXPECT_EQ(parse_observations_csv(grid_csv(2), "obs.csv").observations[0].mount, 0);
  const auto set = parse_observations_csv("mount,point,psi_deg,phi_deg,u,v\n0,L1,1,2,3,4\n1,L1,1,2,5,6\n", "obs.csv");
  ASSERT_EQ(set.observations.size(), 2u);  // the same point and angles on another mount is no duplicate
  EXPECT_EQ(set.observations[1].mount, 1);
  EXPECT_EQ(mounts_of(set.observations), (std::vector<int>{0, 1}));
  const std::string text = observations_to_csv(set.observations);
  EXPECT_EQ(text.rfind("mount,point,", 0), 0u) << text;
  const auto again = parse_observations_csv(text, "again.csv");
  EXPECT_EQ(again.observations[1].mount, 1);
  // One mount 0 writes the published columns.
  EXPECT_EQ(observations_to_csv(parse_observations_csv(grid_csv(2), "obs.csv").observations).rfind("point,", 0), 0u);
  expect_refused("mount,point,psi_deg,phi_deg,u,v\n0,L1,1,2,3,4\n0,L1,1,2,5,6\n", ErrorKind::bad_input, "obs.csv:3: duplicates line 2");
  expect_refused("mount,point,psi_deg,phi_deg,u,v\n1.5,L1,1,2,3,4\n", ErrorKind::bad_input, "obs.csv:2: field 'mount' is not an integer");
  expect_refused("mount,point,psi_deg,phi_deg,u,v\n-1,L1,1,2,3,4\n", ErrorKind::bad_input, "field 'mount'");
  expect_refused("mount,point,psi_deg,phi_deg,u,v\n,L1,1,2,3,4\n", ErrorKind::bad_input, "field 'mount'");
}

}  // namespace
}  // namespace goniocal::calib
