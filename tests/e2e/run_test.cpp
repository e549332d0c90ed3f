// The product's main job end to end: goniocal run against the emulated rig (real firmware core
// on the simulated table, real protocol over a pty, real Aravis with the fake GigE camera in
// hardware-trigger mode), solved and compared with the emulator's ground truth.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>

#include "acquisition/journal.h"
#include "calib/result.h"
#include "calib/rotary_solver.h"
#include "calib/simulate.h"
#include "emulated_rig.h"

namespace goniocal {
namespace {

using namespace std::chrono_literals;
using testing::run_command;
using testing::TempDir;

const std::vector<std::string> kGrid = {"--psi", "-10", "10", "2", "--phi", "-10", "10", "2"};  // 121 positions

std::vector<std::string> with(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

TEST(RunEndToEnd, AGridIsMeasuredSolvedAndMatchesTheGroundTruth) {
  TempDir dir;
  testing::EmulatedRigProcess rig(dir);
  const std::string run_dir = (dir / "run").string();
  std::ofstream(dir / "plan.json") << R"({"psi": {"from_deg": -10, "to_deg": 10, "step_deg": 2},
                                         "phi": {"from_deg": -10, "to_deg": 10, "step_deg": 2},
                                         "keep_frames": true})";
  auto r = run_command(with(rig.run_args(run_dir), {(dir / "plan.json").string()}), 600s);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;

  const calib::CalibrationResult ours = calib::read_result_json(dir / "run" / "RESULT.json");
  const calib::CalibrationResult truth = calib::read_result_json(rig.truth);
  EXPECT_EQ(ours.n_observations, 121u);
  for (const char* name : {"ax", "ay", "u0", "v0", "k1", "p1", "p2"}) {
    const size_t k = static_cast<size_t>(*model::intrinsic_index(name));
    ASSERT_TRUE(std::isfinite(ours.std[k]) && ours.std[k] > 0) << name;
    EXPECT_LT(std::abs(ours.intrinsics[k] - truth.intrinsics[k]), 3 * ours.std[k])
        << name << ": " << ours.intrinsics[k] << " vs truth " << truth.intrinsics[k] << " sigma " << ours.std[k];
  }

  // The reported sigma is what a simulation of the same grid at the same centroid noise predicts.
  calib::SimulationConfig sim;
  sim.psi = {-10, 10, 2};
  sim.phi = {-10, 10, 2};
  sim.noise_px = std::sqrt((ours.rms_u_px * ours.rms_u_px + ours.rms_v_px * ours.rms_v_px) / 2);
  const calib::Simulation simulated = calib::simulate(sim);
  calib::ObservationSet set{"simulated", simulated.observations};
  const calib::CalibrationResult predicted = calib::solve_rotary(set, sim.camera, calib::SolveOptions{});
  const size_t ax = static_cast<size_t>(model::Intrinsic::ax);
  EXPECT_GT(ours.std[ax] / predicted.std[ax], 0.5);
  EXPECT_LT(ours.std[ax] / predicted.std[ax], 2.0);

  // Latched, not commanded, angles were journaled: they differ by the settle window at most.
  const acquisition::JournalContents journal = acquisition::read_journal(dir / "run" / "journal");
  bool any_difference = false;
  for (const auto& o : journal.observations) {
    EXPECT_LT(std::abs(o.psi_deg - o.commanded_psi_deg), 0.01);
    any_difference |= o.psi_deg != o.commanded_psi_deg;
  }
  EXPECT_TRUE(any_difference) << "every latched angle equals its command: commanded angles were journaled";
  // Kept frames reproduce the journaled centre offline.
  size_t frames = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir / "run" / "frames")) frames += entry.is_regular_file();
  EXPECT_EQ(frames, journal.observations.size());
  const auto& last = journal.observations.back();
  std::filesystem::path kept;
  for (const auto& entry : std::filesystem::directory_iterator(dir / "run" / "frames")) {
    if (entry.path().filename().string().rfind(std::to_string(100000 + last.index).substr(1), 0) == 0) kept = entry.path();
  }
  ASSERT_FALSE(kept.empty());
  int x0 = 0, y0 = 0;
  ASSERT_EQ(std::sscanf(kept.filename().c_str(), "%*d_x%d_y%d.png", &x0, &y0), 2) << kept;
  auto spot = run_command({GONIOCAL_CLI, "spot", kept.string(), "--json"}, 60s);
  ASSERT_EQ(spot.exit_code, 0) << spot.err;
  const auto measured = nlohmann::json::parse(spot.out)[0];
  EXPECT_NEAR(measured["u"].get<double>() + x0, last.u, 1e-6);
  EXPECT_NEAR(measured["v"].get<double>() + y0, last.v, 1e-6);

  for (const char* file : {"RESULT-paper.json", "camera.yaml", "camera.cameramodel", "observations.csv",
                           "report/report.md", "plan.json", "rig.json", "camera.json"}) {
    EXPECT_TRUE(std::filesystem::exists(dir / "run" / file)) << file;
  }
}

// Beyond the published method: two LEDs at measured distances as two passes of one run, the
// camera's centre 5 mm in front of the table's rotation centre. The full model finds t_RC and
// the focal length; the published model's focal length is biased by about a*t_z/d.
TEST(RunEndToEnd, TwoLedsAtTwoDistancesMakeTheCameraOffsetObservable) {
  TempDir dir;
  std::ofstream(dir / "scene.json") << R"({"t_rc_mm": [0.3, -0.2, 5.0],
      "points": [{"id": "near", "distance_m": 2.5, "direction": [0.002, -0.001, 1]},
                 {"id": "far", "distance_m": 5.0, "direction": [-0.003, 0.002, 1]}]})";
  std::ofstream(dir / "plan.json") << R"({"psi": {"from_deg": -10, "to_deg": 10, "step_deg": 2},
      "phi": {"from_deg": -10, "to_deg": 10, "step_deg": 2}, "revisit_zero_every": 0,
      "passes": [{"point": "near", "distance_m": 2.5, "distance_sigma_m": 0.001, "prompt": "switch on the near LED"},
                 {"point": "far", "distance_m": 5.0, "distance_sigma_m": 0.001, "prompt": "switch on the far LED"}]})";
  testing::EmulatedRigProcess rig(dir, {"--scene", (dir / "scene.json").string()});
  auto args = with(rig.run_args((dir / "run").string()), {(dir / "plan.json").string()});
  // A pass prompt with nobody at a terminal is refused before anything moves...
  auto refused = run_command(args, 60s);
  EXPECT_EQ(refused.exit_code, 2) << refused.err;
  EXPECT_NE(refused.err.find("--on-pass"), std::string::npos) << refused.err;
  // ...and a relay (here: the emulator's control socket) switches the LEDs instead.
  args.push_back("--on-pass");
  args.push_back("echo 'led {point}' | socat - UNIX-CONNECT:" + (dir / "control").string() + " > /dev/null");
  auto r = run_command(args, 600s);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;

  const calib::CalibrationResult full = calib::read_result_json(dir / "run" / "RESULT.json");
  const calib::CalibrationResult paper = calib::read_result_json(dir / "run" / "RESULT-paper.json");
  const calib::CalibrationResult truth = calib::read_result_json(rig.truth);
  EXPECT_EQ(full.model, "full");
  ASSERT_TRUE(full.t_rc_mm && full.t_rc_std_mm);
  EXPECT_LT(std::abs((*full.t_rc_mm)[2] - 5.0), 3 * (*full.t_rc_std_mm)[2] + 0.05) << (*full.t_rc_mm)[2];
  const size_t ax = static_cast<size_t>(model::Intrinsic::ax);
  EXPECT_LT(std::abs(full.intrinsics[ax] - truth.intrinsics[ax]), 3 * full.std[ax]);
  EXPECT_GT(std::abs(paper.intrinsics[ax] - truth.intrinsics[ax]), 3 * paper.std[ax])
      << "ignoring a 5 mm offset must bias the published model's focal length";
}

TEST(RunEndToEnd, ADryRunPrintsThePlanAndMovesNothing) {
  auto r = run_command({GONIOCAL_CLI, "run", "--dry-run"}, 60s);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("639 positions (625 grid, 14 zero revisits)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("estimated duration"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("expected uncertainty at 0.060 px centroid noise: ax 0.1"), std::string::npos) << r.out;
}

TEST(RunEndToEnd, ARigFaultStopsTheRunWithInstructionsAndKeepsTheJournal) {
  TempDir dir;
  testing::EmulatedRigProcess rig(dir, {"--inject-at", "20", "estop on"});
  auto r = run_command(with(rig.run_args((dir / "run").string()), kGrid), 600s);
  EXPECT_EQ(r.exit_code, 7) << r.out << r.err;
  EXPECT_NE(r.err.find("--resume"), std::string::npos) << r.err;
  const acquisition::JournalContents journal = acquisition::read_journal(dir / "run" / "journal");
  ASSERT_FALSE(journal.notes.empty());
  EXPECT_EQ(journal.notes.back().kind, "fault");
}

}  // namespace
}  // namespace goniocal
